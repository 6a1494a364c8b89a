// A study input from a load law (issue 29): the drawn references and free exponents have the law's
// means and covariance (the main job's payload study takes the link at each sample's box load).
#include <gtest/gtest.h>

#include <cmath>

#include "common/constants.hpp"
#include "fit/load_law.hpp"
#include "study/study.hpp"
#include "test_util.hpp"
#include "wagon/consistency.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

// A law written by hand: references and exponents with a known covariance.
fit::LoadLawResult hand_law() {
  fit::LoadLawResult L;
  L.name = "hand", L.direction = "lateral", L.kind = "decay", L.N_ref = 50000.0, L.converged = true;
  const double ref[] = {3e5, 2e6, 3000.0, 1200.0}, alpha[] = {1.0, 0.87, 1.0, 0.9};
  const bool fixed[] = {true, false, true, false};
  for (int j = 0; j < 4; ++j) {
    auto& p = L.params[j];
    p.name = kLinkNames[j], p.unit = "-", p.ref = ref[j], p.exponent = alpha[j], p.exponent_fixed = fixed[j];
  }
  const double sd[8] = {0.002, 0.003, 0.001, 0.01, 0, 0.02, 0, 0.05};
  for (int a = 0; a < 8; ++a) L.cov[a][a] = sd[a] * sd[a];
  L.cov[1][5] = L.cov[5][1] = 0.5 * sd[1] * sd[5];  // k1_ref and its exponent correlated
  L.records.push_back({"a", "a.csv", "", 33000.0, "vertical_load", {}, {}});
  L.records.push_back({"b", "b.csv", "", 82000.0, "vertical_load", {}, {}});
  return L;
}

TEST(StudyLaw, DrawsHaveTheLawsMeanAndCovariance) {
  const auto dir = test::scratch_dir("study-law");
  fit::write_load_law(hand_law(), dir);
  test::write(dir / "s.toml", "[study]\nbase = \"" + (test::source_dir() / "params/hbbills311-empty.toml").string() +
                                  "\"\nsamples = 4000\n[[input]]\nload_law = \"hand.json\"\n[outputs]\ncritical_speed = \"ramp\"\n");
  const study::Study s = study::read_study(dir / "s.toml");
  const auto names = s.input_names();
  ASSERT_EQ(names.size(), 6u);  // four references, the two free exponents
  EXPECT_EQ(names[1], "suspension.lateral.k1_ref");
  EXPECT_EQ(names[4], "suspension.lateral.k1_exponent");
  const int n = 4000;
  double m[6] = {}, c15 = 0, v[6] = {};
  std::vector<std::vector<double>> xs;
  for (int i = 0; i < n; ++i) xs.push_back(study::draw_inputs(s, i));
  for (const auto& x : xs)
    for (int a = 0; a < 6; ++a) m[a] += (a < 4 ? std::log(x[a]) : x[a]) / n;
  for (const auto& x : xs) {
    double d[6];
    for (int a = 0; a < 6; ++a) d[a] = (a < 4 ? std::log(x[a]) : x[a]) - m[a];
    for (int a = 0; a < 6; ++a) v[a] += d[a] * d[a] / (n - 1);
    c15 += d[1] * d[4] / (n - 1);
  }
  const fit::LoadLawResult L = hand_law();
  const int law_of[6] = {0, 1, 2, 3, 5, 7};
  for (int a = 0; a < 6; ++a) {
    const int k = law_of[a];
    const double mean = k < 4 ? std::log(L.params[k].ref) : L.params[k - 4].exponent, sd = std::sqrt(L.cov[k][k]);
    EXPECT_NEAR(m[a], mean, 4 * sd / std::sqrt(n)) << names[a];
    EXPECT_NEAR(std::sqrt(v[a]), sd, 0.1 * sd) << names[a];
  }
  EXPECT_NEAR(c15 / std::sqrt(v[1] * v[4]), 0.5, 0.06);  // the correlation carried into the draws
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit

namespace uicfit {
namespace {
// A payload sweep on the empty base (issue 49): the links no input sets follow each sample's static
// box load, k and T0 by their laws (so the sample's set agrees with its own laws), and a slot an
// input sets is left to the study.
TEST(StudyLaw, LinksNoInputSetsFollowTheSamplesLoad) {
  const auto dir = test::scratch_dir("study-payload");
  test::write(dir / "s.toml", "[study]\nbase = \"" + (test::source_dir() / "params/hbbills311-empty.toml").string() +
                                  "\"\nsamples = 2\n[[input]]\nparameter = \"freight.mass\"\ndistribution = \"grid\"\nvalues = [0, 20000]\n"
                                  "[[input]]\nparameter = \"suspension.lateral.T0\"\ndistribution = \"grid\"\nvalues = [2000, 2000]\n"
                                  "[outputs]\ncritical_speed = \"ramp\"\n");
  const study::Study s = study::read_study(dir / "s.toml");
  const auto empty = wagon::Parameters::from(study::sample_parameters(s, study::draw_inputs(s, 0)));
  const auto loaded = wagon::Parameters::from(study::sample_parameters(s, study::draw_inputs(s, 1)));
  EXPECT_EQ(empty.values().longitudinal.main.k, 400e3);  // the base's load: unchanged
  const double ratio = (13563.0 + 20000.0) / 13563.0;
  EXPECT_NEAR(loaded.values().longitudinal.main.k, 400e3 * ratio, 1e-6);
  EXPECT_NEAR(loaded.values().longitudinal.main.T0, 3000 * ratio, 1e-9);
  // An input sets the lateral slot: the whole slot is the study's to say, left alone.
  EXPECT_EQ(loaded.values().lateral.main.T0, 2000.0);
  EXPECT_EQ(loaded.values().lateral.main.k, 200e3);
  const auto R = wagon::check_consistency(loaded);
  for (const auto& f : R.findings)
    if (f.check.rfind("suspension.longitudinal", 0) == 0) EXPECT_FALSE(f.warning) << f.check << ": " << f.detail;
  fs::remove_all(dir);
}
}  // namespace
}  // namespace uicfit
