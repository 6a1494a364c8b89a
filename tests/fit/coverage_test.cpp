// Coverage of the profile-likelihood and Wald intervals on fresh noise realisations: 2000 fits,
// the longest tests of the suite, built as their own program (test_fit_coverage, label "slow") so
// that the fit folder's edit-compile-test loop can leave them out (ctest -L fit -LE slow).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fit/fit.hpp"
#include "synth.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

namespace fs = std::filesystem;
using test::SynthCase;

bool covers(const std::optional<double>& lo, const std::optional<double>& hi, double truth) {
  return (!lo || *lo <= truth) && (!hi || truth <= *hi);
}

// 1000 realisations in the main job, 200 in the test suite (test::study_size), each of a decay and
// of a forced test: the profile intervals of k, k1 and T0 cover the truth within 2.9 binomial
// standard deviations of 95 % (the Wald intervals' coverage is printed beside): 930 to 970 of
// 1000, 181 to 199 of 200. So the test fails for an interval too narrow or too wide by 2 points at
// 1000 (4.5 points at 200) and not for sampling luck (with 100 realisations an exact interval
// falls below 93 one time in eight; these seeds gave 92 for k1 at 100 and 94.6 to 95.9 % at 1000).
void coverage(bool forced) {
  const auto dir = test::scratch_dir(forced ? "profile-forced" : "profile-decay");
  const SynthCase c = forced ? SynthCase{"pf", 3391, {2.0e5, 1.5e6, 2000, 500}, 0.0, 30.0, 0, 0, 0, 100, 12.0}
                             : SynthCase{"pd", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05, 50e-6, 2e-3, 0.0, 0.5, 200, 6.0};
  const double truth[3] = {c.link.k, c.link.k1, c.link.T0};
  int prof[3] = {0, 0, 0}, wald[3] = {0, 0, 0};
  const int runs = test::study_size(1000, 200);
  fit::FitOptions o;  // the defaults a user gets (8 starts), with profile intervals
  o.profile = true;
  // Each realisation's profile intervals over the truth (NaN: no bound), for the main job's figure.
  test::ValidationData figure(forced ? "coverage-forced" : "coverage-decay", "run,k_lo,k_hi,k1_lo,k1_hi,T0_lo,T0_hi");
  for (int i = 0; i < runs; ++i) {
    const auto path = forced ? test::write_forced(dir, c, 0.025, 0.25, 7000 + i) : test::write_decay(dir, c, 5000 + i);
    const fit::FitResult r = fit::fit_tests({read_measurement(path)}, o);
    double rel[6];
    for (int j = 0; j < 3; ++j) {
      const auto& p = r.params[static_cast<size_t>(j)];
      ASSERT_TRUE(p.profiled);
      prof[j] += covers(p.profile_lo, p.profile_hi, truth[j]);
      wald[j] += p.ci95 && (*p.ci95)[0] <= truth[j] && truth[j] <= (*p.ci95)[1];
      rel[2 * j] = p.profile_lo ? *p.profile_lo / truth[j] : NAN;
      rel[2 * j + 1] = p.profile_hi ? *p.profile_hi / truth[j] : NAN;
    }
    figure.row({double(i), rel[0], rel[1], rel[2], rel[3], rel[4], rel[5]});
  }
  std::printf("%s, 95 %% intervals covering the truth in %d realisations: profile k %d, k1 %d, T0 %d; Wald k %d, k1 %d, T0 %d\n",
              forced ? "forced" : "decay", runs, prof[0], prof[1], prof[2], wald[0], wald[1], wald[2]);
  const test::Band band = test::binomial_band(runs);
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(prof[j], band.lo) << "parameter " << j << ": intervals too narrow";
    EXPECT_LE(prof[j], band.hi) << "parameter " << j << ": intervals too wide";
  }
  fs::remove_all(dir);
}

TEST(Profile, CoversTheTruthOnDecays) { coverage(false); }
TEST(Profile, CoversTheTruthOnForcedTests) { coverage(true); }

}  // namespace
}  // namespace uicfit
