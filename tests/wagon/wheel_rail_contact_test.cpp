#include "wagon/wheel_rail_contact.hpp"

#include <gtest/gtest.h>

#include "cone_profile.hpp"

#include <cmath>
#include <numbers>

#include "contact/creep.hpp"
#include "solve/cvode.hpp"

namespace uicfit::wagon {
namespace {

using test::Cone;

std::shared_ptr<const contact::ContactTable> table(std::shared_ptr<const contact::Profile> wheel, double y_max, double step) {
  const contact::ContactGeometry g(std::move(wheel), std::make_shared<contact::Uic60Rail>(), contact::TrackSettings{});
  return std::make_shared<const contact::ContactTable>(contact::ContactTable::build(g, contact::Material{}, y_max, step, 2));
}

const std::shared_ptr<const contact::ContactTable>& s1002() {
  static const auto t = table(std::make_shared<contact::S1002Wheel>(), 0.012, 1e-4);
  return t;
}

constexpr double kWeight = 1400 * 9.81, kP = 35e3;  // N

// Klingel through the whole contact chain (table, creepages, Hertz, Kalker, linear law): a free
// wheelset on cones at 2 m/s oscillates with 2 pi sqrt(e0 r0 / gamma_e), with e0 the contact
// half distance and gamma_e the table's rolling-radius difference over 2 y at the amplitude.
TEST(WheelRailContact, FreeWheelsetOnConesHasKlingelsWavelength) {
  for (double gamma : {0.05, 0.1}) {
    const auto T = table(std::make_shared<Cone>(gamma), 0.004, 1e-4);
    ContactSettings cs;
    cs.law = CreepLaw::linear;
    const WheelRailContact c(kWeight, 1.0, T, cs);
    const double r0 = c.reference_radius();
    const double V = 2.0, m = 1400, I = 750, A = 1e-3;
    const double e0 = T->at(0).right.p[0].yc, gamma_e = (T->at(A).right.p[0].r - T->at(A).left.p[0].r) / (2 * A);
    solve::CvodeOptions o;
    o.rtol = 1e-10, o.atol = 1e-14, o.stiff = true;
    solve::Cvode cv(
        4,
        [&](double, std::span<const double> y, std::span<double> d) {
          const auto F = c.forces({y[0], y[2], y[1], y[3], V, kP, kP});
          d[0] = y[2], d[1] = y[3], d[2] = F.Fy / m, d[3] = F.Mz / I;
        },
        1, [](double, std::span<const double> y, std::span<double> g) { g[0] = y[0]; }, o);
    const double y0[4] = {A, 0, 0, 0};
    cv.restart(0.0, y0);
    // Klingel, with the roll term of the contact point's lateral velocity (u + r0 phi): on rounded
    // rails the wheelset rolls by phi' u, which lengthens the wave by sqrt(1 + r0 phi').
    const double roll = r0 * T->slope(A / 2).roll;
    const double klingel = 2 * std::numbers::pi * std::sqrt(e0 * r0 * (1 + roll) / gamma_e);
    std::vector<double> zeros;
    while (zeros.size() < 5 && cv.time() < 20 * klingel / V) {
      const auto r = cv.advance(20 * klingel / V);
      if (r.root) zeros.push_back(r.t);
    }
    ASSERT_GE(zeros.size(), 5u);
    const double wavelength = V * (zeros[4] - zeros[2]);
    EXPECT_NEAR(wavelength / klingel, 1.0, 0.01) << gamma << ": " << wavelength << " m against " << klingel << " m";
  }
}

TEST(WheelRailContact, CentredWheelsetFeelsNoLateralForceAndLoadsBalance) {
  const WheelRailContact c(kWeight, 1.0, s1002(), ContactSettings{});
  const auto F = c.forces({0, 0, 0, 0, 30, kP, kP});
  EXPECT_EQ(F.Fy, 0.0);
  EXPECT_EQ(F.Mz, 0.0);
  EXPECT_EQ(F.wheel[0].Q, F.wheel[1].Q);
  // The creepage's reference is the centred rolling radius (459.9 mm for S1002 on UIC60 1:40,
  // not the file's 460 mm): a centred wheelset on tangent track has no longitudinal creep force.
  EXPECT_NEAR(c.reference_radius(), s1002()->at(0).right.p[0].r, 1e-15);
  EXPECT_LT(c.reference_radius(), 0.46);
  for (const auto& w : F.wheel) {
    EXPECT_EQ(w.Fx, 0.0);
    EXPECT_EQ(w.p[0].xi_x, 0.0);
  }
  // Vertical balance for an arbitrary running state, box loads unequal.
  for (double u : {-0.009, -0.003, 0.001, 0.0065}) {
    const auto G = c.forces({u, 0.02, 2e-3, 0.01, 30, 30e3, 42e3});
    EXPECT_NEAR(G.wheel[0].Q + G.wheel[1].Q, 72e3 + kWeight, 1e-6) << u;
  }
}

// Mirroring the state (u, udot, psi, yaw rate and the box loads) mirrors the forces.
TEST(WheelRailContact, MirroredStateGivesMirroredForces) {
  for (auto law : {CreepLaw::she, CreepLaw::polach, CreepLaw::linear}) {
    ContactSettings cs;
    cs.law = law;
    const WheelRailContact c(kWeight, 1.0, s1002(), cs);
    for (double u : {0.0008, 0.0042, 0.0071}) {
      const auto a = c.forces({u, 0.03, 1.5e-3, -0.02, 25, 33e3, 37e3});
      const auto b = c.forces({-u, -0.03, -1.5e-3, 0.02, 25, 37e3, 33e3});
      EXPECT_NEAR(a.Fy, -b.Fy, 1e-9 * std::abs(a.Fy) + 1e-9);
      EXPECT_NEAR(a.Mz, -b.Mz, 1e-9 * std::abs(a.Mz) + 1e-9);
      EXPECT_NEAR(a.wheel[0].Q, b.wheel[1].Q, 1e-6);
      EXPECT_NEAR(a.wheel[0].Fx, b.wheel[1].Fx, 1e-6);
    }
  }
}

// The full routine: tiny creepage gives the linear law's forces, large creepage mu N per wheel.
TEST(WheelRailContact, SmallCreepIsLinearAndLargeCreepSaturatesAtMuN) {
  ContactSettings lin, she, pol;
  lin.law = CreepLaw::linear, she.law = CreepLaw::she, pol.law = CreepLaw::polach;
  // Cylindrical wheels: no contact angle, hence no spin; tiny yaw gives tiny creepages.
  static const auto cyl = table(std::make_shared<Cone>(0.0), 0.002, 1e-4);
  const WheelRailContact L(kWeight, 1.0, cyl, lin), S(kWeight, 1.0, cyl, she), P(kWeight, 1.0, cyl, pol);
  // SHE: the linear forces for combined small creepage. Polach weights C11 and C22 by the creep
  // direction, so its linear limit is Kalker's for one direction at a time: pure lateral here.
  const WheelsetKinematics small{0.0, 1e-6, 1e-7, 1e-6, 30, kP, kP}, lateral{0.0, 3e-4, 0.0, 0.0, 30, kP, kP};
  const auto a = L.forces(small), b = S.forces(small), c = L.forces(lateral), d = P.forces(lateral);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(b.wheel[j].Fx / a.wheel[j].Fx, 1.0, 1e-3);
    EXPECT_NEAR(b.wheel[j].p[0].F_eta / a.wheel[j].p[0].F_eta, 1.0, 1e-3);
    EXPECT_NEAR(d.wheel[j].p[0].F_eta / c.wheel[j].p[0].F_eta, 1.0, 1e-2);
  }
  const WheelRailContact S2(kWeight, 1.0, s1002(), she), P2(kWeight, 1.0, s1002(), pol);
  const auto big = S2.forces({0.0, 0.0, 0.05, 0.0, 30, kP, kP});
  // (the reported N closes the vertical balance; the creep forces used the pass before: 1e-4)
  for (const auto& w : big.wheel) EXPECT_NEAR(std::hypot(w.p[0].Fx, w.p[0].F_eta), 0.3 * w.p[0].N, 1e-4 * w.p[0].N);
  const auto bigp = P2.forces({0.0, 0.0, 0.05, 0.0, 30, kP, kP});
  for (const auto& w : bigp.wheel) EXPECT_NEAR(std::hypot(w.p[0].Fx, w.p[0].F_eta), 0.3 * w.p[0].N, 0.02 * w.p[0].N);
}

}  // namespace
}  // namespace uicfit::wagon
