// The distributed-slider element (friction/masing.hpp, issue 45) against closed forms, against
// coulomb where it nests it, against an independent many-branch simulator (fixed time steps,
// tests/fit/element_sim.hpp), and its derivatives against finite differences.
#include <gtest/gtest.h>
#include <ceres/jet.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "../fit/element_sim.hpp"
#include "friction/element.hpp"
#include "friction/loop_quantities.hpp"

namespace uicfit {
namespace {

const Element kIwan = Element::parse("iwan");
// k, k1, T0, c, spread: slip displacements 0.33 to 1.0 mm about T0 / k1 = 0.67 mm.
const std::vector<double> kP{2.0e5, 3.0e6, 2000.0, 500.0, 0.5};

// Iwan's loop in closed form (masing.hpp): E(A) = 4 k1 / w * int_{r1}^{min(A, r2)} r (A - r) dr,
// K_s(A) = k + g(A) / A.
TEST(Masing, SteadyLoopsAreTheClosedForm) {
  const double k = kP[0], k1 = kP[1], T0 = kP[2], s = kP[4], r = T0 / k1, r1 = r * (1 - s), r2 = r * (1 + s), w = r2 - r1;
  const MasingShape<double> g{k1, T0, s};
  for (double A : {0.2e-3, 0.5e-3, 0.8e-3, 1.0e-3, 2e-3, 10e-3}) {
    const double b = std::min(A, r2), a = r1;
    const double E = A > r1 ? 4 * k1 / w * (A * (b * b - a * a) / 2 - (b * b * b - a * a * a) / 3) : 0.0;
    const auto q = loop_quantities<double>(kIwan, kP.data(), A, 8000);
    EXPECT_NEAR(q.energy, E, 2e-4 * std::max(E, 1e-3)) << A;
    EXPECT_NEAR(q.secant, k + g.virgin(A) / A, 1e-9 * q.secant) << A;
  }
  // The backbone's pieces meet: continuous at r1 and r2, and T0 beyond.
  EXPECT_NEAR(g.virgin(r1), k1 * r1, 1e-9);
  EXPECT_NEAR(g.virgin(r2), T0, 1e-9);
  EXPECT_NEAR(g.virgin(-5 * r2), -T0, 1e-12);
  EXPECT_NEAR(g.virgin_inverse(g.virgin(0.7e-3)), 0.7e-3, 1e-12);
}

// Spread 0 is coulomb: the same forced force along a path with reversals inside the loop and
// beyond it, and the same decay.
TEST(Masing, SpreadZeroIsCoulomb) {
  std::vector<double> x, v;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 1e-3;
    x.push_back(0.004 * std::sin(2 * std::numbers::pi * t) + 0.0006 * std::sin(23 * t));
    v.push_back(0.0);
  }
  const std::vector<double> pi{2e5, 3e6, 2000, 0, 0.0}, pc{2e5, 3e6, 2000, 0};
  std::vector<double> Fi, Fc;
  sample_forced<double>(kIwan, pi.data(), x, v, 0.3, [&](size_t, double F, double) { Fi.push_back(F); });
  sample_forced<double>(Element::parse("coulomb"), pc.data(), x, v, 0.3, [&](size_t, double F, double) { Fc.push_back(F); });
  for (size_t n = 0; n < x.size(); ++n) ASSERT_NEAR(Fi[n], Fc[n], 1e-9) << n;
  std::vector<double> tau;
  for (double t = 0; t < 3.0; t += 0.01) tau.push_back(t);
  std::vector<double> xi, xc;
  sample_decay<double>(kIwan, std::vector<double>{2e5, 2e6, 1200, 300, 0.0}.data(), 3391.0, 0.012, 0.0, tau, [&](size_t, double q) { xi.push_back(q); });
  sample_decay<double>(Element::parse("coulomb"), std::vector<double>{2e5, 2e6, 1200, 300}.data(), 3391.0, 0.012, 0.0, tau,
                       [&](size_t, double q) { xc.push_back(q); });
  // Coulomb's exact pieces against the integrated continuum (its stick/slip kinks inside steps).
  for (size_t i = 0; i < tau.size(); ++i) EXPECT_NEAR(xi[i], xc[i], 2e-6) << tau[i];
}

// The continuum as 400 branches with slip displacements at the midpoints of 400 equal parts of
// [r1, r2], each k1 / 400: the independent fixed-step simulator's decay and forced force.
TEST(Masing, ManyBranchesOfTheIndependentSimulatorAreTheContinuum) {
  const int N = 400;
  const double k1 = kP[1], T0 = kP[2], s = kP[4], r = T0 / k1, r1 = r * (1 - s), r2 = r * (1 + s);
  std::vector<test::SimBranch> br;
  for (int i = 0; i < N; ++i) {
    const double ri = r1 + (i + 0.5) * (r2 - r1) / N;
    br.push_back({k1 / N, k1 / N * ri, k1 / N * ri});
  }
  std::vector<double> tau;
  for (double t = 0; t < 2.0; t += 0.005) tau.push_back(t);
  const auto ref = test::simulate(3391.0, kP[0], kP[3], br, 0.006, tau, 2e-6);
  std::vector<double> x;
  sample_decay<double>(kIwan, kP.data(), 3391.0, 0.006, 0.0, tau, [&](size_t, double q) { x.push_back(q); });
  double worst = 0;
  for (size_t i = 0; i < tau.size(); ++i) worst = std::max(worst, std::abs(x[i] - ref[i]));
  EXPECT_LT(worst, 2e-6 * 6) << "largest difference " << worst << " m over a 6 mm decay";
  std::vector<double> xf, vf;
  for (int i = 0; i <= 2000; ++i) {
    const double t = i * 1e-3;
    xf.push_back(0.003 * std::sin(2 * std::numbers::pi * t) * (1 - 0.3 * t)), vf.push_back(0.0);
  }
  const auto Fref = test::simulate_forced(kP[0], 0.0, br, xf, vf, -1.0);
  std::vector<double> F;
  sample_forced<double>(kIwan, kP.data(), xf, vf, -1.0, [&](size_t, double Fn, double) { F.push_back(Fn); });
  for (size_t n = 200; n < xf.size(); ++n) ASSERT_NEAR(F[n], Fref[n], 2.0) << n;  // N, of 2 kN: the 400 branches' steps
}

// Jets through the decay and the forced test against central differences in every parameter.
TEST(Masing, DerivativesMatchFiniteDifferences) {
  using J = ceres::Jet<double, 5>;
  const std::vector<double> tau{0.05, 0.3, 0.9, 1.7};
  std::vector<J> pj(5);
  for (int i = 0; i < 5; ++i) pj[i] = J(kP[i], i);
  std::vector<J> xj;
  sample_decay<J>(kIwan, pj.data(), J(3391.0), J(0.006), J(0.0), tau, [&](size_t, const J& q) { xj.push_back(q); });
  std::vector<double> xf{0.0}, vf{0.0};
  for (int i = 1; i <= 1500; ++i) xf.push_back(0.004 * std::sin(2 * std::numbers::pi * i * 1e-3)), vf.push_back(0.01);
  std::vector<J> Fj;
  sample_forced<J>(kIwan, pj.data(), xf, vf, J(0.2), [&](size_t, const J& F, const J&) { Fj.push_back(F); });
  for (int j = 0; j < 5; ++j) {
    const double h = kP[j] * 1e-6;
    auto up = kP, dn = kP;
    up[j] += h, dn[j] -= h;
    std::vector<double> xu, xd, Fu, Fd;
    sample_decay<double>(kIwan, up.data(), 3391.0, 0.006, 0.0, tau, [&](size_t, double q) { xu.push_back(q); });
    sample_decay<double>(kIwan, dn.data(), 3391.0, 0.006, 0.0, tau, [&](size_t, double q) { xd.push_back(q); });
    for (size_t i = 0; i < tau.size(); ++i) {
      const double fd = (xu[i] - xd[i]) / (2 * h);
      EXPECT_NEAR(xj[i].v[j], fd, 1e-4 * std::abs(fd) + 1e-12) << "decay d/d" << kIwan.specs()[j].name << " at " << tau[i];
    }
    sample_forced<double>(kIwan, up.data(), xf, vf, 0.2, [&](size_t, double F, double) { Fu.push_back(F); });
    sample_forced<double>(kIwan, dn.data(), xf, vf, 0.2, [&](size_t, double F, double) { Fd.push_back(F); });
    for (size_t n = 0; n < xf.size(); n += 97) {
      const double fd = (Fu[n] - Fd[n]) / (2 * h);
      EXPECT_NEAR(Fj[n].v[j], fd, 1e-5 * std::abs(fd) + 1e-6) << "forced d/d" << kIwan.specs()[j].name << " at " << n;
    }
  }
}

}  // namespace
}  // namespace uicfit
