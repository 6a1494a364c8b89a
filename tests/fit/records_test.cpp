// The fitter on records as rigs write them (issue 20): every record from the plain element is
// either fitted to the truth or refused with a reason, never a confident wrong answer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fit/fit.hpp"
#include "fit/rig_records.hpp"
#include "io/measurement.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

struct Outcome {
  int ok = 0, refused = 0, warned = 0, wrong = 0, numerical = 0;
  int refused_outliers = 0, refused_residual = 0, refused_iterations = 0, refused_other = 0;
};

bool within_truth(const fit::FitResult& r, const LinkParams<double>& L, std::string& why) {
  const double truth[4] = {L.k, L.k1, L.T0, L.c}, tol[4] = {0.02, 0.02, 0.02, 0.10};
  bool ok = true;
  for (int i = 0; i < 4; ++i) {
    const double e = r.params[i].value / truth[i] - 1;
    if (!r.params[i].identifiable || std::abs(e) > tol[i]) {
      ok = false;
      why += " " + r.params[i].name + (r.params[i].identifiable ? "" : "(n.i.)") + " " + std::to_string(100 * e) + "%";
    }
  }
  return ok;
}

std::vector<test::RigRecord> random_records(int n) {
  std::mt19937_64 rng(2020);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<test::RigRecord> out;
  for (int i = 0; i < n; ++i) {
    test::RigRecord c;
    c.name = "rec-" + std::to_string(i);
    const bool loaded = u(rng) < 0.3;
    c.m = loaded ? 8391 : 3391;
    c.link = {(loaded ? 5e5 : 2.2e5) * (0.8 + 0.4 * u(rng)), (loaded ? 3.4e6 : 1.8e6) * (0.8 + 0.4 * u(rng)),
              (loaded ? 5000 : 2000) * (0.8 + 0.4 * u(rng)), (loaded ? 2000 : 800) * (0.6 + 0.8 * u(rng))};
    c.x0 = 0.035 + 0.025 * u(rng);
    c.noise = 10e-6 + 60e-6 * u(rng);
    c.offset = 4e-3 * (u(rng) - 0.5);
    c.drift = u(rng) < 0.3 ? 2e-5 * (u(rng) - 0.5) : 0.0;
    c.hold = 2.0 * u(rng) * u(rng);
    const double rates[] = {100, 200, 500, 1000, 2000};
    c.rate = rates[static_cast<int>(u(rng) * 5)];
    c.duration = 5 + 55 * u(rng) * u(rng);
    if (c.rate * c.duration > 60000) c.duration = 60000 / c.rate;  // at most 60 s at 1 kHz
    if (u(rng) < 0.25) c.quantum = c.noise * (0.5 + 4 * u(rng));
    if (u(rng) < 0.2) c.missing = 0.02 * u(rng);
    if (u(rng) < 0.3) c.outliers = 1 + static_cast<int>(7 * u(rng)), c.burst = 1 + static_cast<int>(3 * u(rng));
    if (u(rng) < 0.2) c.clip = (c.x0 + c.offset) * (0.8 + 0.1 * u(rng));
    out.push_back(c);
  }
  return out;
}

TEST(Records, EveryRecordIsFittedOrRefusedWithAReason) {
  const fs::path dir = test::scratch_dir("records");
  Outcome o;
  const auto recs = random_records(60);
  for (size_t i = 0; i < recs.size(); ++i) {
    const auto& c = recs[i];
    char desc[300];
    std::snprintf(desc, sizeof desc, "%s: %.0f s at %.0f Hz, hold %.2f s, noise %.0f um, q %.0f um, missing %.1f %%, %d bursts of %d, clip %.1f mm",
                  c.name.c_str(), c.duration, c.rate, c.hold, c.noise * 1e6, c.quantum * 1e6, 100 * c.missing, c.outliers, c.burst,
                  c.clip * 1e3);
    try {
      const fit::FitResult r = fit::fit_tests({read_measurement(test::write_rig_record(dir, c, 100 + static_cast<unsigned>(i)))}, {});
      std::string why;
      if (!r.converged) {
        ++o.refused;
        // Which reason: the outliers move the estimate (the remedy named), the residuals stay
        // above the noise, or saturation that a recorder step hides.
        const std::string& why_not = r.termination;
        if (why_not.find("x the noise level") != std::string::npos) ++o.refused_residual;
        else if (why_not.find("the outlier bursts move the estimate") != std::string::npos) ++o.refused_outliers;
        else if (why_not.find("Maximum number of iterations") != std::string::npos) ++o.refused_iterations;
        else ++o.refused_other;
        std::cout << "refused  " << desc << ": " << r.termination << "\n";
      } else if (within_truth(r, c.link, why)) {
        ++o.ok;
        std::cout << "ok       " << desc << "\n";
      } else if (std::any_of(r.warnings.begin(), r.warnings.end(),
                             [](const std::string& w) { return w.find("outlier") != std::string::npos; })) {
        // Off the truth, but the fit names the outliers that pulled it and the remedy.
        ++o.warned;
        std::cout << "warned   " << desc << ":" << why << "\n";
      } else {
        ++o.wrong;
        std::cout << "WRONG    " << desc << ":" << why << " (" << r.warnings.size() << " warnings)\n";
        for (const auto& w : r.warnings) std::cout << "           " << w << "\n";
      }
    } catch (const NumericalError& e) {
      // A solver failure is no reasoned refusal: counted apart, and there must be none.
      ++o.numerical;
      std::cout << "NUMERICAL " << desc << ": " << e.what() << "\n";
    } catch (const Error& e) {
      ++o.refused;
      ++o.refused_other;
      std::cout << "refused  " << desc << ": " << e.what() << "\n";
    }
  }
  std::cout << "records: " << o.ok << " fitted within 2 % (k, k1, T0) and 10 % (c), " << o.refused << " refused with a reason, "
            << o.warned << " off the truth with an outlier warning, " << o.wrong << " wrong without a warning\n";
  std::cout << "refusals: " << o.refused_outliers << " outliers moving the estimate, " << o.refused_residual
            << " residuals above the noise, " << o.refused_iterations << " at the iteration limit, " << o.refused_other << " other; "
            << o.numerical << " numerical failures\n";
  EXPECT_EQ(o.wrong, 0);
  EXPECT_EQ(o.warned, 0);  // outliers that move the estimate are refused, not reported
  EXPECT_EQ(o.numerical, 0);
  // The manual's breakdown (docs/fitting.md): 50 fitted, 10 refused: 8 whose outliers move the estimate, 1 with
  // residuals above the noise, 1 saturated behind a recorder step (which stops at the iteration
  // limit: not converged).
  EXPECT_EQ(o.ok, 50);
  EXPECT_EQ(o.refused_outliers, 8);
  EXPECT_EQ(o.refused_residual, 1);
  EXPECT_EQ(o.refused_iterations, 1);
  EXPECT_EQ(o.refused_other, 0);
}

}  // namespace
}  // namespace uicfit

namespace uicfit {
namespace {

// The long records: 60 s at 1 kHz, and 30 s at 200 Hz of another link, both fitted to
// the truth (the start comes from the slipping part, not from the length of the tail).
TEST(Records, LongRecordsFitToTheTruth) {
  const fs::path dir = test::scratch_dir("records-long");
  test::RigRecord a;
  a.name = "long-1khz", a.rate = 1000, a.duration = 60, a.link = {2.3e5, 1.9e6, 2100, 850};
  test::RigRecord b;
  b.name = "long-200hz", b.rate = 200, b.duration = 30, b.m = 8391, b.link = {5.2e5, 3.4e6, 5000, 2100}, b.x0 = 0.055;
  for (const auto& c : {a, b}) {
    const fit::FitResult r = fit::fit_tests({read_measurement(test::write_rig_record(dir, c, 7))}, {});
    std::string why;
    EXPECT_TRUE(r.converged) << c.name << ": " << r.termination;
    EXPECT_TRUE(within_truth(r, c.link, why)) << c.name << ":" << why;
    EXPECT_LT(r.residual_rms / r.noise_sigma, 1.1) << c.name;
  }
}

// Eight 2.5 mm spikes in 1800 samples: the plain fit names them with their times; the Huber fit
// (D = 3 noise sigmas) lands within 2 standard errors of the fit of the same record without
// the spikes, with standard errors within 30 % of that fit's, and reports the plain RMS.
TEST(Records, RobustLossRecoversTheCleanFit) {
  const fs::path dir = test::scratch_dir("records-outliers");
  test::RigRecord c;
  c.name = "clean", c.duration = 9, c.noise = 40e-6;
  const Measurement clean = read_measurement(test::write_rig_record(dir, c, 11));
  c.name = "spiky", c.outliers = 8;
  std::vector<double> when;
  const Measurement spiky = read_measurement(test::write_rig_record(dir, c, 11, &when));
  const fit::FitResult ref = fit::fit_tests({clean}, {});
  const fit::FitResult plain = fit::fit_tests({spiky}, {});
  fit::FitOptions o;
  o.loss = "huber:3";
  const fit::FitResult rob = fit::fit_tests({spiky}, o);
  bool named = false, timed = false;
  char t[16];
  std::snprintf(t, sizeof t, "%.3f", when.front());
  for (const auto& w : plain.warnings) {
    if (w.find("outlier burst") == std::string::npos) continue;
    named = true;
    timed = timed || w.find(t) != std::string::npos;
    EXPECT_NE(w.find("huber"), std::string::npos) << w;
  }
  EXPECT_TRUE(named);
  EXPECT_TRUE(timed) << "no warning names the first spike's time, " << t << " s";
  // The spikes move the plain estimate (T0 by about 10 standard errors): not reported as fitted.
  EXPECT_FALSE(plain.converged);
  EXPECT_NE(plain.termination.find("--loss huber:3"), std::string::npos) << plain.termination;
  EXPECT_TRUE(rob.converged) << rob.termination;
  for (int i = 0; i < 4; ++i) {
    const auto& R = ref.params[i];
    ASSERT_TRUE(R.std_error && rob.params[i].std_error) << R.name;
    EXPECT_LT(std::abs(rob.params[i].value - R.value), 2 * *R.std_error) << R.name;
    EXPECT_NEAR(*rob.params[i].std_error / *R.std_error, 1.0, 0.3) << R.name;
    std::printf("%s: clean %.6g +- %.3g, plain %.6g +- %.3g, huber %.6g +- %.3g\n", R.name.c_str(), R.value, *R.std_error,
                plain.params[i].value, plain.params[i].std_error.value_or(0), rob.params[i].value, *rob.params[i].std_error);
  }
  // The reported RMS is the plain RMS of the residuals: the spikes keep it above the noise.
  EXPECT_GT(rob.residual_rms / rob.noise_sigma, 1.0);
  EXPECT_NEAR(rob.residual_rms, plain.residual_rms, 0.1 * plain.residual_rms);
}

// 0.1 mm recorder step over 10 um of noise: the step's q / sqrt(12) is in the noise level, so a
// correct fit's RMS / noise is near 1.
TEST(Records, QuantisedRecordHasRmsAtTheNoise) {
  const fs::path dir = test::scratch_dir("records-quantum");
  test::RigRecord c;
  c.name = "quantised", c.noise = 10e-6, c.quantum = 1e-4, c.duration = 9;
  const fit::FitResult r = fit::fit_tests({read_measurement(test::write_rig_record(dir, c, 5))}, {});
  const double ratio = r.residual_rms / r.noise_sigma;
  EXPECT_GT(ratio, 0.9);
  EXPECT_LT(ratio, 1.1);
  EXPECT_NEAR(r.diagnostics[0].quantum, 1e-4, 1e-9);
  std::string why;
  EXPECT_TRUE(within_truth(r, c.link, why)) << why;
}

// Clipped at the sensor's range (hold and first swing flat): the flat samples are named and left
// out, and the link is fitted from the rest.
TEST(Records, ClippedRecordIsFittedFromTheRest) {
  const fs::path dir = test::scratch_dir("records-clip");
  test::RigRecord c;
  c.name = "clipped", c.clip = 0.042, c.x0 = 0.05, c.duration = 9;
  const fit::FitResult r = fit::fit_tests({read_measurement(test::write_rig_record(dir, c, 9))}, {});
  bool named = false;
  for (const auto& w : r.warnings) named = named || w.find("sensor saturation") != std::string::npos;
  EXPECT_TRUE(named);
  std::string why;
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_TRUE(within_truth(r, c.link, why)) << why;
  // Saturated over most of the record: a clear error.
  c.name = "mostly-clipped", c.clip = 0.0005;
  try {
    fit::fit_tests({read_measurement(test::write_rig_record(dir, c, 9))}, {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("too little of the decay"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace uicfit
