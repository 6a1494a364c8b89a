#pragma once
// FreightWagon: the seed's composition of CarBody, two Wheelsets, Suspension (four axle boxes),
// Impact (axle-guard stops) and WheelRailContact, read from Parameters, integrated by CVODE with
// a root for every stick/slip switch of every link branch and every stop contact.
//
// State: car body (x, y, z, phi, chi, psi) and rates, each wheelset (y, psi) and rates, and for
// the leaf model one spring force per box. Body z = 0 with the springs unloaded.
//
// At standstill (rig) the wheelsets are held on the track. Running (run), they are free in
// lateral and yaw, carried by WheelRailContact: their height and roll follow the contact table,
// so the box deflections include them and the wheel loads come from the actual box forces. The
// frame follows the track (see track.hpp); every body feels the unbalanced lateral acceleration
// of a curve. The wheelsets' spin is the nominal V / r0 (no spin degree of freedom); a speed ramp
// changes V without longitudinal inertia forces (the wagon is hauled).
#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "solve/cvode.hpp"
#include "wagon/car_body.hpp"
#include "wagon/impact.hpp"
#include "wagon/parameters.hpp"
#include "wagon/suspension.hpp"
#include "wagon/track.hpp"
#include "wagon/wheel_rail_contact.hpp"
#include "wagon/wheelset.hpp"

namespace uicfit::wagon {

struct StaticState {
  double z, roll, pitch;                  // body position at rest (m, rad)
  std::array<double, 4> deflection;       // m, vertical spring compression per box
  std::array<double, 4> box_load;         // N, vertical spring force per box
  std::array<double, 8> wheel_load;       // N, Q per wheel (front left, front right, rear left, rear right...)
};

// The SI unit and meaning of a running trace's column ("Q_1L" -> N, "vertical load of the wheel 1L"),
// for the self-describing outputs (HDF5); an Error for a column it does not know.
struct ColumnInfo {
  std::string unit, description;
};
ColumnInfo trace_column_info(const std::string& column);

struct WagonTrace {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // phases as 0 stick, +1 slip+, -1 slip-
  long steps = 0, events = 0;
  solve::CvodeStats cvode;              // the integrator's work over the whole run
  long stick_slip_events = 0;           // roots that switched a link branch
  long stop_events = 0;                 // roots at an axle-guard stop (contact made or lost)
  // Where a run with stop_at_derailment ended: the wheelset (0 leading) that reached the edge of the
  // contact table, at time t (s), track position s (m) and speed V (m/s); the trace's last row is
  // that instant.
  struct Derailment {
    size_t wheelset;
    double t, s, V;
  };
  std::optional<Derailment> derailment;
  // Where the run ended (state and link sliders), to continue from it.
  std::vector<double> y_end;
  Suspension suspension_end;
  double s_end = 0;  // m, track position of the body's reference point at the end
  size_t column(const std::string& name) const;  // throws Error for an unknown name
  std::vector<double> series(const std::string& name) const;
  std::string csv() const;  // header and rows, shortest round-trip decimals
};

enum class RigDirection { lateral, longitudinal };

struct RunSettings {
  std::shared_ptr<const contact::ContactTable> table;
  ContactSettings contact;
  Track track;
  SpeedProfile speed;
  double duration = 60.0;              // s
  double rate = 100.0;                 // Hz, output samples
  std::array<double, 2> y0{0.0, 0.0};  // m, initial lateral displacement of each wheelset from the track
  std::array<double, 2> psi0{0.0, 0.0};  // rad, initial yaw of each wheelset relative to the track
  double s_start = 20.0;               // m, track position of the car body's reference point at t = 0
  solve::CvodeOptions opt;
  // 1/s: the velocity states' absolute tolerance is opt.atol times this rate, the positions'
  // opt.atol, so that a velocity error held over the period of a 10 Hz oscillation (the top of
  // the frequency band the summaries read) moves a position by about its own atol. With one
  // atol in m and m/s alike (0 here, the setting before issue #17) the error test near every
  // velocity zero crossing was 60 times tighter than the positions need, and the wheelset
  // velocities set the step size.
  double velocity_atol_rate = 2 * std::numbers::pi * 10.0;
  std::function<void(double t, double V)> progress;  // called about every simulated second
  // A wheelset at the edge of the contact table (flange climbing) ends the run as a result
  // (WagonTrace::derailment, the trace up to that instant) instead of an error.
  bool stop_at_derailment = false;
  // Continue from the end of an earlier run (state, sliders, track position) instead of the
  // static equilibrium with the disturbance y0, psi0.
  const WagonTrace* continue_from = nullptr;
};

class FreightWagon {
 public:
  explicit FreightWagon(const Parameters& p);

  const CarBody& body() const { return body_; }
  const Suspension& suspension() const { return susp_; }
  // Lock body coordinates (e.g. roll and yaw for the single-element invariant).
  void lock(BodyDof d) { locked_[d] = true; }

  StaticState static_equilibrium() const;

  // The rig test on the whole wagon: the body is displaced by `displacement` (m) along the
  // direction, held for `hold` s with every slider in its pull-out state, then released.
  WagonTrace rig(RigDirection dir, double displacement, double duration, double rate, double hold,
                 const solve::CvodeOptions& opt) const;

  // The wagon running at speed on the track; outputs (SI) per sample: time, track position,
  // speed, body motion, wheelset lateral (absolute and relative to the track) and yaw, wheel
  // loads Q, lateral forces Y and Y/Q (Y positive pushing the rail outward), the track shift
  // force per wheelset, the link forces and phases, and the carbody accelerations on the floor above
  // each wheelset (lateral as an accelerometer reads it, vertical without g). Throws NumericalError when a wheelset
  // reaches the edge of the contact table (flange climbing).
  WagonTrace run(const RunSettings& rs) const;

  const std::array<Wheelset, 2>& wheelsets() const { return ws_; }
  const WagonParams& params() const { return p_; }

  // The running equations y' = f(t, y) with the links in the phases of s, and their Jacobian
  // df/dy by forward-mode automatic differentiation (one ceres::Jet<double, 1> pass per state).
  std::vector<double> derivative(const RunSettings& rs, const Suspension& s, const std::vector<double>& y, double t) const;
  Eigen::MatrixXd jacobian(const RunSettings& rs, const Suspension& s, const std::vector<double>& y, double t) const;
  // The centred running state on tangent track: the static equilibrium, wheelsets on the centre line.
  std::vector<double> centred_state() const { return rest_state(); }
  // Names of the state's entries ("body.y", "d/dt body.y", "ws1.yaw", "leaf1", ...) and, for each
  // velocity entry, the mass or moment of inertia it carries (kg, kg m^2; 0 for the other entries),
  // so that the kinetic energy of a state is sum m_i v_i^2 / 2.
  std::vector<std::string> state_names() const;
  // The car body's floor on its centre line above each wheelset, from the centre of mass (m): where
  // the trace's carbody accelerations acc_y_w, acc_z_w are taken.
  std::array<std::array<double, 3>, 2> floor_points() const;
  std::vector<double> state_inertia() const;

 private:
  struct Running;  // per-run context: settings and the contact model
  // The right-hand side is templated on the scalar (double, or ceres::Jet<double, 1> for the
  // linearisation); the link phases, the track and the speed are data.
  template <class T>
  struct BoxesT {  // kinematics at the four boxes
    std::array<T, 4> d_lat, d_long, v_lat, v_long, delta, delta_dot, N;
  };
  using Boxes = BoxesT<double>;
  template <class T>
  struct WheelsetTrackT {  // a running wheelset relative to the track
    double s;
    T u, u_dot, psi;
  };
  using WheelsetTrack = WheelsetTrackT<double>;
  template <class T>
  struct EvalT {  // everything the right-hand side and the output need
    BoxesT<T> B;
    std::array<T, 4> F_lat, F_long;          // N, link + stop forces per box (on the wheelset)
    std::array<WheelsetTrackT<T>, 2> wt{};
    std::array<WheelsetForcesT<T>, 2> contact{};
    double V = 0;
  };
  using Eval = EvalT<double>;
  template <class T>
  EvalT<T> evaluate(double t, const T* y, const Suspension& s, const Running* run) const;
  template <class T>
  BoxesT<T> kinematics(double t, const T* y, const Suspension& s, const Running* run,
                       std::array<WheelsetTrackT<T>, 2>* wt) const;
  template <class T>
  void rhs(double t, const T* y, T* yd, const Suspension& s, const Running* run) const;
  // The right-hand side from an evaluation already made (the recorder reuses its own).
  template <class T>
  void rhs_from(const EvalT<T>& E, double t, const T* y, T* yd, const Suspension& s, const Running* run) const;
  size_t n_states() const { return 2 * kBodyDofs + 4 * kWheelsetDofs + (leaf() ? 4 : 0); }
  size_t n_link_roots(const Suspension& s) const;
  size_t n_roots(const Suspension& s, bool running) const { return n_link_roots(s) + 16 + (running ? 4 : 0); }
  // Lateral offset (m) of box i from its wheelset's centre: boxes 0, 2 left, 1, 3 right.
  double box_offset(size_t i) const { return (i % 2 == 0 ? 1.0 : -1.0) * p_.box_half_track; }
  bool leaf() const { return susp_.vertical.model == VerticalModel::leaf; }
  void roots(double t, const double* y, double* g, const Suspension& s, const Running* run) const;
  void root_directions(int* dirs, const Suspension& s, bool running) const;
  // Applies the link switches CVODE reported at a root; returns the index of a fired
  // table-edge root (running), or -1.
  int apply_roots(const std::vector<int>& info, double t, const double* y, Suspension& s, const Running* run) const;
  std::string describe(std::span<const double> y) const;
  // rs.opt with per-state absolute tolerances from rs.velocity_atol_rate.
  solve::CvodeOptions running_tolerances(const RunSettings& rs) const;
  // Runs from state y0 with sliders s; pull_out: first pull the sliders out to y0's deflections.
  WagonTrace run_from(const RunSettings& rs, Suspension s, std::vector<double> y0, bool pull_out) const;
  // The static equilibrium as a state (body z, roll, pitch; the leaf springs' forces).
  std::vector<double> rest_state() const;
  // Every slider pulled out quasi-statically from the relaxed state to the deflections at y.
  void pull_out_links(Suspension& s, const double* y, const Running* run) const;
  // Integrates from y0 at t = 0 through the output times (those <= 0 record y0), switching the
  // links at their roots; `record` is called at every output time.
  void integrate(Suspension& s, const Running* run, std::vector<double> y0, const std::vector<double>& t_out,
                 const std::function<void(double, const double*)>& record, const solve::CvodeOptions& opt,
                 WagonTrace& tr) const;

  WagonParams p_;
  CarBody body_;
  std::array<Wheelset, 2> ws_;
  Suspension susp_;
  Impact impact_;
  WheelRailContact contact_;
  std::array<bool, kBodyDofs> locked_{};
};

}  // namespace uicfit::wagon
