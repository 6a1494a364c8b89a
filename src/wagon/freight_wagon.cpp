#include "wagon/freight_wagon.hpp"

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "common/param_spec.hpp"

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
  ws_[0] = {x_mid + 0.5 * p_.wheelbase, p_.wheelset_mass, p_.wheelset_I_yaw};
  ws_[1] = {x_mid - 0.5 * p_.wheelbase, p_.wheelset_mass, p_.wheelset_I_yaw};
  susp_.vertical = {p_.vertical, p_.kz, p_.cz, p_.kz2, p_.knee, p_.k_env, p_.F_c, p_.beta};
  size_t i = 0;
  for (size_t w = 0; w < 2; ++w)
    for (double side : {+1.0, -1.0}) {
      susp_.boxes[i] = {{ws_[w].x, y_mid + side * p_.box_half_track, z_att}, w,
                        LinkElement(p_.lateral_at(i)), LinkElement(p_.longitudinal_at(i))};
      ++i;
    }
  impact_ = {p_.gap_lat, p_.gap_long, p_.k_stop, p_.c_stop};
  contact_ = WheelRailContact(p_.wheelset_mass * WagonParams::g);
}

struct FreightWagon::Running {
  const RunSettings& rs;
  WheelRailContact contact;
  double s_ref(double t) const { return rs.s_start + rs.speed.s(t); }
  // The frame at time t: its origin's track position (m), the centripetal acceleration V^2 kappa
  // (m/s^2) and the yaw acceleration V^2 kappa' + Vdot kappa (rad/s^2; track.hpp).
  struct Frame {
    double s, centripetal, Omega_dot;
  };
  Frame frame(double t) const {
    const double V = rs.speed.V(t), s = s_ref(t), k = rs.track.design.kappa(s);
    return {s, V * V * k, V * V * rs.track.design.dkappa(s) + rs.speed.dV(t) * k};
  }
  // m/s^2, the unbalanced lateral acceleration of a body at x (m) ahead of the frame's origin.
  double a_unbalanced(const Frame& f, double x) const {
    return f.centripetal + f.Omega_dot * x - WagonParams::g * rs.track.design.cant(f.s + x);
  }
};

template <class T>
FreightWagon::BoxesT<T> FreightWagon::kinematics(double t, const T* y, const Suspension& s, const Running* run,
                                                 std::array<WheelsetTrackT<T>, 2>* wt) const {
  BoxesT<T> B{};
  std::array<WheelsetPoseT<T>, 2> pose{};
  std::array<T, 2> u_dot{T(0.0), T(0.0)};
  // The track plane under each wheelset relative to the frame: height (m), roll (rad) and their
  // rates (m/s, rad/s) from the vertical and cross-level irregularities and the cant ramp's twist.
  std::array<double, 2> z_t{}, roll_t{}, z_t_dot{}, roll_t_dot{};
  for (auto& P : pose) P = {T(0.0), T(0.0), T(0.0), T(0.0)};
  if (run) {
    const double V = run->rs.speed.V(t), s_ref = run->s_ref(t);
    for (size_t w = 0; w < 2; ++w) {
      const T* q = y + kW0 + 2 * kWheelsetDofs * w;
      const double x_w = ws_[w].x, s_w = s_ref + x_w;
      const Track& Tr = run->rs.track;
      WheelsetTrackT<T>& k = (*wt)[w];
      const Track::Under U = Tr.under(x_w, s_ref);
      k.s = s_w;
      k.u = q[kWy] - U.lateral;
      k.u_dot = q[kWheelsetDofs + kWy] - V * U.lateral_rate;
      k.psi = q[kWyaw] - U.heading;
      pose[w] = run->contact.pose(k.u);
      u_dot[w] = k.u_dot;
      z_t[w] = U.z, z_t_dot[w] = V * U.dz;
      roll_t[w] = U.roll, roll_t_dot[w] = V * U.roll_rate;
    }
  }
  for (size_t i = 0; i < 4; ++i) {
    const AxleBox& b = s.boxes[i];
    const T* w = y + kW0 + 2 * kWheelsetDofs * b.wheelset;
    const T* wd = w + kWheelsetDofs;
    const auto u = CarBody::point(y + kQ, b.r), ud = CarBody::point(y + kQd, b.r);
    const double y_rel = box_offset(i);
    B.d_lat[i] = u[1] - Wheelset::box_lateral(w);
    B.v_lat[i] = ud[1] - Wheelset::box_lateral(wd);
    B.d_long[i] = u[0] - Wheelset::box_longitudinal(w, y_rel);
    B.v_long[i] = ud[0] - Wheelset::box_longitudinal(wd, y_rel);
    // The box sits on the wheelset at +/- b from its centre: it rises with the wheelset's
    // height and roll from the contact table (zero at standstill).
    const WheelsetPoseT<T>& P = pose[b.wheelset];
    const size_t w_i = b.wheelset;
    B.delta[i] = -(u[2] - (P.z + z_t[w_i]) - (P.roll + roll_t[w_i]) * y_rel);
    B.delta_dot[i] = -(ud[2] - (P.dz_du + P.droll_du * y_rel) * u_dot[w_i] - z_t_dot[w_i] - roll_t_dot[w_i] * y_rel);
    const T F_el = leaf() ? y[kW0 + 4 * kWheelsetDofs + i] : s.vertical.elastic(B.delta[i]);
    B.N[i] = F_el + s.vertical.c * B.delta_dot[i];
  }
  return B;
}

namespace {
template <class T>
T non_negative(const T& x) {
  return value_of(x) > 0 ? x : T(0.0);
}
}  // namespace

template <class T>
FreightWagon::EvalT<T> FreightWagon::evaluate(double t, const T* y, const Suspension& s, const Running* run) const {
  EvalT<T> E;
  E.B = kinematics(t, y, s, run, &E.wt);
  const BoxesT<T>& B = E.B;
  for (size_t i = 0; i < 4; ++i) {
    const AxleBox& b = s.boxes[i];
    const T N = non_negative(B.N[i]);
    E.F_lat[i] = b.lateral.force(B.d_lat[i], B.v_lat[i], N) + impact_.force(B.d_lat[i], B.v_lat[i], impact_.gap_lat);
    E.F_long[i] = b.longitudinal.force(B.d_long[i], B.v_long[i], N) + impact_.force(B.d_long[i], B.v_long[i], impact_.gap_long);
  }
  if (run) {
    E.V = run->rs.speed.V(t);
    for (size_t w = 0; w < 2; ++w) {
      const T* q = y + kW0 + 2 * kWheelsetDofs * w;
      const WheelsetKinematicsT<T> k{E.wt[w].u, E.wt[w].u_dot, E.wt[w].psi,
                                     q[kWheelsetDofs + kWyaw] + E.V * run->rs.track.design.kappa(run->s_ref(t)), E.V,
                                     non_negative(B.N[2 * w]), non_negative(B.N[2 * w + 1])};
      E.contact[w] = run->contact.forces(k);
    }
  }
  return E;
}

template <class T>
void FreightWagon::rhs(double t, const T* y, T* yd, const Suspension& s, const Running* run) const {
  rhs_from(evaluate(t, y, s, run), t, y, yd, s, run);
}

template <class T>
void FreightWagon::rhs_from(const EvalT<T>& E, double t, const T* y, T* yd, const Suspension& s, const Running* run) const {
  std::array<T, 3> F{T(0.0), T(0.0), T(0.0)}, M{T(0.0), T(0.0), T(0.0)};
  std::array<std::array<T, 2>, 2> Fw{};  // forces on the wheelsets: (Fy, Mz)
  for (auto& f : Fw) f = {T(0.0), T(0.0)};
  for (size_t i = 0; i < 4; ++i) {
    const AxleBox& b = s.boxes[i];
    const std::array<T, 3> Fi{-E.F_long[i], -E.F_lat[i], E.B.N[i]};  // on the body
    for (int k = 0; k < 3; ++k) F[k] += Fi[k];
    const auto Mi = CarBody::moment(b.r, Fi);
    for (int k = 0; k < 3; ++k) M[k] += Mi[k];
    Fw[b.wheelset][0] += E.F_lat[i];
    Fw[b.wheelset][1] -= box_offset(i) * E.F_long[i];  // M_z = -y F_x of the box force on the wheelset
  }
  if (run) {  // the frame's inertia forces (track.hpp)
    const Running::Frame fr = run->frame(t);
    F[1] -= body_.inertia().mass * run->a_unbalanced(fr, 0.0);
    M[2] -= body_.inertia().I_yaw * fr.Omega_dot;
    for (size_t w = 0; w < 2; ++w) {
      Fw[w][0] += E.contact[w].Fy - ws_[w].mass * run->a_unbalanced(fr, ws_[w].x);
      Fw[w][1] += E.contact[w].Mz - ws_[w].I_yaw * fr.Omega_dot;
    }
  }
  T qdd[kBodyDofs];
  body_.accelerations(F, M, WagonParams::g, qdd);
  for (size_t k = 0; k < kBodyDofs; ++k) {
    yd[kQ + k] = locked_[k] ? T(0.0) : y[kQd + k];
    yd[kQd + k] = locked_[k] ? T(0.0) : qdd[k];
  }
  for (size_t w = 0; w < 2; ++w) {
    const size_t o = kW0 + 2 * kWheelsetDofs * w;
    if (!run) {  // standstill: held on the track
      for (size_t k = 0; k < 2 * kWheelsetDofs; ++k) yd[o + k] = T(0.0);
    } else {
      yd[o + kWy] = y[o + kWheelsetDofs + kWy];
      yd[o + kWyaw] = y[o + kWheelsetDofs + kWyaw];
      yd[o + kWheelsetDofs + kWy] = Fw[w][0] / ws_[w].mass;
      yd[o + kWheelsetDofs + kWyaw] = Fw[w][1] / ws_[w].I_yaw;
    }
  }
  if (leaf())
    for (size_t i = 0; i < 4; ++i)
      yd[kW0 + 4 * kWheelsetDofs + i] = s.vertical.leaf_rate(E.B.delta[i], E.B.delta_dot[i], y[kW0 + 4 * kWheelsetDofs + i]);
}

size_t FreightWagon::n_link_roots(const Suspension& s) const {
  size_t n = 0;
  for (const auto& b : s.boxes) n += b.lateral.n_roots() + b.longitudinal.n_roots();
  return n;
}

// Root layout: per box the lateral link's roots (2 per branch, 2 for a play), the longitudinal
// link's; then per box 4 stop roots (d_lat -/+ gap, d_long -/+ gap).
void FreightWagon::roots(double t, const double* y, double* g, const Suspension& s, const Running* run) const {
  std::array<WheelsetTrack, 2> wt{};
  const Boxes B = kinematics(t, y, s, run, &wt);
  size_t k = 0;
  for (size_t i = 0; i < 4; ++i) {
    const double N = std::max(B.N[i], 0.0);
    s.boxes[i].lateral.roots(B.d_lat[i], B.v_lat[i], N, g + k);
    k += s.boxes[i].lateral.n_roots();
    s.boxes[i].longitudinal.roots(B.d_long[i], B.v_long[i], N, g + k);
    k += s.boxes[i].longitudinal.n_roots();
  }
  for (size_t i = 0; i < 4; ++i) {
    g[k++] = B.d_lat[i] - impact_.gap_lat;
    g[k++] = B.d_lat[i] + impact_.gap_lat;
    g[k++] = B.d_long[i] - impact_.gap_long;
    g[k++] = B.d_long[i] + impact_.gap_long;
  }
  if (run)  // the edge of the contact table: flange climbing
    for (size_t w = 0; w < 2; ++w) {
      g[k++] = wt[w].u - run->contact.table().y_max();
      g[k++] = wt[w].u + run->contact.table().y_max();
    }
}

void FreightWagon::root_directions(int* dirs, const Suspension& s, bool running) const {
  size_t k = 0;
  for (const auto& b : s.boxes) {
    b.lateral.root_directions(dirs + k);
    k += b.lateral.n_roots();
    b.longitudinal.root_directions(dirs + k);
    k += b.longitudinal.n_roots();
  }
  for (size_t i = 0; i < 16; ++i) dirs[k++] = 0;
  if (running)
    for (int i = 0; i < 2; ++i) dirs[k++] = +1, dirs[k++] = -1;
}

int FreightWagon::apply_roots(const std::vector<int>& info, double t, const double* y, Suspension& s,
                              const Running* run) const {
  std::array<WheelsetTrack, 2> wt{};
  const Boxes B = kinematics(t, y, s, run, &wt);
  size_t k = 0;
  for (size_t i = 0; i < 4; ++i) {
    const double N = std::max(B.N[i], 0.0);
    for (auto [el, d] : {std::pair{&s.boxes[i].lateral, B.d_lat[i]}, std::pair{&s.boxes[i].longitudinal, B.d_long[i]}})
      for (size_t b = 0; 2 * b < el->n_roots(); ++b, k += 2)  // b = branches().size(): the play's pair
        for (int which = 0; which < 2; ++which)
          if (info[k + which] != 0) el->switch_mode(b, which, d, N);
  }
  k += 16;
  if (run)
    for (int r = 0; r < 4; ++r)
      if (info[k + static_cast<size_t>(r)] != 0) return r / 2;
  return -1;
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

void FreightWagon::integrate(Suspension& s, const Running* run, std::vector<double> y0, const std::vector<double>& t_out,
                             const std::function<void(double, const double*)>& record, const solve::CvodeOptions& opt,
                             WagonTrace& tr) const {
  const size_t nr = n_roots(s, run != nullptr);
  solve::Cvode cv(
      n_states(), [&](double t, std::span<const double> y, std::span<double> yd) { rhs(t, y.data(), yd.data(), s, run); }, nr,
      [&](double t, std::span<const double> y, std::span<double> g) { roots(t, y.data(), g.data(), s, run); }, opt);
  cv.set_describe([this](std::span<const double> y) { return describe(y); });
  std::vector<int> dirs(nr);
  auto restart = [&](double t, std::span<const double> y) {
    cv.restart(t, y);
    root_directions(dirs.data(), s, run != nullptr);
    cv.set_root_directions(dirs);
  };
  // The run's end, at the last output time or where a wheelset derailed: the integrator's work over
  // every restart (CVODE's own counter restarts with each), the state and the sliders to go on from.
  auto finish = [&](std::span<const double> y) {
    tr.cvode = cv.stats();
    tr.steps = tr.cvode.steps;
    tr.y_end.assign(y.begin(), y.end());
    tr.suspension_end = s;
  };
  restart(0.0, y0);
  double next_progress = 1.0;
  for (const double t : t_out) {
    if (t <= 0) {
      record(t, y0.data());
      continue;
    }
    while (t > cv.time()) {
      const auto r = cv.advance(t);
      if (!r.root) break;
      ++tr.events;
      // Root layout: two per link branch, then 16 stop roots, then the table edges (running).
      const size_t stop0 = nr - 16 - (run ? 4 : 0);
      for (size_t k = 0; k < r.root_info.size(); ++k) {
        if (r.root_info[k] == 0) continue;
        if (k < stop0) ++tr.stick_slip_events;
        else if (k < stop0 + 16) ++tr.stop_events;
      }
      std::vector<double> y(cv.state().begin(), cv.state().end());
      const int w = apply_roots(r.root_info, r.t, y.data(), s, run);
      if (w >= 0 && run->rs.stop_at_derailment) {
        record(r.t, y.data());
        tr.derailment = WagonTrace::Derailment{static_cast<size_t>(w), r.t, run->s_ref(r.t) + ws_[static_cast<size_t>(w)].x, run->rs.speed.V(r.t)};
        finish(y);
        return;
      }
      if (w >= 0)
        throw NumericalError("wheelset " + std::to_string(w + 1) + " reached the edge of the contact table (|u| = " +
                             format_double(run->contact.table().y_max() * 1e3) + " mm) at t = " + format_double(r.t) +
                             " s, V = " + format_double(run->rs.speed.V(r.t) * 3.6) +
                             " km/h: flange climbing, the rigid-contact model ends there");
      restart(r.t, y);  // stop contacts: the force law changes there, a restart keeps the steps honest
    }
    record(t, cv.state().data());
    if (run && run->rs.progress && t >= next_progress) {
      run->rs.progress(t, run->rs.speed.V(t));
      next_progress = std::floor(t) + 1.0;
    }
  }
  finish(cv.state());
}

ColumnInfo trace_column_info(const std::string& c) {
  struct Entry {
    const char* prefix;
    const char* unit;
    const char* what;
  };
  // An entry without a trailing '_' is a whole name; one with it, a prefix before the wheel,
  // wheelset or box ("Q_" for Q_1L ... Q_2R). No prefix starts another, so the order is free.
  static const Entry kEntries[] = {
      {"t", "s", "time"},
      {"s", "m", "track position of the car body's reference point"},
      {"V", "m/s", "speed"},
      {"body_y", "m", "car body lateral displacement"},
      {"body_z", "m", "car body vertical displacement"},
      {"body_x", "m", "car body longitudinal displacement"},
      {"roll", "rad", "car body roll"},
      {"yaw", "rad", "car body yaw"},
      {"pitch", "rad", "car body pitch"},
      {"ws_yaw_", "rad", "wheelset yaw"},
      {"ws_y_", "m", "wheelset lateral displacement"},
      {"ws_u_", "m", "wheelset lateral displacement relative to the track"},
      {"ws_psi_", "rad", "wheelset yaw relative to the track"},
      {"sumY_", "N", "track shift force of the wheelset (its force on the track, +y left)"},
      {"YQ_", "-", "Y/Q of the wheel"},
      {"Q_", "N", "vertical load of the wheel"},
      {"Y_", "N", "lateral force of the wheel on the rail, positive outward (EN 14363)"},
      {"N_", "N", "normal force of the wheel (its points summed)"},
      {"delta_", "rad", "contact angle of the wheel's point with the larger normal force"},
      {"lift_", "-", "wheel lifted (1) or not (0)"},
      {"F_lat_", "N", "lateral link force of the axle box"},
      {"F_long_", "N", "longitudinal link force of the axle box"},
      {"phase_lat_", "-", "lateral link phase (0 stick, 1 slip+, -1 slip-)"},
      {"phase_long_", "-", "longitudinal link phase (0 stick, 1 slip+, -1 slip-)"},
      {"acc_y_", "m/s^2", "carbody lateral acceleration on the floor above the wheelset"},
      {"acc_z_", "m/s^2", "carbody vertical acceleration on the floor above the wheelset (without g)"},
      {"xi_x_", "-", "longitudinal creepage of the wheel (its points weighted by their normal forces)"},
      {"xi_eta_", "-", "lateral creepage of the wheel in the contact plane (weighted as xi_x)"},
      {"Fx_", "N", "longitudinal creep force of the rail on the wheel"},
      {"F_eta_", "N", "lateral creep force of the rail on the wheel in the contact plane"},
      {"Tgamma_", "N", "wear number T gamma = sum |Fx xi_x + F_eta xi_eta| over the wheel's points"},
  };
  for (const auto& e : kEntries) {
    const std::string p = e.prefix;
    const bool exact = p.back() != '_';
    if (exact ? c == p : c.rfind(p, 0) == 0) return {e.unit, std::string(e.what) + (exact ? "" : " " + c.substr(p.size()))};
  }
  throw Error("wagon trace: no unit known for column '" + c + "'");
}

size_t WagonTrace::column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw Error("wagon trace: no column '" + name + "'");
}

std::string WagonTrace::csv() const {
  std::string out;
  for (size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i];
  out += "\n";
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + format_double(row[i]);
    out += "\n";
  }
  return out;
}

std::vector<double> WagonTrace::series(const std::string& name) const {
  const size_t c = column(name);
  std::vector<double> v;
  v.reserve(rows.size());
  for (const auto& r : rows) v.push_back(r[c]);
  return v;
}

std::vector<double> FreightWagon::rest_state() const {
  const StaticState S = static_equilibrium();
  std::vector<double> y(n_states(), 0.0);
  y[kQ + kZ] = S.z, y[kQ + kRoll] = S.roll, y[kQ + kPitch] = S.pitch;
  if (leaf())
    for (size_t i = 0; i < 4; ++i) y[kW0 + 4 * kWheelsetDofs + i] = S.box_load[i];
  return y;
}

void FreightWagon::pull_out_links(Suspension& s, const double* y, const Running* run) const {
  std::array<WheelsetTrack, 2> wt{};
  const Boxes B = kinematics(0.0, y, s, run, &wt);
  for (size_t i = 0; i < 4; ++i) {
    s.boxes[i].lateral.pull_out(B.d_lat[i], std::max(B.N[i], 0.0));
    s.boxes[i].longitudinal.pull_out(B.d_long[i], std::max(B.N[i], 0.0));
  }
}

namespace {
std::vector<double> output_times(double t0, double t1, double rate) {
  const auto n = static_cast<size_t>(std::floor((t1 - t0) * rate + 1e-9)) + 1;
  std::vector<double> t(n);
  for (size_t i = 0; i < n; ++i) t[i] = t0 + static_cast<double>(i) / rate;
  return t;
}
}  // namespace

WagonTrace FreightWagon::rig(RigDirection dir, double D, double duration, double rate, double hold,
                             const solve::CvodeOptions& opt) const {
  Suspension s = susp_;
  std::vector<double> y0 = rest_state();
  y0[kQ + (dir == RigDirection::lateral ? kY : kX)] = D;
  pull_out_links(s, y0.data(), nullptr);
  WagonTrace tr;
  tr.columns = {"t", "body_x", "body_y", "body_z", "roll", "pitch", "yaw"};
  for (int i = 1; i <= 4; ++i)
    for (const char* c : {"d_lat", "d_long", "F_lat", "F_long", "N", "phase_lat", "phase_long"})
      tr.columns.push_back(std::string(c) + "_" + std::to_string(i));
  auto record = [&](double t, const double* y) {
    std::vector<double> row{t};
    for (size_t k = 0; k < kBodyDofs; ++k) row.push_back(y[kQ + k]);
    const Boxes B = kinematics<double>(t, y, s, nullptr, nullptr);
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
  integrate(s, nullptr, std::move(y0), output_times(-hold, duration, rate), record, opt, tr);
  return tr;
}

WagonTrace FreightWagon::run(const RunSettings& rs) const {
  if (!rs.table) throw Error("wagon run: no contact table");
  if (!(rs.speed.V0 > 0 && rs.speed.V1 > 0)) throw Error("wagon run: the speed must be > 0");
  if (rs.continue_from) {
    RunSettings next = rs;
    next.continue_from = nullptr;
    next.s_start = rs.continue_from->s_end;
    return run_from(next, rs.continue_from->suspension_end, rs.continue_from->y_end, false);
  }
  std::vector<double> y0 = rest_state();
  // Wheelsets on the track centre line plus the initial disturbance; the body centred over them
  // (links relaxed on a curve's chord), the links pulled out to whatever the disturbance deflects.
  std::array<double, 2> y_track{};
  for (size_t w = 0; w < 2; ++w) {
    const double x_w = ws_[w].x;
    y_track[w] = rs.track.lateral(x_w, rs.s_start);
    y0[kW0 + 2 * kWheelsetDofs * w + kWy] = y_track[w] + rs.y0[w];
    y0[kW0 + 2 * kWheelsetDofs * w + kWyaw] = rs.track.heading(x_w, rs.s_start) + rs.psi0[w];
  }
  const double x0 = ws_[0].x, x1 = ws_[1].x;
  y0[kQ + kYaw] = (y_track[0] - y_track[1]) / (x0 - x1);
  y0[kQ + kY] = y_track[0] - y0[kQ + kYaw] * x0;
  return run_from(rs, susp_, std::move(y0), true);
}

WagonTrace FreightWagon::run_from(const RunSettings& rs, Suspension s, std::vector<double> y0, bool pull_out) const {
  const Running run{rs, WheelRailContact(p_.wheelset_mass * WagonParams::g, p_.box_half_track, rs.table, rs.contact)};
  if (pull_out) pull_out_links(s, y0.data(), &run);
  WagonTrace tr;
  tr.columns = {"t", "s", "V", "body_y", "body_z", "roll", "yaw", "body_x", "pitch"};
  for (int w = 1; w <= 2; ++w)
    for (const char* c : {"ws_y", "ws_yaw", "ws_u", "ws_psi", "sumY"}) tr.columns.push_back(std::string(c) + "_" + std::to_string(w));
  for (const char* wheel : {"1L", "1R", "2L", "2R"})
    for (const char* c : {"Q", "Y", "YQ", "N", "delta", "lift"}) tr.columns.push_back(std::string(c) + "_" + wheel);
  for (int i = 1; i <= 4; ++i)
    for (const char* c : {"F_lat", "F_long", "phase_lat", "phase_long"}) tr.columns.push_back(std::string(c) + "_" + std::to_string(i));
  for (int w = 1; w <= 2; ++w)
    for (const char* c : {"acc_y", "acc_z"}) tr.columns.push_back(std::string(c) + "_" + std::to_string(w));
  for (const char* wheel : {"1L", "1R", "2L", "2R"})
    for (const char* c : {"xi_x", "xi_eta", "Fx", "F_eta", "Tgamma"}) tr.columns.push_back(std::string(c) + "_" + wheel);
  std::vector<double> yd(n_states());
  const std::array<std::array<double, 3>, 2> floor = floor_points();
  auto record = [&](double t, const double* y) {
    const Eval E = evaluate(t, y, s, &run);
    rhs_from(E, t, y, yd.data(), s, &run);
    std::vector<double> row;
    row.reserve(tr.columns.size());  // one allocation per sample (the recording was a tenth of a run)
    row.insert(row.end(), {t, rs.s_start + rs.speed.s(t), rs.speed.V(t)});
    for (BodyDof d : {kY, kZ, kRoll, kYaw, kX, kPitch}) row.push_back(y[kQ + d]);
    for (size_t w = 0; w < 2; ++w) {
      const double* q = y + kW0 + 2 * kWheelsetDofs * w;
      // sum Y: the force of the wheelset on the track, +y (left).
      row.insert(row.end(), {q[kWy], q[kWyaw], E.wt[w].u, E.wt[w].psi, -E.contact[w].Fy});
    }
    for (size_t w = 0; w < 2; ++w)
      for (size_t j = 0; j < 2; ++j) {
        const WheelForces& f = E.contact[w].wheel[j];
        // Y (EN 14363): the force of the wheel on the rail, positive outward (towards the field
        // side); f.Y is the rail's force on the wheel in +y (left).
        const double out = (j == 0 ? -1.0 : 1.0) * f.Y;
        row.insert(row.end(), {f.Q, out, f.Q > 0 ? out / f.Q : 0.0, f.N, f.delta, f.lifted ? 1.0 : 0.0});
      }
    for (size_t i = 0; i < 4; ++i)
      row.insert(row.end(), {E.F_lat[i], E.F_long[i], phase_code(s.boxes[i].lateral.branches()[0].mode),
                             phase_code(s.boxes[i].longitudinal.branches()[0].mode)});
    // What an accelerometer on the floor reads (track.hpp): lateral, the point's acceleration in
    // the frame, the frame's unbalanced acceleration there and gravity along the rolled body's
    // lateral axis; vertical, the point's acceleration without g.
    const Running::Frame fr = run.frame(t);
    for (size_t w = 0; w < 2; ++w) {
      const auto a = CarBody::point(yd.data() + kQd, floor[w]);
      row.insert(row.end(), {a[1] + run.a_unbalanced(fr, floor[w][0]) + WagonParams::g * y[kQ + kRoll], a[2]});
    }
    // Per wheel: the creepages weighted by the points' normal forces, the creep forces summed
    // (longitudinal, lateral in the contact plane; the rail on the wheel) and the wear number
    //   T gamma = sum over the points |Fx xi_x + F_eta xi_eta|   (N; the spin's part left out)
    for (size_t w = 0; w < 2; ++w)
      for (size_t j = 0; j < 2; ++j) {
        const WheelForces& f = E.contact[w].wheel[j];
        double N = 0, xi_x = 0, xi_eta = 0, Fx = 0, Fe = 0, Tg = 0;
        for (const auto& pt : f.p) {
          if (!(pt.N > 0)) continue;  // an unloaded point has no creepage
          N += pt.N, xi_x += pt.N * pt.xi_x, xi_eta += pt.N * pt.xi_eta, Fx += pt.Fx, Fe += pt.F_eta;
          Tg += std::abs(pt.Fx * pt.xi_x + pt.F_eta * pt.xi_eta);
        }
        row.insert(row.end(), {N > 0 ? xi_x / N : 0.0, N > 0 ? xi_eta / N : 0.0, Fx, Fe, Tg});
      }
    tr.rows.push_back(std::move(row));
  };
  const std::vector<double> t_out = output_times(0.0, rs.duration, rs.rate);
  tr.rows.reserve(t_out.size());
  integrate(s, &run, std::move(y0), t_out, record, running_tolerances(rs), tr);
  tr.s_end = rs.s_start + rs.speed.s(rs.duration);
  return tr;
}

std::vector<double> FreightWagon::derivative(const RunSettings& rs, const Suspension& s, const std::vector<double>& y,
                                             double t) const {
  if (y.size() != n_states()) throw Error("wagon derivative: state of size " + std::to_string(y.size()) + ", expected " + std::to_string(n_states()));
  const Running run{rs, WheelRailContact(p_.wheelset_mass * WagonParams::g, p_.box_half_track, rs.table, rs.contact)};
  std::vector<double> yd(n_states());
  rhs(t, y.data(), yd.data(), s, &run);
  return yd;
}

Eigen::MatrixXd FreightWagon::jacobian(const RunSettings& rs, const Suspension& s, const std::vector<double>& y, double t) const {
  using Jet = ceres::Jet<double, 1>;
  const size_t n = n_states();
  if (y.size() != n) throw Error("wagon jacobian: state of size " + std::to_string(y.size()) + ", expected " + std::to_string(n));
  const Running run{rs, WheelRailContact(p_.wheelset_mass * WagonParams::g, p_.box_half_track, rs.table, rs.contact)};
  Eigen::MatrixXd J(n, n);
  std::vector<Jet> yj(n), ydj(n);
  for (size_t c = 0; c < n; ++c) {
    for (size_t i = 0; i < n; ++i) yj[i] = Jet(y[i]);
    yj[c].v[0] = 1.0;
    rhs(t, yj.data(), ydj.data(), s, &run);
    for (size_t i = 0; i < n; ++i) J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c)) = ydj[i].v[0];
  }
  if (!J.allFinite()) throw NumericalError("wagon jacobian: not finite (a state outside the contact table?)");
  return J;
}

std::array<std::array<double, 3>, 2> FreightWagon::floor_points() const {
  const Inertia& I = body_.inertia();
  const double y_mid = 0.5 * p_.floor_width - I.com[1], z_floor = p_.floor_height - I.com[2];
  return {{{ws_[0].x, y_mid, z_floor}, {ws_[1].x, y_mid, z_floor}}};
}

std::vector<std::string> FreightWagon::state_names() const {
  std::vector<std::string> names;
  std::vector<std::string> pos(kDofNames, kDofNames + kBodyDofs);
  for (const auto& p : pos) names.push_back(p);
  for (const auto& p : pos) names.push_back("d/dt " + p);
  for (int w = 1; w <= 2; ++w) {
    const std::string ws = "ws" + std::to_string(w);
    names.insert(names.end(), {ws + ".y", ws + ".yaw", "d/dt " + ws + ".y", "d/dt " + ws + ".yaw"});
  }
  if (leaf())
    for (int i = 1; i <= 4; ++i) names.push_back("leaf" + std::to_string(i));
  return names;
}

solve::CvodeOptions FreightWagon::running_tolerances(const RunSettings& rs) const {
  solve::CvodeOptions opt = rs.opt;
  if (!opt.atol_per_state.empty() || rs.velocity_atol_rate <= 0) return opt;
  const std::vector<double> m = state_inertia();  // > 0 exactly at the velocity entries
  opt.atol_per_state.assign(n_states(), opt.atol);
  for (size_t i = 0; i < m.size(); ++i)
    if (m[i] > 0) opt.atol_per_state[i] = opt.atol * rs.velocity_atol_rate;
  return opt;
}

std::vector<double> FreightWagon::state_inertia() const {
  const Inertia& I = body_.inertia();
  std::vector<double> m(n_states(), 0.0);
  const double body[kBodyDofs] = {I.mass, I.mass, I.mass, I.I_roll, I.I_pitch, I.I_yaw};
  for (size_t k = 0; k < kBodyDofs; ++k) m[kQd + k] = body[k];
  for (size_t w = 0; w < 2; ++w) {
    m[kW0 + 2 * kWheelsetDofs * w + kWheelsetDofs + kWy] = ws_[w].mass;
    m[kW0 + 2 * kWheelsetDofs * w + kWheelsetDofs + kWyaw] = ws_[w].I_yaw;
  }
  return m;
}

}  // namespace uicfit::wagon
