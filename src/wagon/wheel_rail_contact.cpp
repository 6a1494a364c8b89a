#include "wagon/wheel_rail_contact.hpp"

#include <cmath>

#include "contact/creep.hpp"

namespace uicfit::wagon {

WheelRailContact::WheelRailContact(double wheelset_weight, double box_half_track,
                                   std::shared_ptr<const contact::ContactTable> table, ContactSettings s)
    : weight_(wheelset_weight), b_(box_half_track), table_(std::move(table)), s_(s) {
  // The reference radius: the centred wheelset's load-weighted rolling radius (both wheels equal).
  const auto c = table_->at(0.0).right;
  r_c_ = (c.p[0].share * c.p[0].r + c.p[1].share * c.p[1].r) / (c.p[0].share + c.p[1].share);
}

// The table is in the geometry's frame (y to the right): the wagon's u maps to y = -u; its left
// and right wheels are the table's; contact positions and roll change sign.
std::array<WheelRailContact::Wheel, 2> WheelRailContact::wheels(const contact::WheelsetContact& T, double u) {
  auto make = [&](const contact::WheelContact& c, double sigma) {
    const double total = std::max(c.p[0].share, 0.0) + std::max(c.p[1].share, 0.0);
    Wheel w;
    for (size_t i = 0; i < 2; ++i) {
      const auto& p = c.p[i];
      w[i] = {sigma, p.r, p.delta, -p.yc - u, p.a1, p.b1, std::max(p.share, 0.0) / total, {p.C11, p.C22, p.C23},
              std::cos(p.delta), std::sin(p.delta)};
    }
    return w;
  };
  return {make(T.left, +1.0), make(T.right, -1.0)};
}

WheelsetPose WheelRailContact::pose(double u) const {
  contact::WheelsetContact T, D;
  table_->lookup(-u, &T, &D);
  return {T.z, -T.roll, -D.z, D.roll};
}

void WheelRailContact::creep(const Point& w, const WheelsetKinematics& k, double phidot, double N, PointForces& out) const {
  const double cd = w.cd, sd = w.sd;
  out.xi_x = (1 - w.r / r_c_) - w.e * k.w_z / k.V;
  out.xi_eta = (k.u_dot + w.r * phidot - k.V * k.psi) / (k.V * cd);
  out.spin = k.w_z * cd / k.V - w.sigma * sd / r_c_;
  out.N = N, out.delta = w.delta, out.r = w.r, out.e = w.e, out.share = w.share;
  out.Fx = out.F_eta = 0;
  if (N > 1.0) {  // an unloaded point (N ~ 0) carries no creep force
    const double n3 = std::cbrt(N), a = w.a1 * n3, b = w.b1 * n3, G = s_.material.G();
    contact::CreepForce<double> F{};
    switch (s_.law) {
      case CreepLaw::linear: F = contact::kalker_linear(out.xi_x, out.xi_eta, out.spin, G, a, b, w.C); break;
      case CreepLaw::she:
        F = contact::shen_hedrick_elkins(contact::kalker_linear(out.xi_x, out.xi_eta, out.spin, G, a, b, w.C), s_.mu * N);
        break;
      case CreepLaw::polach: F = contact::polach(out.xi_x, out.xi_eta, out.spin, G, a, b, w.C, N, s_.mu); break;
    }
    out.Fx = F.Fx, out.F_eta = F.Fy;
  }
  out.Y = out.F_eta * cd - w.sigma * N * sd;
  out.Q = w.sigma * out.F_eta * sd + N * cd;
}

// Vertical loads from the wheelset's vertical and roll balance under the box forces (at +/- b)
// and its weight, with the load-weighted contacts at e_L, e_R; each wheel's load shared between
// its points; then N from Q_p = sigma F_eta sin delta + N cos delta.
WheelRailContact::PointLoads WheelRailContact::normal_forces(const std::array<Wheel, 2>& w, const WheelsetKinematics& k,
                                                             const PointLoads& F_eta) const {
  auto offset = [](const Wheel& v) { return v[0].share * v[0].e + v[1].share * v[1].e; };
  const double e = 0.5 * (offset(w[0]) - offset(w[1]));
  const double total = k.P_left + k.P_right + weight_, transfer = b_ * (k.P_left - k.P_right) / e;
  const double Q[2] = {0.5 * (total + transfer), 0.5 * (total - transfer)};
  PointLoads N{};
  for (size_t j = 0; j < 2; ++j)
    for (size_t p = 0; p < 2; ++p) {
      const Point& q = w[j][p];
      N[j][p] = q.share > 0 ? std::max(0.0, (q.share * Q[j] - q.sigma * F_eta[j][p] * q.sd) / q.cd) : 0.0;
    }
  return N;
}

WheelsetForces WheelRailContact::forces(const WheelsetKinematics& k) const {
  contact::WheelsetContact T, D;  // one interpolation for the contacts and the roll rate
  table_->lookup(-k.u, &T, &D);
  const auto w = wheels(T, k.u);
  const double phidot = D.roll * k.u_dot;  // d(wagon roll)/du = d(table roll)/dy
  WheelsetForces out{};
  PointLoads F_eta{};
  for (int pass = 0; pass < 2; ++pass) {
    const auto N = normal_forces(w, k, F_eta);
    for (size_t j = 0; j < 2; ++j)
      for (size_t p = 0; p < 2; ++p) {
        creep(w[j][p], k, phidot, N[j][p], out.wheel[j].p[p]);
        F_eta[j][p] = out.wheel[j].p[p].F_eta;
      }
  }
  // The normal forces for the final creep forces: the vertical balance then holds exactly.
  const auto N = normal_forces(w, k, F_eta);
  out.Fy = out.Mz = 0;
  for (size_t j = 0; j < 2; ++j) {
    WheelForces& f = out.wheel[j];
    f.N = f.Q = f.Y = f.Fx = 0;
    for (size_t p = 0; p < 2; ++p) {
      PointForces& q = f.p[p];
      const Point& g = w[j][p];
      q.N = N[j][p];
      q.Y = q.F_eta * g.cd - g.sigma * q.N * g.sd;
      q.Q = g.sigma * q.F_eta * g.sd + q.N * g.cd;
      f.N += q.N, f.Q += q.Q, f.Y += q.Y, f.Fx += q.Fx;
      out.Mz -= q.e * q.Fx;
    }
    f.delta = f.p[1].N > f.p[0].N ? f.p[1].delta : f.p[0].delta;
    out.Fy += f.Y;
  }
  return out;
}

}  // namespace uicfit::wagon
