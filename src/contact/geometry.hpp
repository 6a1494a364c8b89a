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
// The roll is found such that both wheels touch (the deepest point of each wheel at equal
// height, bisection on the gap difference): one rigid contact point per wheel.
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
  std::vector<ContactPoint> table(double y_max, double step) const;
  // Equivalent conicity (harmonic linearisation, EN 15302 style): for
  // y = A sin(theta), tan gamma_e = dr1 / (2 A),
  // dr1 = (2/pi) int_0^pi (r_right - r_left)(A sin theta) sin theta dtheta.
  double equivalent_conicity(double amplitude) const;

 private:
  struct Candidate {
    double gap = 1e300, Y = 0, S = 0, w = 0;  // mm
  };
  Candidate side(double y_mm, double roll, bool right, double yaw = 0.0) const;
  PointGeometry point(const Candidate& c, bool right) const;
  double rail_z(double Y_mm, bool right) const;  // rail surface height (mm, up) in track coordinates
  double rail_slope(double Y_mm, bool right) const;
  double rail_curvature(double Y_mm, bool right) const;  // 1/mm, convex positive
  double wheel_curvature(double S_mm) const;             // 1/mm, of the tread seen from the rail, convex positive
  std::shared_ptr<const Profile> wheel_, rail_;
  TrackSettings s_;
  double rail_offset_ = 0;  // mm, lateral position of the right rail crown
  // The canted right rail surface sampled once, monotonic in Y (mm), and the wheel samples.
  std::vector<double> rail_Y_, rail_Z_, wheel_S_, wheel_w_;
};

}  // namespace uicfit::contact
