// The progressive element's decay (integrated pieces, friction/progressive.hpp) against CVODE
// with root finding (a second integrator, variable order and step), against the closed-form
// one-slider solver where the progression vanishes, and its derivatives through the events
// against finite differences.
#include <gtest/gtest.h>
#include <ceres/jet.h>

#include <array>
#include <cmath>

#include "common/error.hpp"
#include "friction/progressive.hpp"
#include "friction/rig.hpp"

namespace uicfit {
namespace {

const double kMass = 3391, kX0 = 0.015;
ProgressiveParams<double> stiffening() { return {2.0e5, 1.5e6, 1200.0, 300.0, 0.012}; }  // k doubles at 12 mm

std::vector<double> solve(const ProgressiveParams<double>& p, const std::vector<double>& times, int* events = nullptr) {
  ProgressiveDecay<double> sol(kMass, p, kX0);
  std::vector<double> x;
  double at = 0;
  int mode = 0, switches = 0;
  for (double t : times) {
    sol.advance(t - at);
    at = t;
    switches += sol.state().mode != mode;
    mode = sol.state().mode;
    x.push_back(sol.state().x);
  }
  if (events) *events = switches;
  return x;
}

// Against CVODE (BDF with roots at rtol 1e-10): the same motion to 2e-8 m over 3 s of a 15 mm
// release with many stick/slip changes; the spring's progression changes it by millimetres, so
// the agreement is not that of two linear solutions.
TEST(Progressive, MatchesCvodeWithRoots) {
  const auto p = stiffening();
  const auto times = uniform_times(3.0, 200.0);
  int switches = 0;
  const auto x = solve(p, times, &switches);
  solve::CvodeOptions o;
  o.rtol = 1e-10, o.atol = 1e-13;
  const RigDecaySetup<double> su = pulled_out_setup(kMass, LinkParams<double>{p.k, p.k1, p.T0, p.c}, kX0);
  const RigTrace cv = simulate_decay_cvode(su, times, o, nullptr, p.x_p);
  const RigTrace lin = simulate_decay_cvode(su, times, o);
  double worst = 0, apart = 0;
  for (size_t i = 0; i < times.size(); ++i) worst = std::max(worst, std::abs(x[i] - cv.x[i])), apart = std::max(apart, std::abs(cv.x[i] - lin.x[i]));
  std::printf("progressive against CVODE: %.2e m over %zu samples, %d stick/slip changes (the linear spring's motion is %.2e m away)\n",
              worst, times.size(), switches, apart);
  EXPECT_GE(switches, 6);  // changes of mode between samples (several events may fall between two)
  EXPECT_LT(worst, 2e-8);
  EXPECT_GT(apart, 1e-3);
}

// x_p far beyond the motion: the seed's element, whose closed-form solution it must then follow
// (to 2e-8 m: the integration error of the fixed steps).
TEST(Progressive, AVanishingProgressionIsTheSeedsElement) {
  auto p = stiffening();
  p.x_p = 1e4;
  const auto times = uniform_times(3.0, 137.0);
  const auto x = solve(p, times);
  const RigDecaySolution<double> exact(pulled_out_setup(kMass, LinkParams<double>{p.k, p.k1, p.T0, p.c}, kX0), 3.0);
  for (size_t i = 0; i < times.size(); ++i) {
    double xe, v, f;
    exact.eval(times[i], xe, v, f);
    EXPECT_NEAR(x[i], xe, 2e-8) << times[i];  // the Runge-Kutta steps' truncation: 6e-9 m
  }
}

// The derivatives of x(t) through the event chain (Jets, a Newton step at each event) against
// central differences of the double solution, for all five parameters.
TEST(Progressive, DerivativesThroughTheEventsMatchFiniteDifferences) {
  using J = ceres::Jet<double, 5>;
  const auto p = stiffening();
  const std::array<double, 5> theta{p.k, p.k1, p.T0, p.c, p.x_p};
  auto make = [](const auto& q) { return ProgressiveParams<std::decay_t<decltype(q[0])>>{q[0], q[1], q[2], q[3], q[4]}; };
  std::array<J, 5> tj;
  for (int i = 0; i < 5; ++i) tj[i] = J(theta[i], i);
  for (double t : {0.23, 0.71, 1.49}) {
    ProgressiveDecay<J> sj(J(kMass), make(tj), J(kX0));
    sj.advance(J(t));
    for (int i = 0; i < 5; ++i) {
      const double h = 1e-6 * theta[i];
      auto up = theta, dn = theta;
      up[i] += h, dn[i] -= h;
      ProgressiveDecay<double> su(kMass, make(up), kX0), sd(kMass, make(dn), kX0);
      su.advance(t), sd.advance(t);
      const double fd = (su.state().x - sd.state().x) / (2 * h);
      EXPECT_NEAR(sj.state().x.v[i], fd, 1e-4 * std::abs(fd) + 1e-10) << "parameter " << i << " at " << t << " s";
    }
  }
}

TEST(Progressive, DegenerateParametersAreRefused) {
  auto p = stiffening();
  p.x_p = 0;
  EXPECT_THROW(ProgressiveDecay<double>(kMass, p, kX0), NumericalError);
  p = stiffening();
  p.T0 = -1;
  EXPECT_THROW(ProgressiveDecay<double>(kMass, p, kX0), NumericalError);
}

}  // namespace
}  // namespace uicfit
