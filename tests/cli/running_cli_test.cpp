// wagon run and wagon critical-speed through the real binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <regex>
#include <sstream>
#include <vector>

#include "cli_util.hpp"
#include "test_util.hpp"

namespace uicfit::test {
namespace {

std::string params(const char* name) { return (source_dir() / "params" / name).string(); }

// wagon curve: the page, the JSON's quasi-static values and their limits; the speed is required in
// one of its two forms; the CSV carries the carbody accelerations.
TEST(CliRunning, WagonCurveWritesItsQuasiStaticValuesAndPage) {
  const auto dir = scratch_dir("cli-curve");
  const auto r = uicfit("wagon curve --params " + params("hbbills311-empty.toml") +
                        " --radius -450 --cant 80 --cant-deficiency 100 --transition 40 --curve-length 80 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto js = nlohmann::json::parse(slurp(dir / "curve.json"));
  const auto& c = js["curve"];
  EXPECT_NEAR(c["cant_deficiency_mm"].get<double>(), 100.0, 1e-6);
  EXPECT_EQ(c["zone"].get<int>(), 3);  // 450 m at 100 mm: small-radius curves (at 90 mm it would test none)
  EXPECT_NEAR(c["Y_qst_limit_kN"].get<double>(), 30 + 10500 / 450.0, 1e-9);
  // A right curve (R < 0): the rails are pushed to the right's outside, the sum Y to the left (+).
  EXPECT_GT(c["sumY_expected_kN"].get<double>(), 0.0);
  EXPECT_NEAR(c["sumY_qst_total_kN"].get<double>(), c["sumY_expected_kN"].get<double>(), 0.05 * c["sumY_expected_kN"].get<double>());
  EXPECT_EQ(js["track"]["kind"], "curve with transitions");
  EXPECT_NE(r.out.find("Y_qst [kN]"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "index.html"));
  EXPECT_NE(slurp(dir / "index.html").find("could not be checked against the standard"), std::string::npos);
  const std::string header = slurp(dir / "curve.csv").substr(0, 2000);
  for (const char* c : {"acc_y_1", "acc_z_1", "acc_y_2", "acc_z_2"}) EXPECT_NE(header.find(c), std::string::npos) << c;
  const auto none = uicfit("wagon curve --params " + params("hbbills311-empty.toml") + " --radius 450 --out " + (dir / "x").string());
  EXPECT_EQ(none.status, 1) << none.out;
  EXPECT_NE(none.out.find("give --speed KMH or --cant-deficiency MM"), std::string::npos) << none.out;
  const auto both = uicfit("wagon curve --params " + params("hbbills311-empty.toml") + " --radius 450 --speed 60 --cant-deficiency 50 --out " +
                           (dir / "y").string());
  EXPECT_EQ(both.status, 2) << both.out;  // the two exclude each other
}

// A measured track file: a bad value is refused with its file, line and column, and it replaces
// the generated irregularities rather than adding to them.
TEST(CliRunning, ATrackFileIsReadOrRefusedWithItsLine) {
  const auto dir = scratch_dir("cli-track");
  std::ofstream(dir / "bad.csv") << "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n0,0,0,0\n5,0,abc,0\n";
  const auto bad = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 60 --duration 4 --track-file " +
                          (dir / "bad.csv").string() + " --out " + (dir / "bad-run.csv").string());
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_NE(bad.out.find("bad.csv:3:3: column 'vertical_mm'"), std::string::npos) << bad.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad-run.csv"));
  std::ofstream good(dir / "good.csv");
  good << "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n";
  for (int i = 0; i <= 200; ++i) good << i << "," << 2 * std::sin(i / 7.0) << "," << 3 * std::sin(i / 11.0) << "," << std::sin(i / 5.0) << "\n";
  good.close();
  const auto twice = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 60 --duration 4 --irregularity random --track-file " +
                            (dir / "good.csv").string() + " --out " + (dir / "twice.csv").string());
  EXPECT_EQ(twice.status, 1) << twice.out;
  const auto ok = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 60 --duration 4 --settle 1 --track-file " +
                         (dir / "good.csv").string() + " --out " + (dir / "good-run.csv").string());
  ASSERT_EQ(ok.status, 0) << ok.out;
  const auto js = nlohmann::json::parse(slurp(dir / "good-run.json"));
  EXPECT_GT(js["en14363"]["carbody"]["acc_z_rms_m_s2"][0].get<double>(), 0.0);  // the vertical input moves the body
  // A recording car's German export (Latin-1, ';', decimal comma, km): read, and the run inside it.
  std::ofstream de(dir / "export.csv", std::ios::binary);
  de << "Messfahrt 2026-11-03\r\nKm [km];Richtung [mm];H\xF6he [mm];\xDC" "berh\xF6hung [mm]\r\n";
  for (int i = 0; i <= 800; ++i) {
    std::string row = std::to_string(0.00025 * i) + ";" + std::to_string(2 * std::sin(i / 28.0)) + ";" + std::to_string(std::sin(i / 44.0)) + ";0.0";
    for (auto& c : row)
      if (c == '.') c = ',';
    de << row << "\r\n";
  }
  de.close();
  const auto german = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 60 --duration 4 --settle 1 --track-file " +
                             (dir / "export.csv").string() + " --out " + (dir / "de-run.csv").string());
  EXPECT_EQ(german.status, 0) << german.out;
  EXPECT_NE(german.out.find("delimiter ';', decimal ',', header line 2 (1 preamble lines), latin-1, CRLF (detected)"), std::string::npos) << german.out;
  EXPECT_NE(german.out.find("chainage: column 1 'Km [km]' in km (header cell)"), std::string::npos) << german.out;
  // The same kilometres under a metre header: refused, and nothing written.
  std::ofstream km(dir / "km.csv");
  km << "chainage_m,alignment_mm,vertical_mm,cross_level_mm\n";
  for (int i = 0; i <= 800; ++i) km << 0.00025 * i << ",1,0,0\n";
  km.close();
  const auto in_km = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 60 --duration 4 --track-file " +
                            (dir / "km.csv").string() + " --out " + (dir / "km-run.csv").string());
  EXPECT_EQ(in_km.status, 1) << in_km.out;
  EXPECT_NE(in_km.out.find("the chainage reads as kilometres, state its unit as km"), std::string::npos) << in_km.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "km-run.csv"));
  // A run longer than the file: refused with both ranges.
  const auto longer = uicfit("wagon run --params " + params("hbbills311-empty.toml") + " --speed 100 --duration 10 --track-file " +
                             (dir / "good.csv").string() + " --out " + (dir / "long-run.csv").string());
  EXPECT_EQ(longer.status, 1) << longer.out;
  EXPECT_NE(longer.out.find("the run covers s = 15 to "), std::string::npos) << longer.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "long-run.csv"));
}

TEST(CliRunning, WagonRunWritesTraceAndSummary) {
  const auto dir = scratch_dir("cli-run");
  const auto out = dir / "run.csv";
  const auto r = uicfit("wagon run --params " + params("hbbills311-h2o.toml") +
                        " --speed 80 --duration 6 --irregularity bump --amplitude 4 --settle 0 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto js = nlohmann::json::parse(slurp(dir / "run.json"));
  for (const char* k : {"wheelset_u_max_mm", "en14363", "dominant_frequency_hz", "limit_cycle", "diagnostic", "verdict"})
    EXPECT_TRUE(js.contains(k)) << k;
  for (const char* k : {"settle_s", "YQ_2m", "sumY_2m_kN", "sumY_rms_100m_max_kN", "sumY_rms_limit_kN", "passed"})
    EXPECT_TRUE(js["en14363"].contains(k)) << k;
  EXPECT_EQ(js["en14363"]["settle_s"].get<double>(), 0.0);
  EXPECT_EQ(js["verdict"].get<std::string>().rfind("EN 14363: passed", 0), 0u) << js["verdict"];
  // The bump of 4 mm moves the wheelsets by about as much.
  EXPECT_GT(js["wheelset_u_max_mm"][0].get<double>(), 1.0);
  EXPECT_LT(js["wheelset_u_max_mm"][0].get<double>(), 14.0);
  const std::string csv = slurp(out);
  EXPECT_EQ(csv.substr(0, 8), "t,s,V,bo");
  EXPECT_NE(r.out.find("(Y/Q)_2m, 99.85 % [-]"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "run.svg"));
  // Bad choices are usage errors; nothing is written.
  const auto bad = uicfit("wagon run --params " + params("hbbills311-h2o.toml") + " --speed 80 --irregularity wavy --out " +
                          (dir / "bad.csv").string());
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.csv"));
  const auto curve = uicfit("wagon run --params " + params("hbbills311-h2o.toml") + " --speed 80 --track curve --out " +
                            (dir / "c.csv").string());
  EXPECT_EQ(curve.status, 1) << curve.out;
  EXPECT_NE(curve.out.find("--radius"), std::string::npos) << curve.out;
  // The velocities' absolute tolerance (issue #17): 0 is the single atol of before, which costs
  // more steps for the same motion; it is recorded in the summary; a negative rate is refused.
  const auto one = uicfit("wagon run --params " + params("hbbills311-h2o.toml") +
                          " --speed 80 --duration 6 --irregularity bump --amplitude 4 --settle 0 --velocity-atol-rate 0 --out " +
                          (dir / "one.csv").string());
  ASSERT_EQ(one.status, 0) << one.out;
  const auto js1 = nlohmann::json::parse(slurp(dir / "one.json"));
  EXPECT_EQ(js1["integrator"]["velocity_atol_rate_per_s"].get<double>(), 0.0);
  EXPECT_NEAR(js["integrator"]["velocity_atol_rate_per_s"].get<double>(), 2 * M_PI * 10, 1e-9);
  EXPECT_GT(js1["integrator"]["steps"].get<long>(), js["integrator"]["steps"].get<long>());
  EXPECT_NEAR(js1["wheelset_u_max_mm"][0].get<double>(), js["wheelset_u_max_mm"][0].get<double>(), 1e-3);
  EXPECT_EQ(uicfit("wagon run --params " + params("hbbills311-h2o.toml") + " --velocity-atol-rate -1 --out " +
                   (dir / "neg.csv").string()).status, 2);
  const auto help = uicfit("wagon run --help");
  for (const char* u : {"[km/h]", "[mm]", "[m]", "[s]", "[Hz]"}) EXPECT_NE(help.out.find(u), std::string::npos) << u;
  EXPECT_NE(uicfit("wagon critical-speed --help").out.find("=160"), std::string::npos);  // defaults shown
  std::filesystem::remove_all(dir);
}

// The critical-speed command is deterministic, and the two speed steps it reports bracket the
// hunting onset: independent runs from a large disturbance hunt above it and not below it.
TEST(CliRunning, CriticalSpeedIsDeterministicAndBracketsTheOnset) {
  const auto dir = scratch_dir("cli-critical");
  // A loaded wagon's limit cycle (about 1 mm) stands well clear of a 0.5 mm threshold: the H2O set
  // with the empty wagon's longitudinal links (the bundled set before issue 49), which hunts below
  // 80 km/h; the corrected set does not hunt below 160 km/h.
  std::string set = slurp(params("hbbills311-h2o.toml"));
  for (auto [from, to] : {std::pair{"\nk = 968000.0 ", "\nk = 400000.0 "}, std::pair{"\nk1 = 5480000.0 ", "\nk1 = 2500000.0 "},
                          std::pair{"\nT0 = 7410.0 ", "\nT0 = 3000.0 "}, std::pair{"\nc = 2470.0 ", "\nc = 1000.0 "}}) {
    ASSERT_NE(set.find(from), std::string::npos) << from;
    set.replace(set.find(from), std::string(from).size(), to);
  }
  write(dir / "h2o-soft-longitudinal.toml", set);
  const std::string soft = (dir / "h2o-soft-longitudinal.toml").string();
  const std::string args = "wagon critical-speed --params " + soft +
                           " --from 80 --to 30 --step 10 --step-duration 10 --decel 5 --settle 4 --threads 2 --threshold 0.5 --out ";
  const auto a = uicfit(args + (dir / "a").string()), b = uicfit(args + (dir / "b").string());
  ASSERT_EQ(a.status, 0) << a.out;
  ASSERT_EQ(b.status, 0) << b.out;
  const std::string ja = slurp(dir / "a" / "critical-speed.json"), jb = slurp(dir / "b" / "critical-speed.json");
  EXPECT_EQ(ja.substr(ja.find("\"bracket")), jb.substr(jb.find("\"bracket")));  // all but the output path
  EXPECT_EQ(slurp(dir / "a" / "critical-speed-steps.csv"), slurp(dir / "b" / "critical-speed-steps.csv"));
  EXPECT_EQ(slurp(dir / "a" / "critical-speed-ramp.csv"), slurp(dir / "b" / "critical-speed-ramp.csv"));
  const auto js = nlohmann::json::parse(ja);
  ASSERT_TRUE(js["bracket_kmh"].is_array()) << ja;
  const double lo = js["bracket_kmh"][0], hi = js["bracket_kmh"][1];
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "critical-speed.svg"));
  auto hunts = [&](double v) {
    const auto out = dir / ("v" + std::to_string(static_cast<int>(v)) + ".csv");
    const auto r = uicfit("wagon run --params " + soft + " --speed " + std::to_string(v) + " --duration 16 --y0 6 --threshold 0.5 --out " +
                          out.string());
    EXPECT_EQ(r.status, 0) << r.out;
    auto p = out;
    return nlohmann::json::parse(slurp(p.replace_extension(".json")))["limit_cycle"].get<bool>();
  };
  // The bracket's own width and the continued branch's hunting at its upper end hold by its
  // definition (two neighbouring steps, hunting above and not below), so they are not tested here.
  // At the upper bracket the limit cycle coexists with a stable centre that a fresh 6 mm start may
  // reach (it does at 70 km/h with the elastic contact), so the independent runs (separate
  // `wagon run`s) check one step above it (hunting from a large disturbance) and one below the
  // lower bracket (no hunting).
  EXPECT_TRUE(hunts(hi + 10)) << "no hunting above the upper bracket " << hi << " km/h";
  EXPECT_FALSE(hunts(lo - 10)) << "hunting below the lower bracket " << lo << " km/h";
  std::filesystem::remove_all(dir);
}

// wagon eigen writes its JSON, CSV, figure and page; the critical speed it reports separates a
// speed with every mode damped from one with a growing mode (read back from its own CSV), and the
// links' choice is validated.
TEST(CliRunning, WagonEigenWritesModesAndTheLinearCriticalSpeed) {
  const auto dir = scratch_dir("cli-eigen");
  const auto r = uicfit("wagon eigen --params " + params("hbbills311-empty.toml") + " --from 40 --to 160 --step 20 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto js = nlohmann::json::parse(slurp(dir / "eigen.json"));
  ASSERT_TRUE(js["critical_kmh"].is_number()) << js["verdict"];
  const double vc = js["critical_kmh"].get<double>();
  bool below = false, above = false;
  for (const auto& p : js["speeds"]) {
    const double v = p["speed_kmh"].get<double>(), s = p["max_sigma_per_s"].get<double>();
    if (v < vc) {
      EXPECT_LT(s, 0.0) << v;
      below = true;
    }
    if (v > vc) {
      EXPECT_GT(s, 0.0) << v;
      above = true;
    }
  }
  EXPECT_TRUE(below && above);
  EXPECT_EQ(slurp(dir / "eigen-modes.csv").substr(0, 19), "speed_kmh,mode,name");
  EXPECT_TRUE(std::filesystem::exists(dir / "eigen.svg"));
  EXPECT_NE(slurp(dir / "index.html").find("Linear stability"), std::string::npos);
  const auto bad = uicfit("wagon eigen --params " + params("hbbills311-empty.toml") + " --links loose --out " + (dir / "x").string());
  EXPECT_EQ(bad.status, 2) << bad.out;
  std::filesystem::remove_all(dir);
}

// contact table writes both points of the elastic contact per wheel; their shares sum to 1 and
// at 5 mm the right wheel's flange point carries part of the load.
TEST(CliRunning, ContactTableWritesTheSecondPoint) {
  const auto dir = scratch_dir("cli-contact");
  const auto out = dir / "t.csv";
  const auto r = uicfit("contact table --params " + params("hbbills311-empty.toml") + " --y-max 0.008 --step 0.001 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(slurp(out));
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> cols;
  for (std::istringstream h(header); std::getline(h, line, ',');) cols.push_back(line);
  auto col = [&](const std::string& n) { return static_cast<size_t>(std::find(cols.begin(), cols.end(), n) - cols.begin()); };
  for (const char* c : {"e2_yc_right", "e2_r_right", "e2_angle_right", "e2_share_right", "e2_N_left"}) EXPECT_LT(col(c), cols.size()) << c;
  bool two = false;
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (std::istringstream l(line); std::getline(l, header, ',');) v.push_back(std::stod(header));
    EXPECT_NEAR(v[col("e1_share_right")] + v[col("e2_share_right")], 1.0, 1e-12);
    if (std::abs(v[0] - 0.005) < 1e-9) two = v[col("e2_share_right")] > 0.2 && v[col("e1_share_right")] > 0.2;
  }
  EXPECT_TRUE(two);
  EXPECT_TRUE(std::filesystem::exists(dir / "t-geometry.png"));
  std::filesystem::remove_all(dir);
}


// Printed labels (issue 49): --cant raises the outer rail (the right rail only on a left curve);
// eigen's progress lines print numbers as the project prints them, not as round-trip decimals
// ("4.716940499930607 Hz").
TEST(CliRunning, LabelsSayWhatTheValuesAre) {
  const auto help = uicfit("wagon run --help");
  EXPECT_NE(help.out.find("raising the curve's outer rail"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("positive raises the right rail"), std::string::npos) << help.out;
  const auto dir = scratch_dir("cli-eigen-labels");
  const auto r = uicfit("wagon eigen --params " + params("hbbills311-empty.toml") + " --from 60 --to 100 --step 20 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("80 km/h: least damped"), std::string::npos) << r.out;
  std::smatch m;
  EXPECT_FALSE(std::regex_search(r.out, m, std::regex(R"([0-9]\.[0-9]{6,})"))) << m.str() << " in\n" << r.out;
  std::filesystem::remove_all(dir);
}


// Derailment as a result (issue 49): the empty set through R = 300 m with 160 mm cant reached over
// a 10 m ramp (16 mm/m, far beyond any line's ramp) at zero cant deficiency climbs the flange on
// the ramp. The run ends there with "failed: derailment", exit 1, the trace and summary written up
// to that instant; Nadal's quotient on the climbing wheel is the trace's Y / Q at its last row, and
// its limit (tan g - mu) / (1 + mu tan g) at the reported flange angle, both by hand here.
TEST(CliRunning, ADerailingRunIsWrittenUpToTheDerailmentWithItsVerdict) {
  const auto dir = scratch_dir("cli-derail");
  const auto r = uicfit("wagon curve --params " + params("hbbills311-empty.toml") +
                        " --radius 300 --cant 160 --transition 10 --curve-length 60 --cant-deficiency 0 --out " + dir.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("failed: derailment: wheelset "), std::string::npos) << r.out;
  const auto js = nlohmann::json::parse(slurp(dir / "curve.json"));
  EXPECT_FALSE(js.at("passed").get<bool>());
  // The page up to the derailment, with its figure.
  EXPECT_NE(slurp(dir / "index.html").find("failed: derailment: wheelset "), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "curve.svg"));
  const auto& d = js.at("derailment");
  std::istringstream csv(slurp(dir / "curve.csv"));
  std::string header, line, last;
  std::getline(csv, header);
  while (std::getline(csv, line)) last = line;
  auto column = [&](const std::string& name) {
    std::istringstream h(header), v(last);
    for (std::string c, x; std::getline(h, c, ',') && std::getline(v, x, ',');)
      if (c == name) return std::stod(x);
    throw std::runtime_error("no column " + name);
  };
  EXPECT_NEAR(column("t"), d.at("t_s").get<double>(), 1e-9);  // the trace ends at the derailment
  const std::string wheel = d.at("wheel");
  EXPECT_EQ(wheel.substr(0, 1), std::to_string(d.at("wheelset").get<int>()));
  EXPECT_NEAR(d.at("YQ").get<double>(), column("Y_" + wheel) / column("Q_" + wheel), 1e-6);
  const double g = d.at("contact_angle_rad"), mu = d.at("mu");
  EXPECT_NEAR(d.at("nadal_limit").get<double>(), (std::tan(g) - mu) / (1 + mu * std::tan(g)), 1e-12);
  // The climbing wheel went over Nadal's limit on its way up (unloaded as it climbs), at the
  // largest Y/Q the trace shows over the last second, by hand from the CSV.
  EXPECT_GT(d.at("YQ_peak_last_second").get<double>(), d.at("nadal_limit").get<double>()) << "the climbing wheel exceeds Nadal's limit";
  EXPECT_GT(g, 60 * std::numbers::pi / 180) << "the flange angle is the table's steepest (S1002: about 70 degrees)";
  {
    std::istringstream all(slurp(dir / "curve.csv"));
    std::string l, h;
    std::getline(all, h);
    double peak = 0, t_end = d.at("t_s");
    std::vector<std::string> names;
    for (std::istringstream hs(h); std::getline(hs, l, ',');) names.push_back(l);
    const auto col = [&](const std::string& n) { return static_cast<size_t>(std::find(names.begin(), names.end(), n) - names.begin()); };
    const size_t ct = col("t"), cy = col("Y_" + wheel), cq = col("Q_" + wheel);
    while (std::getline(all, l)) {
      std::vector<double> v;
      for (std::istringstream ls(l); std::getline(ls, h, ',');) v.push_back(std::stod(h));
      if (v[ct] >= t_end - 1.0 && v[cq] > 0) peak = std::max(peak, v[cy] / v[cq]);
    }
    EXPECT_NEAR(peak, d.at("YQ_peak_last_second").get<double>(), 1e-6 * peak);
  }
  // The same curve with a 60 m ramp runs through.
  const auto ok = uicfit("wagon curve --params " + params("hbbills311-empty.toml") +
                         " --radius 300 --cant 160 --transition 60 --curve-length 60 --cant-deficiency 0 --out " + (dir / "ok").string());
  EXPECT_EQ(ok.out.find("derailment"), std::string::npos) << ok.out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::test
