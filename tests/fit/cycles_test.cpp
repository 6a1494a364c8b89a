// A forced record's own cycles (fit/cycles.hpp) against closed forms, and the fit's third outcome
// between "converged" and "not converged" (issue 45).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "calib/regen.hpp"
#include "fit/cycles.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "friction/rig.hpp"
#include "synth.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

// A coulomb link driven by x = A sin(w t): each cycle's work is the dry friction's 4 T0 (A - r),
// r = T0 / k1, plus the damper's pi c w A^2, and its secant between the turning points (v = 0
// there) is Masing's k + T0 / A.
TEST(Cycles, AnExactLoopsWorkAndSecantAreTheClosedForms) {
  const LinkParams<double> L{2.4e5, 1.9e6, 2000.0, 800.0};
  const double A = 20e-3, f = 0.5, w = 2 * std::numbers::pi * f, rate = 1000;
  const RigTrace tr = simulate_forced_sine(L, A, f, 4.25 / f, rate);
  std::vector<double> x(tr.t.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = A * std::sin(w * tr.t[i]);
  const auto cycles = fit::compare_cycles("sine", tr.t, x, tr.F, tr.F, 10.0);
  ASSERT_EQ(cycles.size(), 3u);  // maxima at 0.25, 1.25, 2.25, 3.25 periods
  const double r = L.T0 / L.k1, W = 4 * L.T0 * (A - r) + std::numbers::pi * L.c * w * A * A, K = L.k + L.T0 / A;
  for (const auto& c : cycles) {
    EXPECT_NEAR(c.amplitude, A, 1e-6 * A);
    EXPECT_NEAR(c.energy_measured / W, 1.0, 2e-4) << c.energy_measured << " vs " << W;
    EXPECT_NEAR(c.secant_measured / K, 1.0, 1e-4) << c.secant_measured << " vs " << K;
    EXPECT_TRUE(c.judged && c.agrees);
    EXPECT_EQ(c.tolerance, fit::kCycleToleranceLarge);  // 20 mm: from 10 mm up
    // sigma_F sqrt(sum w_i^2): the trapezoid's weights are the displacement steps.
    EXPECT_GT(c.energy_se, 0);
    EXPECT_LT(c.energy_se, 10.0 * 4 * A / std::sqrt(rate / f) * 1.2);
  }
}

// The band: a fitted work 4 % off agrees at 20 mm (5 %) and 8 % off does not; at 5 mm (10 %)
// 8 % agrees. The secant is held the same way.
TEST(Cycles, TheBandIsFivePercentFromTenMillimetresAndTenBelow) {
  const LinkParams<double> L{2.4e5, 1.9e6, 2000.0, 0.0};
  for (auto [A, scale, agrees] : {std::tuple{20e-3, 1.04, true}, std::tuple{20e-3, 1.08, false}, std::tuple{5e-3, 1.08, true},
                                  std::tuple{5e-3, 1.12, false}}) {
    const RigTrace tr = simulate_forced_sine(L, A, 1.0, 3.25, 500);
    std::vector<double> x(tr.t.size()), F_fit(tr.F);
    for (size_t i = 0; i < x.size(); ++i) x[i] = A * std::sin(2 * std::numbers::pi * tr.t[i]);
    for (double& F : F_fit) F *= scale;
    const auto cycles = fit::compare_cycles("s", tr.t, x, tr.F, F_fit, 1e-3);
    ASSERT_FALSE(cycles.empty());
    for (const auto& c : cycles) EXPECT_EQ(c.agrees, agrees) << A << " x" << scale;
  }
}

// A record with an elastic error no element has (a cubic force of 150 N at the stroke, no work
// per cycle, and under 6 noise sigma of residual): sample by sample a mismatch, but the loops
// agree, so the fit is "approximate" where it was "converged" beside its mismatch warning before
// issue 45's outcome (outcome empty, the line's verdict "converged"); regen takes it and writes
// the mismatch into the set's notes.
TEST(Cycles, MismatchWithLoopsInTheirBandsIsApproximateAndRegenNotesIt) {
  const auto dir = test::scratch_dir("cycles-approx");
  test::SynthCase c{"cubic", 3391.0, {2.4e5, 1.9e6, 2000.0, 700.0}, 0.0, 20.0};
  c.duration = 12.0, c.rate = 200.0, c.cubic_force = 150.0;
  const auto m = read_measurement(test::write_forced(dir, c, 0.02, 0.5, 7));
  const fit::FitResult R = fit::fit_tests({m}, {});
  ASSERT_TRUE(R.converged) << R.termination;
  EXPECT_TRUE(R.model_mismatch);
  EXPECT_GT(R.residual_rms / R.noise_sigma, 1.5);
  EXPECT_EQ(R.outcome, "approximate") << R.outcome_reason;
  EXPECT_NE(fit::one_line_summary(R).find("APPROXIMATE (model mismatch; the record's cycles within their bands)"), std::string::npos)
      << fit::one_line_summary(R);
  ASSERT_GE(R.cycles.size(), 4u);
  for (const auto& k : R.cycles) EXPECT_TRUE(!k.judged || k.agrees) << k.amplitude;
  fit::write_fit(R, dir / "fits");
  const auto out = calib::regenerate(test::source_dir() / "params" / "hbbills311-empty.toml",
                                     {{dir / "fits" / "cubic.json"}}, {});
  bool noted = false;
  for (const auto& n : out.notes) noted = noted || n.find("approximate: model mismatch sample by sample") != std::string::npos;
  EXPECT_TRUE(noted);
  EXPECT_NE(out.file.meta.at("notes").find("approximate"), std::string::npos);
  fs::remove_all(dir);
}

// The same with the fitted element's loop pushed outside its band: "mismatch", and regen
// refuses it (unless --allow-mismatch), naming the cycle.
TEST(Cycles, LoopsOutsideTheirBandsAreAMismatchThatRegenRefuses) {
  const auto dir = test::scratch_dir("cycles-mismatch");
  test::SynthCase c{"cubic", 3391.0, {2.4e5, 1.9e6, 2000.0, 700.0}, 0.0, 20.0};
  c.duration = 12.0, c.rate = 200.0, c.cubic_force = 150.0;
  const auto m = read_measurement(test::write_forced(dir, c, 0.02, 0.5, 7));
  fit::FitResult R = fit::fit_tests({m}, {});
  ASSERT_TRUE(R.converged);
  for (auto& p : R.params)
    if (p.name == "T0") p.value *= 1.15;  // 15 % more friction than the record's
  fit::judge_outcome(R, {m});
  EXPECT_EQ(R.outcome, "mismatch");
  EXPECT_NE(R.outcome_reason.find("the work per cycle is"), std::string::npos) << R.outcome_reason;
  fit::write_fit(R, dir / "fits");
  const fs::path base = test::source_dir() / "params" / "hbbills311-empty.toml";
  try {
    (void)calib::regenerate(base, {{dir / "fits" / "cubic.json"}}, {});
    ADD_FAILURE() << "regen took a fit whose loops disagree";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not reproduce the record's own loops"), std::string::npos) << e.what();
  }
  calib::RegenOptions allow;
  allow.allow_mismatch = true;
  const auto out = calib::regenerate(base, {{dir / "fits" / "cubic.json"}}, allow);
  EXPECT_NE(out.file.meta.at("notes").find("--allow-mismatch"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
