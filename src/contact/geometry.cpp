#include "contact/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "contact/hertz.hpp"

namespace uicfit::contact {

namespace {
constexpr double kStep = 0.05;       // mm, sampling of the wheel profile
constexpr double kRollRange = 0.03;  // rad, bracket of the roll bisection
constexpr size_t kHertzGrid = 801;
constexpr double kMaxRatio = 200.0;  // beyond the clamp of clamp_hertz_curvatures (131)
constexpr double kBand = 0.5;        // mm, penetrations searched beyond the first touch (Hertz approach ~0.1 to 0.2 mm)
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
  // h(ratio) = delta_1 A_min^{-1/3} E*^{2/3} from the exact solution at A = 1, E* = 1.
  hertz_h_.resize(kHertzGrid);
  for (size_t i = 0; i < kHertzGrid; ++i) {
    const double ratio = std::exp(std::log(kMaxRatio) * static_cast<double>(i) / (kHertzGrid - 1));
    hertz_h_[i] = hertz(1.0, ratio, 1.0, 2 * (1 - 0.25 * 0.25), 0.25).delta;  // E chosen so that E* = 1
  }
}

double ContactGeometry::approach_1N(double A, double B, double E, double nu) const {
  const double a_min = std::min(A, B), ratio = std::max(A, B) / a_min;
  const double u = std::clamp(std::log(ratio) / std::log(kMaxRatio), 0.0, 1.0) * (kHertzGrid - 1);
  const size_t i = std::min(static_cast<size_t>(u), kHertzGrid - 2);
  const double t = u - static_cast<double>(i), h = (1 - t) * hertz_h_[i] + t * hertz_h_[i + 1];
  const double Es = E / (2 * (1 - nu * nu));
  return h * std::cbrt(a_min) / std::cbrt(Es * Es);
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

// Wheel sample k placed: right wheel Yw = 750 mm + S (taping line 70 mm outside the flange
// back), left mirrored; the point of its circle at angle th from the bottom, rolled (c, sn: cos
// and sin of the roll) and yawed (cy, sy); th = 0 at zero yaw.
ContactGeometry::Placed ContactGeometry::place(size_t k, double y, double c, double sn, bool right, double th, double cy,
                                               double sy) const {
  const double taping = 0.5 * s_.flange_back * 1e3 + 70.0, r0 = s_.r0 * 1e3;
  const double S = wheel_S_[k], R = r0 + wheel_w_[k];
  const double Yw = right ? taping + S : -(taping + S);
  return {y + R * std::sin(th) * sy + (Yw * c + R * std::cos(th) * sn) * cy, r0 + Yw * sn - R * std::cos(th) * c};
}

// The deepest point of one wheel (gap at z = 0).
ContactGeometry::Candidate ContactGeometry::side(double y, double roll, bool right, double yaw) const {
  const double c = std::cos(roll), sn = std::sin(roll), cy = std::cos(yaw), sy = std::sin(yaw);
  Candidate best;
  for (size_t k = 0; k < wheel_S_.size(); ++k) {
    // With yaw, th is iterated to the circle's deepest point over the rail.
    double th = 0;
    for (int it = 0; yaw != 0.0 && it < 3; ++it) {
      const double s = rail_slope(place(k, y, c, sn, right, th, cy, sy).Y, right);
      th = std::atan(s * sy / (c + s * sn * cy));
    }
    const Placed P = place(k, y, c, sn, right, th, cy, sy);
    const double gap = P.Z - rail_z(P.Y, right);
    if (gap < best.gap) best = {gap, P.Y, wheel_S_[k], wheel_w_[k]};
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

std::vector<ContactGeometry::Sample> ContactGeometry::samples(double y, double roll, bool right, double band) const {
  const double c = std::cos(roll), sn = std::sin(roll);
  std::vector<Sample> all(wheel_S_.size());
  double g_min = 1e300;
  std::array<size_t, 2> deepest{0, 0};
  std::array<double, 2> zone_min{1e300, 1e300};
  for (size_t k = 0; k < wheel_S_.size(); ++k) {
    const Placed P = place(k, y, c, sn, right);
    const double S = wheel_S_[k];
    all[k] = {P.Z - rail_z(P.Y, right), P.Y, S, wheel_w_[k], 0.0};
    g_min = std::min(g_min, all[k].gap);
    const size_t zn = S > kZoneBoundary ? 0 : 1;
    if (all[k].gap < zone_min[zn]) zone_min[zn] = all[k].gap, deepest[zn] = k;
  }
  std::vector<Sample> near;
  for (size_t k = 0; k < all.size(); ++k)
    if (all[k].gap < g_min + band || k == deepest[0] || k == deepest[1]) {
      near.push_back(all[k]);
      near.back().slope_angle = std::atan(rail_slope(all[k].Y, right));
    }
  return near;
}

std::array<ContactGeometry::Zone, 2> ContactGeometry::zones(const std::vector<Sample>& s, double z, bool right, double E,
                                                            double nu) const {
  struct Sums {
    double W = 0, Y = 0, S = 0, S2 = 0, w = 0, ang = 0, p_max = 0;
    const Sample* deepest = nullptr;
  };
  std::array<Sums, 2> m{};
  for (const Sample& q : s) {
    Sums& a = m[q.S > kZoneBoundary ? 0 : 1];
    if (!a.deepest || q.gap < a.deepest->gap) a.deepest = &q;
    const double p = z - q.gap;
    if (p <= 0) continue;
    a.W += p, a.Y += p * q.Y, a.S += p * q.S, a.S2 += p * q.S * q.S, a.w += p * q.w, a.ang += p * q.slope_angle;
    a.p_max = std::max(a.p_max, p);
  }
  std::array<Zone, 2> out{};
  for (size_t zn = 0; zn < 2; ++zn) {
    const Sums& a = m[zn];
    if (!a.deepest) continue;
    if (a.W <= 0) {
      out[zn].g = point({a.deepest->gap, a.deepest->Y, a.deepest->S, a.deepest->w}, right);
      continue;
    }
    PointGeometry& g = out[zn].g = point({z - a.p_max, a.Y / a.W, a.S / a.W, a.w / a.W}, right);
    g.angle = (right ? 1.0 : -1.0) * a.ang / a.W;  // the weighted angle, not the slope at the mean position
    // The lateral relative curvature from the penetration's spread, not from the profiles'
    // curvatures at one point: for p(s) = p_max - B s^2 the p-weighted variance of s is
    // p_max / (5 B). Near conformal contact the point curvatures are noisy and change sign from
    // one sample to the next; the moments are continuous. (A sample cell's own variance h^2/12
    // keeps a one-sample patch finite.)
    const double var = std::max(a.S2 / a.W - (a.S / a.W) * (a.S / a.W), 0.0) + kStep * kStep / 12;  // mm^2
    g.B = 1e3 * a.p_max / (5 * var);  // 1/m
    double B = g.B;
    clamp_hertz_curvatures(g.A, B);
    const double delta1 = approach_1N(g.A, B, E, nu);             // m at 1 N
    const double delta = a.p_max * 1e-3 * std::cos(a.ang / a.W);  // m, normal approach
    out[zn].N = std::pow(delta / delta1, 1.5);
  }
  return out;
}

ContactPoint ContactGeometry::solve_elastic(double y_m, double Q, double E, double nu) const {
  if (!(Q > 0)) throw Error("elastic contact: the wheel load must be > 0 N");
  const double y = y_m * 1e3;
  struct Wheel {
    double z;
    std::array<Zone, 2> zn;
  };
  // The drop (mm below touching) at which a wheel carries Q: vertical load sum N cos(angle).
  auto carry = [&](const std::vector<Sample>& s, bool right) {
    double g_min = 1e300;
    for (const Sample& q : s) g_min = std::min(g_min, q.gap);
    double lo = g_min, hi = g_min + kBand;
    Wheel W{};
    for (int it = 0; it < 32; ++it) {
      const double mid = 0.5 * (lo + hi);
      const auto zn = zones(s, mid, right, E, nu);
      const double load = zn[0].N * std::cos(zn[0].g.angle) + zn[1].N * std::cos(zn[1].g.angle);
      (load > Q ? hi : lo) = mid;
    }
    W.z = 0.5 * (lo + hi);
    W.zn = zones(s, W.z, right, E, nu);
    return W;
  };
  double lo = -kRollRange, hi = kRollRange;
  Wheel R{}, L{};
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    R = carry(samples(y, mid, true, kBand), true), L = carry(samples(y, mid, false, kBand), false);
    ((R.z - L.z) > 0 ? hi : lo) = mid;  // the right wheel needs the larger drop: roll it down
  }
  const double roll = 0.5 * (lo + hi);
  R = carry(samples(y, roll, true, kBand), true), L = carry(samples(y, roll, false, kBand), false);
  ContactPoint c;
  c.y = y_m, c.roll = roll;
  c.z = -0.5 * (R.z + L.z) * 1e-3;
  auto fill = [](WheelGeometry& g, const Wheel& w) {
    double total = 0;
    for (const Zone& z : w.zn) total += z.N * std::cos(z.g.angle);
    for (size_t i = 0; i < 2; ++i) {
      g.p[i] = w.zn[i].g;
      g.p[i].N = w.zn[i].N;
      g.p[i].share = total > 0 ? w.zn[i].N * std::cos(w.zn[i].g.angle) / total : 0.0;
    }
  };
  fill(c.right, R), fill(c.left, L);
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
