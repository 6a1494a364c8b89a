// Linear stability: the AD Jacobian against finite differences, the centred state as an
// equilibrium, eigenvalues against the time domain (growth rate, frequency, onset) and a free
// wheelset's eigenvalue against Klingel.
#include "wagon/eigen.hpp"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "cone_profile.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "test_util.hpp"
#include "wagon/running.hpp"

namespace uicfit::wagon {
namespace {

// The empty wagon with sliders that never slip (limits 1e7 N) and the linear creep law: the
// time-domain model is then the linear model's nonlinear parent with nothing switching.
Parameters stuck_empty() {
  Parameters P = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  auto& v = P.values();
  v.lateral.main.T0 = v.longitudinal.main.T0 = 1e7;
  for (auto& b : v.longitudinal.extra_branches) b.second = 1e7;
  v.creep_law = "linear";
  return P;
}

RunSettings settings(const Parameters& P) {
  RunSettings rs = running_settings(P.values(), contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
  rs.opt.rtol = 1e-9, rs.opt.atol = 1e-13, rs.opt.stiff = true, rs.opt.max_step = 0.005;
  return rs;
}

// Forward-mode AD against central differences, column by column, at a state off the centre
// (wheelsets displaced and yawed, body moving; the wheelsets' lateral velocity is zero, where the
// table's second derivatives, which the Jacobian leaves out, do not enter).
TEST(Eigen, JacobianMatchesCentralDifferences) {
  const Parameters P = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  const FreightWagon w(P);
  RunSettings rs = settings(P);
  rs.speed = SpeedProfile::constant(100 / 3.6);
  const auto names = w.state_names();
  std::vector<double> y = w.centred_state();
  auto at = [&](const std::string& n) -> double& { return y[static_cast<size_t>(std::find(names.begin(), names.end(), n) - names.begin())]; };
  at("ws1.y") = 2.3e-3, at("ws2.y") = -1.1e-3, at("ws1.yaw") = 1e-3, at("d/dt ws2.yaw") = 4e-3;
  at("body.y") = 1e-3, at("d/dt body.yaw") = 2e-3, at("d/dt body.roll") = -1e-3;
  Suspension s = w.suspension();  // sliders sticking at zero: the links are linear springs here
  const Eigen::MatrixXd J = w.jacobian(rs, s, y, 0.0);
  for (size_t c = 0; c < y.size(); ++c) {
    const double h = 1e-6 * std::max(1e-3, std::abs(y[c]));
    auto yp = y, ym = y;
    yp[c] += h, ym[c] -= h;
    const auto fp = w.derivative(rs, s, yp, 0.0), fm = w.derivative(rs, s, ym, 0.0);
    for (size_t r = 0; r < y.size(); ++r) {
      const double fd = (fp[r] - fm[r]) / (2 * h), ad = J(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
      EXPECT_NEAR(ad, fd, 1e-5 * std::abs(fd) + 1e-6 * J.col(static_cast<Eigen::Index>(c)).cwiseAbs().maxCoeff() + 1e-9)
          << names[r] << " by " << names[c];
    }
  }
}

// The centred state on tangent track is an equilibrium (the creepage's reference radius is the
// centred one, so no creep force acts), for every speed.
TEST(Eigen, CentredStateIsAnEquilibrium) {
  const Parameters P = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  const FreightWagon w(P);
  RunSettings rs = settings(P);
  for (double kmh : {20.0, 120.0}) {
    rs.speed = SpeedProfile::constant(kmh / 3.6);
    const auto f = w.derivative(rs, w.suspension(), w.centred_state(), 0.0);
    for (size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(f[i], 0.0, 1e-9) << w.state_names()[i] << " at " << kmh;
  }
}

struct Growth {
  double sigma, frequency;  // 1/s, Hz
};

// Growth rate and frequency of ws_u_1 from its positive peaks after t0 until the first that
// reaches a_max (the end of the linear range): least squares on log(peak) against time.
Growth measure(const WagonTrace& tr, double t0, double a_max) {
  const auto t = tr.series("t"), u = tr.series("ws_u_1");
  std::vector<double> tp, lp;
  for (size_t i = 1; i + 1 < u.size(); ++i)
    if (u[i] > u[i - 1] && u[i] >= u[i + 1] && u[i] > 0 && t[i] > t0) {
      if (u[i] >= a_max) break;
      const double a = u[i - 1], b = u[i], c = u[i + 1], d = 0.5 * (a - c) / (a - 2 * b + c);
      tp.push_back(t[i] + d * (t[1] - t[0]));
      lp.push_back(std::log(b - 0.25 * (a - c) * d));
    }
  EXPECT_GE(tp.size(), 10u);
  const double n = static_cast<double>(tp.size());
  double mt = 0, ml = 0;
  for (size_t i = 0; i < tp.size(); ++i) mt += tp[i] / n, ml += lp[i] / n;
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < tp.size(); ++i) sxy += (tp[i] - mt) * (lp[i] - ml), sxx += (tp[i] - mt) * (tp[i] - mt);
  return {sxy / sxx, (n - 1) / (tp.back() - tp.front())};
}

// The eigenvalue analysis against the time domain: a start of the leading wheelset at 5 km/h
// below and 5 and 10 km/h above the linear critical speed grows or decays with the least damped
// eigenvalue's real part and frequency (3 %), and the onset interpolated between the two speeds
// around it lies within 1 km/h of eigen's critical speed. The start is 0.002 mm: the table is
// linear only within a fraction of its 0.1 mm step about the centre (the elastic tread contact
// moves 7 mm across the hollow tread within the first 0.75 mm, the Hermite cubics follow it), and
// a growing 0.05 mm start grows 13-20 % faster than the linear rate by the time it is
// measurable. Below the critical speed, where it decays, the 0.05 mm start is checked too.
TEST(Eigen, AgreesWithTheTimeDomain) {
  const Parameters P = stuck_empty();
  const FreightWagon w(P);
  const RunSettings base = settings(P);
  EigenSettings es;
  es.from_kmh = 30, es.to_kmh = 200, es.step_kmh = 10;
  const EigenResult R = eigen_study(w, base, es);
  ASSERT_TRUE(R.critical_kmh.has_value()) << R.verdict;
  const double Vc = *R.critical_kmh;
  std::vector<std::pair<double, double>> sigma_td;  // (km/h, 1/s)
  for (double dv : {-5.0, 5.0, 10.0}) {
    const double kmh = Vc + dv;
    // The branch that crosses at Vc: below it another mode (the body's lower sway, which a
    // wheelset start hardly excites) can be the least damped, so the mode followed is the one of
    // the crossing mode's name nearest to it in frequency.
    const EigenPoint E = modes_at(w, base, kmh / 3.6, LinkLinearisation::stuck);
    const Mode* m = nullptr;
    const double fc = R.critical_mode->frequency_hz;
    for (const Mode& q : E.modes)
      if (q.name == R.critical_mode->name && (!m || std::abs(q.frequency_hz - fc) < std::abs(m->frequency_hz - fc))) m = &q;
    ASSERT_NE(m, nullptr);
    for (double y0 : {2e-6, 5e-5}) {
      if (y0 > 1e-5 && dv > 0) continue;
      RunSettings rs = base;
      rs.speed = SpeedProfile::constant(kmh / 3.6);
      rs.duration = 30, rs.rate = 200, rs.y0 = {y0, 0.0};
      const Growth g = measure(w.run(rs), 3.0, 20 * y0);
      EXPECT_NEAR(g.sigma / m->lambda.real(), 1.0, 0.03) << kmh << " km/h, start " << y0 * 1e3 << " mm: " << g.sigma << " against " << m->lambda.real();
      EXPECT_NEAR(g.frequency / m->frequency_hz, 1.0, 0.03) << kmh << " km/h, start " << y0 * 1e3 << " mm";
      if (dv <= 5 && y0 < 1e-5) sigma_td.emplace_back(kmh, g.sigma);
    }
  }
  const auto [v0, s0] = sigma_td[0];
  const auto [v1, s1] = sigma_td[1];
  const double onset = v0 - s0 * (v1 - v0) / (s1 - s0);
  EXPECT_NEAR(onset, Vc, 1.0) << "time-domain onset " << onset << " km/h, eigen " << Vc << " km/h";
}

// A free wheelset on cones (linear creep) at 2 m/s: the kinematic eigenvalue's frequency is
// Klingel's V / L with L = 2 pi sqrt(e0 r0 (1 + r0 phi') / gamma_e) (within 1 %; creep forces
// dominate inertia at this speed), from the contact model's own Jet linearisation.
TEST(Eigen, FreeWheelsetEigenvalueGivesKlingel) {
  using Jet = ceres::Jet<double, 1>;
  for (double gamma : {0.05, 0.1}) {
    const contact::ContactGeometry g(std::make_shared<test::Cone>(gamma), std::make_shared<contact::Uic60Rail>(), contact::TrackSettings{});
    const auto T = std::make_shared<const contact::ContactTable>(contact::ContactTable::build(g, contact::Material{}, 0.004, 1e-4, 2));
    ContactSettings cs;
    cs.law = CreepLaw::linear;
    const WheelRailContact c(1400 * 9.81, 1.0, T, cs);
    const double V = 2.0, m = 1400, I = 750, P = 35e3;
    Eigen::Matrix4d A;
    for (int col = 0; col < 4; ++col) {
      Jet y[4] = {Jet(0.0), Jet(0.0), Jet(0.0), Jet(0.0)};
      y[col].v[0] = 1.0;
      const auto F = c.forces(WheelsetKinematicsT<Jet>{y[0], y[2], y[1], y[3], V, Jet(P), Jet(P)});
      const Jet d[4] = {y[2], y[3], F.Fy / m, F.Mz / I};
      for (int r = 0; r < 4; ++r) A(r, col) = d[r].v[0];
    }
    const Eigen::Vector4cd ev = Eigen::EigenSolver<Eigen::Matrix4d>(A).eigenvalues();
    double f = 0;
    for (int i = 0; i < 4; ++i) f = std::max(f, ev[i].imag() / (2 * std::numbers::pi));
    const double r0 = c.reference_radius(), e0 = T->at(0).right.p[0].yc;
    const auto D = T->slope(0.0);
    const double gamma_e = (D.right.p[0].r - D.left.p[0].r) / 2, roll = r0 * D.roll;
    const double L = 2 * std::numbers::pi * std::sqrt(e0 * r0 * (1 + roll) / gamma_e);
    EXPECT_NEAR(f / (V / L), 1.0, 0.01) << gamma << ": " << f << " Hz against " << V / L;
  }
}

// Every eigenvalue is counted once (a conjugate pair as one mode), every mode named, and the
// bounce mode sits where the vertical springs put it.
TEST(Eigen, ModesAreNamedAndConjugatePairsCountedOnce) {
  const Parameters P = Parameters::read(test::source_dir() / "params/hbbills311-empty.toml");
  const FreightWagon w(P);
  const EigenPoint E = modes_at(w, settings(P), 100 / 3.6, LinkLinearisation::stuck);
  size_t count = 0;
  for (const Mode& m : E.modes) {
    EXPECT_FALSE(m.name.empty());
    EXPECT_GE(m.frequency_hz, 0.0);
    count += m.frequency_hz > 0 ? 2 : 1;
  }
  EXPECT_EQ(count, w.state_names().size());
  // Bounce: the four vertical springs' slope at the static deflection on the body mass,
  // |lambda| = sqrt(4 k / M) (the wheelsets' height is fixed by the table at the centre; the
  // centre of mass sits near the middle of the wheelbase, so pitch barely couples: 2 %).
  const double k = w.suspension().vertical.loading_slope(w.static_equilibrium().deflection[0]);
  const double omega = std::sqrt(4 * k / w.body().inertia().mass);
  size_t bounce = 0;
  for (const Mode& m : E.modes)
    if (m.name == "body bounce") {
      ++bounce;
      EXPECT_NEAR(std::abs(m.lambda) / omega, 1.0, 0.02);
    }
  EXPECT_EQ(bounce, 1u);
}

}  // namespace
}  // namespace uicfit::wagon
