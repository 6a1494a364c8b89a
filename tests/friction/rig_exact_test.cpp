#include "friction/rig_exact.hpp"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "friction/rig.hpp"
#include "friction/rig_cases.hpp"

namespace uicfit {
namespace {

using test::rig_cases;

// Independent reference: a fixed-step, second-order (velocity Verlet, damping implicit) scheme
// whose friction branch is the discrete stop operator f <- clamp(f + k1 dx, -T0, T0).
std::vector<double> brute_force(const test::RigCase& c, double t_end, double h, double out_dt) {
  const auto& L = c.link;
  double x = c.x0, v = 0, f = UicLink<double>{L}.pulled_out_branch_force(c.x0);
  double a = -(L.k * x + f + L.c * v) / c.m;
  std::vector<double> out{x};
  const long steps = std::lround(t_end / h), every = std::lround(out_dt / h);
  for (long n = 1; n <= steps; ++n) {
    const double vh = v + 0.5 * h * a;
    const double xn = x + h * vh;
    f = std::clamp(f + L.k1 * (xn - x), -L.T0, L.T0);
    x = xn;
    v = (vh - 0.5 * h * (L.k * x + f) / c.m) / (1 + 0.5 * h * L.c / c.m);
    a = -(L.k * x + f + L.c * v) / c.m;
    if (n % every == 0) out.push_back(x);
  }
  return out;
}

TEST(RigExact, MatchesCvodeOnAllCasesWithin1e7m) {
  const auto times = uniform_times(10.0, 200.0);
  solve::CvodeOptions opt;
  opt.rtol = 1e-10;
  opt.atol = 1e-13;
  for (const auto& c : rig_cases()) {
    const auto su = pulled_out_setup(c.m, c.link, c.x0);
    const auto ex = simulate_decay_exact(su, times);
    CvodeRigStats st;
    const auto cv = simulate_decay_cvode(su, times, opt, &st);
    double worst = 0;
    for (size_t i = 0; i < times.size(); ++i) worst = std::max(worst, std::abs(ex.x[i] - cv.x[i]));
    EXPECT_LE(worst, 1e-7) << c.name;
    EXPECT_GT(st.events, 2) << c.name << ": the case must exercise stick/slip switching";
  }
}

TEST(RigExact, MatchesBruteForceStopOperatorWithin1e6m) {
  const double t_end = 10.0, dt = 0.01;
  for (const auto& c : rig_cases()) {
    const auto ref = brute_force(c, t_end, 2e-6, dt);
    const auto ex = simulate_decay_exact(pulled_out_setup(c.m, c.link, c.x0), uniform_times(t_end, 1 / dt));
    ASSERT_EQ(ref.size(), ex.x.size());
    double worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(ref[i] - ex.x[i]));
    EXPECT_LE(worst, 1e-6) << c.name;
  }
}

// The sampled solution obeys each phase's ODE: xddot = -(K/m)(x - xe) - (c/m) xdot, with
// K = k + k1 in stick and K = k in slip about xe = -/+T0/k. Second differences give xddot.
TEST(RigExact, PhaseStiffnessesFromTheTrajectory) {
  for (const auto& c : rig_cases()) {
    RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0), 10.0);
    const auto& P = sol.pieces();
    int checked_stick = 0, checked_slip = 0;
    for (size_t i = 0; i + 1 < P.size(); ++i) {
      const double t0 = P[i].t0, t1 = P[i + 1].t0, tm = 0.5 * (t0 + t1), h = 1e-4 * (t1 - t0);
      if (t1 - t0 < 1e-3) continue;
      double x[3], v[3], f;
      for (int j = 0; j < 3; ++j) sol.eval(tm + (j - 1) * h, x[j], v[j], f);
      const double acc = (x[0] - 2 * x[1] + x[2]) / (h * h);
      const bool stick = P[i].phase == Phase::stick;
      const double K = stick ? c.link.k + c.link.k1 : c.link.k;
      const double xe = stick ? c.link.k1 * P[i].s / K : (P[i].phase == Phase::slip_pos ? -1 : 1) * c.link.T0 / c.link.k;
      const double expect = -(K * (x[1] - xe) + c.link.c * v[1]) / c.m;
      EXPECT_NEAR(acc, expect, 1e-4 * std::abs(K * c.x0 / c.m)) << c.name << " piece " << i;
      (stick ? checked_stick : checked_slip)++;
    }
    EXPECT_GT(checked_stick, 0);
    EXPECT_GT(checked_slip, 0);
  }
}

TEST(RigExact, FinalStickPeriodAndCoulombSlipHalfPeriod) {
  // Undamped: the time between the last velocity zeros is pi / sqrt((k + k1)/m).
  const test::RigCase c = rig_cases()[5];
  RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0), 20.0);
  const auto& last = sol.pieces().back();
  ASSERT_EQ(last.phase, Phase::stick);
  const double ws = std::sqrt((c.link.k + c.link.k1) / c.m);
  // Scan for velocity sign changes after the last event.
  std::vector<double> zeros;
  double xp, vp, f;
  const double dt = 1e-5;
  sol.eval(last.t0 + dt, xp, vp, f);
  for (double t = last.t0 + 2 * dt; t < 20.0 && zeros.size() < 4; t += dt) {
    double x, v;
    sol.eval(t, x, v, f);
    if ((v > 0) != (vp > 0)) zeros.push_back(t - dt * v / (v - vp));
    vp = v;
  }
  ASSERT_GE(zeros.size(), 3u);
  EXPECT_NEAR(zeros[2] - zeros[1], std::numbers::pi / ws, 1e-6);

  // Coulomb limit (k1 >> k): successive slip->stick events are a slip half period apart.
  const LinkParams<double> coul{2e5, 2e9, 3000.0, 0.0};
  RigDecaySolution<double> s2(pulled_out_setup(3391.0, coul, 0.2), 10.0);
  std::vector<double> ends;
  for (size_t i = 1; i < s2.pieces().size(); ++i)
    if (s2.pieces()[i].phase == Phase::stick) ends.push_back(s2.pieces()[i].t0);
  ASSERT_GE(ends.size(), 3u);
  const double half = std::numbers::pi / std::sqrt(2e5 / 3391.0);
  EXPECT_NEAR(ends[1] - ends[0], half, 2e-3 * half);
}

// Energy: initial elastic energy = final energy + T0 * (total slip distance) + int c v^2 dt
// (+ with a static peak beta: every breakaway drops the branch force from beta T0 to T0, the
// slider taking the branch spring's (beta^2 - 1) T0^2 / (2 k1)).
TEST(RigExact, EnergyBalance) {
  for (const double beta : {1.0, 1.3})
  for (const auto& c : rig_cases()) {
    const double t_end = 10.0;
    RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0, beta, beta), t_end);
    const auto& L = c.link;
    const auto& P = sol.pieces();
    double slip = 0, damper = 0;
    // 20-point Gauss-Legendre on sub-intervals of each piece for the damper integral.
    static const double gx[5] = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244,
                                 0.8650633666889845, 0.9739065285171717};
    static const double gw[5] = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820,
                                 0.1494513491505806, 0.0666713443086881};
    for (size_t i = 0; i < P.size(); ++i) {
      const double a = P[i].t0, b = i + 1 < P.size() ? P[i + 1].t0 : t_end;
      double xa, xb, v, f;
      sol.eval(a, xa, v, f);
      sol.eval(b - 1e-15 * b, xb, v, f);
      if (P[i].phase != Phase::stick) slip += std::abs(xb - xa);
      const int sub = 200;
      for (int j = 0; j < sub; ++j) {
        const double lo = a + (b - a) * j / sub, hi = a + (b - a) * (j + 1) / sub;
        const double mid = 0.5 * (lo + hi), hw = 0.5 * (hi - lo);
        for (int q = 0; q < 5; ++q)
          for (int sgn : {-1, 1}) {
            double x, vv, ff;
            RigDecaySolution<double>::state_in_piece(P[i], mid + sgn * hw * gx[q] - P[i].t0, x, vv);
            damper += gw[q] * hw * L.c * vv * vv;
          }
      }
    }
    const double f0 = sol.setup().f0;
    const double E0 = 0.5 * L.k * c.x0 * c.x0 + 0.5 * f0 * f0 / L.k1;
    double x, v, f;
    sol.eval(t_end, x, v, f);
    const double E1 = 0.5 * L.k * x * x + 0.5 * f * f / L.k1 + 0.5 * c.m * v * v;
    int breakaways = 0;
    for (const auto& p : P) breakaways += p.phase != Phase::stick;
    const double jumps = breakaways * (beta * beta - 1) * L.T0 * L.T0 / (2 * L.k1);
    const double lost = L.T0 * slip + damper + jumps;
    EXPECT_NEAR((E0 - E1) / lost, 1.0, 1e-8) << c.name << " beta " << beta;
    if (beta > 1) EXPECT_GT(breakaways, 0) << c.name;
  }
}

TEST(RigExact, UndampedFinalMotionIsHarmonicOffCentreInsideTheBand) {
  const test::RigCase c = rig_cases()[5];
  RigDecaySolution<double> sol(pulled_out_setup(c.m, c.link, c.x0), 30.0);
  const auto& last = sol.pieces().back();
  ASSERT_EQ(last.phase, Phase::stick);
  EXPECT_LT(last.t0, 10.0);  // sticks for good well before the end
  // Centre off zero, inside the static band |k xe| <= T0 (equivalently |f| <= T0 at rest).
  EXPECT_GT(std::abs(last.xe), 1e-6);
  EXPECT_LE(std::abs(c.link.k * last.xe), c.link.T0);
  // Undamped: equal amplitude at every later instant.
  const double amp = std::hypot(last.y0, last.v0 / last.wd);
  for (double t = last.t0 + 0.1; t < 30.0; t += 0.37) {
    double x, v, f;
    sol.eval(t, x, v, f);
    EXPECT_NEAR(std::hypot(x - last.xe, v / last.wd), amp, 1e-12);
    EXPECT_LE(std::abs(f), c.link.T0 * (1 + 1e-12));
  }
}

// Turning points of the undamped decay follow an energy recurrence derived independently:
// stick from turning point x_n (v = 0) over 2r, then slip to the next turning point.
TEST(RigExact, SlipAmplitudesDecayLinearlyAsTheEnergyRecurrence) {
  const double m = 3391.0;
  for (double k1 : {2e6, 2e8}) {
    const LinkParams<double> L{2e5, k1, 3000.0, 0.0};
    RigDecaySolution<double> sol(pulled_out_setup(m, L, 0.3), 10.0);
    std::vector<double> turns;
    for (const auto& p : sol.pieces())
      if (p.phase == Phase::stick && p.t0 > 0) turns.push_back(std::abs(p.xe + p.y0));
    ASSERT_GE(turns.size(), 6u);
    const double r = L.T0 / L.k1, K = L.k + L.k1;
    double x = 0.3;
    for (size_t i = 0; i < 6; ++i) {
      const double A = (L.k * x + L.T0) / K, lev = x - 2 * r;
      const double v2m = K * (4 * A * r - 4 * r * r);
      const double ys = lev - L.T0 / L.k;
      x = std::sqrt(ys * ys + v2m / L.k) - L.T0 / L.k;
      EXPECT_NEAR(turns[i], x, 1e-10) << "k1 " << k1 << " turn " << i;
    }
    // Linear envelope: the drop per half cycle is constant (to 2 % for this k1/k = 10, to
    // 0.1 % near the Coulomb limit) and tends to 2 T0 / k.
    const double tol = k1 > 1e7 ? 1e-3 : 2e-2;
    for (size_t i = 0; i + 1 < 6; ++i)
      EXPECT_NEAR((turns[i] - turns[i + 1]) / (2 * L.T0 / L.k), 1.0, tol);
  }
}

TEST(RigExact, JetDerivativesMatchCentralDifferences) {
  using J = ceres::Jet<double, 5>;
  for (const auto& c : rig_cases()) {
    const double p0[5] = {c.link.k, c.link.k1, c.link.T0, c.link.c, c.x0};
    auto make = [&](auto& p) {
      using T = std::decay_t<decltype(p[0])>;
      return RigDecaySolution<T>(pulled_out_setup(T(c.m), LinkParams<T>{p[0], p[1], p[2], p[3]}, p[4]), 6.0);
    };
    J pj[5];
    for (int i = 0; i < 5; ++i) pj[i] = J(p0[i], i);
    const auto sj = make(pj);
    RigDecaySolution<double> sd = make(p0);
    int checked = 0;
    for (double t = 0.05; t < 6.0; t += 0.173) {
      // Away from events: no piece boundary within 2 ms.
      bool near = false;
      for (const auto& pc : sd.pieces()) near = near || std::abs(pc.t0 - t) < 2e-3;
      if (near) continue;
      J x, v, f;
      sj.eval(J(t), x, v, f);
      for (int i = 0; i < 5; ++i) {
        if (i == 3 && p0[3] == 0) continue;  // c = 0 sits on its bound: no central difference
        double pp[5], pm[5];
        std::copy(p0, p0 + 5, pp), std::copy(p0, p0 + 5, pm);
        const double h = 1e-6 * std::max(std::abs(p0[i]), i == 3 ? 100.0 : 1e-3);
        pp[i] += h, pm[i] -= h;
        double xp, xm, vv, ff;
        make(pp).eval(t, xp, vv, ff);
        make(pm).eval(t, xm, vv, ff);
        const double fd = (xp - xm) / (2 * h);
        const double scale = std::abs(fd) + 1e-9 / std::max(std::abs(p0[i]), 1e-3);
        EXPECT_NEAR(x.v[i], fd, 1e-5 * scale) << c.name << " t=" << t << " param " << i;
      }
      ++checked;
    }
    EXPECT_GT(checked, 20);
  }
}

TEST(RigExact, UniformRecurrenceEqualsDirectEvaluation) {
  using J = ceres::Jet<double, 2>;
  for (const auto& c : rig_cases()) {
    RigDecaySolution<double> sd(pulled_out_setup(c.m, c.link, c.x0), 10.0);
    const double t0 = -0.3, h = 0.005;
    const size_t n = 2000;
    double worst = 0;
    sd.sample_uniform(t0, h, n, [&](size_t i, double x) {
      double xe, v, f;
      sd.eval(t0 + static_cast<double>(i) * h, xe, v, f);
      worst = std::max(worst, std::abs(x - xe));
    });
    EXPECT_LE(worst, 1e-12) << c.name;
    // Jets: the derivatives of the recurrence equal those of the direct evaluation.
    const J k1(c.link.k1, 0), x0(c.x0, 1);
    RigDecaySolution<J> sj(pulled_out_setup(J(c.m), LinkParams<J>{J(c.link.k), k1, J(c.link.T0), J(c.link.c)}, x0), 10.0);
    double worst_d = 0;
    sj.sample_uniform(J(t0), h, n, [&](size_t i, const J& x) {
      J xe, v, f;
      sj.eval(J(t0 + static_cast<double>(i) * h), xe, v, f);
      worst_d = std::max({worst_d, std::abs(x.v[0] - xe.v[0]) * c.link.k1, std::abs(x.v[1] - xe.v[1]) * c.x0});
    });
    EXPECT_LE(worst_d, 1e-9) << c.name;
    // The full trace on a uniform grid (fast path) carries the same v, f and phase.
    const auto su = pulled_out_setup(c.m, c.link, c.x0);
    const auto tr = simulate_decay_exact(su, uniform_times(8.0, 200.0));
    for (size_t i = 0; i < tr.t.size(); i += 7) {
      double x, v, f;
      const Phase ph = sd.eval(tr.t[i], x, v, f);
      EXPECT_NEAR(tr.v[i], v, 1e-11) << c.name;
      EXPECT_NEAR(tr.f[i], f, 1e-6) << c.name;
      EXPECT_EQ(tr.phase[i], ph) << c.name;
    }
  }
}

TEST(RigExact, RejectsOverdampedAndNonPositive) {
  EXPECT_THROW((RigDecaySolution<double>(pulled_out_setup(1.0, LinkParams<double>{1.0, 1.0, 1.0, 10.0}, 0.1), 1.0)),
               NumericalError);
  EXPECT_THROW((RigDecaySolution<double>(pulled_out_setup(1.0, LinkParams<double>{-1.0, 1.0, 1.0, 0.0}, 0.1), 1.0)),
               NumericalError);
}

TEST(UicLink, StopOperatorIsRateIndependentAndBounded) {
  const LinkParams<double> L{1e5, 1e6, 2000.0, 0.0};
  UicLink<double> el{L};
  // The same path, sampled coarsely and finely between the same turning points, gives the same
  // branch force at the common samples.
  std::vector<double> coarse = {0, 0.01, -0.02, -0.019};
  std::vector<double> fine;
  for (size_t i = 0; i + 1 < coarse.size(); ++i)
    for (int j = 0; j < 100; ++j) fine.push_back(coarse[i] + (coarse[i + 1] - coarse[i]) * j / 100.0);
  fine.push_back(coarse.back());
  std::vector<double> fc(coarse.size()), ff(fine.size());
  el.branch_forces(coarse, 0.0, [&](size_t n, double f) { fc[n] = f; });
  el.branch_forces(fine, 0.0, [&](size_t n, double f) { ff[n] = f; });
  for (size_t i = 0; i < coarse.size(); ++i) EXPECT_NEAR(fc[i], ff[i * 100], 1e-9);
  for (double f : ff) EXPECT_LE(std::abs(f), L.T0);
  EXPECT_DOUBLE_EQ(fc[1], 2000.0);                    // slipped at +T0
  EXPECT_DOUBLE_EQ(fc[2], -2000.0);                   // slipped at -T0
  EXPECT_NEAR(fc[3], -2000.0 + 1e6 * 0.001, 1e-9);    // unloading in stick
}

}  // namespace
}  // namespace uicfit
