#pragma once
// The link with play, the `clearance` member of the element family (issue 45): coulomb's link
// (main spring k, one spring-slider branch k1, T0) in series with a free travel `gap`, the viscous
// damper c across the whole. With x the outer displacement, y the link's own and b = gap / 2,
//
//   F = G(y) + c xdot,   G(y) = k y + f,   f the branch's stop operator along y (|f| <= T0),
//   |x - y| < b: the play is open and G(y) = 0;  x - y = +b: G(y) >= 0;  x - y = -b: G(y) <= 0.
//
// The link is massless, so y follows x as a play operator of the link's zero-force position: while
// x rises, y rises to where G vanishes (the loaded link springs back through the open play), but
// never below x - b nor above x + b; falling, mirrored. Along a monotone x the link's y is monotone
// too and the branch a stop operator of y, so the state at the samples is exact for any path that
// is monotone between them. G(y(x)) is continuous and piecewise linear in x; its kinks (the play
// closes or opens, the branch slips) are the levels next_level() gives, carrying their derivatives.
//
// A steady cycle of amplitude A > b moves the link through coulomb's cycle of amplitude A - b with
// stretches of zero force between (F dx = G dy wherever the play is closed, 0 where it is open):
//   E(A) = E_coulomb(A - b),   K_s(A) = K_s,coulomb(A - b) (A - b) / A     (A > b; below, 0 and 0).
// gap = 0 is coulomb's link.
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

#include "common/error.hpp"
#include "friction/integrate.hpp"
#include "friction/scalar.hpp"

namespace uicfit {

template <class T>
struct ClearanceParams {
  T k, k1, T0, c, gap;  // N/m, N/m, N, N s/m, m (the whole free travel: b = gap / 2 each side)
};

// The quasi-static series of play and link: the outer displacement x, the link's y, the branch's f.
template <class T>
struct PlayState {
  T x, y, f;  // m, m, N
};

template <class T>
class PlayLink {
 public:
  explicit PlayLink(const ClearanceParams<T>& p) : p_(p), b_(p.gap / T(2.0)) {}

  const ClearanceParams<T>& params() const { return p_; }
  // N, the force through the play and the link, without the damper.
  T force(const PlayState<T>& s) const { return p_.k * s.y + s.f; }

  // The state after x moved monotonically from s.x to x.
  PlayState<T> moved(const PlayState<T>& s, const T& x) const {
    const double d = value_of(x) - value_of(s.x);
    if (d == 0) return {x, s.y, s.f};
    if (d > 0) return up(s, x);
    const PlayState<T> m = up(mirror(s), T(-x));
    return mirror(m);
  }

  // m, the nearest outer displacement beyond s.x in direction dir (+1 / -1) where the force's law
  // changes: the play closes or opens, or the branch starts to slip; +-infinity when none.
  T next_level(const PlayState<T>& s, int dir) const {
    if (dir > 0) return level_up(s);
    if (dir < 0) return T(-level_up(mirror(s)));
    return T(std::numeric_limits<double>::infinity());
  }

  // The start of a forced test mid-cycle at x0, the branch at the fraction phi of its limit: the
  // play closed on the side the link's force pushes (above for G >= 0, below for G <= 0), or, where
  // the link's zero-force position lies inside the play, open with the link resting there. At
  // gap 0 this is coulomb's start whatever the sign.
  PlayState<T> start(const T& x0, const T& phi) const {
    const T f = clamp_scalar(T(phi * p_.T0), T(-p_.T0), p_.T0);
    if (value_of(p_.k * (x0 - b_) + f) >= 0) return {x0, T(x0 - b_), f};
    if (value_of(p_.k * (x0 + b_) + f) <= 0) return {x0, T(x0 + b_), f};
    return {x0, T(-f / p_.k), f};  // k > 0 here
  }

 private:
  ClearanceParams<T> p_;
  T b_;

  static PlayState<T> mirror(const PlayState<T>& s) { return {T(-s.x), T(-s.y), T(-s.f)}; }

  // The link's zero-force position above y, reached along a rising y (stuck with slope k + k1
  // until f = T0, then k); y itself when G(y) >= 0. The tolerance keeps a state that was put at an
  // opening level from finding the same level again.
  T relaxed_up(const PlayState<T>& s) const {
    const T G = force(s);
    if (!(value_of(G) < -1e-12 * value_of(p_.T0))) return s.y;
    const T y_e = s.y + (p_.T0 - s.f) / p_.k1;  // the branch reaches +T0
    if (value_of(p_.k * y_e + p_.T0) >= 0) return s.y - G / (p_.k + p_.k1);
    return T(-p_.T0 / p_.k);  // k > 0 here: the slipping link's spring alone brings G to 0
  }

  PlayState<T> up(const PlayState<T>& s, const T& x) const {
    T y = relaxed_up(s);
    if (value_of(y) > value_of(x + b_)) y = x + b_;
    if (value_of(y) < value_of(x - b_)) y = x - b_;
    return {x, y, clamp_scalar(T(s.f + p_.k1 * (y - s.y)), T(-p_.T0), p_.T0)};
  }

  T level_up(const PlayState<T>& s) const {
    const T &k = p_.k, &k1 = p_.k1, &T0 = p_.T0, &b = b_, &y = s.y, &f = s.f;
    const T G = k * y + f;
    if (value_of(G) < -1e-12 * value_of(T0)) {  // the play closed below: the link springs back, then the play opens
      const T y_e = y + (T0 - f) / k1;          // the branch reaches +T0 (y itself: it slips already)
      if (value_of(f) >= value_of(T0)) return -T0 / k - b;  // the slipping link's spring alone brings G to 0
      return (value_of(k * y_e + T0) > 0 ? T(y - G / (k + k1)) : y_e) - b;
    }
    if (value_of(y) > value_of(s.x - b)) return y + b;  // open (or closed below with no force): it closes above
    if (value_of(f) < value_of(T0)) return y + (T0 - f) / k1 + b;
    return T(std::numeric_limits<double>::infinity());
  }
};

// The decay test: mass m released at rest from x0, the link pulled out quasi-statically to it from
// the relaxed state (y = 0, f = 0, the play centred), then m xddot + c xdot + G(y(x)) = 0. The force
// is piecewise linear in x: classical fourth-order Runge-Kutta at 1/80 of the stuck period, each
// step ending on the next kink or velocity zero (found by bisection on the values, one Newton
// step in T carrying its derivatives).
template <class T>
class ClearanceDecay {
 public:
  struct State {
    T x, v;
  };
  ClearanceDecay(const T& m, const ClearanceParams<T>& p, const T& x0) : m_(m), link_(p) {
    if (!(value_of(m) > 0 && value_of(p.k) >= 0 && value_of(p.k1) > 0 && value_of(p.T0) > 0 && value_of(p.c) >= 0 && value_of(p.gap) >= 0))
      throw NumericalError("rig model (clearance): expected m, k1, T0 > 0 and k, c, gap >= 0");
    st_ = {x0, T(0.0)};
    ps_ = link_.moved({T(0.0), T(0.0), T(0.0)}, x0);
    const double F = value_of(link_.force(ps_));
    dir_ = F > 0 ? -1 : F < 0 ? 1 : 0;  // released inside the play: no force, no motion
    h_ = 2 * std::numbers::pi * std::sqrt(value_of(m) / (value_of(p.k) + value_of(p.k1))) / 80;
  }
  const State& state() const { return st_; }
  T branch() const { return ps_.f; }                  // N
  T link_displacement() const { return ps_.y; }       // m
  int direction() const { return dir_; }
  // The branch slips: at its limit in the direction of motion.
  bool slipping() const { return dir_ != 0 && std::abs(value_of(ps_.f)) >= value_of(link_.params().T0) * (1 - 1e-12) && dir_ * value_of(ps_.f) > 0; }

  void advance(const T& dt) {
    auto past_turn = [&](const State& S) { return dir_ * value_of(S.v) < 0; };
    T left = dt;
    for (int guard = 0; dir_ != 0 && value_of(left) > 0; ++guard) {
      if (guard > 10000000) throw NumericalError("rig model (clearance): no progress");
      const T h = value_of(left) > h_ ? T(h_) : left;
      const State next = step(st_, h);
      const T L = link_.next_level(ps_, dir_);  // m, the kink ahead
      auto past_level = [&](const State& S) { return dir_ * (value_of(S.x) - value_of(L)) > 0; };
      // The first event in the step: a velocity zero, or the kink ahead before it.
      double until = value_of(h);
      bool turns = past_turn(next);
      if (turns) until = event_bisection(until, [&](double t) { return past_turn(step(st_, T(t))); });
      const bool kink = past_level(turns ? step(st_, T(until)) : next);
      if (kink) until = event_bisection(until, [&](double t) { return past_level(step(st_, T(t))); }), turns = false;
      T tau = until == value_of(h) ? h : T(until);
      if constexpr (!std::is_arithmetic_v<T>) {
        // The event's time as a function of the parameters: one Newton step on v = 0 (a reversal)
        // or on x = L (a kink) carries its derivatives, as masing.hpp's reversals. Without them the
        // derivatives drift by 1e-3 after the first reversal and by 3 % once the play has opened
        // (measured against central differences and coulomb's closed form).
        if (turns) {
          const State Q = step(st_, tau);
          tau = newton_event_time(tau, Q.v, accel(Q.x, Q.v));
        } else if (until != value_of(h)) {
          const State Q = step(st_, tau);
          tau = newton_event_time(tau, T(Q.x - L), Q.v);
        }
      }
      st_ = turns || kink ? step(st_, tau) : next;
      ps_ = link_.moved(ps_, st_.x);
      if (turns) dir_ = -dir_;
      left -= tau;
    }
  }

 private:
  T m_;  // kg
  PlayLink<T> link_;
  PlayState<T> ps_;
  State st_;
  int dir_;
  double h_;

  T accel(const T& x, const T& v) const { return -(link_.force(link_.moved(ps_, x)) + link_.params().c * v) / m_; }
  State step(const State& S, const T& h) const {
    const auto [x, v] = rk4_step(S.x, S.v, h, [&](const T& q, const T& w) { return accel(q, w); });
    return {x, v};
  }
};

}  // namespace uicfit
