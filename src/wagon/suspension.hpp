#pragma once
// Suspension at the four axle boxes: a vertical spring (linear, two-stage parabolic, or leaf
// with Fancher-type friction hysteresis) and, laterally and longitudinally, the UIC link
// element of the rig model (main spring k, damper c, and one or more slider branches k1, T0 in
// parallel: one laterally, optionally several longitudinally after Piotrowski).
//
// Vertical, for compression delta (m) and its rate:
//   linear:    F = k delta + c deltadot
//   parabolic: F = k delta (delta <= knee), k knee + k2 (delta - knee) beyond, + c deltadot
//   leaf:      F = F_L + c deltadot, dF_L/dt = deltadot (F_env - F_L) / beta,
//              F_env = k_env delta +/- F_c (loading / unloading): the force approaches the
//              upper or lower envelope over a deflection of about beta (Fancher).
// Links, for relative displacement d of car body and axle box:
//   F = k d + sum_b f_b + c ddot,  branch b: stick f_b = k1_b (d - s_b), slip f_b = +/-T0_b;
//   load dependent: T0_b = T0_b,nom (mu N / T0_nom) and k = N / pendulum_length.
#include <array>
#include <vector>

#include "friction/uic_link.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::wagon {

struct Branch {
  double k1, T0_nominal;
  Phase mode = Phase::stick;
  double s = 0;  // m, slider anchor while sticking
};

class LinkElement {
 public:
  LinkElement() = default;
  explicit LinkElement(const LinkSet& set);
  double k(double N) const { return set_.load_dependent ? N / set_.pendulum_length : set_.main.k; }
  double T0(const Branch& b, double N) const {
    return set_.load_dependent ? b.T0_nominal * set_.mu * N / set_.main.T0 : b.T0_nominal;
  }
  double branch_force(const Branch& b, double d, double N) const {
    if (b.mode == Phase::stick) return b.k1 * (d - b.s);
    return b.mode == Phase::slip_pos ? T0(b, N) : -T0(b, N);
  }
  double force(double d, double ddot, double N) const;
  // Slider state of a quasi-static pull-out from the relaxed state to d.
  void pull_out(double d, double N);
  // Every branch sticking at d with branch force phi T0 (|phi| <= 1).
  void start_at(double d, double phi, double N);
  // Stop operator: the branches follow a prescribed displacement step to d,
  // f <- clamp(f + k1 (d - d_prev), -T0, T0).
  void follow(double d, double N);
  // Roots: two per branch (stick: f - T0 rising, f + T0 falling; slip: ddot).
  void roots(double d, double ddot, double N, double* g) const;
  void root_directions(int* dirs) const;
  // Applies the root that fired for branch b (which: 0 or 1).
  void switch_mode(size_t b, int which, double d, double N);
  std::vector<Branch>& branches() { return branches_; }
  const std::vector<Branch>& branches() const { return branches_; }
  double c() const { return set_.main.c; }

 private:
  LinkSet set_;
  std::vector<Branch> branches_;
};

struct VerticalSpring {
  VerticalModel model;
  double k, c, k2, knee, k_env, F_c, beta;
  // Elastic force for the memory-free models; for leaf the force comes from the state F_L.
  double elastic(double delta) const;
  double leaf_rate(double delta, double deltadot, double F_L) const;
  // Force on the loading curve from the unloaded state (static equilibrium, monotone loading).
  double loading_curve(double delta) const;
  double loading_slope(double delta) const;
};

struct AxleBox {
  std::array<double, 3> r;  // m, from the car body centre of mass
  size_t wheelset;          // 0 front, 1 rear
  LinkElement lateral, longitudinal;
};

struct Suspension {
  VerticalSpring vertical;
  std::array<AxleBox, 4> boxes;
};

}  // namespace uicfit::wagon
