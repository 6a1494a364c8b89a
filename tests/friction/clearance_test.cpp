// The link with play (friction/clearance.hpp, issue 45) against its closed-form loop, against coulomb
// where it nests it (gap 0), against an independent penalty simulator of the same series
// (tests/fit/element_sim.hpp: a stiff contact spring, the link's equilibrium by bisection, fixed
// steps), and its derivatives against finite differences.
#include <gtest/gtest.h>
#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "../fit/element_sim.hpp"
#include "friction/element.hpp"
#include "friction/loop_quantities.hpp"

namespace uicfit {
namespace {

const Element kClearance = Element::parse("clearance");
// k, k1, T0, c, gap: the link's slip displacement T0 / k1 = 0.67 mm behind 1.5 mm of play.
const std::vector<double> kP{2.0e5, 3.0e6, 2000.0, 500.0, 1.5e-3};
constexpr double kMass = 3391.0;  // kg

std::vector<double> decay(const Element& e, const std::vector<double>& p, const std::vector<double>& tau, double x0 = 0.012) {
  std::vector<double> x(tau.size());
  sample_decay<double>(e, p.data(), kMass, x0, 0.0, tau, [&](size_t i, double xi) { x[i] = xi; });
  return x;
}

std::vector<double> forced(const Element& e, const std::vector<double>& p, const std::vector<double>& x, const std::vector<double>& v) {
  std::vector<double> F;
  sample_forced<double>(e, p.data(), x, v, 0.0, [&](size_t, double f, double) { F.push_back(f); });
  return F;
}

// A path from rest at 0: a sine of 4 mm with a faster one of 0.9 mm on it, so that it reverses
// inside the play, inside the link's stick range and beyond both.
void wandering_path(std::vector<double>& x, std::vector<double>& v) {
  for (int i = 0; i < 4000; ++i) {
    const double t = i * 1e-3, w1 = 2 * std::numbers::pi, w2 = 23.0;
    x.push_back(0.004 * std::sin(w1 * t) + 0.0009 * std::sin(w2 * t));
    v.push_back(0.004 * w1 * std::cos(w1 * t) + 0.0009 * w2 * std::cos(w2 * t));
  }
}

// The steady loop of amplitude A is coulomb's at A - b with zero-force stretches: for
// A - b > r = T0 / k1, E = 4 T0 (A - b - r) and K_s = (k (A - b) + T0) / A; within the play and
// the stick range no energy, K_s = (k + k1) (A - b) / A.
TEST(Clearance, SteadyLoopsAreTheClosedForm) {
  const double k = kP[0], k1 = kP[1], T0 = kP[2], b = kP[4] / 2, r = T0 / k1;
  for (double A : {0.5e-3, 1.0e-3, 1.6e-3, 2e-3, 5e-3, 20e-3}) {
    const double a = std::max(A - b, 0.0);
    const double E = a > r ? 4 * T0 * (a - r) : 0.0, Ks = a > r ? (k * a + T0) / A : (k + k1) * a / A;
    const auto q = loop_quantities<double>(kClearance, kP.data(), A, 8000);
    EXPECT_NEAR(q.energy, E, 1e-3 * std::max(E, 1e-2)) << A;
    EXPECT_NEAR(q.secant, Ks, 1e-9 * (k + k1)) << A;
  }
}

// gap = 0 is coulomb's link: the same forced force along a wandering path and the same decay as
// coulomb's closed-form pieces (to the Runge-Kutta steps' error).
TEST(Clearance, GapZeroIsCoulomb) {
  std::vector<double> x, v;
  wandering_path(x, v);
  const std::vector<double> pc{kP[0], kP[1], kP[2], kP[3]}, p0{kP[0], kP[1], kP[2], kP[3], 0.0};
  const auto Fc = forced(Element::parse("coulomb"), pc, x, v), F0 = forced(kClearance, p0, x, v);
  for (size_t n = 0; n < x.size(); ++n) ASSERT_NEAR(F0[n], Fc[n], 1e-9) << n;
  std::vector<double> tau;
  for (double t = -0.05; t < 3.0; t += 0.01) tau.push_back(t);
  const auto xc = decay(Element::parse("coulomb"), pc, tau), x0 = decay(kClearance, p0, tau);
  for (size_t i = 0; i < tau.size(); ++i) ASSERT_NEAR(x0[i], xc[i], 2e-8) << tau[i];
}

// The forced force along the wandering path against the penalty simulator (contact stiffness 10^4
// times the link's: its displacements err by F / K_c, 0.1 um at these forces), once the path has
// first slipped the link through (the simulator starts relaxed with the play centred, the element
// with the play closed below: its force k (x0 + b) <= 0 at x0 = 0 with phi = 0 puts it there).
TEST(Clearance, ForcedTestIsTheIndependentSimulation) {
  std::vector<double> x, v;
  wandering_path(x, v);
  const test::PlayLinkSim sim{kP[0], kP[1], kP[2], kP[4], 1e4 * (kP[0] + kP[1])};
  const auto Fs = test::simulate_play_forced(sim, kP[3], x, v), F = forced(kClearance, kP, x, v);
  double most = 0;
  for (size_t n = 300; n < x.size(); ++n) most = std::max(most, std::abs(F[n] - Fs[n]));
  EXPECT_LT(most, 1e-3 * kP[2]) << "largest force difference (N)";
  // The play shows: the force is the damper's alone over stretches of the path.
  int open = 0;
  for (size_t n = 0; n < x.size(); ++n) open += std::abs(F[n] - kP[3] * v[n]) < 1e-9;
  EXPECT_GT(open, 100);
}

// The decay against the penalty simulator (semi-implicit Euler at 2 us), released from 12 mm and
// from 2 mm (inside the link's slip range after the play): the play's free flights, the contacts
// and the slips as one motion.
TEST(Clearance, DecayIsTheIndependentSimulation) {
  std::vector<double> tau;
  for (double t = 0; t < 1.5; t += 0.005) tau.push_back(t);
  const test::PlayLinkSim sim{kP[0], kP[1], kP[2], kP[4], 1e3 * (kP[0] + kP[1])};
  for (double x0 : {0.012, 0.002}) {
    const auto xs = test::simulate_play(kMass, kP[3], sim, x0, tau, 2e-6), xe = decay(kClearance, kP, tau, x0);
    double most = 0, range = 0;
    for (size_t i = 0; i < tau.size(); ++i) most = std::max(most, std::abs(xe[i] - xs[i])), range = std::max(range, std::abs(xs[i]));
    EXPECT_LT(most, 2e-3 * range) << "x0 " << x0 << ": largest difference (m) " << most;
  }
  // Released inside the play the mass feels no force and stays.
  const auto still = decay(kClearance, kP, tau, 0.5e-3);
  for (double q : still) ASSERT_EQ(q, 0.5e-3);
}

// The derivatives the fitter takes (Jets through the play operator, its kinks and the Runge-Kutta
// steps) against central differences, every parameter, decay and forced test.
TEST(Clearance, JetsMatchFiniteDifferences) {
  using J = ceres::Jet<double, 5>;
  const std::vector<double> tau{0.1, 0.45, 0.9, 1.4};
  std::vector<double> x, v;
  wandering_path(x, v);
  std::vector<J> pj(kP.size());
  for (size_t i = 0; i < kP.size(); ++i) pj[i] = J(kP[i], static_cast<int>(i));
  std::vector<J> xj(tau.size()), Fj(x.size());
  sample_decay<J>(kClearance, pj.data(), J(kMass), J(0.012), J(0.0), tau, [&](size_t i, const J& q) { xj[i] = q; });
  sample_forced<J>(kClearance, pj.data(), x, v, J(0.0), [&](size_t n, const J& F, const J&) { Fj[n] = F; });
  for (size_t j = 0; j < kP.size(); ++j) {
    const double h = 1e-6 * kP[j];
    auto up = kP, dn = kP;
    up[j] += h, dn[j] -= h;
    const auto xu = decay(kClearance, up, tau), xd = decay(kClearance, dn, tau);
    for (size_t i = 0; i < tau.size(); ++i) {
      const double fd = (xu[i] - xd[i]) / (2 * h);
      EXPECT_NEAR(xj[i].v[static_cast<long>(j)], fd, 2e-4 * std::abs(fd) + 1e-9 * 0.012 / kP[j]) << "decay d/d" << j << " at " << tau[i];
    }
    const auto Fu = forced(kClearance, up, x, v), Fd = forced(kClearance, dn, x, v);
    for (size_t n = 0; n < x.size(); n += 97) {
      const double fd = (Fu[n] - Fd[n]) / (2 * h);
      EXPECT_NEAR(Fj[n].v[static_cast<long>(j)], fd, 1e-5 * std::abs(fd) + 1e-7 * kP[2] / kP[j]) << "forced d/d" << j << " at " << n;
    }
  }
}

}  // namespace
}  // namespace uicfit
