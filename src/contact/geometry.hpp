#pragma once
// Contact geometry of a wheelset on two rails, against its lateral displacement y: rails canted
// inward by `cant` (1:40 default), gauge measured 14 mm below the top of rail, wheel profiles
// placed with their flange backs at +/- flange_back/2.
//
// The wheelset is a rigid body: a wheel point at lateral position Yw and radius R = r0 + w(S)
// (below the axle) is placed, under the roll phi and the lift z of the axle, at
//   Y = y + Yw cos phi + R sin phi,   Z = z + r0 + Yw sin phi - R cos phi   (track frame, exact),
// so a roll shifts the low points of the wheels laterally by about R phi as well as vertically.
// A yaw angle psi (used by benchmarks; the running model's table is at psi = 0) turns each wheel
// circle about the vertical: its point at angle theta from the bottom lies at
// x = R sin(theta) cos(psi) - Y1 sin(psi), Y = y + R sin(theta) sin(psi) + Y1 cos(psi) with Y1 the
// rolled lateral position, and the deepest point of each circle, where the gap's derivative in
// theta vanishes, leads the axle: tan(theta) = s sin(psi) / (cos(phi) + s sin(phi) cos(psi)),
// s the rail slope there.
// Rigid (solve): the roll is found such that both wheels touch (the deepest point of each wheel
// at equal height, bisection on the gap difference): one contact point per wheel.
//
// Elastic (solve_elastic), two zones per wheel: the wheel profile is split at S = -22 mm (a part
// of S1002 that no rigid contact visits: the tread contacts lie at S > -17 mm, the flange
// contacts at S < -28 mm), tread outside, flange inside. Lowered by z below touching, wheel
// sample k penetrates the rail by p_k = z - gap_k. A zone with penetrating samples is one contact:
// its position, radius and contact angle are the p-weighted means over those samples (so a
// conformal patch with two near-equal gap minima, as the flange root and flank or the hollow
// tread, gives one point that moves smoothly instead of jumping between the minima), its normal
// approach delta = max p cos(angle), and Hertz gives its normal force N = (delta / delta_1)^{3/2}
// with delta_1 the approach at 1 N from its curvatures. The wheelset's drop and roll are those at
// which both wheels carry the vertical load Q (nested bisections). Points appear with zero load
// (N ~ delta^{3/2}) when a zone first touches, vanish the same way, and never merge (one per
// zone); the unloaded zone's slot keeps its deepest point with share 0.
// Lengths in m at this interface; the profiles work in mm inside.
#include <array>
#include <memory>
#include <vector>

#include "contact/profiles.hpp"

namespace uicfit::contact {

struct TrackSettings {
  double gauge = 1.435;        // m, 14 mm below the top of rail
  double flange_back = 1.360;  // m, flange-back spacing
  double cant = 1.0 / 40.0;    // rad (tan), rail inclination
  double r0 = 0.46;            // m, nominal rolling radius at the taping line
};

// One contact point of one wheel.
struct PointGeometry {
  double yc = 0;     // m, lateral contact position in the track (from its centre)
  double r = 0;      // m, rolling radius
  double angle = 0;  // rad, contact angle (positive: flange side rising)
  // 1/m, Hertz relative curvatures: A in the rolling direction (1 / 2r, the rail being
  // straight), B across it (half the sum of the rail head's and the wheel profile's curvatures,
  // a concave wheel counting negative).
  double A = 0, B = 0;
  double share = 0;  // -, this point's part of the wheel's vertical load (1 alone, 0 unloaded)
  double N = 0;      // N, normal force at the solved load (elastic contact; 0 for the rigid one)
};

// Up to two contact points per wheel, as the ContactTable and the running model carry them; the
// rigid geometry fills point 0 (share 1) and leaves point 1 unloaded (share 0).
struct WheelGeometry {
  std::array<PointGeometry, 2> p;
};

struct ContactPoint {
  double y;     // m, lateral wheelset displacement
  double roll;  // rad, wheelset roll (positive lifts the right wheel)
  double z;     // m, height of the wheelset centre (0: both wheels touching with the axle at the nominal height)
  WheelGeometry right, left;
};

class ContactGeometry {
 public:
  ContactGeometry(std::shared_ptr<const Profile> wheel, std::shared_ptr<const Profile> rail, TrackSettings s);
  ContactPoint solve(double y, double yaw = 0.0) const;  // m, rad
  // y in m; Q: N, vertical load on each wheel; E (Pa), nu (-): steel for Hertz.
  ContactPoint solve_elastic(double y, double Q, double E, double nu) const;
  static constexpr double kZoneBoundary = -22.0;  // mm, wheel coordinate S between tread and flange
  std::vector<ContactPoint> table(double y_max, double step) const;
  // Equivalent conicity (harmonic linearisation, EN 15302 style): for
  // y = A sin(theta), tan gamma_e = dr1 / (2 A),
  // dr1 = (2/pi) int_0^pi (r_right - r_left)(A sin theta) sin theta dtheta.
  double equivalent_conicity(double amplitude) const;

 private:
  struct Candidate {
    double gap = 1e300, Y = 0, S = 0, w = 0;  // mm
  };
  struct Placed {
    double Y, Z;  // mm, track position and height of a wheel point
  };
  Placed place(size_t k, double y_mm, double cos_roll, double sin_roll, bool right, double th = 0.0, double cos_yaw = 1.0,
               double sin_yaw = 0.0) const;
  Candidate side(double y_mm, double roll, bool right, double yaw = 0.0) const;
  struct Sample {
    double gap, Y, S, w;  // mm
    double slope_angle;   // rad, atan of the rail slope under the sample
  };
  // The wheel samples within `band` (mm) of the deepest gap at roll (no yaw), the wheel placed as
  // in side(), and the deepest sample of each zone (whatever its gap).
  std::vector<Sample> samples(double y_mm, double roll, bool right, double band) const;
  struct Zone {
    double N = 0;          // N, normal force
    PointGeometry g;       // weighted point (share left 0 here)
  };
  // The two zones (tread, flange) of one wheel lowered by z (mm) below its rail.
  std::array<Zone, 2> zones(const std::vector<Sample>& s, double z, bool right, double E, double nu) const;
  PointGeometry point(const Candidate& c, bool right) const;
  double rail_z(double Y_mm, bool right) const;  // rail surface height (mm, up) in track coordinates
  double rail_slope(double Y_mm, bool right) const;
  double rail_curvature(double Y_mm, bool right) const;  // 1/mm, convex positive
  double wheel_curvature(double S_mm) const;             // 1/mm, of the tread seen from the rail, convex positive
  // Hertz approach at 1 N (m) for relative curvatures A, B (1/m): delta_1 = h(B_max / A_min)
  // A_min^{1/3} E*^{-2/3}, with h tabulated once against ln(ratio) (linear, 5e-6 relative); the
  // elliptic-integral root find at every step of the load bisections cost 60 % of the time.
  double approach_1N(double A, double B, double E, double nu) const;
  std::vector<double> hertz_h_;  // h on a uniform grid in ln(ratio) from 0 to ln(kMaxRatio)
  std::shared_ptr<const Profile> wheel_, rail_;
  TrackSettings s_;
  double rail_offset_ = 0;  // mm, lateral position of the right rail crown
  // The canted right rail surface sampled once, monotonic in Y (mm), and the wheel samples.
  std::vector<double> rail_Y_, rail_Z_, wheel_S_, wheel_w_;
};

}  // namespace uicfit::contact
