// verify --running: a set beside its base set at speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "calib/verify_running.hpp"
#include "cli_util.hpp"
#include "io/param_file.hpp"
#include "io/text_file.hpp"
#include "test_util.hpp"

namespace uicfit::calib {
namespace {
namespace fs = std::filesystem;

// A "fitted" set: the base with a firmer lateral slider, and [meta] base naming the base file.
fs::path make_fitted(const fs::path& dir, const char* base_name, double T0) {
  const fs::path base = test::source_dir() / "params" / base_name;
  auto f = io::read_param_file(base, wagon::wagon_schema());
  f.set("suspension.lateral", "T0", T0);
  f.meta["base"] = base.string() + " sha256 " + io::sha256_file(base);
  const fs::path out = dir / "fitted.toml";
  io::write_param_file(out, f, wagon::wagon_schema());
  return out;
}

RunningVerifyOptions quick() {
  RunningVerifyOptions o;
  o.cache_dir = contact::contact_cache_dir();
  o.critical.from_kmh = 80, o.critical.to_kmh = 40, o.critical.step_kmh = 20, o.critical.step_duration_s = 6;
  o.critical.decel_kmh_s = 10, o.critical.settle_s = 2, o.critical.threads = 2;
  o.nominal_duration_s = 8;
  return o;
}

TEST(VerifyRunning, FittedBesideBaseWithNominalSpeedByLoadState) {
  const auto dir = test::scratch_dir("verify-running");
  const auto fitted = make_fitted(dir, "hbbills311-empty.toml", 2600.0);
  ASSERT_TRUE(base_of(fitted));
  EXPECT_EQ(*base_of(fitted), test::source_dir() / "params/hbbills311-empty.toml");
  // regen names the base as given, "params/X.toml" from a project's root, for a set in fits/: from
  // another folder it is found beside the set's folder.
  fs::create_directories(dir / "project" / "fits"), fs::create_directories(dir / "project" / "params");
  fs::copy_file(test::source_dir() / "params/hbbills311-empty.toml", dir / "project/params/hbbills311-empty.toml");
  auto f = io::read_param_file(fitted, wagon::wagon_schema());
  f.meta["base"] = "params/hbbills311-empty.toml sha256 0";
  io::write_param_file(dir / "project/fits/fitted.toml", f, wagon::wagon_schema());
  ASSERT_FALSE(fs::exists(fs::current_path() / "params/hbbills311-empty.toml"));
  const auto relative = base_of(dir / "project/fits/fitted.toml");
  ASSERT_TRUE(relative);
  EXPECT_TRUE(fs::equivalent(*relative, dir / "project/params/hbbills311-empty.toml"));
  // A study's summary.json whose spread holds the base set's tangent sum Y RMS and not its (Y/Q)_2m.
  const fs::path study = dir / "study-summary.json";
  io::write_file_atomic(study, R"({"outputs": {"nominal_sumY_rms_kN": {"q05": 0.0, "q95": 1e9},
                                              "nominal_YQ_2m": {"q05": 10.0, "q95": 11.0}}})");
  auto o = quick();
  o.study = study;
  const auto r = verify_running(fitted, o);
  ASSERT_TRUE(r.base);
  for (const auto& q : r.compared) {
    if (q.run == "tangent at 120 km/h" && q.quantity.rfind("sum Y band-passed", 0) == 0)
      EXPECT_EQ(q.base_inside, std::optional<bool>(true)) << q.quantity;
    else if (q.run == "tangent at 120 km/h" && q.quantity.rfind("(Y/Q)_2m", 0) == 0)
      EXPECT_EQ(q.base_inside, std::optional<bool>(false)) << q.quantity;
    else
      EXPECT_FALSE(q.spread) << q.run << " " << q.quantity;  // the study has no other output
    ASSERT_TRUE(q.base);
    if (q.limit > 0) EXPECT_GT(q.fitted, 0.0) << q.run << " " << q.quantity;
    // A difference beyond tolerance is one beyond a tenth of the limit (no study spread holds it).
    if (q.limit > 0 && !q.base_inside.value_or(false)) EXPECT_EQ(q.beyond_tolerance, std::abs(q.fitted - *q.base) > 0.1 * q.limit) << q.quantity;
  }
  // A file that is not a study's summary is refused with its name.
  const fs::path bad = dir / "not-a-study.json";
  io::write_file_atomic(bad, "{\"page_title\": \"x\"}");
  o.study = bad;
  try {
    verify_running(fitted, o);
    ADD_FAILURE() << "a summary without outputs was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not-a-study.json"), std::string::npos) << e.what();
  }
  EXPECT_EQ(r.fitted.nominal_kmh, 120.0);  // empty
  EXPECT_NEAR(r.fitted.test_kmh, 132.0, 1e-9);
  EXPECT_FALSE(r.fitted.loaded);
  EXPECT_EQ(r.fitted.critical.steps.size(), 3u);
  // The procedure: two tangent runs, three random sections, a curve per zone testing that zone
  // (radius and cant deficiency), the twist.
  ASSERT_EQ(r.fitted.cases.size(), 9u);
  int zone = 2;
  for (const auto& k : r.fitted.cases)
    if (k.kind == "curve") {
      ASSERT_TRUE(k.curve) << k.name << ": " << k.verdict;
      ASSERT_NE(k.curve->zone, nullptr) << k.name << ": " << k.curve->zone_note;
      EXPECT_EQ(k.curve->zone->zone, zone++) << k.name;
    }
  EXPECT_EQ(zone, 5);
  EXPECT_EQ(r.fitted.cases.back().kind, "twist");
  // Pass or fail follows the EN 14363 comparison it reports.
  const auto& N = r.fitted.nominal();
  EXPECT_EQ(N.passed, N.sumY_rms_max_kN <= N.sumY_rms_limit_kN && N.sumY_2m_kN <= N.sumY_2m_limit_kN && N.YQ_2m_max <= 0.8 && N.wheel_lift_s == 0);
  // The empty set hunts at its admissible 120 km/h (a 1 mm limit cycle, docs/running.md): a
  // finding that refuses "acceptable" whatever the runs' limits say.
  EXPECT_TRUE(N.hunting) << N.diagnostic;
  EXPECT_FALSE(r.fitted.limit_cycles.empty());
  EXPECT_FALSE(r.passed) << r.verdict;
  EXPECT_NE(r.verdict.find("refused: "), std::string::npos) << r.verdict;
  EXPECT_NE(r.verdict.find("limit cycle(s) at or below the admissible speed 120 km/h"), std::string::npos) << r.verdict;
  // The limit by hand: half of Prud'homme's 0.85 (10 + P0/3) kN, P0 the static axle load in kN,
  // here the empty body's weight over two axles plus a wheelset's (masses from the file).
  {
    const auto f = io::read_param_file(test::source_dir() / "params/hbbills311-empty.toml", wagon::wagon_schema());
    const double g = 9.81, M = f.get("carbody", "mass").value(), m_w = f.get("wheelset", "mass").value();
    const double P0 = (M * g / 2 + m_w * g) / 1e3;
    EXPECT_NEAR(r.fitted.nominal().sumY_rms_limit_kN, 0.5 * 0.85 * (10 + P0 / 3), 1e-6);
  }
  EXPECT_NE(r.verdict.find("base set"), std::string::npos) << r.verdict;
  const auto page = write_running_report(r, dir / "page");
  EXPECT_TRUE(fs::exists(page));
  EXPECT_TRUE(fs::exists(dir / "page" / "fitted-bifurcation.svg"));
  EXPECT_TRUE(fs::exists(dir / "page" / "fitted-nominal.svg"));
  const auto js = nlohmann::json::parse(test::slurp(dir / "page" / "summary.json"));
  EXPECT_TRUE(js["base"].is_object());
  EXPECT_EQ(js["fitted"]["nominal_kmh"], 120.0);
  EXPECT_EQ(js["fitted"]["runs"].size(), 9u);
  EXPECT_FALSE(js["findings"].empty());
  // Waived by the engineer: acceptable if every run passes, the reason in the verdict and the page.
  o.study.clear();
  o.waive_limit_cycle = "the 1 mm cycle at 2.7 Hz is within the track shift force limit; operated at 100 km/h";
  const auto w = verify_running(fitted, o);
  EXPECT_EQ(w.passed, w.fitted.runs_pass()) << w.verdict;
  if (w.passed) EXPECT_EQ(w.verdict.rfind("acceptable with a waived finding: ", 0), 0u) << w.verdict;
  EXPECT_NE(w.verdict.find("waived by the engineer (the 1 mm cycle at 2.7 Hz"), std::string::npos) << w.verdict;
  write_running_report(w, dir / "waived");
  EXPECT_NE(test::slurp(dir / "waived" / "index.html").find("Waived by the engineer: the 1 mm cycle"), std::string::npos);
  // A loaded set runs at 100 km/h; without a base in its [meta] it stands alone.
  auto lo = quick();
  lo.critical.from_kmh = 60, lo.critical.to_kmh = 40;
  const auto loaded = verify_running(test::source_dir() / "params/hbbills311-h2o.toml", lo);
  EXPECT_EQ(loaded.fitted.nominal_kmh, 100.0);
  EXPECT_FALSE(loaded.base);
  EXPECT_TRUE(loaded.fitted.limit_cycles.empty());  // the loaded set does not hunt below 160 km/h
  EXPECT_EQ(loaded.passed, loaded.fitted.runs_pass()) << loaded.verdict;
  fs::remove_all(dir);
}

// A set that fails at speed: longitudinally rigid links (no yaw freedom for the wheelsets),
// laterally almost free ones, heavy wheelsets and mu = 0.9 hunt in flange contact at 120 km/h;
// sum Y exceeds the EN 14363 limit, verify says FAILED and exits with 1.
TEST(VerifyRunning, ASetThatFailsAtSpeedExitsWithOne) {
  const auto dir = test::scratch_dir("verify-fails");
  auto f = io::read_param_file(test::source_dir() / "params/hbbills311-empty.toml", wagon::wagon_schema());
  f.set("suspension.longitudinal", "k", 2e7);
  f.set("suspension.longitudinal", "T0", 1e6);
  f.set("suspension.lateral", "k", 2e4);
  f.set("suspension.lateral", "T0", 100.0);
  f.set("wheelset", "mass", 3000.0);
  f.set("contact", "mu", 0.9);
  const fs::path set = dir / "fails.toml";
  io::write_param_file(set, f, wagon::wagon_schema());
  const auto r = test::uicfit("verify --running --params " + set.string() + " --from 80 --to 40 --step 20 --step-duration 6");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("NOT acceptable: runs fail (tangent at 120 km/h: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; the furthest over is "), std::string::npos) << r.out;
  fs::remove_all(dir);
}

// The help states the procedure the page and the manual state (one text, procedure_text), and the
// waiver option.
TEST(VerifyRunning, HelpStatesTheProcedure) {
  auto h = test::uicfit("verify --help");
  std::replace(h.out.begin(), h.out.end(), '\n', ' ');  // wrapped lines read as one text
  for (const char* s : {"at 1.1 v_adm", "three 60 s sections (seeds 1, 1001,", "zone 2: R = 600 m at the admissible 130 mm", "a twist (R = 250 m",
                        "--waive-limit-cycle", "no unwaived limit cycle at or below the", "Nadal's Y/Q"})
    EXPECT_NE(h.out.find(s), std::string::npos) << s << " in\n" << h.out;
  EXPECT_EQ(h.out.find("exit status 1 when the track shift force"), std::string::npos);
  const std::string manual = test::manual_one_line();
  for (const char* s : {"three 60 s sections", "1.1 v_adm", "--waive-limit-cycle"}) EXPECT_NE(manual.find(s), std::string::npos) << s;
}

TEST(VerifyRunning, CliNeedsMeasurementsOrRunning) {
  const auto r = test::uicfit("verify --params " + (test::source_dir() / "params/hbbills311-empty.toml").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--running"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace uicfit::calib
