#pragma once
// The UIC double-link element (seed ch. 8): a main spring k in parallel with a spring k1 in
// series with a Coulomb slider of limit T0, plus a viscous damper c.
//
//   F = k x + f + c xdot,        f = k1 (x - s),   |f| <= T0
//   sdot = 0                      if |f| < T0, or |f| = T0 and f xdot <= 0   (stick)
//   sdot = xdot                   if |f| = T0 and f xdot > 0                 (slip)
//
// Equivalently f = k1 S_r[x] with the stop operator S_r, r = T0/k1, whose exact discrete form
// for a displacement path sampled at x_n is
//   f_{n+1} = clamp(f_n + k1 (x_{n+1} - x_n), -T0, T0).
// Static and kinetic friction are the same here (the seed's assumption); the slip law is kept
// in one function so that a static peak can be added without touching callers.
#include <array>
#include <span>

#include "common/param_spec.hpp"
#include "friction/scalar.hpp"

namespace uicfit {

template <class T>
struct LinkParams {
  T k;   // N/m, main (pendulum) spring, the slip stiffness
  T k1;  // N/m, series spring of the slider branch; stick stiffness is k + k1
  T T0;  // N, slider limit (breakout force)
  T c;   // N s/m, viscous damper in parallel
};

inline constexpr ParamSpec kLinkSpecs[] = {
    {"k", "N/m", "main (pendulum) spring stiffness, the slip stiffness", 2.0e5, 0.0, 1e9, true},
    {"k1", "N/m", "series spring of the slider branch (stick stiffness is k + k1)", 2.0e6, 0.0, 1e10, true},
    {"T0", "N", "slider limit (breakout force of the dry friction)", 3000.0, 0.0, 1e7, true},
    {"c", "N s/m", "viscous damping in parallel", 0.0, 0.0, 1e7},
};
inline constexpr std::array<const char*, 4> kLinkNames = {"k", "k1", "T0", "c"};

enum class Phase { stick, slip_pos, slip_neg };
inline const char* to_string(Phase p) {
  return p == Phase::stick ? "stick" : (p == Phase::slip_pos ? "slip+" : "slip-");
}

template <class T>
struct UicLink {
  LinkParams<T> p;

  // Stop-operator update of the branch force for a displacement increment dx.
  T update_branch_force(const T& f, const T& dx) const {
    return clamp_scalar(T(f + p.k1 * dx), T(-p.T0), p.T0);
  }
  // Branch force after a quasi-static pull-out from the relaxed state to x.
  T pulled_out_branch_force(const T& x) const { return clamp_scalar(T(p.k1 * x), T(-p.T0), p.T0); }
  // Total restoring force on the mass.
  T force(const T& x, const T& v, const T& f) const { return p.k * x + f + p.c * v; }

  // Branch forces along a sampled path (forced experiment), starting from f_init at x[0].
  template <class Out>
  void branch_forces(std::span<const double> x, const T& f_init, Out&& out) const {
    T f = clamp_scalar(f_init, T(-p.T0), p.T0);
    out(0, f);
    for (size_t n = 1; n < x.size(); ++n) {
      f = update_branch_force(f, T(x[n] - x[n - 1]));
      out(n, f);
    }
  }
};

}  // namespace uicfit
