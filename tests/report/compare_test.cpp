// Loop comparison with noise bands: correct fits are judged within noise, richer rigs are not,
// and the noise estimate behind the bands holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fit/fit.hpp"
#include "fit/model_eval.hpp"
#include "fit/noise.hpp"
#include "fit/synth.hpp"
#include "friction/rig.hpp"
#include "report/brute_rig.hpp"
#include "report/compare.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

report::TestComparison fit_and_compare(const fs::path& csv, fit::FitResult* out = nullptr) {
  const Measurement m = read_measurement(csv);
  const fit::FitResult r = fit::fit_tests({m}, fit::FitOptions{});
  if (out) *out = r;
  return report::compare_test(fit::evaluate_fit(r, 0, m));
}

// Plain-element decays over the range users record: masses of the empty and loaded wagon,
// soft and stiff links, noise 20-80 um, 100-1000 Hz, mm/ms and m/s files.
std::vector<test::SynthCase> plain_cases() {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<test::SynthCase> cs;
  for (int i = 0; i < 20; ++i) {
    const bool loaded = i % 3 == 2;
    const double m = loaded ? 8391 : 3391 * (0.9 + 0.2 * u(rng));
    const double k = (loaded ? 5e5 : 2e5) * (0.8 + 0.4 * u(rng)), k1 = (loaded ? 3.5e6 : 1.5e6) * (0.8 + 0.4 * u(rng));
    const double T0 = (loaded ? 5000 : 2000) * (0.8 + 0.4 * u(rng)), c = (loaded ? 2000 : 800) * (0.5 + u(rng));
    const double rates[] = {100, 200, 500, 1000};
    test::SynthCase s{"plain-" + std::to_string(i), m, {k, k1, T0, c}, (0.03 + 0.03 * u(rng)) * (loaded ? 1.2 : 1.0),
                      20e-6 + 60e-6 * u(rng), 3e-3 * (u(rng) - 0.5), 0.0, 0.3 + 0.7 * u(rng), rates[i % 4],
                      8.0 + 2 * u(rng)};
    s.si_units = i % 2 == 1;
    cs.push_back(s);
  }
  return cs;
}

TEST(Compare, CorrectFitsOfPlainDecaysAreWithinNoise) {
  const fs::path dir = test::scratch_dir("compare-plain");
  int judged = 0, within = 0, consistent = 0;
  const auto cases = plain_cases();
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto c = fit_and_compare(test::write_decay(dir, cases[i], 300 + static_cast<unsigned>(i)));
    for (const auto& r : c.rows) {
      if (r.informative) ++judged, within += *r.within ? 1 : 0;
      if (r.informative && !*r.within) std::cout << "  outside: " << r.name << " " << *r.measured << " " << *r.fitted << " [" << *r.lo << ", " << *r.median << ", " << *r.hi << "]\n";
    }
    consistent += c.consistent ? 1 : 0;
    std::cout << cases[i].name << ": " << report::verdict_line(c) << "\n";
    if (!c.consistent) std::cout << report::format_table(c);
  }
  std::cout << within << " of " << judged << " verdicts within noise, " << consistent << " of 20 consistent\n";
  // The manual's numbers (docs/loops.md) ("421 of 437 verdicts within noise ... and 20 of 20 consistent"), which a
  // correct fit should give: at the 5 % per-metric level about 415 of 437 are expected.
  EXPECT_EQ(judged, 437);
  EXPECT_EQ(within, 421);
  EXPECT_EQ(consistent, 20);
  const std::string readme = test::manual_text();
  EXPECT_NE(readme.find("give " + std::to_string(within) + " of " + std::to_string(judged) + " verdicts within noise"), std::string::npos);
  // Displacement metrics are judged on every record (they need no second derivative).
  EXPECT_GE(judged, 20 * 8);
}

// The brute-force rig with one symmetric branch is the plain element: its record must agree
// with the exact solution (this is what makes it a second, independent simulator).
TEST(Compare, BruteForceRigReproducesThePlainElement) {
  const test::BruteDecay d{"brute-plain", 3391, 2e5, 800, {{1.5e6, 2000, 2000}}, 0.05};
  test::BruteRig rig(d);
  rig.pull_out();
  RigDecaySolution<double> sol(pulled_out_setup(3391.0, LinkParams<double>{2e5, 1.5e6, 2000, 800}, 0.05), 6.0);
  double worst = 0, t = 0;
  for (int i = 0; i < 600000; ++i) {
    rig.step(1e-5), t += 1e-5;
    if (i % 1000 != 999) continue;
    double x, v, f;
    sol.eval(t, x, v, f);
    worst = std::max(worst, std::abs(x - rig.x()));
  }
  EXPECT_LT(worst, 5e-6) << "m";  // 0.01 % of the pull-out
}

const report::MetricRow& row(const report::TestComparison& c, const std::string& name) {
  for (const auto& r : c.rows)
    if (r.name == name) return r;
  throw std::runtime_error("no row " + name);
}

// The whole-decay energies against the second simulator's own bookkeeping of what its slider
// and damper dissipated (|f| times the slip, c v^2 dt), read at its turning points: from the
// displacement (W_j = k (x_{j-1}^2 - x_j^2) / 2) and from the force channel.
TEST(Compare, WholeDecayEnergiesMatchTheSecondSimulatorsDissipation) {
  const fs::path dir = test::scratch_dir("compare-energy");
  const test::BruteDecay d{"brute-energy", 3391, 2e5, 800, {{1.5e6, 2000, 2000}}, 0.05};
  test::BruteRig rig(d);
  rig.pull_out();
  std::vector<double> at_turn{0.0};  // J, dissipated at each turning point, the release first
  double v_prev = 0;
  for (int i = 0; i < 400000; ++i) {
    rig.step(1e-5);
    if (rig.v() * v_prev < 0) at_turn.push_back(rig.dissipated());
    v_prev = rig.v();
  }
  const auto c = fit_and_compare(test::write_brute_decay(dir, d, 7, true));
  std::cout << report::format_table(c);
  int slipping = 0;
  for (size_t j = 1; j <= 4; ++j) {
    const std::string name = "energy dissipated, slipping half cycle " + std::to_string(j);
    if (std::none_of(c.rows.begin(), c.rows.end(), [&](const auto& r) { return r.name == name; })) break;
    const auto& r = row(c, name);
    ASSERT_TRUE(r.measured) << name;
    const double truth = at_turn.at(j) - at_turn.at(j - 1);
    EXPECT_NEAR(*r.measured, truth, std::max(0.015 * truth, 1.0)) << name;
    ++slipping;
  }
  ASSERT_GE(slipping, 2);  // a 50 mm pull-out with T0 / k = 10 mm slips for at least two half cycles
  const double total = at_turn.at(static_cast<size_t>(slipping));
  const auto& w = row(c, "energy dissipated, release to the end of slipping");
  EXPECT_NEAR(*w.measured, total, 0.015 * total);
  const auto& wf = row(c, "energy dissipated, release to the end of slipping (force channel)");
  ASSERT_TRUE(wf.measured && wf.fitted);
  EXPECT_NEAR(*wf.measured, total, 0.015 * total);
  EXPECT_NEAR(*wf.fitted, total, 0.015 * total);
  EXPECT_FALSE(wf.informative);  // compared, not judged
  // The release peak k x0 + T0 from the channel; -m a's one-sided estimate within its band.
  const auto& pf = row(c, "first cycle's peak force (force channel)");
  EXPECT_NEAR(*pf.measured, 2e5 * 0.05 + 2000, 100.0);
}

TEST(Compare, RicherRigsFailAVerdict) {
  const fs::path dir = test::scratch_dir("compare-rich");
  // Asymmetric slider limits with a static peak; two branches with different breakout
  // displacements (T0 / k1 = 0.5 mm and 4.3 mm).
  const std::vector<test::BruteDecay> rigs = {
      {"asym-static", 3391, 2e5, 800, {{1.5e6, 2300, 1700, 2800}}, 0.05},
      {"two-branch", 3391, 2e5, 800, {{2.0e6, 1000, 1000}, {0.3e6, 1300, 1300}}, 0.05},
  };
  for (const auto& d : rigs) {
    fit::FitResult r;
    const auto c = fit_and_compare(test::write_brute_decay(dir, d, 41), &r);
    std::cout << report::format_table(c);
    int outside = 0;
    for (const auto& row : c.rows) outside += row.informative && !*row.within ? 1 : 0;
    EXPECT_GE(outside, 1) << d.name;
    EXPECT_FALSE(c.consistent) << d.name;
  }
}

TEST(Compare, ForcedTestsKeepTheirAgreementWithBands) {
  const fs::path dir = test::scratch_dir("compare-forced");
  const test::SynthCase s{"forced", 3391, {2e5, 1.5e6, 2000, 500}, 0.0, 30.0, 0, 0, 0, 100, 12.0};
  const auto c = fit_and_compare(test::write_forced(dir, s, 0.025, 0.25, 5));
  EXPECT_TRUE(c.consistent) << report::format_table(c);
  for (const auto& r : c.rows) {
    ASSERT_TRUE(r.lo && r.measured) << r.name;
    EXPECT_TRUE(r.informative) << r.name;
    EXPECT_LT(std::abs(*r.relative_difference()), 0.01) << r.name;  // within 1 % as before the bands
  }
}

TEST(Compare, AllowedOutsideIsTheBinomialQuantile) {
  // P(Bin(6, .05) > 1) = 0.0328, P(> 0) = 0.265; P(Bin(20, .05) > 2) = 0.0755, P(> 3) = 0.0159.
  EXPECT_EQ(report::allowed_outside(6), 1);
  EXPECT_EQ(report::allowed_outside(20), 3);
  EXPECT_EQ(report::allowed_outside(1), 1);
}

// The noise level from the hold and the final oscillation, on holds of 0.3 to 1 s: within
// 10 % of the truth, and the correct fit's residual RMS / noise within 0.9-1.1.
TEST(Noise, EstimateHoldsOnShortHolds) {
  const fs::path dir = test::scratch_dir("noise-holds");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20; ++i) {
    const double sigma = 20e-6 + 80e-6 * u(rng);
    test::SynthCase s{"n" + std::to_string(i), 3391, {2e5 * (0.8 + 0.4 * u(rng)), 1.5e6, 2000, 800}, 0.05, sigma, 2e-3, 0.0,
                      0.3 + 0.7 * u(rng), i % 2 ? 200.0 : 500.0, 9.0};
    const Measurement m = read_measurement(test::write_decay(dir, s, 900 + static_cast<unsigned>(i)));
    const fit::PreparedDecay p = fit::prepare_decay(m);
    EXPECT_NEAR(p.noise_sigma / sigma, 1.0, 0.10) << s.name << " (" << p.noise.source << ")";
    const fit::FitResult r = fit::fit_tests({m}, fit::FitOptions{});
    const double ratio = r.diagnostics[0].residual_rms / r.diagnostics[0].noise_sigma;
    EXPECT_GT(ratio, 0.9) << s.name;
    EXPECT_LT(ratio, 1.1) << s.name;
  }
}

TEST(Noise, QuantumIsFoundAndEntersTheLevel) {
  std::vector<double> x;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 10e-6);
  const double q = 1e-4;
  for (int i = 0; i < 2000; ++i) x.push_back(q * std::round((0.02 * std::sin(0.01 * i) + n(rng)) / q));
  EXPECT_NEAR(fit::detect_quantum(x), q, 1e-12);
  std::vector<double> smooth;
  for (int i = 0; i < 2000; ++i) smooth.push_back(0.02 * std::sin(0.01 * i) + n(rng));
  EXPECT_EQ(fit::detect_quantum(smooth), 0.0);
}

// A held signal that a quantiser does not dither is left out; the final oscillation's residual
// carries white noise and the quantisation error, and the white part is what q^2 / 12 leaves.
TEST(Noise, UnditheredHoldIsLeftOutAndTheStepSeparated) {
  const double q = 1e-4, total2 = 1e-10 + q * q / 12;  // 10 um white noise and the step
  std::vector<double> hold(200, 0.05);                   // still, on the grid
  fit::DecayFeatures f;
  f.has_final = true;
  f.final.n = 1000, f.final.dof = 994, f.final.rss = 994 * total2;
  const fit::NoiseEstimate e = fit::estimate_noise(hold, f, q);
  EXPECT_FALSE(e.hold.has_value());
  EXPECT_NEAR(e.sigma, std::sqrt(total2), 1e-12);
  EXPECT_NEAR(e.white, 1e-5, 1e-9);
}

}  // namespace
}  // namespace uicfit
