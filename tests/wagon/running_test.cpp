#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "contact/kalker.hpp"
#include "solve/cvode.hpp"
#include "wagon/running.hpp"
#include "wagon/running_wheelset.hpp"
#include "wagon/track.hpp"

namespace uicfit::wagon {
namespace {

// The random alignment as the simulation reads it (y_t every 0.1 m over 13 km, Hann-windowed
// periodogram, resolution 5e-4 rad/m against the harmonics' 3.4e-3) has the requested RMS, no
// power outside 3 to 120 m, and in each octave of wavelength the share of the variance that the
// ORE B176 shape Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)) gives it (its integral
// by Simpson's rule, not the harmonics' amplitudes).
TEST(Track, RandomAlignmentHasTheB176ShapeAndItsRms) {
  Irregularity irr;
  irr.kind = IrregularityKind::random;
  irr.amplitude = 1.5e-3;
  irr.seed = 7;
  constexpr size_t N = size_t{1} << 17;
  constexpr double ds = 0.1;
  irr.prepare(N * ds);
  std::vector<double> y(N);
  double var = 0;
  for (size_t i = 0; i < N; ++i) y[i] = irr.y(static_cast<double>(i) * ds), var += y[i] * y[i] / N;
  EXPECT_NEAR(std::sqrt(var), 1.5e-3, 0.01 * 1.5e-3);
  double w2 = 0;
  for (size_t i = 0; i < N; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / N);
    y[i] *= w, w2 += w * w;
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> X;
  fft.fwd(X, y);
  const double dO = 2 * std::numbers::pi / (N * ds);  // rad/m per bin
  const auto band_power = [&](double lambda_hi, double lambda_lo) {  // wavelengths in m
    double p = 0;
    for (size_t k = 1; k < N / 2; ++k) {
      const double O = static_cast<double>(k) * dO;
      if (O >= 2 * std::numbers::pi / lambda_hi && O < 2 * std::numbers::pi / lambda_lo) p += 2 * std::norm(X[k]) / (N * w2);
    }
    return p;
  };
  const auto shape = [](double O) {
    constexpr double Oc = 0.8246, Or = 0.0206;  // rad/m
    return Oc * Oc / ((O * O + Or * Or) * (O * O + Oc * Oc));
  };
  const auto integral = [&](double lambda_hi, double lambda_lo) {
    const double a = 2 * std::numbers::pi / lambda_hi, b = 2 * std::numbers::pi / lambda_lo;
    const int n = 2000;
    double sum = shape(a) + shape(b);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * shape(a + (b - a) * i / n);
    return sum * (b - a) / (3 * n);
  };
  const double total = band_power(1e9, 0.2);
  EXPECT_NEAR(total, var, 0.02 * var);  // Parseval through the window
  EXPECT_LT(band_power(1e9, 130.0) + band_power(2.8, 0.2), 0.01 * total) << "power outside 3 to 120 m";
  const double all = integral(120.0, 3.0);
  const std::vector<std::array<double, 2>> octaves = {{120, 60}, {60, 30}, {30, 15}, {15, 7.5}, {7.5, 3.75}};
  for (const auto& [hi, lo] : octaves) {
    const double got = band_power(hi, lo) / total, want = integral(hi, lo) / all;
    std::printf("wavelengths %5.1f to %5.1f m: %.4f of the variance (B176 shape %.4f)\n", hi, lo, got, want);
    EXPECT_NEAR(got / want, 1.0, 0.03) << hi << " to " << lo << " m";
  }
}

// A free wheelset with a linear conical profile at low speed oscillates with Klingel's
// wavelength 2 pi sqrt(e r0 / gamma).
TEST(Running, FreeWheelsetHasKlingelsWavelength) {
  const double G = 8.2e10, a = 6e-3, b = 6e-3;
  const auto C = contact::kalker(a, b, 0.28);
  for (double gamma : {0.05, 0.1, 0.2}) {
    RunningWheelset w{1400.0, 750.0, 0.75, 0.46, gamma, G * a * b * C.C11, G * a * b * C.C22, 2.0};
    solve::CvodeOptions o;
    o.rtol = 1e-10, o.atol = 1e-14, o.stiff = true;
    solve::Cvode cv(
        4, [&](double, std::span<const double> y, std::span<double> d) {
          const auto r = w.derivative({y[0], y[1], y[2], y[3]});
          for (int i = 0; i < 4; ++i) d[i] = r[i];
        },
        1, [](double, std::span<const double> y, std::span<double> g) { g[0] = y[0]; }, o);
    const double y0[4] = {1e-3, 0, 0, 0};
    cv.restart(0.0, y0);
    std::vector<double> zeros;
    const double klingel = 2 * std::numbers::pi * std::sqrt(0.75 * 0.46 / gamma);
    while (zeros.size() < 5 && cv.time() < 20 * klingel / w.V) {
      const auto r = cv.advance(20 * klingel / w.V);
      if (r.root) zeros.push_back(r.t);
    }
    ASSERT_GE(zeros.size(), 5u) << gamma;
    const double wavelength = w.V * (zeros[4] - zeros[2]);
    std::printf("gamma %.2f: wavelength %.4f m, Klingel %.4f m\n", gamma, wavelength, klingel);
    // The manual states 1e-4 (the creep forces dwarf inertia at 2 m/s).
    EXPECT_NEAR(wavelength / klingel, 1.0, 1e-4) << "gamma " << gamma << ": " << wavelength << " m vs " << klingel << " m";
  }
}

TEST(Running, CentredWheelsetStaysCentredAndMirrorsMirror) {
  const auto C = contact::kalker(6e-3, 6e-3, 0.28);
  RunningWheelset w{1400.0, 750.0, 0.75, 0.46, 0.1, 8.2e10 * 36e-6 * C.C11, 8.2e10 * 36e-6 * C.C22, 10.0};
  const auto d0 = w.derivative({0, 0, 0, 0});
  for (double v : d0) EXPECT_EQ(v, 0.0);
  const auto p = w.derivative({1e-3, 2e-4, 0.01, -0.003}), m = w.derivative({-1e-3, -2e-4, -0.01, 0.003});
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(p[i], -m[i]);
}

}  // namespace
}  // namespace uicfit::wagon

namespace uicfit::wagon {
namespace {
// Nadal's limit by hand: a 70 degree flange at mu = 0.3 gives (2.7475 - 0.3) / (1 + 0.3 x 2.7475)
// = 1.3416; a frictionless flange tan(gamma); mu = tan(gamma) nothing.
TEST(Nadal, LimitByHand) {
  const double g70 = 70 * std::numbers::pi / 180;
  EXPECT_NEAR(nadal_limit(g70, 0.3), 1.3416, 5e-4);
  EXPECT_NEAR(nadal_limit(g70, 0.0), std::tan(g70), 1e-12);
  EXPECT_NEAR(nadal_limit(0.3, std::tan(0.3)), 0.0, 1e-12);
}
}  // namespace
}  // namespace uicfit::wagon
