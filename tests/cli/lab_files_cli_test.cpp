// Issue 28 through the command as a user types it: a German lab export to a parameter set, the
// unit slips that must stop before one, and a measured wheel profile on the running wagon.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "io/lab_files.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::decimal;

std::string params(const char* name) { return (test::source_dir() / "params" / name).string(); }

// The export of the issue: semicolons, decimal commas, five metadata lines above the header
// `Zeit;Weg;Kraft` and the unit row `ms;mm;kN`, Latin-1 with CRLF as the DAQ's Windows PC wrote it.
fs::path german_export(const fs::path& dir, bool unit_row = true) {
  const auto r = test::make_lab_record();
  std::string s = test::to_latin1("Messprogramm: catman\r\nPrüfstand: UIC-Doppelschakengehänge, quer\r\nDatum;17.12.2026\r\n"
                                  "Abtastrate;200 Hz\r\nBemerkung;Wagen leer\r\nZeit;Weg;Kraft\r\n");
  if (unit_row) s += "ms;mm;kN\r\n";
  for (size_t i = 0; i < r.t.size(); ++i)
    s += decimal(r.t[i], 1, ',') + ";" + decimal(r.x[i], 5, ',') + ";" + decimal(r.F[i], 4, ',') + "\r\n";
  const fs::path f = dir / "abkling_quer.csv";
  test::write(f, s);
  return f;
}

TEST(CliLabFiles, AGermanExportGoesFromSidecarToParameterSet) {
  const auto dir = test::scratch_dir("cli-german");
  const fs::path f = german_export(dir);
  const auto sc = test::uicfit("sidecar " + f.string() + " --kind decay --direction lateral --mass 3391");
  ASSERT_EQ(sc.status, 0) << sc.out;
  for (const char* said : {"delimiter ';' (detected)", "decimal mark ',' (detected)", "header line 6 (detected: 5 preamble lines above it)",
                           "unit row on line 7 (detected)", "encoding latin-1, CRLF line ends (detected)", "time unit ms (unit row)"})
    EXPECT_NE(sc.out.find(said), std::string::npos) << said << "\n" << sc.out;
  const auto ins = test::uicfit("inspect " + f.string());
  ASSERT_EQ(ins.status, 0) << ins.out;
  EXPECT_NE(ins.out.find("read: text: delimiter ';', decimal ',', header line 6 (5 preamble lines), unit row, latin-1, CRLF"),
            std::string::npos) << ins.out;
  EXPECT_NE(ins.out.find("read: time: column 1 'Zeit', ms (sidecar; the unit row (line 7) agrees)"), std::string::npos) << ins.out;
  const auto fit = test::uicfit("fit " + f.string() + " --out " + (dir / "fits").string());
  ASSERT_EQ(fit.status, 0) << fit.out;
  EXPECT_NE(fit.out.find("converged"), std::string::npos) << fit.out;
  const auto j = nlohmann::json::parse(test::slurp(dir / "fits/abkling_quer.json"));
  EXPECT_TRUE(j["plausibility"]["plausible"].get<bool>());
  EXPECT_NEAR(j["plausibility"]["force_checks"][0]["ratio"].get<double>(), 1.0, 0.02);
  const auto rg = test::uicfit("regen --base " + params("hbbills311-empty.toml") + " --fit " + (dir / "fits/abkling_quer.json").string() +
                               " --out " + (dir / "set.toml").string());
  EXPECT_EQ(rg.status, 0) << rg.out;
  EXPECT_TRUE(fs::exists(dir / "set.toml"));
  fs::remove_all(dir);
}

TEST(CliLabFiles, UnitSlipsStopBeforeAParameterSet) {
  const auto dir = test::scratch_dir("cli-slip");
  // The unit row says ms: a sidecar that says s is refused at reading.
  const fs::path f = german_export(dir);
  ASSERT_EQ(test::uicfit("sidecar " + f.string() + " --kind decay --direction lateral --mass 3391").status, 0);
  std::string toml = test::slurp(dir / "abkling_quer.toml");
  toml.replace(toml.find("time = \"ms\""), 11, "time = \"s\"");
  test::write(dir / "abkling_quer.toml", toml);
  const auto ins = test::uicfit("inspect " + f.string());
  EXPECT_EQ(ins.status, 1) << ins.out;
  EXPECT_NE(ins.out.find("the sidecar says time = \"s\" but the unit row (line 7)"), std::string::npos) << ins.out;
  // Without the unit row nothing in the file contradicts it: the fit is implausible, exit 1, no
  // parameter file; regen refuses it and writes nothing.
  fs::remove(dir / "abkling_quer.toml");
  german_export(dir, false);
  ASSERT_EQ(test::uicfit("sidecar " + f.string() + " --kind decay --direction lateral --mass 3391 --time-unit s").status, 0);
  const auto fit = test::uicfit("fit " + f.string() + " --out " + (dir / "fits").string());
  EXPECT_EQ(fit.status, 1) << fit.out;
  EXPECT_NE(fit.out.find("IMPLAUSIBLE"), std::string::npos) << fit.out;
  EXPECT_NE(fit.out.find("a record in ms declared s?"), std::string::npos) << fit.out;
  EXPECT_FALSE(fs::exists(dir / "fits/abkling_quer.toml"));
  const auto rg = test::uicfit("regen --base " + params("hbbills311-empty.toml") + " --fit " + (dir / "fits/abkling_quer.json").string() +
                               " --out " + (dir / "set.toml").string());
  EXPECT_EQ(rg.status, 1) << rg.out;
  EXPECT_NE(rg.out.find("implausible"), std::string::npos) << rg.out;
  EXPECT_FALSE(fs::exists(dir / "set.toml"));
  // A mass in tonnes never gets a sidecar.
  fs::remove(dir / "abkling_quer.toml");
  const auto t = test::uicfit("sidecar " + f.string() + " --kind decay --direction lateral --mass 3.391");
  EXPECT_NE(t.status, 0);
  EXPECT_NE(t.out.find("a mass in tonnes?"), std::string::npos) << t.out;
  fs::remove_all(dir);
}

TEST(CliLabFiles, AMeasuredWheelOnUic60RunsSixtySeconds) {
  const auto dir = test::scratch_dir("cli-wheel");
  const fs::path fmt = test::source_dir() / "tests/data/contact/formats";
  const std::string prof = " --wheel-profile " + (fmt / "Car7216_0001r.whl").string() + " --rail-profile " + (fmt / "MBench_UIC60_v3.prr").string();
  const auto tb = test::uicfit("contact table --params " + params("hbbills311-empty.toml") + prof + " --out " + (dir / "t.csv").string());
  ASSERT_EQ(tb.status, 0) << tb.out;
  EXPECT_NE(tb.out.find("contact geometry of Car7216_0001r.whl on MBench_UIC60_v3.prr"), std::string::npos) << tb.out;
  EXPECT_NE(tb.out.find("equivalent conicity"), std::string::npos) << tb.out;
  const auto run = test::uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 100 --duration 60" + prof +
                                " --out " + (dir / "run.csv").string());
  ASSERT_EQ(run.status, 0) << run.out;
  const auto j = nlohmann::json::parse(test::slurp(dir / "run.json"));
  EXPECT_NEAR(j["duration_s"].get<double>(), 60.0, 1e-9) << j.dump();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
