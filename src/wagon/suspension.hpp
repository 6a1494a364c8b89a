#pragma once
// Suspension at the four axle boxes: a vertical spring (linear, two-stage parabolic, or leaf
// with Fancher-type friction hysteresis) and, laterally and longitudinally, the UIC link
// element of the rig model (main spring k, damper c, and one or more slider branches k1, T0 in
// parallel: one laterally, optionally several longitudinally after Piotrowski).
//
// Vertical, for compression delta (m) and its rate:
//   linear:    F = k delta + c deltadot
//   parabolic: F = k delta (delta <= knee), k knee + k2 (delta - knee) beyond, + c deltadot
//   leaf:      F = F_L + c deltadot, dF_L/dt = |deltadot| (F_env - F_L) / beta,
//              F_env = k_env delta +/- F_c (loading / unloading): the force approaches the
//              upper or lower envelope over a deflection of about beta (Fancher).
// Links, for relative displacement d of car body and axle box:
//   F = k d + sum_b f_b + c ddot,  branch b: stick f_b = k1_b (d - s_b), slip f_b = +/-T0_b;
//   load dependent: T0_b = T0_b,nom (mu N / T0_nom) and k = N / pendulum_length.
// With a play (element clearance, friction/clearance.hpp) of free travel gap = 2 b in series with
// the spring and the one branch, they see the link's own displacement y instead of d: y = d - b
// while the play is closed above (G(y) = k y + sum f_b >= 0), d + b closed below (G <= 0), and
// fixed where G(y) = 0 while it is open; the damper acts on d.
#include <array>
#include <cmath>
#include <vector>

#include "friction/clearance.hpp"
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
  // Templated on the scalar (double, or a Jet for the linearisation); the phases are data.
  template <class T>
  T k(const T& N) const {
    return set_.load_dependent ? N / set_.pendulum_length : T(set_.main.k);
  }
  template <class T>
  T T0(const Branch& b, const T& N) const {
    return set_.load_dependent ? b.T0_nominal * set_.mu * N / set_.main.T0 : T(b.T0_nominal);
  }
  template <class T>
  T branch_force(const Branch& b, const T& d, const T& N) const {
    if (b.mode == Phase::stick) return b.k1 * (d - b.s);
    return b.mode == Phase::slip_pos ? T0(b, N) : -T0(b, N);
  }
  // N, the main spring: k d, or k d (1 + (d / x_p)^2) for the progressive element.
  template <class T>
  T spring(const T& d, const T& N) const {
    if (!std::isfinite(set_.x_p)) return k(N) * d;
    const T u = d / set_.x_p;
    return k(N) * d * (T(1.0) + u * u);
  }
  // N, the force at which a stuck branch breaks away: T0, or the static breakout of two-level.
  template <class T>
  T breakout(const Branch& b, const T& N) const {
    return set_.breakaway * T0(b, N);
  }
  // m, the displacement the spring and the branches see: d, or d -+ b behind a closed play, or the
  // link's rest while it is open.
  template <class T>
  T link_displacement(const T& d) const {
    switch (play_) {
      case Play::none: return d;
      case Play::above: return d - b();
      case Play::below: return d + b();
      case Play::open: return T(y_open_);
    }
    return d;
  }
  // N, the spring's and the branches' force at the link's own displacement y.
  template <class T>
  T elastic(const T& y, const T& N) const {
    T G = spring(y, N);
    for (const auto& b : branches_) G += branch_force(b, y, N);
    return G;
  }
  template <class T>
  T force(const T& d, const T& ddot, const T& N) const {
    return elastic(link_displacement(d), N) + set_.main.c * ddot;
  }
  // Slider state of a quasi-static pull-out from the relaxed state to d.
  void pull_out(double d, double N);
  // Every branch sticking at d with branch force phi T0 (|phi| <= 1).
  void start_at(double d, double phi, double N);
  // Stop operator: the branches follow a prescribed displacement step to d,
  // f <- clamp(f + k1 (d - d_prev), -T0, T0); two-level: a stuck branch breaks away beyond its
  // breakout and slides at T0 while the displacement keeps its direction.
  void follow(double d, double N);
  // Roots: two per branch (stick: f - breakout rising, f + breakout falling; slip: ddot), then two
  // for a play (open: d - y - b rising, d - y + b falling; closed: G falling through 0 above,
  // rising below): n_roots() in all.
  void roots(double d, double ddot, double N, double* g) const;
  void root_directions(int* dirs) const;
  size_t n_roots() const { return 2 * branches_.size() + (has_play() ? 2 : 0); }
  // Applies the root that fired for branch b (which: 0 or 1); b = branches().size(): the play's.
  void switch_mode(size_t b, int which, double d, double N);
  bool has_play() const { return set_.gap > 0; }
  std::vector<Branch>& branches() { return branches_; }
  const std::vector<Branch>& branches() const { return branches_; }
  double c() const { return set_.main.c; }

 private:
  enum class Play { none, open, above, below };
  LinkSet set_;
  std::vector<Branch> branches_;
  Play play_ = Play::none;
  double y_open_ = 0;  // m, the link's displacement while the play is open
  double d_last_ = 0;  // m, follow's previous displacement
  double b() const { return set_.gap / 2; }
  // The play's state and the branch's after d moved monotonically from d_last_ to d (follow).
  void follow_play(double d, double N);
  PlayLink<double> play_link(double N) const;
  void set_play(const PlayState<double>& s);
};

struct VerticalSpring {
  VerticalModel model;
  double k, c, k2, knee, k_env, F_c, beta;
  // Elastic force for the memory-free models; for leaf the force comes from the state F_L.
  template <class T>
  T elastic(const T& delta) const {
    switch (model) {
      case VerticalModel::linear: return k * delta;
      case VerticalModel::parabolic: return value_of(delta) <= knee ? k * delta : k * knee + k2 * (delta - knee);
      case VerticalModel::leaf: return loading_curve(delta);
    }
    return T(0.0);
  }
  template <class T>
  T leaf_rate(const T& delta, const T& deltadot, const T& F_L) const {
    // |deltadot|: on either side the force moves towards its envelope (a plain deltadot raised
    // the force while unloading).
    const bool loading = value_of(deltadot) > 0;
    const T env = k_env * delta + (loading ? F_c : -F_c);
    return (loading ? deltadot : -deltadot) * (env - F_L) / beta;
  }
  // Force on the loading curve from the unloaded state (static equilibrium, monotone loading).
  // Leaf: monotone loading from F = 0 at delta = 0 solves dF/ddelta = (k_env delta + F_c - F)/beta:
  //   F = k_env delta + F_c - k_env beta + (k_env beta - F_c) e^{-delta/beta}.
  template <class T>
  T loading_curve(const T& delta) const {
    using std::exp;
    if (model != VerticalModel::leaf) return elastic(delta);
    return k_env * delta + F_c - k_env * beta + (k_env * beta - F_c) * exp(-delta / beta);
  }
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
