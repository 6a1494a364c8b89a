// Issue 47: a wagon is eight links. Per-axle-box sections fall back key by key to the common one;
// a set whose positions are all equal runs to the bit as the common set; one lateral link with
// half the slider limit shows what it must: that box's peak link force is k D + T0/2 where the
// others' is k D + T0, and the body, symmetric before, yaws.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "calib/regen.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "io/measurement.hpp"
#include "test_util.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::wagon {
namespace {
namespace fs = std::filesystem;

// The shortest decimal that reads back to v (the parameter files' own rule).
std::string exact(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string base_text() { return test::slurp(test::source_dir() / "params/hbbills311-empty.toml"); }

// The base set with `extra` sections added before [impact].
Parameters with_sections(const fs::path& dir, const std::string& name, const std::string& extra) {
  std::string s = base_text();
  s.insert(s.find("[impact]"), extra + "\n");
  test::write(dir / name, s);
  return Parameters::read(dir / name);
}

WagonTrace pull_out(const Parameters& P) {
  solve::CvodeOptions o;
  o.rtol = 1e-9;
  return FreightWagon(P).rig(RigDirection::lateral, 0.05, 3.0, 100.0, 0.2, o);
}

double peak(const WagonTrace& t, const std::string& col) {
  double m = 0;
  for (double v : t.series(col)) m = std::max(m, std::abs(v));
  return m;
}

TEST(PerPosition, SectionsFallBackKeyByKey) {
  const auto dir = test::scratch_dir("per-position");
  const Parameters P = with_sections(dir, "asym.toml", "[suspension.lateral.1L]\nT0 = 1000.0\n\n[suspension.longitudinal.2R]\nc = 1500.0\n");
  const WagonParams& v = P.values();
  EXPECT_EQ(v.lateral_at(0).main.T0, 1000.0);
  EXPECT_EQ(v.lateral_at(0).main.k, v.lateral.main.k);  // not in the box's section: the common's
  EXPECT_EQ(v.lateral_at(0).main.k1, v.lateral.main.k1);
  for (size_t i = 1; i < 4; ++i) EXPECT_EQ(v.lateral_at(i).main.T0, v.lateral.main.T0) << kBoxes[i];
  EXPECT_EQ(v.longitudinal_at(3).main.c, 1500.0);
  EXPECT_EQ(v.longitudinal_at(3).main.T0, v.longitudinal.main.T0);
  // An unknown box is an unknown table.
  EXPECT_THROW(with_sections(dir, "bad.toml", "[suspension.lateral.3L]\nT0 = 1000.0\n"), Error);
  fs::remove_all(dir);
}

TEST(PerPosition, AllEqualPositionsRunToTheBitAsTheCommonSet) {
  const auto dir = test::scratch_dir("per-position-equal");
  const Parameters base = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  const auto& L = base.values().lateral.main;
  std::string all;
  for (auto b : kBoxes)
    all += "[suspension.lateral." + std::string(b) + "]\nk = " + exact(L.k) + "\nk1 = " + exact(L.k1) + "\nT0 = " +
           exact(L.T0) + "\nc = " + exact(L.c) + "\n\n";
  const Parameters equal = with_sections(dir, "equal.toml", all);
  const WagonTrace a = pull_out(base), b = pull_out(equal);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  EXPECT_EQ(a.rows, b.rows) << "an all-equal per-position set is not the common set to the bit";
  fs::remove_all(dir);
}

TEST(PerPosition, OneLinkWithHalfTheSliderLimitShowsItsAsymmetry) {
  const auto dir = test::scratch_dir("per-position-asym");
  const Parameters base = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  const Parameters asym = with_sections(dir, "asym.toml", "[suspension.lateral.1L]\nT0 = " + exact(base.values().lateral.main.T0 / 2) + "\n");
  const WagonTrace s = pull_out(base), a = pull_out(asym);
  const auto& L = base.values().lateral.main;
  const double D = 0.05;
  // Pulled out by D, every slider slips: the link force is k D + T0 at each box (k D + T0/2 at 1L).
  EXPECT_NEAR(peak(a, "F_lat_1"), L.k * D + L.T0 / 2, 1e-6 * L.k * D);
  for (const char* c : {"F_lat_2", "F_lat_3", "F_lat_4"}) EXPECT_NEAR(peak(a, c), L.k * D + L.T0, 1e-6 * L.k * D) << c;
  for (const char* c : {"F_lat_1", "F_lat_2", "F_lat_3", "F_lat_4"}) EXPECT_NEAR(peak(s, c), L.k * D + L.T0, 1e-6 * L.k * D) << c;
  // The symmetric wagon does not yaw (its mirror symmetry); one weaker link at the front left does.
  EXPECT_EQ(peak(s, "yaw"), 0.0);
  EXPECT_GT(peak(a, "yaw"), 1e-4);  // rad (6.2e-4 seen)
  fs::remove_all(dir);
}

TEST(PerPosition, RegenWritesAFitIntoOneBoxAndItReadsBack) {
  const auto dir = test::scratch_dir("per-position-regen");
  const auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-worn.csv")}, {});
  ASSERT_TRUE(r.converged) << r.termination;
  fit::write_fit(r, dir / "fits");
  const auto R = calib::regenerate(test::source_dir() / "params/hbbills311-empty.toml", {{dir / "fits/lat-empty-decay-worn.json", "lateral.2R"}}, false);
  io::write_param_file(dir / "wagon.toml", R.file, wagon_schema());
  const Parameters P = Parameters::read(dir / "wagon.toml");
  const Parameters base = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  EXPECT_EQ(P.values().lateral_at(3).main.T0, r.params[2].value);
  EXPECT_EQ(P.values().lateral_at(3).main.k, r.params[0].value);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(P.values().lateral_at(i).main.T0, base.values().lateral.main.T0) << kBoxes[i];
  EXPECT_EQ(P.values().lateral.main.T0, base.values().lateral.main.T0);  // the common section untouched
  EXPECT_NE(test::slurp(dir / "wagon.toml").find("[suspension.lateral.2R]"), std::string::npos);
  // The direction of a box's slot is checked as the common slot's is.
  EXPECT_THROW(calib::regenerate(test::source_dir() / "params/hbbills311-empty.toml", {{dir / "fits/lat-empty-decay-worn.json", "longitudinal.2R"}}, false),
               Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::wagon

#include "study/study.hpp"

namespace uicfit::wagon {
namespace {

// A study draws each position independently: an input on one box's key lands in that box's link
// alone (issue 47).
TEST(PerPosition, AStudyDrawsOneBoxsLink) {
  const auto dir = test::scratch_dir("per-position-study");
  test::write(dir / "s.toml", "[study]\nname = \"box\"\nbase = \"" + (test::source_dir() / "params/hbbills311-empty.toml").string() +
                                  "\"\nsamples = 4\nseed = 3\nservice_speed = 100\n\n[[input]]\nparameter = \"suspension.lateral.2R.T0\"\n"
                                  "distribution = \"uniform\"\nlow = 1000\nhigh = 1500\n\n[outputs]\ncritical_speed = \"none\"\n"
                                  "nominal_speed = 100\nnominal_duration = 3\nnominal_settle = 0.5\n");
  const study::Study S = study::read_study(dir / "s.toml");
  for (int i = 0; i < S.samples; ++i) {
    const auto x = study::draw_inputs(S, i);
    const Parameters P = Parameters::from(study::sample_parameters(S, x));
    EXPECT_EQ(P.values().lateral_at(3).main.T0, x[0]);
    EXPECT_GE(x[0], 1000.0);
    EXPECT_LE(x[0], 1500.0);
    for (size_t b = 0; b < 3; ++b) EXPECT_EQ(P.values().lateral_at(b).main.T0, P.values().lateral.main.T0) << kBoxes[b];
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::wagon
