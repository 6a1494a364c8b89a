#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::uicfit;

const std::string kMeas = (test::source_dir() / "measurements").string();

TEST(Cli, HelpExplainsEveryCommandWithUnits) {
  const auto top = uicfit("--help");
  EXPECT_EQ(top.status, 0);
  for (const char* c : {"inspect", "rig", "fit", "compare", "report", "wagon", "regen", "verify"})
    EXPECT_NE(top.out.find(c), std::string::npos) << c;
  const auto fit = uicfit("fit --help");
  EXPECT_NE(fit.out.find("[N/m]"), std::string::npos) << fit.out;
  EXPECT_NE(fit.out.find("--zero-shift"), std::string::npos);
  const auto sim = uicfit("rig simulate --help");
  for (const char* u : {"[kg]", "[N/m]", "[N]", "[N s/m]", "[m]", "[s]", "[Hz]"}) EXPECT_NE(sim.out.find(u), std::string::npos) << u;
  EXPECT_EQ(uicfit("fit --no-such-option x.csv").status, 2);
  EXPECT_EQ(uicfit("").status, 2);
}

// A start at which the model cannot be evaluated (c = 1e7 N s/m overdamps every phase) makes Ceres
// log "Terminating: Residual and Jacobian evaluation failed." through glog. Without --verbose the
// terminal shows uicfit's own message only, which carries what Ceres said; with it, glog's line too.
TEST(Cli, NoThirdPartyLogLinesUnlessVerbose) {
  const auto d = test::scratch_dir("cli-glog");
  const std::string args = "fit " + kMeas + "/lat-empty-decay-01.toml --start c=1e7 --starts 1 --out " + d.string();
  const auto quiet = uicfit(args);
  EXPECT_EQ(quiet.status, 1) << quiet.out;
  EXPECT_NE(quiet.out.find("uicfit: error: lat-empty-decay-01: fit failed"), std::string::npos) << quiet.out;
  EXPECT_NE(quiet.out.find("Residual and Jacobian evaluation failed"), std::string::npos) << quiet.out;
  EXPECT_EQ(quiet.out.find("InitGoogleLogging"), std::string::npos) << quiet.out;
  EXPECT_EQ(quiet.out.find("trust_region_minimizer.cc"), std::string::npos) << quiet.out;
  const auto loud = uicfit(args + " --verbose");
  EXPECT_EQ(loud.status, 1);
  EXPECT_NE(loud.out.find("trust_region_minimizer.cc"), std::string::npos) << loud.out;
}

TEST(Cli, InspectEveryBundledRecording) {
  const auto r = uicfit("inspect --json " + kMeas + "/*.csv");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.size(), 9u);
}

// Each bad-input class through the command line: a message naming the place, exit 1, and the
// good file beside it still reported.
TEST(Cli, BadInputsAreClearErrorsWithNonZeroExit) {
  const auto d = test::scratch_dir("cli-bad");
  const std::string toml = test::slurp(test::source_dir() / "measurements/lat-empty-decay-01.toml");
  const std::string csv = test::slurp(test::source_dir() / "measurements/lat-empty-decay-01.csv");
  auto rep = [](std::string s, const std::string& a, const std::string& b) { return s.replace(s.find(a), a.size(), b); };
  struct Case { std::string name, toml, csv, needle; };
  const std::vector<Case> cases = {
      {"unknown-key", rep(toml, "kind =", "kindd ="), csv, "unknown key 'kindd'"},
      {"bad-kind", rep(toml, "\"decay\"", "\"sweep\""), csv, "unknown kind 'sweep'"},
      {"bad-unit", rep(toml, "displacement = \"mm\"", "displacement = \"furlong\""), csv, "unknown unit 'furlong'"},
      {"zero-mass", rep(toml, "mass = 3391.0", "mass = 0"), csv, "mass must be > 0"},
      {"no-column", toml, rep(csv, "t,x", "t,y"), "column 'x'"},
      {"not-number", toml, rep(csv, "0.015000,47.70300", "0.015000,4x"), ":5:2: column 'x': '4x' is not a number"},
      {"nan", toml, rep(csv, "0.015000,47.70300", "nan,47.70300"), "time of this sample is missing"},
      {"short-row", toml, rep(csv, "0.015000,47.70300", "0.015000"), ":5: short line"},
      {"empty", toml, "", "empty file"},
      {"few", toml, "t,x\n0,1\n0.1,2\n", "only 2 samples"},
      {"time", toml, rep(csv, "0.015000,", "0.005000,"), "not strictly increasing"},
      {"binary", toml, rep(csv, "0.015000", std::string("0.01\0\0", 6)), "binary data"},
      {"utf8", toml, rep(csv, "0.015000", "0.0\xfe"), "invalid UTF-8"},
  };
  for (const auto& c : cases) {
    test::write(d / (c.name + ".toml"), rep(c.toml, "lat-empty-decay-01", c.name));
    test::write(d / (c.name + ".csv"), c.csv);
    const auto r = uicfit("inspect " + (d / (c.name + ".csv")).string() + " " + kMeas + "/lat-empty-decay-02.csv");
    EXPECT_EQ(r.status, 1) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.name), std::string::npos) << c.name << ": the message names the file: " << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find("lat-empty-decay-02 "), std::string::npos) << c.name << ": the good file is still reported";
    EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  }
  // Missing sidecar.
  test::write(d / "lonely.csv", csv);
  const auto r = uicfit("inspect " + (d / "lonely.csv").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("missing sidecar"), std::string::npos) << r.out;
  // A fit of a bad file among good ones: the good one is written, the bad one is not, exit 1.
  const auto out = d / "fits";
  const auto f = uicfit("fit --quiet --out " + out.string() + " " + (d / "nan.csv").string() + " " + kMeas + "/lat-empty-decay-02.csv");
  EXPECT_EQ(f.status, 1) << f.out;
  EXPECT_TRUE(fs::exists(out / "lat-empty-decay-02.json"));
  EXPECT_FALSE(fs::exists(out / "nan.json"));
  fs::remove_all(d);
}

TEST(Cli, RigSimulateAndWagonInertia) {
  const auto d = test::scratch_dir("cli-rig");
  const auto r = uicfit("rig simulate --mass 3391 --k 2e5 --k1 1.5e6 --T0 2000 --c 800 --x0 0.05 --duration 2 --rate 100 --out " +
                        (d / "a.csv").string() + " --solver cvode");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string csv = test::slurp(d / "a.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,x,v,F,f,phase");
  EXPECT_NE(csv.find("slip"), std::string::npos);
  const auto bad = uicfit("rig simulate --k -5 --out " + (d / "b.csv").string());
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.out.find("out of range"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("command line: option '--k'"), std::string::npos) << bad.out;  // named as typed
  EXPECT_FALSE(fs::exists(d / "b.csv"));
  const auto w = uicfit("wagon inertia --params " + (test::source_dir() / "params/hbbills311-au.toml").string());
  ASSERT_EQ(w.status, 0) << w.out;
  const auto j = nlohmann::json::parse(w.out);
  EXPECT_NEAR(j["com"][2].get<double>(), 0.489, 5e-4);
  const auto too_high = uicfit("wagon inertia --params " + (test::source_dir() / "params/hbbills311-au.toml").string() +
                               " --freight-density 100");
  EXPECT_EQ(too_high.status, 1);
  EXPECT_NE(too_high.out.find("largest height d4"), std::string::npos) << too_high.out;
  fs::remove_all(d);
}

}  // namespace
}  // namespace uicfit

namespace uicfit {
namespace {
// compare --json carries the fields: metrics[] with name, unit, measured, fitted,
// band95 and within_noise, and a top-level consistent; the same seed gives the same bands.
TEST(Cli, CompareJsonHasBandsAndVerdicts) {
  const fs::path out = test::scratch_dir("cli-compare");
  ASSERT_EQ(test::uicfit("fit --quiet --out " + out.string() + " " + kMeas + "/lat-empty-decay-02.csv").status, 0);
  const std::string fit = (out / "lat-empty-decay-02.json").string();
  const auto a = test::uicfit("compare --json --realisations 40 --out " + (out / "fig").string() + " " + fit);
  ASSERT_EQ(a.status, 0) << a.out;
  const auto j = nlohmann::json::parse(a.out.substr(a.out.find("[\n")));
  ASSERT_EQ(j.size(), 1u);
  EXPECT_TRUE(j[0]["consistent"].is_boolean());
  EXPECT_EQ(j[0]["realisations"], 40);
  int judged = 0;
  for (const auto& m : j[0]["metrics"]) {
    for (const char* k : {"name", "unit", "measured", "fitted", "band95", "within_noise"}) EXPECT_TRUE(m.contains(k)) << k;
    if (m["judged"].get<bool>()) {
      ++judged;
      EXPECT_LE(m["band95"][0].get<double>(), m["band95"][1].get<double>());
      EXPECT_TRUE(m["within_noise"].is_boolean());
    }
  }
  EXPECT_GE(judged, 8);
  const auto b = test::uicfit("compare --json --realisations 40 --out " + (out / "fig").string() + " " + fit);
  EXPECT_EQ(nlohmann::json::parse(b.out.substr(b.out.find("[\n")))[0]["metrics"], j[0]["metrics"]);
  EXPECT_NE(test::uicfit("compare --realisations -1 " + fit).status, 0);
}

// The bundled records' loop verdicts as the manual (docs/loops.md) states them: every decay and forced test
// consistent except the worn link's decay (6 of 20 judged metrics outside, 2 far outside), and
// lat-empty-decay-01 with 1 of 20 outside.
TEST(Cli, BundledLoopVerdictsAreTheReadmes) {
  const fs::path out = test::scratch_dir("cli-verdicts");
  ASSERT_EQ(test::uicfit("fit --quiet --out " + out.string() + " " + kMeas + "/*.csv").status, 0);
  const std::string readme = test::manual_text();
  for (const auto& e : fs::directory_iterator(out)) {
    if (e.path().extension() != ".json") continue;
    const auto r = test::uicfit("compare --json --out " + (out / "fig").string() + " " + e.path().string());
    ASSERT_EQ(r.status, 0) << r.out;
    const auto c = nlohmann::json::parse(r.out.substr(r.out.find("[\n")))[0];
    const std::string name = c["test"];
    int far = 0;
    for (const auto& m : c["metrics"]) far += m["far_outside"].get<bool>() ? 1 : 0;
    if (name == "lat-empty-decay-worn") {
      EXPECT_FALSE(c["consistent"].get<bool>());
      EXPECT_EQ(c["outside"], 6);
      EXPECT_EQ(c["judged"], 20);
      EXPECT_EQ(far, 2);
      EXPECT_NE(readme.find("is not (6 of 20 outside, two far outside"), std::string::npos);
    } else {
      EXPECT_TRUE(c["consistent"].get<bool>()) << name;
      EXPECT_EQ(c["outside"], name == "lat-empty-decay-01" ? 1 : 0) << name;
    }
  }
  EXPECT_NE(readme.find("1 of 20\nfor lat-empty-decay-01"), std::string::npos);
}
}  // namespace
}  // namespace uicfit

namespace uicfit {
namespace {
// Every bundled CSV without its sidecar: the missing-sidecar error names the command; the
// template it writes, with the kind, direction and mass of the bundled sidecar, reads back to
// the same recording (samples, duration, ranges) as the bundled sidecar gives; a second call
// does not overwrite it.
TEST(Cli, SidecarTemplateRoundTripsTheBundledRecordings) {
  const fs::path dir = test::scratch_dir("cli-sidecar");
  int n = 0;
  for (const auto& e : fs::directory_iterator(kMeas)) {
    if (e.path().extension() != ".csv") continue;
    const fs::path csv = dir / e.path().filename();
    fs::copy_file(e.path(), csv, fs::copy_options::overwrite_existing);
    const auto miss = test::uicfit("inspect " + csv.string());
    EXPECT_NE(miss.status, 0);
    EXPECT_NE(miss.out.find("uicfit sidecar"), std::string::npos) << miss.out;
    const auto ref = nlohmann::json::parse(test::uicfit("inspect --json " + e.path().string()).out)[0];
    const std::string kind = ref["kind"].get<std::string>();
    // A decay's model needs the mass; a forced test's has none (issue 45): --mass optional there.
    const auto bare = test::uicfit("sidecar " + csv.string() + " --kind " + kind + " --direction " + ref["direction"].get<std::string>());
    if (kind == "decay") {
      EXPECT_NE(bare.status, 0);
      EXPECT_NE(bare.out.find("a decay test needs --mass KG"), std::string::npos) << bare.out;
    } else {
      ASSERT_EQ(bare.status, 0) << bare.out;
      fs::path toml = csv;
      toml.replace_extension(".toml");
      EXPECT_NE(test::slurp(toml).find("# mass = "), std::string::npos);
      fs::remove(toml);
    }
    const auto w = test::uicfit("sidecar " + csv.string() + " --kind " + kind + " --direction " +
                                ref["direction"].get<std::string>() + " --mass " + std::to_string(ref["mass_kg"].get<double>()));
    ASSERT_EQ(w.status, 0) << w.out;
    const auto got = nlohmann::json::parse(test::uicfit("inspect --json " + csv.string()).out)[0];
    EXPECT_EQ(got["samples"], ref["samples"]) << csv;
    EXPECT_NEAR(got["duration_s"].get<double>(), ref["duration_s"].get<double>(), 1e-9) << csv;
    for (int k = 0; k < 2; ++k)
      EXPECT_NEAR(got["displacement_mm"][k].get<double>(), ref["displacement_mm"][k].get<double>(), 1e-9) << csv;
    if (ref.contains("force_kn"))
      EXPECT_NEAR(got["force_kn"][1].get<double>(), ref["force_kn"][1].get<double>(), 1e-9) << csv;
    const auto again = test::uicfit("sidecar " + csv.string() + " --kind decay --direction lateral --mass 1");
    EXPECT_NE(again.status, 0);
    EXPECT_NE(again.out.find("not overwritten"), std::string::npos) << again.out;
    ++n;
  }
  EXPECT_EQ(n, 9);
}
}  // namespace
}  // namespace uicfit
