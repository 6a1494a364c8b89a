#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "contact/kalker.hpp"
#include "solve/cvode.hpp"
#include "wagon/running_wheelset.hpp"

namespace uicfit::wagon {
namespace {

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
    // The README states 1e-4 (the creep forces dwarf inertia at 2 m/s).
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
