// Profile-likelihood intervals: agreement with Wald where the fit is well determined, and what a
// record that never slips can and cannot bound (their coverage: coverage_test.cpp).
#include <gtest/gtest.h>

#include <cstdio>

#include "fit/fit.hpp"
#include "synth.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

namespace fs = std::filesystem;
using test::SynthCase;

// A well-determined fit (a bundled decay): profile and Wald intervals agree to a few per cent of
// their width at both ends (the manual's claim; 3 % here), and the profile is 0 at the estimate
// and rises on both sides.
TEST(Profile, AgreesWithWaldOnAWellDeterminedFit) {
  fit::FitOptions o;
  o.profile = true;
  const auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-02.csv")}, o);
  for (const auto& p : r.params) {
    ASSERT_TRUE(p.ci95 && p.profile_lo && p.profile_hi) << p.name;
    const double w = (*p.ci95)[1] - (*p.ci95)[0];
    EXPECT_NEAR(*p.profile_lo, (*p.ci95)[0], 0.03 * w) << p.name;
    EXPECT_NEAR(*p.profile_hi, (*p.ci95)[1], 0.03 * w) << p.name;
    EXPECT_GT(p.profile.front().lr, fit::kProfileThreshold) << p.name;
    EXPECT_GT(p.profile.back().lr, fit::kProfileThreshold) << p.name;
  }
}

// A record that never slips identifies only k + k1 and T0 / k1 >= the slip displacement. The
// profile says so: k and k1 are bounded above only (each at most k + k1, as the other cannot go
// negative), unbounded below; T0 is unbounded on both sides, because a smaller T0 with a
// proportionally smaller k1 (and a larger k) never slips either and fits the same; Wald gives k,
// k1 and T0 no interval at all, and k + k1 a finite one.
TEST(Profile, ARecordThatNeverSlipsBoundsOnlyWhatItCan) {
  fit::FitOptions o;
  o.profile = true;
  const auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-small.csv")}, o);
  const auto &k = r.params[0], &k1 = r.params[1], &T0 = r.params[2];
  double sum_hi = 0;
  for (const auto& cmb : r.combinations)
    if (cmb.name == "k + k1") sum_hi = cmb.value + 1.96 * cmb.std_error;
  ASSERT_GT(sum_hi, 0.0);
  for (const auto* p : {&k, &k1}) {
    EXPECT_FALSE(p->ci95.has_value()) << p->name;
    EXPECT_FALSE(p->profile_lo.has_value()) << p->name;
    ASSERT_TRUE(p->profile_hi.has_value()) << p->name;
    EXPECT_LT(*p->profile_hi, 1.01 * sum_hi) << p->name;
  }
  EXPECT_FALSE(T0.profile_lo.has_value());
  EXPECT_FALSE(T0.profile_hi.has_value());
  // T0 was profiled (a path over at least a factor of two), and stays below the threshold on it.
  ASSERT_GE(T0.profile.size(), 5u);
  EXPECT_GT(T0.profile.back().value / T0.profile.front().value, 2.0);
  for (const auto& q : T0.profile) EXPECT_LT(q.lr, fit::kProfileThreshold);
  // What the data do bound: T0 / k1, from below only.
  ASSERT_EQ(r.profiled_combinations.size(), 1u);
  const auto& q = r.profiled_combinations[0];
  EXPECT_EQ(q.name, "T0 / k1");
  ASSERT_TRUE(q.lo.has_value());
  EXPECT_FALSE(q.hi.has_value());
  EXPECT_NEAR(*q.lo * 1e3, 1.15, 0.005) << "docs/fitting.md's 'here >= 1.15 mm'";
}

// The one-sided bound moves with the release amplitude as the physics says: a slider that never
// slips deflects by at most the pull-out x0, so the data say T0 / k1 >= x0 and nothing above (the
// profile's bound lies at x0 give or take what the noise hides: a slip of a few um at the first
// peak, or a little more margin). Two records of the same link (T0 / k1 = 1.33 mm) pulled out by
// 0.5 and 0.9 mm: each bound within -5 to +8 % of its x0, both below the truth, and their ratio
// 1.8 within 5 %.
TEST(Profile, TheNeverSlippingBoundMovesWithTheReleaseAmplitude) {
  const auto dir = test::scratch_dir("profile-ratio");
  fit::FitOptions o;
  o.profile = true;
  double lo[2] = {0, 0};
  const double x0[2] = {0.5e-3, 0.9e-3}, truth = 2000.0 / 1.5e6;
  for (int a = 0; a < 2; ++a) {
    const SynthCase c{"ns" + std::to_string(a), 3391, {2.0e5, 1.5e6, 2000, 800}, x0[a], 20e-6, 2e-3, 0.0, 0.5, 200, 6.0};
    const auto r = fit::fit_tests({read_measurement(test::write_decay(dir, c, 11 + a))}, o);
    ASSERT_FALSE(r.params[2].identifiable) << "the record slipped";
    ASSERT_EQ(r.profiled_combinations.size(), 1u);
    const auto& q = r.profiled_combinations[0];
    ASSERT_TRUE(q.lo.has_value());
    EXPECT_FALSE(q.hi.has_value());
    lo[a] = *q.lo;
    std::printf("x0 %.2f mm: T0 / k1 >= %.4f mm (truth %.4f mm)\n", x0[a] * 1e3, lo[a] * 1e3, truth * 1e3);
    EXPECT_GE(lo[a], 0.95 * x0[a]);
    EXPECT_LE(lo[a], 1.08 * x0[a]);
    EXPECT_LT(lo[a], truth);
  }
  EXPECT_NEAR(lo[1] / lo[0], x0[1] / x0[0], 0.05 * x0[1] / x0[0]);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
