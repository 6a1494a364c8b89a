// The load law (issue 29) on records made from a known law by the rig's exact solution: the law
// recovered, a fourth load predicted, a law the records violate rejected and its exponent freed.
#include "fit/load_law.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/constants.hpp"
#include "fit/synth.hpp"
#include "io/measurement.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

// A link whose parameters follow p = p0 (N / N0)^alpha, N0 = 33263 N (the empty wagon's box).
struct TrueLaw {
  std::array<double, 4> p0{2.08e5, 1.55e6, 2050.0, 850.0};
  std::array<double, 4> alpha{1.0, 0.87, 1.0, 0.9};
  double N0 = 3390.75 * kGravity;
  double at(int j, double N) const { return p0[j] * std::pow(N / N0, alpha[j]); }
};

// The rig of one box of the wagon with `freight` kg on board (body 13563 kg).
fs::path record(const fs::path& dir, const TrueLaw& law, double freight, unsigned seed) {
  const double m = (13563.0 + freight) / 4, N = m * kGravity;
  test::SynthCase c{"load-" + std::to_string(static_cast<int>(freight)) + "-" + std::to_string(seed), m,
                    {law.at(0, N), law.at(1, N), law.at(2, N), law.at(3, N)}, 0.045};
  return test::write_decay(dir, c, seed);
}

std::vector<Measurement> read(const std::vector<fs::path>& p) {
  std::vector<Measurement> v;
  for (const auto& f : p) v.push_back(read_measurement(f));
  return v;
}

TEST(LoadLaw, RecoversAKnownLawAndPredictsAFourthLoad) {
  const auto dir = test::scratch_dir("law");
  const TrueLaw law;
  const auto ms = read({record(dir, law, 0, 1), record(dir, law, 13000, 2), record(dir, law, 20000, 3)});
  const fit::LoadLawResult L = fit::fit_load_law(ms, {});
  ASSERT_TRUE(L.converged) << L.termination;
  EXPECT_FALSE(L.rejected) << "p = " << L.p_value;
  EXPECT_EQ(L.lr_df, 12 - 6);
  for (int j = 0; j < 4; ++j) {
    const auto& p = L.params[j];
    EXPECT_NEAR(p.ref, law.at(j, L.N_ref), 2 * p.ref_se) << p.name;
    if (!p.exponent_fixed) {
      EXPECT_NEAR(p.exponent, law.alpha[j], 2 * p.exponent_se) << p.name;
      ASSERT_TRUE(p.exponent_ci95) << "three loads: the exponent's interval";
    }
  }
  // mu and the pendulum length follow from the law's T0 and k.
  ASSERT_TRUE(L.mu && L.pendulum_length);
  EXPECT_NEAR(*L.mu, law.p0[2] / law.N0, 2 * *L.mu_se);
  EXPECT_NEAR(*L.pendulum_length, law.N0 / law.p0[0], 2 * *L.pendulum_length_se);
  // A fourth record at 6 t: its own fit against the law's prediction at its load.
  const Measurement m6 = read_measurement(record(dir, law, 6000, 4));
  const fit::FitResult own = fit::fit_tests({m6}, {});
  ASSERT_TRUE(own.converged);
  for (int j = 0; j < 4; ++j) {
    const auto pred = fit::law_value(L, j, fit::record_load(m6));
    const double se = std::hypot(pred.se, own.params[j].std_error.value_or(0));
    EXPECT_NEAR(own.params[j].value, pred.value, 3 * se) << kLinkNames[j];
  }
  // Written and read back.
  fit::LoadLawResult named = L;
  named.name = "law";
  fit::write_load_law(named, dir);
  ASSERT_TRUE(fit::is_load_law_file(dir / "law.json"));
  const fit::LoadLawResult back = fit::read_load_law(dir / "law.json");
  EXPECT_EQ(back.params[1].exponent, L.params[1].exponent);
  EXPECT_EQ(back.cov[1][5], L.cov[1][5]);
  EXPECT_EQ(back.records.size(), 3u);
  fs::remove_all(dir);
}

// Ten realisations: the Coulomb law rejected in every one; the freed exponent within 2 of its
// standard errors in at least 8 (a z-score is outside in 4.6 % of cases: 3 or more of 10 in 1 %).
TEST(LoadLaw, AViolatedLawIsRejectedAndItsExponentFreed) {
  const auto dir = test::scratch_dir("law-sqrt");
  TrueLaw law;
  law.alpha[2] = 0.5;  // T0 grows as the square root of the load, not as mu N
  int within = 0;
  for (unsigned s = 0; s < 10; ++s) {
    const auto ms = read({record(dir, law, 0, 10 + 3 * s), record(dir, law, 13000, 11 + 3 * s), record(dir, law, 20000, 12 + 3 * s)});
    const fit::LoadLawResult coulomb = fit::fit_load_law(ms, {});
    EXPECT_TRUE(coulomb.rejected) << "seed " << s;
    EXPECT_LT(coulomb.p_value, 0.05);
    EXPECT_FALSE(coulomb.converged);
    EXPECT_NE(coulomb.termination.find("violate the load law"), std::string::npos) << coulomb.termination;
    fit::LawOptions free;
    free.free_exponents = true;
    const fit::LoadLawResult L = fit::fit_load_law(ms, free);
    EXPECT_FALSE(L.mu.has_value());  // no mu for a slider limit that is not mu N
    within += std::abs(L.params[2].exponent - 0.5) < 2 * L.params[2].exponent_se;
  }
  EXPECT_GE(within, 8);
  fs::remove_all(dir);
}

TEST(LoadLaw, RecordsAtOneLoadAreRefused) {
  const auto dir = test::scratch_dir("law-one");
  const TrueLaw law;
  const auto ms = read({record(dir, law, 0, 8), record(dir, law, 0, 9)});
  EXPECT_THROW(fit::fit_load_law(ms, {}), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
