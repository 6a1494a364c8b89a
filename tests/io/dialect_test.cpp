// Files as labs write them (issue 28): each dialect and binary format of one record, read by a
// sidecar that `uicfit sidecar` wrote with nothing but kind, direction and mass, must give the
// plain CSV's samples and the same fit.
#include <gtest/gtest.h>

#include <cstdio>
#include <cctype>
#include <cstdlib>
#include <functional>

#include "common/error.hpp"
#include "fit/fit.hpp"
#include "io/binary_data.hpp"
#include "io/dialect.hpp"
#include "io/measurement.hpp"
#include "io/sidecar.hpp"
#include "lab_binary.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::decimal;
using test::LabRecord;
using test::row;

io::SidecarRequest decay_request() {
  io::SidecarRequest q;
  q.kind = "decay";
  q.direction = "lateral";
  q.mass = 3391.0;
  return q;
}

// The reference: a plain CSV (',' '.', ms, mm, kN) with a sidecar written by hand.
Measurement plain(const fs::path& dir, const LabRecord& r) {
  std::string csv = "t,x,F\n";
  for (size_t i = 0; i < r.t.size(); ++i) csv += row(r, i, test::ms_mm_kN(), ',', '.') + "\n";
  test::write(dir / "plain.csv", csv);
  test::write(dir / "plain.toml", "[test]\nname = \"plain\"\nkind = \"decay\"\ndirection = \"lateral\"\n[rig]\nmass = 3391.0\n"
                                  "[channels]\ntime = \"t\"\ndisplacement = \"x\"\nforce = \"F\"\n"
                                  "[units]\ntime = \"ms\"\ndisplacement = \"mm\"\nforce = \"kN\"\n");
  return read_measurement(dir / "plain.csv");
}

struct Dialect {
  std::string name, file;
  std::function<void(const fs::path&, const LabRecord&)> write;
  std::vector<std::string> notes;  // each must be among the sidecar's notes
};

std::string lines(const LabRecord& r, test::Printed p, char sep, char dec, const std::string& eol) {
  std::string s;
  for (size_t i = 0; i < r.t.size(); ++i) s += row(r, i, p, sep, dec) + eol;
  return s;
}

std::vector<Dialect> dialects() {
  std::vector<Dialect> d;
  d.push_back({"german", "versuch.csv",
               [](const fs::path& f, const LabRecord& r) {
                 test::write(f, "Prüfstand: UIC-Doppelschakengehänge\nDatum;17.12.2026\nVersuch;Abklingversuch quer\n"
                                "Messrate;200 Hz\nBemerkung;leer\nZeit;Weg;Kraft\nms;mm;kN\n" +
                                    lines(r, test::ms_mm_kN(), ';', ',', "\n"));
               },
               {"delimiter ';' (detected)", "decimal mark ',' (detected)", "header line 6 (detected: 5 preamble lines above it)",
                "unit row on line 7 (detected)", "time unit ms (unit row)", "displacement unit mm (unit row)"}});
  d.push_back({"tab, units in header cells", "tab.txt",
               [](const fs::path& f, const LabRecord& r) {
                 test::write(f, "Zeit [s]\tWeg [mm]\tKraft [kN]\n" + lines(r, test::s_mm_kN(), '\t', '.', "\n"));
               },
               {"delimiter tab (detected)", "time unit s (header cell)", "force unit kN (header cell)"}});
  d.push_back({"Latin-1, CRLF, um and N", "latin1.csv",
               [](const fs::path& f, const LabRecord& r) {
                 test::write(f, test::to_latin1("Prüfstand Gärtnerstraße\r\nKanäle: 3\r\nZeit/s;Weg/µm;Kraft/N\r\n") +
                                    lines(r, test::s_um_N(), ';', ',', "\r\n"));
               },
               {"encoding latin-1, CRLF line ends (detected)", "displacement unit µm (header cell)", "force unit N (header cell)"}});
  d.push_back({"UTF-8 with BOM, CRLF, quoted cells", "bom.csv",
               [](const fs::path& f, const LabRecord& r) {
                 std::string s = "\xEF\xBB\xBF\"t (s)\",\"x (mm)\",\"F (kN)\"\r\n";
                 for (size_t i = 0; i < r.t.size(); ++i)
                   s += "\"" + decimal(r.t[i], 4) + "\"," + decimal(r.x[i], 5) + "," + decimal(r.F[i], 4) + "\r\n";
                 test::write(f, s);
               },
               {"delimiter ',' (detected)", "encoding utf-8 with BOM, CRLF line ends (detected)", "time unit s (header cell)"}});
  d.push_back({"whitespace-aligned, units as name suffixes", "aligned.dat",
               [](const fs::path& f, const LabRecord& r) {
                 std::string s = "# exported by rigctl 2.1\n      t_ms        x_mm      F_kN\n";
                 char b[128];
                 for (size_t i = 0; i < r.t.size(); ++i) {
                   std::snprintf(b, sizeof b, "%12s%12s%10s\n", decimal(r.t[i], 1).c_str(), decimal(r.x[i], 5).c_str(),
                                 decimal(r.F[i], 4).c_str());
                   s += b;
                 }
                 test::write(f, s);
               },
               {"delimiter runs of blanks (detected)", "time unit ms (name suffix)", "displacement unit mm (name suffix)"}});
  d.push_back({"HDF5 with unit attributes", "rig.h5", [](const fs::path& f, const LabRecord& r) { test::write_hdf5(f, r); },
               {"time unit s (unit attribute)", "displacement unit mm (unit attribute)", "force unit kN (unit attribute)"}});
  d.push_back({"MATLAB v5, column vectors", "rig5.mat",
               [](const fs::path& f, const LabRecord& r) { test::write_mat(f, r, MAT_FT_MAT5, false); },
               {"time channel 't' (by its name)"}});
  d.push_back({"MATLAB v7.3, row vectors", "rig73.mat",
               [](const fs::path& f, const LabRecord& r) { test::write_mat(f, r, MAT_FT_MAT73, true); },
               {"time channel 't' (by its name)"}});
  return d;
}

void expect_same_samples(const Measurement& a, const Measurement& ref) {
  ASSERT_EQ(a.t.size(), ref.t.size());
  ASSERT_EQ(a.force.size(), ref.force.size());
  auto close = [](double u, double v) { return std::abs(u - v) <= 1e-12 * std::max(std::abs(v), 1e-3); };
  for (size_t i = 0; i < ref.t.size(); ++i) {
    ASSERT_TRUE(close(a.t[i], ref.t[i])) << "t[" << i << "] " << a.t[i] << " vs " << ref.t[i];
    ASSERT_TRUE(close(a.x[i], ref.x[i])) << "x[" << i << "] " << a.x[i] << " vs " << ref.x[i];
    ASSERT_TRUE(close(a.force[i], ref.force[i])) << "F[" << i << "] " << a.force[i] << " vs " << ref.force[i];
  }
  EXPECT_NEAR(a.sample_rate, ref.sample_rate, 1e-9 * ref.sample_rate);
}

// One test per dialect: the file written, its sidecar from kind, direction and mass alone, the
// samples against the plain CSV's, the fit against the plain CSV's.
class EveryDialect : public ::testing::TestWithParam<size_t> {};

TEST_P(EveryDialect, ReadsToThePlainCsvsSamplesAndFit) {
  const Dialect d = dialects()[GetParam()];
  const auto dir = test::scratch_dir("dialects");
  const LabRecord rec = test::make_lab_record();
  const Measurement ref = plain(dir, rec);
  const fit::FitResult ref_fit = fit::fit_tests({ref}, {});
  ASSERT_TRUE(ref_fit.converged) << ref_fit.termination;
  ASSERT_EQ(ref_fit.force_checks.size(), 1u);
  EXPECT_TRUE(ref_fit.force_checks[0].agrees);
  EXPECT_NEAR(ref_fit.force_checks[0].ratio, 1.0, 0.02);
  const fs::path f = dir / d.file;
  d.write(f, rec);
  std::vector<std::string> notes;
  ASSERT_NO_THROW(io::write_sidecar_template(f, decay_request(), &notes));
  for (const auto& want : d.notes)
    EXPECT_NE(std::find(notes.begin(), notes.end(), want), notes.end()) << "no note '" << want << "' among the sidecar's";
  const Measurement m = read_measurement(f);
  expect_same_samples(m, ref);
  EXPECT_FALSE(m.format_notes.empty());
  const fit::FitResult r = fit::fit_tests({m}, {});
  ASSERT_TRUE(r.converged) << r.termination;
  for (int p = 0; p < 4; ++p) {
    const double se = ref_fit.params[p].std_error.value_or(0);
    EXPECT_NEAR(r.params[p].value, ref_fit.params[p].value, 1e-3 * se + 1e-9 * std::abs(ref_fit.params[p].value))
        << ref_fit.params[p].name;
  }
  // scripts/fuzz seeds its dialect, HDF5 and MAT targets with these files.
  if (const char* keep = std::getenv("UICFIT_KEEP_LAB_FILES")) {
    fs::create_directories(keep);
    fs::copy_file(f, fs::path(keep) / d.file, fs::copy_options::overwrite_existing);
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(LabFiles, EveryDialect, ::testing::Range<size_t>(0, dialects().size()), [](const auto& info) {
  const std::string name = dialects()[info.param].name;  // a copy: the vector is a temporary
  std::string n;
  for (char c : name) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return n;
});

TEST(LabFiles, MatFilesWithoutUnitsTakeTheOnePlausibleUnitAndSaySo) {
  const auto dir = test::scratch_dir("matunits");
  test::write_mat(dir / "r.mat", test::make_lab_record(), MAT_FT_MAT5, false);
  std::vector<std::string> notes;
  io::write_sidecar_template(dir / "r.mat", decay_request(), &notes);
  auto has = [&](const std::string& s) {
    return std::any_of(notes.begin(), notes.end(), [&](const std::string& n) { return n.starts_with(s); });
  };
  EXPECT_TRUE(has("time unit s (guessed: no unit in the file; as s the record is 200 Hz for"));
  EXPECT_TRUE(has("displacement unit mm (guessed"));
  EXPECT_TRUE(has("force unit kN (guessed"));
  const std::string toml = test::slurp(dir / "r.toml");
  EXPECT_NE(toml.find("type = \"mat\""), std::string::npos);
  EXPECT_NE(toml.find("file = \"r.mat\""), std::string::npos);
  fs::remove_all(dir);
}

std::string expect_sidecar_error(const std::string& csv, const io::SidecarRequest& q = decay_request()) {
  const auto dir = test::scratch_dir("sniff");
  test::write(dir / "r.csv", csv);
  std::string what;
  try {
    io::draft_sidecar(dir / "r.csv", q);
    ADD_FAILURE() << "expected the sidecar to be refused";
  } catch (const Error& e) {
    what = e.what();
  }
  fs::remove_all(dir);
  return what;
}

TEST(LabFiles, TwoPlausibleTimeUnitsAreRefusedWithTheOptionThatSettlesIt) {
  // 0.05 steps for 1000: 20 Hz for 1000 s as seconds, 20 kHz for 1 s as milliseconds.
  std::string csv = "t,x\n";
  for (int i = 0; i < 20000; ++i) csv += decimal(5 * i, 2) + "," + decimal(4000 + (i % 50) * 37, 2) + "\n";
  const std::string e = expect_sidecar_error(csv);
  EXPECT_NE(e.find("2 units stay plausible"), std::string::npos) << e;
  EXPECT_NE(e.find("--time-unit s | ms"), std::string::npos) << e;
  // With the option it goes through, and says so.
  auto q = decay_request();
  q.time_unit = "ms";
  const auto dir = test::scratch_dir("sniff2");
  test::write(dir / "r.csv", csv);
  const auto d = io::draft_sidecar(dir / "r.csv", q);
  EXPECT_NE(std::find(d.notes.begin(), d.notes.end(), "time unit ms (--time-unit)"), d.notes.end());
  fs::remove_all(dir);
}

TEST(LabFiles, AnOptionThatContradictsTheFileIsRefused) {
  std::string csv = "Zeit [ms];Weg [mm]\n";
  const auto r = test::make_lab_record();
  for (size_t i = 0; i < r.t.size(); ++i) csv += decimal(r.t[i], 1) + ";" + decimal(r.x[i], 5) + "\n";
  auto q = decay_request();
  q.time_unit = "s";
  const std::string e = expect_sidecar_error(csv, q);
  EXPECT_NE(e.find("--time-unit s contradicts the header cell, which says ms"), std::string::npos) << e;
}

TEST(LabFiles, UnknownChannelNamesNeedTheChannelOptions) {
  std::string csv = "a,b\n";
  for (int i = 0; i < 50; ++i) csv += decimal(i * 50, 4) + "," + decimal(i, 1) + "\n";
  const std::string e = expect_sidecar_error(csv);
  EXPECT_NE(e.find("name it with --time-channel"), std::string::npos) << e;
  EXPECT_NE(e.find("'a', 'b'"), std::string::npos) << e;
}

TEST(LabFiles, ImplausibleMassIsRefusedByTheSidecarWriter) {
  auto q = decay_request();
  q.mass = 4.1;
  const std::string e = expect_sidecar_error("t,x\n0,1\n0.005,2\n0.01,3\n", q);
  EXPECT_NE(e.find("a mass in tonnes?"), std::string::npos) << e;
}

// ---------------------------------------------------------------- the reader's hints

const char* kSidecar = R"([test]
name = "r"
kind = "decay"
direction = "lateral"
[rig]
mass = 3391.0
[channels]
time = "Zeit"
displacement = "Weg"
[units]
time = "ms"
displacement = "mm"
)";

std::string expect_read_error(const std::string& csv, const std::string& toml = kSidecar) {
  const auto dir = test::scratch_dir("hint");
  test::write(dir / "r.csv", csv);
  test::write(dir / "r.toml", toml);
  std::string what;
  try {
    read_measurement(dir / "r.csv");
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    what = e.what();
  }
  fs::remove_all(dir);
  return what;
}

std::string german(bool unit_row, char sep = ';', char dec = ',', bool preamble = false) {
  const auto r = test::make_lab_record();
  std::string s = preamble ? "Versuch;Abklingversuch\nDatum;17.12.2026\n" : "";
  s += std::string("Zeit") + sep + "Weg\n" + (unit_row ? std::string("ms") + sep + "mm\n" : "");
  for (size_t i = 0; i < r.t.size(); ++i) s += decimal(r.t[i], 1, dec) + sep + decimal(r.x[i], 5, dec) + "\n";
  return s;
}

TEST(LabFiles, TheReadersErrorsNameTheFormatKeyThatFixesThem) {
  std::string with_format = std::string(kSidecar) + "[format]\ndelimiter = \";\"\n";
  EXPECT_NE(expect_read_error(german(false), kSidecar).find("[format] delimiter = \";\""), std::string::npos);
  EXPECT_NE(expect_read_error(german(false), with_format).find("[format] decimal = \",\""), std::string::npos);
  EXPECT_NE(expect_read_error(german(true, ';', '.'), with_format).find("[format] unit_row = true"), std::string::npos);
  const std::string h = expect_read_error(german(false, ';', '.', true), with_format);
  EXPECT_NE(h.find("line 3 names it"), std::string::npos) << h;
  EXPECT_NE(h.find("[format] header_line = 3"), std::string::npos) << h;
}

TEST(LabFiles, AUnitRowThatContradictsTheSidecarIsAnError) {
  std::string toml = std::string(kSidecar) + "[format]\ndelimiter = \";\"\ndecimal = \",\"\nunit_row = true\n";
  const size_t p = toml.find("time = \"ms\"");
  toml.replace(p, 11, "time = \"s\"");
  const std::string e = expect_read_error(german(true), toml);
  EXPECT_NE(e.find("r.toml:11"), std::string::npos) << e;
  EXPECT_NE(e.find("the sidecar says time = \"s\" but the unit row (line 2)"), std::string::npos) << e;
  EXPECT_NE(e.find("says ms"), std::string::npos) << e;
  EXPECT_NE(e.find("factor 1000"), std::string::npos) << e;
}

TEST(LabFiles, Latin1WithoutItsDeclarationNamesTheEncodingKey) {
  std::string csv = test::to_latin1("Prüfung\n") + german(false, ';', '.');
  std::string toml = std::string(kSidecar) + "[format]\ndelimiter = \";\"\nheader_line = 2\n";
  const std::string e = expect_read_error(csv, toml);
  EXPECT_NE(e.find("r.csv:1"), std::string::npos) << e;
  EXPECT_NE(e.find("[format] encoding = \"latin-1\""), std::string::npos) << e;
}

TEST(LabFiles, ADamagedMatFileIsRefusedBeforeMatioAllocatesWhatItClaims) {
  const fs::path f = test::source_dir() / "tests/data/io/mat5-claims-2gb.mat";
  ASSERT_EQ(io::binary_kind(f), io::BinaryKind::mat);
  try {
    io::list_channels(f, io::BinaryKind::mat);
    ADD_FAILURE() << "a damaged MAT-file was listed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("MAT-file damaged or truncated: the element at byte 128 claims"), std::string::npos) << e.what();
  }
}

TEST(LabFiles, AFileThatIsNotAMatFileNeverReachesMatio) {
  const fs::path f = test::source_dir() / "tests/data/io/not-a-mat-file.mat";
  EXPECT_FALSE(io::binary_kind(f).has_value());
  try {
    io::list_channels(f, io::BinaryKind::mat);
    ADD_FAILURE() << "listed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a MAT-file"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- pieces

TEST(Dialect, HeaderCellsGiveNameAndUnit) {
  auto h = [](const char* c) {
    const auto p = io::parse_header_cell(c);
    return p.name + "|" + p.unit + "|" + p.unit_from;
  };
  EXPECT_EQ(h("Weg [mm]"), "Weg|mm|header cell");
  EXPECT_EQ(h("Kraft/kN"), "Kraft|kN|header cell");
  EXPECT_EQ(h("t (s)"), "t|s|header cell");
  EXPECT_EQ(h("s/\xc2\xb5m"), "s|\xc2\xb5m|header cell");
  EXPECT_EQ(h("Zeit in ms"), "Zeit|ms|header cell");
  EXPECT_EQ(h("x_mm"), "x|mm|name suffix");
  EXPECT_EQ(h("F_kN"), "F|kN|name suffix");
  EXPECT_EQ(h("t_ms"), "t|ms|name suffix");
  EXPECT_EQ(h("F_max"), "F_max||");  // not a unit: part of the name
  EXPECT_EQ(h("x"), "x||");
}

TEST(Dialect, ChannelNamesInEnglishAndGerman) {
  using io::Quantity;
  for (const char* t : {"t", "time", "Zeit", "TIME_1", "zeit"}) EXPECT_EQ(io::channel_quantity(t), Quantity::time) << t;
  for (const char* x : {"x", "s", "disp", "Displacement", "Weg", "weg2"}) EXPECT_EQ(io::channel_quantity(x), Quantity::length) << x;
  for (const char* f : {"F", "force", "Kraft", "load"}) EXPECT_EQ(io::channel_quantity(f), Quantity::force) << f;
  EXPECT_FALSE(io::channel_quantity("temperature").has_value());
}

TEST(Dialect, CellsQuotesAndNumbers) {
  EXPECT_EQ(io::split_cells("a;\"b;c\";d", ';'), (std::vector<std::string>{"a", "b;c", "d"}));
  EXPECT_EQ(io::split_cells("  1.5   2.5\t3 ", ' '), (std::vector<std::string>{"1.5", "2.5", "3"}));
  EXPECT_EQ(io::split_cells("\"say \"\"hi\"\"\",2", ','), (std::vector<std::string>{"say \"hi\"", "2"}));
  EXPECT_EQ(io::parse_number("1,25", ','), 1.25);
  EXPECT_EQ(io::parse_number("-3,5e-2", ','), -0.035);
  EXPECT_FALSE(io::parse_number("1.000,5", ',').has_value());  // thousands marks are not guessed
  EXPECT_FALSE(io::parse_number("1,25", '.').has_value());
  EXPECT_EQ(io::parse_number("+7", '.'), 7.0);
}

}  // namespace
}  // namespace uicfit
