// The wagon through curves with transitions and over vertical and cross-level irregularities,
// against the force balance of the steady curve, the quasi-static following of long waves, and
// finite differences of the recorded motion.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "test_util.hpp"
#include "wagon/curving.hpp"

namespace uicfit::wagon {
namespace {

Parameters set(const char* name) { return Parameters::read(test::source_dir() / "params" / name); }

RunSettings base(const Parameters& P) {
  RunSettings rs = running_settings(P.values(), contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
  rs.rate = 100;
  return rs;
}

double total_mass(const FreightWagon& w) { return w.body().inertia().mass + w.wheelsets()[0].mass + w.wheelsets()[1].mass; }

// In the steady full curve the rails carry the whole wagon's unbalanced force: the quasi-static
// (sum Y) of both wheelsets is -(M + 2 m_w) a_q with a_q = g I / 1.5 m, within 1 %, entering
// through a clothoid and cant ramp. The empty wagon at 100 mm of cant deficiency (a_q > 0, outward
// forces) and the loaded one at a cant excess of 26 mm (a_q < 0: the wagon leans on the inner rail).
// On the entry ramp's twist the diagonal 1L-2R unloads, on the exit the other diagonal.
TEST(Curving, QuasiStaticSumYIsTheWagonsUnbalancedForce) {
  struct Case {
    const char* params;
    double speed_kmh;  // < 0: from the cant deficiency
    double deficiency_mm;
  };
  for (const Case& c : {Case{"hbbills311-empty.toml", -1, 100}, Case{"hbbills311-h2o.toml", 50, 0}}) {
    const auto P = set(c.params);
    const FreightWagon w(P);
    CurveLayout L;
    L.radius = 400, L.cant = 0.1, L.transition = 60, L.length = 300;
    const double V = c.speed_kmh > 0 ? c.speed_kmh / 3.6 : speed_for_cant_deficiency(L.radius, L.cant, c.deficiency_mm * 1e-3);
    const RunSettings rs = curve_run(base(P), L, V);
    const WagonTrace tr = w.run(rs);
    const CurveSummary C = summarise_curve(tr, w, L, rs.track.design);
    const double expected = -1e-3 * total_mass(w) * WagonParams::g * cant_deficiency(V, L.radius, L.cant) / 1.5;
    EXPECT_NEAR(C.sumY_expected_kN, expected, 1e-9 * std::abs(expected));
    EXPECT_NEAR(C.sumY_qst_total_kN, expected, 0.01 * std::abs(expected)) << c.params;
    std::printf("%s at %.1f km/h: (sum Y)_qst %.3f kN against -(M + 2 m_w) a_q = %.3f kN\n", c.params, V * 3.6, C.sumY_qst_total_kN, expected);
    // The twist of the ramps, quasi-statically (a 1 m mean around the middle of each ramp).
    const auto s = tr.series("s");
    auto diagonal = [&](double at) {  // Q_1R + Q_2L - Q_1L - Q_2R around body position `at`
      double d = 0;
      int n = 0;
      for (size_t i = 0; i < s.size(); ++i)
        if (std::abs(s[i] - at) < 0.5)
          d += tr.rows[i][tr.column("Q_1R")] + tr.rows[i][tr.column("Q_2L")] - tr.rows[i][tr.column("Q_1L")] - tr.rows[i][tr.column("Q_2R")], ++n;
      return d / n;
    };
    const double entry = rs.track.design.full_from() - 30, exit = rs.track.design.full_to() + 30;
    EXPECT_GT(diagonal(entry), 0.0) << c.params;
    EXPECT_LT(diagonal(exit), 0.0) << c.params;
  }
}

// A vertical wave 200 m long at 36 km/h (0.05 Hz, far below the bounce and pitch modes) is
// followed quasi-statically: the body rises by the mean of the wheelsets' rail heights and pitches
// by their difference over the wheelbase, to 1 % of the amplitude.
TEST(Curving, LongVerticalWavesAreFollowedQuasiStatically) {
  const auto P = set("hbbills311-empty.toml");
  const FreightWagon w(P);
  RunSettings rs = base(P);
  rs.speed = SpeedProfile::constant(10.0);
  rs.duration = 25;
  rs.track.vertical.kind = IrregularityKind::sine, rs.track.vertical.amplitude = 0.01, rs.track.vertical.wavelength = 200;
  const WagonTrace tr = w.run(rs);
  const double z_rest = w.static_equilibrium().z, x1 = w.wheelsets()[0].x, x2 = w.wheelsets()[1].x;
  const auto s = tr.series("s"), z = tr.series("body_z"), pitch = tr.series("pitch");
  double worst_z = 0, worst_pitch = 0;
  for (size_t i = 500; i < s.size(); ++i) {  // after 5 s
    const double z1 = rs.track.vertical.y(s[i] + x1), z2 = rs.track.vertical.y(s[i] + x2);
    worst_z = std::max(worst_z, std::abs(z[i] - z_rest - 0.5 * (z1 + z2)));
    // pitch positive lowers the front (CarBody::point: z - pitch x)
    worst_pitch = std::max(worst_pitch, std::abs(pitch[i] + (z1 - z2) / (x1 - x2)));
  }
  EXPECT_LT(worst_z, 0.01 * 0.01);
  EXPECT_LT(worst_pitch * (x1 - x2), 0.01 * 0.01);
}

// The carbody accelerations the trace records (from the equations of motion at each sample) are
// the second time derivatives of the floor point's recorded motion (central differences, 100 Hz),
// on random vertical, cross-level and lateral track at 60 km/h: within 3 % RMS of the signal; the
// lateral one once gravity along the rolled body (g roll) is taken out.
TEST(Curving, CarbodyAccelerationsAreTheFloorsSecondDerivative) {
  const auto P = set("hbbills311-empty.toml");
  const FreightWagon w(P);
  RunSettings rs = base(P);
  rs.speed = SpeedProfile::constant(60 / 3.6);
  rs.duration = 6;
  rs.y0 = {0.003, 0.0};
  for (Irregularity* irr : {&rs.track.irregularity, &rs.track.vertical, &rs.track.cross_level})
    irr->kind = IrregularityKind::random, irr->quality = TrackQuality::high;
  rs.track.vertical.seed = 2, rs.track.cross_level.seed = 3;
  rs.track.prepare(200);
  const WagonTrace tr = w.run(rs);
  const auto floor = w.floor_points();
  const double dt = 0.01;
  for (size_t ws = 0; ws < 2; ++ws) {
    std::vector<std::array<double, 3>> p;
    for (const auto& row : tr.rows) {
      double q[kBodyDofs];
      q[kX] = row[tr.column("body_x")], q[kY] = row[tr.column("body_y")], q[kZ] = row[tr.column("body_z")];
      q[kRoll] = row[tr.column("roll")], q[kPitch] = row[tr.column("pitch")], q[kYaw] = row[tr.column("yaw")];
      p.push_back(CarBody::point(q, floor[ws]));
    }
    const auto ay = tr.series("acc_y_" + std::to_string(ws + 1)), az = tr.series("acc_z_" + std::to_string(ws + 1));
    const auto roll = tr.series("roll");
    double ey = 0, ez = 0, sy = 0, sz = 0;
    for (size_t i = 100; i + 1 < p.size(); ++i) {
      const double fy = (p[i + 1][1] - 2 * p[i][1] + p[i - 1][1]) / (dt * dt), fz = (p[i + 1][2] - 2 * p[i][2] + p[i - 1][2]) / (dt * dt);
      const double y = ay[i] - WagonParams::g * roll[i];
      ey += (y - fy) * (y - fy), sy += y * y, ez += (az[i] - fz) * (az[i] - fz), sz += az[i] * az[i];
    }
    EXPECT_LT(std::sqrt(ey / sy), 0.03) << "lateral, wheelset " << ws + 1;
    EXPECT_LT(std::sqrt(ez / sz), 0.03) << "vertical, wheelset " << ws + 1;
    EXPECT_GT(sz, 0.0);
  }
}

// The speed for a cant deficiency inverts the deficiency; the zones and limits read as stated.
TEST(Curving, CantDeficiencyAndZones) {
  EXPECT_NEAR(cant_deficiency(speed_for_cant_deficiency(600, 0.12, 0.13), 600, 0.12), 0.13, 1e-12);
  EXPECT_NEAR(cant_deficiency(std::sqrt(9.81 * 400 * 0.1 / 1.5), 400, 0.1), 0.0, 1e-12);
  EXPECT_THROW(speed_for_cant_deficiency(400, 0.05, -0.06), Error);
  ASSERT_NE(zone_of_radius(450), nullptr);
  EXPECT_EQ(zone_of_radius(450)->zone, 3);
  EXPECT_EQ(zone_of_radius(-300)->zone, 4);
  EXPECT_EQ(zone_of_radius(2000)->zone, 2);
  EXPECT_EQ(zone_of_radius(200), nullptr);
  // Radius and cant deficiency together (issue 49: R = 600 m at zero cant deficiency was "zone 2").
  EXPECT_EQ(zone_of(600, 0.0), nullptr);
  ASSERT_NE(zone_of(600, 0.130), nullptr);
  EXPECT_EQ(zone_of(600, 0.130)->zone, 2);
  EXPECT_EQ(zone_of(600, 0.100), nullptr);  // zone 2 asks for 0.9 of the admissible 130 mm
  EXPECT_EQ(zone_of(450, 0.100)->zone, 3);   // zones 3 and 4: at least 0.75 of it (97.5 mm)
  EXPECT_EQ(zone_of(450, 0.090), nullptr);
  EXPECT_EQ(zone_of(-300, 0.100)->zone, 4);
  EXPECT_FALSE(zone_of(2000, 0.13)->Y_qst);  // zone 2 does not assess Y_qst
  EXPECT_FALSE(zone_of(300, 0.13)->sumY_2m); // zone 4 does not assess (sum Y)_2m
  EXPECT_NEAR(Y_qst_limit_kN(350), 60.0, 1e-12);
}

}  // namespace
}  // namespace uicfit::wagon
