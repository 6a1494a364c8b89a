#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "friction/clearance.hpp"
#include "friction/iwan.hpp"
#include "friction/masing.hpp"
#include "friction/progressive.hpp"
#include "friction/rig.hpp"
#include "test_util.hpp"
#include "wagon/freight.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::wagon {
namespace {

Parameters params(const std::string& name) {
  return Parameters::read(test::source_dir() / "params" / ("hbbills311-" + name + ".toml"));
}

TEST(Freight, CarBodyMassIsTheSumOfTable71) {
  // Seed table 7.1: element masses (each) and counts.
  const double elements[][2] = {{6395, 1}, {662, 1}, {550, 2}, {1339, 1}, {244, 4},
                                {1024, 2}, {132, 2}, {149, 4}, {183, 1}};
  double sum = 0;
  for (const auto& e : elements) sum += e[0] * e[1];
  EXPECT_EQ(sum, 13563.0);
  EXPECT_EQ(params("empty").values().body_mass, sum);
}

// Seed table 7.3 from the table 7.1/7.2 inputs: centre of mass to its three decimals, yaw
// inertia to its unit. The roll inertias of the table do not follow from Steiner's theorem with
// these floor dimensions; computed correctly they differ by up to 2 % (documented).
// The loaded body's roll inertia by quadrature, independent of loaded_inertia's closed form: the
// empty body as a point mass at its centre of mass with its own roll inertia, the freight as a
// uniform block on the floor (width d9, height M / (rho d8 d9), from d3 up) cut into n x n cells,
// each a point mass; I_roll = sum m (y^2 + z^2) about the combined centre of mass (Steiner's theorem
// done by summation), plus each cell's own (dy^2 + dz^2) / 12.
double roll_inertia_by_quadrature(const WagonParams& v, int n = 200) {
  const double M = v.freight_mass, h = M / (v.freight_density * v.floor_length * v.floor_width);
  const double m = M / (n * n), dy = v.floor_width / n, dz = h / n;
  double Mt = v.body_mass, My = v.body_mass * v.com_y, Mz = v.body_mass * v.com_z;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double y = v.com_y + (i + 0.5) * dy - 0.5 * v.floor_width, z = v.floor_height + (j + 0.5) * dz;
      Mt += m, My += m * y, Mz += m * z;
    }
  const double yc = My / Mt, zc = Mz / Mt;
  double I = v.I_roll + v.body_mass * ((v.com_y - yc) * (v.com_y - yc) + (v.com_z - zc) * (v.com_z - zc));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double y = v.com_y + (i + 0.5) * dy - 0.5 * v.floor_width, z = v.floor_height + (j + 0.5) * dz;
      I += m * ((y - yc) * (y - yc) + (z - zc) * (z - zc) + (dy * dy + dz * dz) / 12);
    }
  return I;
}

TEST(Freight, Table73CentreOfMassAndYawInertia) {
  const std::string readme = test::manual_text();
  struct Row { const char* file; double z, I_roll, I_yaw; };
  for (const Row& r : {Row{"h2o", 0.610, 48428, 854314}, Row{"au", 0.489, 49893, 854314}, Row{"packed", 1.182, 58014, 854314}}) {
    const Parameters P = params(r.file);
    const auto& v = P.values();
    const Inertia I = loaded_inertia(v, v.freight_mass, v.freight_density);
    EXPECT_NEAR(I.com[0], 8.005, 5e-4) << r.file;
    EXPECT_NEAR(I.com[1], 1.450, 5e-4) << r.file;
    EXPECT_NEAR(I.com[2], r.z, 5e-4) << r.file;
    EXPECT_NEAR(I.I_yaw, r.I_yaw, 0.5) << r.file;
    EXPECT_NEAR(I.I_roll / r.I_roll, 1.0, 0.025) << r.file;
    EXPECT_GT(std::abs(I.I_roll / r.I_roll - 1.0), 0.005) << r.file << ": the table's roll inertia is not Steiner's";
    const double own = roll_inertia_by_quadrature(v);
    EXPECT_NEAR(I.I_roll, own, 0.5) << r.file << ": the closed form against the quadrature";
    EXPECT_NEAR(I.mass, 33563.0, 1e-9);
    // The manual (docs/wagon.md) prints the quadrature's value to the kg m^2 ("47 837").
    const long k = std::lround(own);
    char printed[32];
    std::snprintf(printed, sizeof printed, "%ld %03ld", k / 1000, k % 1000);
    EXPECT_NE(readme.find(printed), std::string::npos) << r.file << ": the manual lacks " << printed;
  }
}

TEST(Freight, TooHighFreightIsAnError) {
  const Parameters P = params("empty");
  const auto& v = P.values();
  EXPECT_THROW(loaded_inertia(v, 20000.0, 150.0), Error);  // 2.87 m > d4
  EXPECT_NO_THROW(loaded_inertia(v, 20000.0, 183.3));      // fills to d4 within the density's rounding
}

// Static sag: every box carries a quarter of the weight (symmetric wagon), and the deflection is
// the closed form of the spring model.
TEST(Static, SagEqualsTheSpringModelsClosedForm) {
  for (const char* file : {"empty", "h2o"}) {
    for (const char* model : {"linear", "parabolic", "leaf"}) {
      Parameters P = params(file);
      auto& v = P.values();
      v.vertical = std::string(model) == "linear" ? VerticalModel::linear
                   : std::string(model) == "parabolic" ? VerticalModel::parabolic : VerticalModel::leaf;
      const FreightWagon w(P);
      const StaticState S = w.static_equilibrium();
      const double Q = w.body().inertia().mass * WagonParams::g / 4;
      double expect;
      if (v.vertical == VerticalModel::linear) expect = Q / v.kz;
      else if (v.vertical == VerticalModel::parabolic) expect = Q <= v.kz * v.knee ? Q / v.kz : v.knee + (Q - v.kz * v.knee) / v.kz2;
      else {
        // Leaf: bisection on F(d) = k_env d + F_c - k_env beta + (k_env beta - F_c) e^{-d/beta} = Q.
        double lo = 0, hi = 1;
        for (int i = 0; i < 200; ++i) {
          const double mid = 0.5 * (lo + hi);
          const double F = v.k_env * mid + v.F_c - v.k_env * v.beta + (v.k_env * v.beta - v.F_c) * std::exp(-mid / v.beta);
          (F < Q ? lo : hi) = mid;
        }
        expect = 0.5 * (lo + hi);
      }
      for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(S.deflection[i], expect, 1e-9) << file << " " << model;
        EXPECT_NEAR(S.box_load[i], Q, 1e-6 * Q) << file << " " << model;
      }
      EXPECT_NEAR(S.roll, 0.0, 1e-12);
      EXPECT_NEAR(S.pitch, 0.0, 1e-12);
      EXPECT_NEAR(S.wheel_load[0], Q + 0.5 * v.wheelset_mass * WagonParams::g, 1e-6 * Q);
    }
  }
}

// The leaf spring follows its envelopes: loading from rest traces the closed-form loading curve,
// and unloading from a point on it approaches the lower envelope k_env d - F_c as
//   F(d) = k_env d - F_c + k_env beta + (F0 - k_env d0 + F_c - k_env beta) e^{(d - d0)/beta}.
TEST(Suspension, LeafSpringLoadsAndUnloadsAlongItsEnvelopes) {
  const VerticalSpring v{VerticalModel::leaf, 0, 0, 0, 0, 8e5, 2000.0, 0.003};
  auto sweep = [&](double d0, double F0, double d1) {  // RK4 in d with |d'| = 1
    const int n = 20000;
    const double h = (d1 - d0) / n, rate = d1 > d0 ? 1.0 : -1.0;
    double d = d0, F = F0;
    auto f = [&](double dd, double FF) { return v.leaf_rate(dd, rate, FF) / rate; };  // dF/dd
    for (int i = 0; i < n; ++i, d += h) {
      const double k1 = f(d, F), k2 = f(d + h / 2, F + h / 2 * k1), k3 = f(d + h / 2, F + h / 2 * k2), k4 = f(d + h, F + h * k3);
      F += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return F;
  };
  const double d0 = 0.02, F0 = sweep(0.0, 0.0, d0);
  EXPECT_NEAR(F0, v.loading_curve(d0), 1e-6 * F0);
  const double d1 = d0 - 2 * v.beta;
  const double expect = v.k_env * d1 - v.F_c + v.k_env * v.beta +
                        (F0 - v.k_env * d0 + v.F_c - v.k_env * v.beta) * std::exp((d1 - d0) / v.beta);
  EXPECT_NEAR(sweep(d0, F0, d1), expect, 1e-6 * F0);
  EXPECT_GT(std::abs(expect - v.loading_curve(d1)), 100.0);  // not back on the loading curve: hysteresis
}

solve::CvodeOptions tight() {
  solve::CvodeOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-13;
  o.stiff = true;
  return o;
}

// The wagon's rig test with the body's rotations locked (the quarter-mass element's invariant):
// displaced by D (m), held 0.2 s, released, sampled at 100 Hz for `duration` s.
WagonTrace locked_rig(const Parameters& P, RigDirection dir, double D, double duration) {
  FreightWagon w(P);
  w.lock(kRoll), w.lock(kYaw), w.lock(kPitch);
  return w.rig(dir, D, duration, 100.0, 0.2, tight());
}

// m, the largest difference of the lateral trace's body_y from an integrated element's decay
// (progressive.hpp, masing.hpp, clearance.hpp), advanced from row to row.
template <class Solution>
double deviation_from(const WagonTrace& tr, Solution sol) {
  double worst = 0, at = 0;
  for (const auto& row : tr.rows) {
    const double t = std::max(row[0], 0.0);
    sol.advance(t - at), at = t;
    worst = std::max(worst, std::abs(row[2] - sol.state().x));
  }
  return worst;
}

// With the body's other rotations locked and four identical boxes, the whole-wagon rig decay is
// the single-element rig with a quarter of the body mass per box.
TEST(WagonRig, QuarterMassSingleElementInvariant) {
  for (const auto dir : {RigDirection::lateral, RigDirection::longitudinal}) {
    Parameters P = params("empty");
    const double D = dir == RigDirection::lateral ? 0.05 : 0.03;
    const WagonTrace tr = locked_rig(P, dir, D, 10.0);
    const auto& v = P.values();
    const LinkParams<double> L = dir == RigDirection::lateral ? v.lateral.main : v.longitudinal.main;
    const auto su = pulled_out_setup(v.body_mass / 4, L, D);
    RigDecaySolution<double> ref(su, 10.0);
    const size_t col = dir == RigDirection::lateral ? 2 : 1;  // body_y or body_x
    double worst = 0;
    for (const auto& row : tr.rows) {
      double x, vv, f;
      ref.eval(std::max(row[0], 0.0), x, vv, f);
      worst = std::max(worst, std::abs(row[col] - x));
    }
    std::printf("%s: max deviation from the quarter-mass single element %.3g m over %zu samples, %ld events\n",
                dir == RigDirection::lateral ? "lateral" : "longitudinal", worst, tr.rows.size(), tr.events);
    // The manual states 7.5e-10 m laterally and 6.4e-10 m longitudinally: held to 1e-9 m.
    EXPECT_LE(worst, 1e-9) << (dir == RigDirection::lateral ? "lateral" : "longitudinal");
    EXPECT_GT(tr.events, 2);
  }
}

// The same invariant with further slider branches (the sliders:N element of issue #30: keys k1_2,
// T0_2 ... k1_4, T0_4): a two-branch lateral and a four-branch longitudinal link (Piotrowski's)
// against the N-branch element's exact solution with a quarter of the body mass.
TEST(WagonRig, SeveralSliderBranchesMatchTheExactNBranchElement) {
  for (const auto dir : {RigDirection::lateral, RigDirection::longitudinal}) {
    Parameters P = params("empty");
    auto& v = P.values();
    LinkSet& set = dir == RigDirection::lateral ? v.lateral : v.longitudinal;
    set.extra_branches = dir == RigDirection::lateral ? std::vector<std::pair<double, double>>{{0.5 * set.main.k1, 1.8 * set.main.T0}}
                                                      : std::vector<std::pair<double, double>>{{0.4 * set.main.k1, 1.5 * set.main.T0},
                                                                                               {0.2 * set.main.k1, 2.5 * set.main.T0},
                                                                                               {0.1 * set.main.k1, 1.5 * set.main.T0}};
    const double D = dir == RigDirection::lateral ? 0.05 : 0.03;
    const WagonTrace tr = locked_rig(P, dir, D, 10.0);
    IwanParams<double> ip{set.main.k, {{set.main.k1, set.main.T0}}, set.main.c};
    for (auto [k1, T0] : set.extra_branches) ip.branches.push_back({k1, T0});
    const IwanDecaySolution<double> ref(v.body_mass / 4, ip, D, 10.0);
    const size_t col = dir == RigDirection::lateral ? 2 : 1;  // body_y or body_x
    double worst = 0;
    size_t hint = 0;
    for (const auto& row : tr.rows) {
      double x, vv;
      ref.eval(std::max(row[0], 0.0), x, vv, &hint);
      worst = std::max(worst, std::abs(row[col] - x));
    }
    std::printf("%s, %zu branches: max deviation from the quarter-mass N-branch element %.3g m, %zu exact pieces, %ld events\n",
                dir == RigDirection::lateral ? "lateral" : "longitudinal", ip.branches.size(), worst, ref.pieces().size(), tr.events);
    EXPECT_LE(worst, 3e-9) << (dir == RigDirection::lateral ? "lateral" : "longitudinal");  // 1.2e-9 and 8.4e-10 m
    EXPECT_GT(ref.pieces().size(), 2 * ip.branches.size());
  }
}

// The same invariant for the two-level element (a static breakout 1.6 times the kinetic limit)
// and the progressive one (x_p = 40 mm) on the lateral link: the whole wagon's rig test against
// the exact two-level solution and the integrated progressive one with a quarter of the body mass.
TEST(WagonRig, TwoLevelAndProgressiveLinksMatchTheirElements) {
  for (const bool two : {true, false}) {
    Parameters P = params("empty");
    auto& v = P.values();
    LinkSet& set = v.lateral;
    if (two) set.breakaway = 1.6;
    else set.x_p = 0.04;
    const double D = 0.05, m = v.body_mass / 4;
    const WagonTrace tr = locked_rig(P, RigDirection::lateral, D, 10.0);
    const RigDecaySolution<double> two_ref(pulled_out_setup(m, set.main, D, 1.6, 1.6), 10.0);
    ProgressiveDecay<double> prog(m, {set.main.k, set.main.k1, set.main.T0, set.main.c, 0.04}, D);
    double worst = 0, at = 0;
    size_t hint = 0;
    for (const auto& row : tr.rows) {
      const double t = std::max(row[0], 0.0);
      double x;
      if (two) {
        double vv, f;
        two_ref.eval(t, x, vv, f, &hint);
      } else {
        prog.advance(t - at), at = t;
        x = prog.state().x;
      }
      worst = std::max(worst, std::abs(row[2] - x));  // body_y
    }
    std::printf("%s lateral link: max deviation from the quarter-mass element %.3g m, %ld events\n", two ? "two-level" : "progressive",
                worst, tr.events);
    EXPECT_LE(worst, two ? 3e-9 : 5e-8) << (two ? "two-level" : "progressive");
    EXPECT_GT(tr.events, 2);
  }
}

// The distributed-slider element (iwan, issue 45) in the wagon's link: its continuum as
// kContinuumBranches equal branches. The whole wagon's lateral rig test against the exact
// eight-branch element with a quarter of the body mass (the wagon's own discretisation), and
// against the continuum's integrated decay (what the discretisation costs: within 1 % of the
// pull-out).
TEST(WagonRig, TheDistributedSliderLinkIsItsContinuumAsEqualBranches) {
  Parameters P = params("empty");
  auto& v = P.values();
  LinkSet& set = v.lateral;
  set.spread = 0.8;
  const double D = 0.02, m = v.body_mass / 4;
  const WagonTrace tr = locked_rig(P, RigDirection::lateral, D, 8.0);
  const double r = set.main.T0 / set.main.k1, r1 = r * (1 - set.spread), r2 = r * (1 + set.spread);
  IwanParams<double> ip{set.main.k, {}, set.main.c};
  for (int i = 0; i < kContinuumBranches; ++i)
    ip.branches.push_back({set.main.k1 / kContinuumBranches, set.main.k1 / kContinuumBranches * (r1 + (r2 - r1) * (i + 0.5) / kContinuumBranches)});
  const IwanDecaySolution<double> eight(m, ip, D, 8.0);
  double worst = 0;
  size_t hint = 0;
  for (const auto& row : tr.rows) {
    double x, vv;
    eight.eval(std::max(row[0], 0.0), x, vv, &hint);
    worst = std::max(worst, std::abs(row[2] - x));  // body_y
  }
  const double off = deviation_from(tr, DistributedDecay<double>(m, {set.main.k, set.main.k1, set.main.T0, set.spread, set.main.c}, D));
  std::printf("iwan lateral link: max deviation from the quarter-mass eight-branch element %.3g m, from the continuum %.3g m, %ld events\n",
              worst, off, tr.events);
  EXPECT_LE(worst, 3e-9);
  EXPECT_LE(off, 0.01 * D);
  EXPECT_GT(tr.events, 2 * kContinuumBranches);
}

// A lateral link behind a play (element clearance) on the wagon rig, rotations locked: the wagon's
// CVODE run with the play's roots (it closes and opens as events) is the quarter-mass rig decay of
// friction/clearance.hpp, a different integrator with its own event location.
TEST(WagonRig, ThePlayLinkIsTheClearanceElement) {
  Parameters P = params("empty");
  auto& v = P.values();
  LinkSet& set = v.lateral;
  set.gap = 0.003;
  const double D = 0.015, m = v.body_mass / 4;
  const WagonTrace tr = locked_rig(P, RigDirection::lateral, D, 6.0);
  const double off = deviation_from(tr, ClearanceDecay<double>(m, {set.main.k, set.main.k1, set.main.T0, set.main.c, set.gap}, D));
  std::printf("clearance lateral link (gap %.1f mm): max deviation from the quarter-mass rig decay %.3g m, %ld events\n", set.gap * 1e3, off,
              tr.events);
  EXPECT_LE(off, 1e-5 * D);
  EXPECT_GT(tr.events, 8);  // the play closes and opens on every swing
}

// A link with a play pulled out from rest is the element's pull-out from the relaxed state (the
// play centred, the branch unloaded), with and without a main spring: with k = 0 the pull-out once
// started with the play closed below and the branch loaded by k1 b, a force at rest.
TEST(WagonRig, APlayLinkPulledOutIsTheElementsPullOut) {
  for (const double k : {2.0e5, 0.0}) {
    LinkSet set = params("empty").values().lateral;
    set.main.k = k, set.gap = 0.003;
    const PlayLink<double> element({k, set.main.k1, set.main.T0, set.main.c, set.gap});
    for (const double d : {0.0, 0.001, -0.001, 0.0025, 0.008, -0.008}) {
      LinkElement link(set);
      link.pull_out(d, 0.0);
      const double expected = element.force(element.moved({0.0, 0.0, 0.0}, d));
      EXPECT_NEAR(link.force(d, 0.0, 0.0), expected, 1e-9) << "k " << k << ", d " << d;
    }
  }
}

// Load dependence T0 = mu N, k = N / l with mu and l chosen to give the fixed values at the
// static box load: with the rotations locked N stays static, so the runs agree.
TEST(WagonRig, LoadDependentLinkAtStaticLoadEqualsTheFixedLink) {
  Parameters fixed = params("empty");
  const FreightWagon wf(fixed);
  const double N = wf.static_equilibrium().box_load[0];
  Parameters dep = fixed;
  auto& L = dep.values().lateral;
  L.load_dependent = true;
  L.mu = L.main.T0 / N;
  L.pendulum_length = N / L.main.k;
  FreightWagon wd(dep), wf2(fixed);
  for (auto* w : {&wd, &wf2}) w->lock(kRoll), w->lock(kYaw), w->lock(kPitch);
  const auto a = wf2.rig(RigDirection::lateral, 0.05, 5.0, 100.0, 0.1, tight());
  const auto b = wd.rig(RigDirection::lateral, 0.05, 5.0, 100.0, 0.1, tight());
  for (size_t i = 0; i < a.rows.size(); ++i) EXPECT_NEAR(a.rows[i][2], b.rows[i][2], 1e-8);
}

TEST(WagonRig, SymmetricWagonPulledLaterallyDoesNotYaw) {
  for (double attach : {0.802, 0.0}) {  // at the centre-of-mass height, and at the underframe
    Parameters P = params("empty");
    P.values().attachment_z = attach;
    const FreightWagon w(P);
    const WagonTrace tr = w.rig(RigDirection::lateral, 0.05, 5.0, 100.0, 0.1, tight());
    double yaw = 0, roll = 0, pitch = 0;
    for (const auto& row : tr.rows) yaw = std::max(yaw, std::abs(row[6])), roll = std::max(roll, std::abs(row[4])),
                                    pitch = std::max(pitch, std::abs(row[5]));
    EXPECT_LE(yaw, 1e-12) << attach;
    EXPECT_LE(pitch, 1e-12) << attach;
    if (attach == 0.802) EXPECT_LE(roll, 1e-12);
    else EXPECT_GT(roll, 1e-4);  // links below the centre of mass roll the body
  }
}

TEST(WagonRig, MirroredPullGivesMirroredResponse) {
  const FreightWagon w(params("h2o"));
  const auto a = w.rig(RigDirection::lateral, 0.05, 4.0, 100.0, 0.1, tight());
  const auto b = w.rig(RigDirection::lateral, -0.05, 4.0, 100.0, 0.1, tight());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    EXPECT_NEAR(a.rows[i][2], -b.rows[i][2], 1e-9);  // body y
    EXPECT_NEAR(a.rows[i][4], -b.rows[i][4], 1e-9);  // roll
    EXPECT_NEAR(a.rows[i][3], b.rows[i][3], 1e-9);   // body z
  }
}

TEST(WagonRig, SundialsFailureNamesTimeAndState) {
  const FreightWagon w(params("empty"));
  solve::CvodeOptions o = tight();
  o.max_steps = 5;
  try {
    w.rig(RigDirection::lateral, 0.05, 2.0, 100.0, 0.1, o);
    FAIL();
  } catch (const NumericalError& e) {
    const std::string s = e.what();
    EXPECT_NE(s.find("at t = "), std::string::npos) << s;
    EXPECT_NE(s.find("CV_TOO_MUCH_WORK"), std::string::npos) << s;
    EXPECT_NE(s.find("body.y = "), std::string::npos) << s;
  }
}

TEST(WagonParams, EveryValueHasASource) {
  for (const char* f : {"empty", "h2o", "au", "packed"}) {
    const Parameters P = params(f);
    const auto sch = wagon_schema();
    for (const auto& sec : sch.sections) {
      if (!P.file().has(sec.path)) continue;
      for (const auto& [k, v] : P.file().values.at(sec.path)) {
        (void)v;
        const bool link_extra = k == "mu" || k == "pendulum_length" || k == "k_env" || k == "F_c" || k == "beta" ||
                                k == "c" || k == "k_stop" || k == "c_stop";
        if (!link_extra) EXPECT_TRUE(P.file().sources.count(sec.path + "." + k)) << f << ": " << sec.path << "." << k;
      }
    }
  }
}

}  // namespace
}  // namespace uicfit::wagon
