#pragma once
// The link element with a progressive (parabolic) main spring, the `progressive` member of the
// element family (issue #30), after the seed's Suspension class:
//
//   F = k x (1 + (x / x_p)^2) + f + c xdot,   f = k1 (x - s),   |f| <= T0
//
// Decay test: mass m released at rest from x0, the slider pulled out quasi-statically to it
// (f = clamp(k1 x0, +-T0)). The pieces between stick/slip events are no longer linear, so they
// are integrated: classical fourth-order Runge-Kutta on (x, v) at a fixed step h of 1/80 of the
// stiffest stick period (the local error is O((w h)^5), some 3e-8 of the amplitude per step), each
// step ending on a sample time or an event. Events, as in the closed-form solvers:
//   stick -> slip when |k1 (x - s)| reaches T0 (the root g = sigma k1 (x - s) - T0),
//   slip  -> stick at a velocity zero (g = v), the anchor then s = x - sigma T0 / k1.
// An event inside a step is found by bisection on the step length with the Runge-Kutta step
// itself as the dense output (a smooth function of the step length), on the values alone (plain
// doubles: the same arithmetic as the scalars' value parts, a fraction of its cost); for
// automatic-differentiation scalars one Newton step in T at the root, tau -= g / g', carries the
// event time's derivatives (the implicit function theorem). Checked against CVODE
// (tests/friction/progressive_test.cpp).
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <type_traits>

#include "common/error.hpp"
#include "friction/integrate.hpp"
#include "friction/scalar.hpp"
#include "friction/uic_link.hpp"

namespace uicfit {

template <class T>
struct ProgressiveParams {
  T k;    // N/m, main spring at small deflection
  T k1;   // N/m, series spring of the slider branch
  T T0;   // N, slider limit
  T c;    // N s/m, viscous damper
  T x_p;  // m, progression length: the main spring's force is k x (1 + (x / x_p)^2)
};

template <class T>
class ProgressiveDecay {
 public:
  template <class U>
  struct BasicState {
    U x, v;  // m, m/s
    U s;     // m, the slider's anchor while stuck
    int mode = 0;  // 0 stuck, +1 / -1 slipping with f = +T0 / -T0
  };
  using State = BasicState<T>;

  ProgressiveDecay(const T& m, const ProgressiveParams<T>& p, const T& x0)
      : m_(m), p_(p) {
    if (!(value_of(m) > 0 && value_of(p.k) > 0 && value_of(p.k1) > 0 && value_of(p.T0) > 0 && value_of(p.c) >= 0 && value_of(p.x_p) > 0))
      throw NumericalError("rig model (progressive): expected m, k, k1, T0, x_p > 0 and c >= 0");
    const T f0 = clamp_scalar(T(p.k1 * x0), T(-p.T0), p.T0);
    st_ = {x0, T(0), x0 - f0 / p.k1, 0};
    using std::sqrt;
    const double u = value_of(x0) / value_of(p.x_p);
    const double K = value_of(p.k) * (1 + 3 * u * u) + value_of(p.k1);  // the stiffest stick
    h_ = 2 * std::numbers::pi * std::sqrt(value_of(m) / K) / 80;
  }

  // N, the main spring's force.
  T spring(const T& x) const { return spring(x, p_); }
  // N, the slider branch's force in state S.
  T branch(const State& S) const {
    if (S.mode == 0) return p_.k1 * (S.x - S.s);
    return S.mode > 0 ? p_.T0 : T(-p_.T0);
  }
  const State& state() const { return st_; }

  // Advances the state by dt >= 0 (s), stepping through the events on the way.
  void advance(const T& dt) {
    T left = dt;
    for (int guard = 0; value_of(left) > 0; ++guard) {
      if (guard > 10000000) throw NumericalError("rig model (progressive): no progress");
      const T h = value_of(left) > h_ ? T(h_) : left;
      const State next = step(st_, h, p_, m_);
      if (!crossed(st_, next)) {
        st_ = next;
        left -= h;
        continue;
      }
      const T tau = event_time(st_, value_of(h));
      st_ = step(st_, tau, p_, m_);
      switch_mode(st_);
      left -= tau;
    }
  }

 private:
  T m_;
  ProgressiveParams<T> p_;
  State st_;
  double h_;

  template <class U>
  static U spring(const U& x, const ProgressiveParams<U>& p) {
    const U u = x / p.x_p;
    return p.k * x * (U(1) + u * u);
  }
  template <class U>
  static U accel(const BasicState<U>& S, const U& x, const U& v, const ProgressiveParams<U>& p, const U& m) {
    const U f = S.mode == 0 ? U(p.k1 * (x - S.s)) : (S.mode > 0 ? p.T0 : U(-p.T0));
    return -(spring(x, p) + f + p.c * v) / m;
  }
  // One Runge-Kutta step of length h in S's mode (a slipping anchor follows x).
  template <class U>
  static BasicState<U> step(const BasicState<U>& S, const U& h, const ProgressiveParams<U>& p, const U& m) {
    BasicState<U> out = S;
    std::tie(out.x, out.v) = rk4_step(S.x, S.v, h, [&](const U& x, const U& v) { return accel(S, x, v, p, m); });
    return out;
  }
  // The event function of S's mode at state Q: its sign change marks the event.
  template <class U>
  double g(const State& S, const BasicState<U>& Q) const {
    if (S.mode == 0) {
      const double f = value_of(p_.k1) * (value_of(Q.x) - value_of(S.s));
      return value_of(p_.T0) - std::abs(f);  // > 0 while stuck
    }
    return S.mode * value_of(Q.v);  // > 0 while slipping in the direction of the slip
  }
  bool crossed(const State& S, const State& Q) const { return g(S, Q) < 0; }
  // The event time within (0, h]: bisection on the values, then a Newton step in T.
  T event_time(const State& S, double h) const {
    const BasicState<double> Sd{value_of(S.x), value_of(S.v), value_of(S.s), S.mode};
    const ProgressiveParams<double> pd{value_of(p_.k), value_of(p_.k1), value_of(p_.T0), value_of(p_.c), value_of(p_.x_p)};
    const double md = value_of(m_);
    const double tau_d = event_bisection(h, [&](double t) { return g(S, step(Sd, t, pd, md)) < 0; });
    if constexpr (std::is_arithmetic_v<T>) {
      return T(tau_d);
    } else {
      const State Q = step(S, T(tau_d), p_, m_);
      if (S.mode == 0) {  // g = sigma k1 (x - s) - T0, g' = sigma k1 v
        const double sigma = value_of(Q.x) - value_of(S.s) > 0 ? 1.0 : -1.0;
        return newton_event_time(T(tau_d), T(T(sigma) * p_.k1 * (Q.x - S.s) - p_.T0), T(T(sigma) * p_.k1 * Q.v));
      }
      return newton_event_time(T(tau_d), Q.v, accel(S, Q.x, Q.v, p_, m_));  // g = v, g' = a
    }
  }
  // At an event: stick -> slip in the direction of the branch force, slip -> stick where it is.
  void switch_mode(State& S) const {
    if (S.mode == 0) {
      S.mode = value_of(S.x) - value_of(S.s) > 0 ? 1 : -1;
    } else {
      S.s = S.x - T(S.mode) * p_.T0 / p_.k1;
      S.mode = 0;
    }
  }
};

}  // namespace uicfit
