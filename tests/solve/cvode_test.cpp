#include "solve/cvode.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <utility>
#include <vector>

namespace uicfit::solve {
namespace {

TEST(Cvode, HarmonicOscillatorAndRootOfPosition) {
  // xddot = -w^2 x, x(0) = 1: x = cos(w t); root x = 0 at t = pi / (2 w).
  const double w = 3.0;
  Cvode cv(
      2, [&](double, std::span<const double> y, std::span<double> d) { d[0] = y[1], d[1] = -w * w * y[0]; }, 1,
      [](double, std::span<const double> y, std::span<double> g) { g[0] = y[0]; }, {1e-10, 1e-12});
  const double y0[2] = {1.0, 0.0};
  cv.restart(0.0, y0);
  auto r = cv.advance(10.0);
  ASSERT_TRUE(r.root);
  EXPECT_NEAR(r.t, std::numbers::pi / (2 * w), 1e-9);
  EXPECT_EQ(r.root_info[0], -1);
  // The next zero crossing, rising, at 3 pi / (2 w) = 1.571 s, before the requested 2 s: it must
  // be found, not stepped over.
  r = cv.advance(2.0);
  ASSERT_TRUE(r.root) << "the second root was missed";
  EXPECT_NEAR(r.t, 3 * std::numbers::pi / (2 * w), 1e-9);
  EXPECT_EQ(r.root_info[0], 1);
  r = cv.advance(2.0);
  EXPECT_FALSE(r.root);
  EXPECT_NEAR(cv.time(), 2.0, 1e-12);
}

// The stiff path (BDF with Newton on I - gamma J, factorised by the Eigen LU of cvode.cpp) on a
// linear system y' = A y with eigenvalues -1, -10 and -1e4 and a full, non-symmetric
// eigenvector matrix V (so that every LU pivot and solve matters): y(t) = V exp(D t) V^-1 y0.
TEST(Cvode, StiffLinearSystemMatchesItsMatrixExponential) {
  Eigen::Matrix3d V;
  V << 1.0, 0.3, -0.2, 0.5, 1.0, 0.4, -0.1, 0.6, 1.0;
  const Eigen::Vector3d lambda(-1.0, -10.0, -1e4);
  const Eigen::Matrix3d A = V * lambda.asDiagonal() * V.inverse();
  const Eigen::Vector3d y0(1.0, -2.0, 0.5);
  CvodeOptions opt{1e-9, 1e-12};
  opt.stiff = true;
  Cvode cv(3, [&](double, std::span<const double> y, std::span<double> d) {
    Eigen::Map<Eigen::Vector3d>(d.data()) = A * Eigen::Map<const Eigen::Vector3d>(y.data());
  }, 0, {}, opt);
  cv.restart(0.0, {y0.data(), 3});
  for (double t : {0.001, 0.1, 1.0, 3.0}) {
    cv.advance(t);
    const Eigen::Vector3d exact = V * (lambda * t).array().exp().matrix().asDiagonal() * V.inverse() * y0;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(cv.state()[static_cast<size_t>(i)], exact[i], 1e-7 * (1 + std::abs(exact[i]))) << t;
  }
  // Stiff: the fast mode is not resolved (an explicit method would need about 3e4 steps to 3 s).
  EXPECT_LT(cv.stats().steps, 2000);
  EXPECT_GT(cv.stats().lin_setups, 0);
}

// Per-state absolute tolerances: the same value on every state is the scalar tolerance to the
// bit, a loose one on one state changes the steps (it is in effect) and keeps the answer within
// it; a vector of the wrong size is refused.
TEST(Cvode, PerStateAbsoluteTolerances) {
  const double w = 3.0;
  auto run = [&](double atol, std::vector<double> atols) {
    CvodeOptions opt{1e-10, atol};
    opt.atol_per_state = std::move(atols);
    Cvode cv(2, [&](double, std::span<const double> y, std::span<double> d) { d[0] = y[1], d[1] = -w * w * y[0]; }, 0, {}, opt);
    const double y0[2] = {1.0, 0.0};
    cv.restart(0.0, y0);
    cv.advance(5.0);
    return std::pair{cv.state()[0], cv.stats().steps};
  };
  const auto scalar = run(1e-12, {}), same = run(0.0, {1e-12, 1e-12});
  EXPECT_EQ(same.first, scalar.first);
  EXPECT_EQ(same.second, scalar.second);
  const auto mixed = run(0.0, {1e-12, 1e-5});
  EXPECT_NE(mixed.second, scalar.second);
  EXPECT_NEAR(scalar.first, std::cos(w * 5.0), 1e-8);
  EXPECT_NEAR(mixed.first, std::cos(w * 5.0), 1e-4);
  EXPECT_THROW(run(0.0, {1e-6}), Error);
}

TEST(Cvode, FailureIsAnErrorNamingTimeAndState) {
  // Finite-time blow-up: ydot = y^2, y(0) = 1 -> y = 1/(1 - t), singular at t = 1.
  CvodeOptions o;
  o.max_steps = 2000;
  Cvode cv(1, [](double, std::span<const double> y, std::span<double> d) { d[0] = y[0] * y[0]; }, 0, nullptr, o);
  const double y0[1] = {1.0};
  cv.restart(0.0, y0);
  try {
    cv.advance(2.0);
    FAIL() << "expected a CVODE failure";
  } catch (const NumericalError& e) {
    const std::string s = e.what();
    EXPECT_NE(s.find("CVODE CVode failed at t = "), std::string::npos) << s;
    EXPECT_NE(s.find("CV_"), std::string::npos) << s;
    EXPECT_NE(s.find("state"), std::string::npos) << s;
  }
}

TEST(Cvode, CallbackExceptionBecomesAnError) {
  Cvode cv(1, [](double t, std::span<const double>, std::span<double> d) {
        if (t > 0.5) throw std::runtime_error("model exploded");
        d[0] = 1.0;
      }, 0, nullptr, {});
  const double y0[1] = {0.0};
  cv.restart(0.0, y0);
  try {
    cv.advance(1.0);
    FAIL();
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("model exploded"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace uicfit::solve
