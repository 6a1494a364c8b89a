#include "wagon/freight_wagon.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "common/error.hpp"

namespace uicfit::wagon {

namespace {
constexpr size_t kQ = 0, kQd = kBodyDofs, kW0 = 2 * kBodyDofs;  // offsets in the state
const char* kDofNames[] = {"body.x", "body.y", "body.z", "body.roll", "body.pitch", "body.yaw"};
double phase_code(Phase p) { return p == Phase::stick ? 0.0 : (p == Phase::slip_pos ? 1.0 : -1.0); }
}  // namespace

FreightWagon::FreightWagon(const Parameters& P)
    : p_(P.values()), body_(loaded_inertia(P.values(), P.values().freight_mass, P.values().freight_density)) {
  const Inertia& I = body_.inertia();
  // Wheelbase centred on the floor; boxes at the suspension attachment height.
  const double x_mid = 0.5 * p_.floor_length - I.com[0], y_mid = 0.5 * p_.floor_width - I.com[1];
  const double z_att = p_.attachment_z - I.com[2];
  ws_[0] = {x_mid + 0.5 * p_.wheelbase, p_.wheelset_mass, p_.wheelset_I_yaw, true};
  ws_[1] = {x_mid - 0.5 * p_.wheelbase, p_.wheelset_mass, p_.wheelset_I_yaw, true};
  susp_.vertical = {p_.vertical, p_.kz, p_.cz, p_.kz2, p_.knee, p_.k_env, p_.F_c, p_.beta};
  size_t i = 0;
  for (size_t w = 0; w < 2; ++w)
    for (double side : {+1.0, -1.0}) {
      susp_.boxes[i] = {{ws_[w].x, y_mid + side * p_.box_half_track, z_att}, w,
                        LinkElement(p_.lateral), LinkElement(p_.longitudinal)};
      ++i;
    }
  impact_ = {p_.gap_lat, p_.gap_long, p_.k_stop, p_.c_stop};
  contact_ = {p_.wheelset_mass * WagonParams::g};
}

FreightWagon::Boxes FreightWagon::kinematics(const double* y, const Suspension& s) const {
  Boxes B{};
  for (size_t i = 0; i < 4; ++i) {
    const AxleBox& b = s.boxes[i];
    const double* w = y + kW0 + 2 * kWheelsetDofs * b.wheelset;
    const double* wd = w + kWheelsetDofs;
    const auto u = CarBody::point(y + kQ, b.r), ud = CarBody::point(y + kQd, b.r);
    B.d_lat[i] = u[1] - Wheelset::box_lateral(w);
    B.v_lat[i] = ud[1] - Wheelset::box_lateral(wd);
    B.d_long[i] = u[0] - Wheelset::box_longitudinal(w, b.r[1]);
    B.v_long[i] = ud[0] - Wheelset::box_longitudinal(wd, b.r[1]);
    B.delta[i] = -u[2];
    B.delta_dot[i] = -ud[2];
    const double F_el = leaf() ? y[kW0 + 4 * kWheelsetDofs + i] : s.vertical.elastic(B.delta[i]);
    B.N[i] = F_el + s.vertical.c * B.delta_dot[i];
  }
  return B;
}

void FreightWagon::rhs(const double* y, double* yd, const Suspension& s) const {
  const Boxes B = kinematics(y, s);
  std::array<double, 3> F{0, 0, 0}, M{0, 0, 0};
  std::array<std::array<double, 2>, 2> Fw{};  // forces on the wheelsets: (Fy, Mz)
  for (size_t i = 0; i < 4; ++i) {
    const AxleBox& b = s.boxes[i];
    const double N = std::max(B.N[i], 0.0);
    const double Fy = b.lateral.force(B.d_lat[i], B.v_lat[i], N) + impact_.force(B.d_lat[i], B.v_lat[i], impact_.gap_lat);
    const double Fx = b.longitudinal.force(B.d_long[i], B.v_long[i], N) +
                      impact_.force(B.d_long[i], B.v_long[i], impact_.gap_long);
    const std::array<double, 3> Fi{-Fx, -Fy, B.N[i]};  // on the body
    for (int k = 0; k < 3; ++k) F[k] += Fi[k];
    const auto Mi = CarBody::moment(b.r, Fi);
    for (int k = 0; k < 3; ++k) M[k] += Mi[k];
    Fw[b.wheelset][0] += Fy;
    Fw[b.wheelset][1] += Fx * b.r[1];  // a longitudinal box force at lateral offset y yaws the wheelset
  }
  double qdd[kBodyDofs];
  body_.accelerations(F, M, WagonParams::g, qdd);
  for (size_t k = 0; k < kBodyDofs; ++k) {
    yd[kQ + k] = locked_[k] ? 0.0 : y[kQd + k];
    yd[kQd + k] = locked_[k] ? 0.0 : qdd[k];
  }
  for (size_t w = 0; w < 2; ++w) {
    const size_t o = kW0 + 2 * kWheelsetDofs * w;
    if (ws_[w].held) {
      for (size_t k = 0; k < 2 * kWheelsetDofs; ++k) yd[o + k] = 0.0;
    } else {
      yd[o + kWy] = y[o + kWheelsetDofs + kWy];
      yd[o + kWyaw] = y[o + kWheelsetDofs + kWyaw];
      yd[o + kWheelsetDofs + kWy] = Fw[w][0] / ws_[w].mass;
      yd[o + kWheelsetDofs + kWyaw] = Fw[w][1] / ws_[w].I_yaw;
    }
  }
  if (leaf())
    for (size_t i = 0; i < 4; ++i)
      yd[kW0 + 4 * kWheelsetDofs + i] = s.vertical.leaf_rate(B.delta[i], B.delta_dot[i], y[kW0 + 4 * kWheelsetDofs + i]);
}

size_t FreightWagon::n_link_roots(const Suspension& s) const {
  size_t n = 0;
  for (const auto& b : s.boxes) n += 2 * (b.lateral.branches().size() + b.longitudinal.branches().size());
  return n;
}

// Root layout: per box the lateral branches (2 each), the longitudinal branches (2 each); then
// per box 4 stop roots (d_lat -/+ gap, d_long -/+ gap).
void FreightWagon::roots(const double* y, double* g, const Suspension& s) const {
  const Boxes B = kinematics(y, s);
  size_t k = 0;
  for (size_t i = 0; i < 4; ++i) {
    const double N = std::max(B.N[i], 0.0);
    s.boxes[i].lateral.roots(B.d_lat[i], B.v_lat[i], N, g + k);
    k += 2 * s.boxes[i].lateral.branches().size();
    s.boxes[i].longitudinal.roots(B.d_long[i], B.v_long[i], N, g + k);
    k += 2 * s.boxes[i].longitudinal.branches().size();
  }
  for (size_t i = 0; i < 4; ++i) {
    g[k++] = B.d_lat[i] - impact_.gap_lat;
    g[k++] = B.d_lat[i] + impact_.gap_lat;
    g[k++] = B.d_long[i] - impact_.gap_long;
    g[k++] = B.d_long[i] + impact_.gap_long;
  }
}

void FreightWagon::root_directions(int* dirs, const Suspension& s) const {
  size_t k = 0;
  for (const auto& b : s.boxes) {
    b.lateral.root_directions(dirs + k);
    k += 2 * b.lateral.branches().size();
    b.longitudinal.root_directions(dirs + k);
    k += 2 * b.longitudinal.branches().size();
  }
  for (size_t i = 0; i < 16; ++i) dirs[k++] = 0;
}

std::string FreightWagon::describe(std::span<const double> y) const {
  std::ostringstream o;
  for (size_t k = 0; k < kBodyDofs; ++k) o << (k ? ", " : "") << kDofNames[k] << " = " << y[kQ + k];
  for (size_t k = 0; k < kBodyDofs; ++k) o << ", d/dt " << kDofNames[k] << " = " << y[kQd + k];
  return o.str();
}

// Rest: sum of box forces = weight, no roll or pitch moment. The spring curves are those of
// monotone loading from the unloaded state; Newton on (z, roll, pitch).
StaticState FreightWagon::static_equilibrium() const {
  const Inertia& I = body_.inertia();
  const double W = I.mass * WagonParams::g;
  Eigen::Vector3d q(-W / (4 * susp_.vertical.loading_slope(0.0)), 0, 0);
  StaticState S{};
  for (int it = 0; it < 100; ++it) {
    Eigen::Vector3d R(-W, 0, 0);
    Eigen::Matrix3d Jm = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < 4; ++i) {
      const auto& r = susp_.boxes[i].r;
      const double delta = -(q[0] + q[1] * r[1] - q[2] * r[0]);
      const double Fz = susp_.vertical.loading_curve(delta), kz = susp_.vertical.loading_slope(delta);
      const Eigen::Vector3d dd(-1, -r[1], r[0]);  // d delta / d(z, roll, pitch)
      const Eigen::Vector3d lever(1, r[1], -r[0]);  // (force, roll moment, pitch moment) per unit Fz
      R += Fz * lever;
      Jm += kz * lever * dd.transpose();
    }
    const Eigen::Vector3d step = Jm.colPivHouseholderQr().solve(-R);
    q += step;
    if (step.norm() < 1e-14 * (1 + q.norm())) break;
    if (it == 99) throw NumericalError("static equilibrium: Newton did not converge in 100 iterations");
  }
  S.z = q[0], S.roll = q[1], S.pitch = q[2];
  for (size_t i = 0; i < 4; ++i) {
    const auto& r = susp_.boxes[i].r;
    S.deflection[i] = -(q[0] + q[1] * r[1] - q[2] * r[0]);
    S.box_load[i] = susp_.vertical.loading_curve(S.deflection[i]);
  }
  for (size_t w = 0; w < 2; ++w) {
    const auto Q = contact_.standstill_wheel_loads(S.box_load[2 * w], S.box_load[2 * w + 1]);
    S.wheel_load[2 * w] = Q[0], S.wheel_load[2 * w + 1] = Q[1];
  }
  return S;
}

WagonTrace FreightWagon::rig(RigDirection dir, double D, double duration, double rate, double hold,
                             const solve::CvodeOptions& opt) const {
  Suspension s = susp_;
  const StaticState S = static_equilibrium();
  std::vector<double> y0(n_states(), 0.0);
  y0[kQ + kZ] = S.z, y0[kQ + kRoll] = S.roll, y0[kQ + kPitch] = S.pitch;
  y0[kQ + (dir == RigDirection::lateral ? kY : kX)] = D;
  if (leaf())
    for (size_t i = 0; i < 4; ++i) y0[kW0 + 4 * kWheelsetDofs + i] = S.box_load[i];
  {
    const Boxes B = kinematics(y0.data(), s);
    for (size_t i = 0; i < 4; ++i) {
      s.boxes[i].lateral.pull_out(B.d_lat[i], std::max(B.N[i], 0.0));
      s.boxes[i].longitudinal.pull_out(B.d_long[i], std::max(B.N[i], 0.0));
    }
  }
  const size_t nr = n_link_roots(s) + 16;
  solve::Cvode cv(
      n_states(), [&](double, std::span<const double> y, std::span<double> yd) { rhs(y.data(), yd.data(), s); }, nr,
      [&](double, std::span<const double> y, std::span<double> g) { roots(y.data(), g.data(), s); }, opt);
  cv.set_describe([this](std::span<const double> y) { return describe(y); });
  std::vector<int> dirs(nr);
  auto restart = [&](double t, std::span<const double> y) {
    cv.restart(t, y);
    root_directions(dirs.data(), s);
    cv.set_root_directions(dirs);
  };
  restart(0.0, y0);

  WagonTrace tr;
  tr.columns = {"t", "body_x", "body_y", "body_z", "roll", "pitch", "yaw"};
  for (int i = 1; i <= 4; ++i)
    for (const char* c : {"d_lat", "d_long", "F_lat", "F_long", "N", "phase_lat", "phase_long"})
      tr.columns.push_back(std::string(c) + "_" + std::to_string(i));
  auto record = [&](double t, const double* y) {
    std::vector<double> row{t};
    for (size_t k = 0; k < kBodyDofs; ++k) row.push_back(y[kQ + k]);
    const Boxes B = kinematics(y, s);
    for (size_t i = 0; i < 4; ++i) {
      const double N = std::max(B.N[i], 0.0);
      row.push_back(B.d_lat[i]);
      row.push_back(B.d_long[i]);
      row.push_back(s.boxes[i].lateral.force(B.d_lat[i], B.v_lat[i], N));
      row.push_back(s.boxes[i].longitudinal.force(B.d_long[i], B.v_long[i], N));
      row.push_back(B.N[i]);
      row.push_back(phase_code(s.boxes[i].lateral.branches()[0].mode));
      row.push_back(phase_code(s.boxes[i].longitudinal.branches()[0].mode));
    }
    tr.rows.push_back(std::move(row));
  };
  const auto n_out = static_cast<size_t>(std::floor((duration + hold) * rate + 1e-9)) + 1;
  for (size_t n = 0; n < n_out; ++n) {
    const double t_out = -hold + static_cast<double>(n) / rate;
    if (t_out <= 0) {
      record(t_out, y0.data());
      continue;
    }
    while (t_out > cv.time()) {
      const auto r = cv.advance(t_out);
      if (!r.root) break;
      ++tr.events;
      std::vector<double> y(cv.state().begin(), cv.state().end());
      const Boxes B = kinematics(y.data(), s);
      size_t k = 0;
      for (size_t i = 0; i < 4; ++i) {
        const double N = std::max(B.N[i], 0.0);
        for (auto [el, d] : {std::pair{&s.boxes[i].lateral, B.d_lat[i]}, std::pair{&s.boxes[i].longitudinal, B.d_long[i]}})
          for (size_t b = 0; b < el->branches().size(); ++b, k += 2)
            for (int which = 0; which < 2; ++which)
              if (r.root_info[k + which] != 0) el->switch_mode(b, which, d, N);
      }
      restart(r.t, y);  // stop contacts: the force law changes there, a restart keeps the steps honest
    }
    record(t_out, cv.state().data());
  }
  tr.steps = cv.steps();
  return tr;
}

}  // namespace uicfit::wagon
