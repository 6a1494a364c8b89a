#pragma once
// FreightWagon: the seed's composition of CarBody, two Wheelsets, Suspension (four axle boxes),
// Impact (axle-guard stops) and WheelRailContact, read from Parameters, integrated by CVODE with
// a root for every stick/slip switch of every link branch and every stop contact.
//
// State: car body (x, y, z, phi, chi, psi) and rates, each wheelset (y, psi) and rates, and for
// the leaf model one spring force per box. Body z = 0 with the springs unloaded.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "solve/cvode.hpp"
#include "wagon/car_body.hpp"
#include "wagon/impact.hpp"
#include "wagon/parameters.hpp"
#include "wagon/suspension.hpp"
#include "wagon/wheel_rail_contact.hpp"
#include "wagon/wheelset.hpp"

namespace uicfit::wagon {

struct StaticState {
  double z, roll, pitch;                  // body position at rest (m, rad)
  std::array<double, 4> deflection;       // m, vertical spring compression per box
  std::array<double, 4> box_load;         // N, vertical spring force per box
  std::array<double, 8> wheel_load;       // N, Q per wheel (front left, front right, rear left, rear right...)
};

struct WagonTrace {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // phases as 0 stick, +1 slip+, -1 slip-
  long steps = 0, events = 0;
};

enum class RigDirection { lateral, longitudinal };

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

 private:
  struct Boxes {  // kinematics at the four boxes
    std::array<double, 4> d_lat, d_long, v_lat, v_long, delta, delta_dot, N;
  };
  Boxes kinematics(const double* y, const Suspension& s) const;
  void rhs(const double* y, double* yd, const Suspension& s) const;
  size_t n_states() const { return 2 * kBodyDofs + 4 * kWheelsetDofs + (leaf() ? 4 : 0); }
  size_t n_link_roots(const Suspension& s) const;
  bool leaf() const { return susp_.vertical.model == VerticalModel::leaf; }
  void roots(const double* y, double* g, const Suspension& s) const;
  void root_directions(int* dirs, const Suspension& s) const;
  std::string describe(std::span<const double> y) const;

  WagonParams p_;
  CarBody body_;
  std::array<Wheelset, 2> ws_;
  Suspension susp_;
  Impact impact_;
  WheelRailContact contact_;
  std::array<bool, kBodyDofs> locked_{};
};

}  // namespace uicfit::wagon
