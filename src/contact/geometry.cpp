#include "contact/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace uicfit::contact {

namespace {
constexpr double kStep = 0.05;       // mm, sampling of the wheel profile
constexpr double kRollRange = 0.03;  // rad, bracket of the roll bisection
}  // namespace

ContactGeometry::ContactGeometry(std::shared_ptr<const Profile> wheel, std::shared_ptr<const Profile> rail, TrackSettings s)
    : wheel_(std::move(wheel)), rail_(std::move(rail)), s_(s) {
  // Canted rail surface: local point (u, h = -z(u)) rotated by the cant about the crown so that
  // the head tilts toward the track centre: Y = u cos d - h sin d, Z = u sin d + h cos d. Y(u) is
  // monotonic (the flanks are 1 in 20), so the surface is a table Z(Y).
  const double d = std::atan(s_.cant);
  for (double u = rail_->y_min(); u <= rail_->y_max(); u += 0.01) {
    const double h = -rail_->z(u);
    rail_Y_.push_back(u * std::cos(d) - h * std::sin(d));
    rail_Z_.push_back(u * std::sin(d) + h * std::cos(d));
  }
  for (double S = wheel_->y_min(); S <= wheel_->y_max(); S += kStep) wheel_S_.push_back(S), wheel_w_.push_back(wheel_->z(-S));
  // Place the right rail so that its gauge point (14 mm below its top, the highest point of the
  // canted head, on the gauge side) lies at gauge/2: search along the gauge face.
  rail_offset_ = 0;
  const double top = *std::max_element(rail_Z_.begin(), rail_Z_.end());
  double Y = 0;
  for (double u = 0; u > -60; u -= 0.001) {
    if (rail_z(u, true) < top - 14.0) {
      Y = u;
      break;
    }
  }
  rail_offset_ = 0.5 * s_.gauge * 1e3 - Y;
}

// Rail surface height (mm, up) at track lateral position Y (mm); the left rail mirrors the right.
double ContactGeometry::rail_z(double Y, bool right) const {
  const double Yr = right ? Y - rail_offset_ : -Y - rail_offset_;
  if (Yr <= rail_Y_.front() || Yr >= rail_Y_.back()) return -1e6;  // beyond the head: no contact
  const auto it = std::upper_bound(rail_Y_.begin(), rail_Y_.end(), Yr);
  const size_t i = static_cast<size_t>(it - rail_Y_.begin()) - 1;
  const double a = (Yr - rail_Y_[i]) / (rail_Y_[i + 1] - rail_Y_[i]);
  return (1 - a) * rail_Z_[i] + a * rail_Z_[i + 1];
}

double ContactGeometry::rail_slope(double Y, bool right) const {
  return (rail_z(Y + 0.05, right) - rail_z(Y - 0.05, right)) / 0.1;
}

// Curvature of a height function from central differences: kappa = z'' / (1 + z'^2)^{3/2}.
namespace {
template <class F>
double curvature(F&& f, double x, double h) {
  const double d1 = (f(x + h) - f(x - h)) / (2 * h), d2 = (f(x + h) - 2 * f(x) + f(x - h)) / (h * h);
  return d2 / std::pow(1 + d1 * d1, 1.5);
}
}  // namespace

double ContactGeometry::rail_curvature(double Y, bool right) const {
  return -curvature([&](double u) { return rail_z(u, right); }, Y, 0.3);  // surface height up: convex has z'' < 0
}

double ContactGeometry::wheel_curvature(double S) const {
  // The tread's height below the axle is -w(S): a tread whose radius grows towards the flange
  // (w'' > 0) is concave seen from the rail.
  return -curvature([&](double s) { return wheel_->z(-s); }, S, 0.3);
}

// The deepest point of one wheel (gap at z = 0). Right wheel: Yw = 750 mm + S (taping line
// 70 mm outside the flange back), left mirrored.
ContactGeometry::Candidate ContactGeometry::side(double y, double roll, bool right, double yaw) const {
  const double taping = 0.5 * s_.flange_back * 1e3 + 70.0, r0 = s_.r0 * 1e3;
  const double c = std::cos(roll), sn = std::sin(roll);
  Candidate best;
  for (size_t k = 0; k < wheel_S_.size(); ++k) {
    // S along the closed form's coordinate (flange at negative S, towards the track centre).
    const double S = wheel_S_[k], w = wheel_w_[k], R = r0 + w;
    const double Yw = right ? taping + S : -(taping + S);
    // The point of the wheel circle at angle th from its bottom, rolled and yawed (th = 0 at
    // zero yaw); with yaw, th is iterated to the circle's deepest point over the rail.
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    auto lateral = [&](double th) { return y + R * std::sin(th) * sy + (Yw * c + R * std::cos(th) * sn) * cy; };
    double th = 0;
    for (int it = 0; yaw != 0.0 && it < 3; ++it) {
      const double s = rail_slope(lateral(th), right);
      th = std::atan(s * sy / (c + s * sn * cy));
    }
    const double Yt = lateral(th), Zt = r0 + Yw * sn - R * std::cos(th) * c;
    const double gap = Zt - rail_z(Yt, right);
    if (gap < best.gap) best = {gap, Yt, S, w};
  }
  return best;
}

PointGeometry ContactGeometry::point(const Candidate& c, bool right) const {
  PointGeometry p;
  p.yc = c.Y * 1e-3;
  p.r = s_.r0 + c.w * 1e-3;
  // Contact angle from the rail surface slope at the contact point (track coordinates).
  p.angle = right ? std::atan(rail_slope(c.Y, true)) : -std::atan(rail_slope(c.Y, false));
  p.A = 0.5 / p.r;
  p.B = 0.5e3 * (rail_curvature(c.Y, right) + wheel_curvature(c.S));
  return p;
}

ContactPoint ContactGeometry::solve(double y_m, double yaw) const {
  const double y = y_m * 1e3;
  // Bisection on the roll for equal gaps (then the common vertical shift closes both).
  double lo = -kRollRange, hi = kRollRange;
  Candidate R, L;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    R = side(y, mid, true, yaw), L = side(y, mid, false, yaw);
    ((R.gap - L.gap) > 0 ? hi : lo) = mid;
  }
  const double roll = 0.5 * (lo + hi);
  R = side(y, roll, true, yaw), L = side(y, roll, false, yaw);
  ContactPoint c;
  c.y = y_m, c.roll = roll;
  c.z = -R.gap * 1e-3;  // the common drop that closes both gaps
  c.right.p[0] = point(R, true), c.left.p[0] = point(L, false);
  c.right.p[0].share = c.left.p[0].share = 1.0;
  // One point per wheel: the second slot repeats the first, unloaded.
  c.right.p[1] = c.right.p[0], c.left.p[1] = c.left.p[0];
  c.right.p[1].share = c.left.p[1].share = 0.0;
  return c;
}

std::vector<ContactPoint> ContactGeometry::table(double y_max, double step) const {
  std::vector<ContactPoint> t;
  for (double y = -y_max; y <= y_max + 1e-12; y += step) t.push_back(solve(y));
  return t;
}

double ContactGeometry::equivalent_conicity(double A) const {
  const int n = 64;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) * std::numbers::pi / n;
    const auto c = solve(A * std::sin(th));
    s += (c.right.p[0].r - c.left.p[0].r) * std::sin(th);
  }
  const double dr1 = 2.0 / std::numbers::pi * s * std::numbers::pi / n;
  return dr1 / (2 * A);
}

}  // namespace uicfit::contact
