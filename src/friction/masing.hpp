#pragma once
// The distributed-slider link, the `iwan` member of the element family (issue 45): the main spring
// and damper with Iwan's continuum of spring-slider elements in parallel instead of one branch,
// their slip displacements r spread evenly over [r1, r2] about the mean r = T0 / k1,
//
//   F = k x + f + c xdot,   r1 = (T0 / k1) (1 - s),  r2 = (T0 / k1) (1 + s),  0 <= s < 1,
//
// k1 the continuum's stiffness while every element sticks, T0 its force when every one slips, s
// the spread (0: every element slips at once, coulomb's loop; towards 1: slip begins at once and
// the stick stiffness fades over 2 T0 / k1: a rounded loop, as measured UIC links show). The
// continuum's virgin curve (the backbone) is, for u >= 0 and w = r2 - r1,
//
//   g(u) = k1 u                                 u <= r1
//        = k1 (u - (u - r1)^2 / (2 w))          r1 < u < r2
//        = T0                                   u >= r2,        g(-u) = -g(u),
//
// and every other branch follows Masing's rules, exact for Iwan's model with a density that is
// nowhere negative: after a reversal at (u_r, f_r) the force is f_r + 2 g((u - u_r) / 2); a
// branch that reaches the turning point before the one it started from (the loop closes) is wiped
// out and the older branch goes on; the first reversal from the virgin curve rejoins it at -u_r.
//
// The loop of a steady cycle of amplitude A (the loop quantities' closed form):
//   E(A) = 4 k1 / w * integral_{r1}^{min(A, r2)} r (A - r) dr,   K_s(A) = k + g(A) / A.
#include <cmath>
#include <numbers>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/error.hpp"

#include "friction/integrate.hpp"
#include "friction/scalar.hpp"

namespace uicfit {

template <class T>
struct MasingShape {
  T k1, T0, s;  // N/m, N, -
  T r1() const { return T0 / k1 * (T(1.0) - s); }
  T r2() const { return T0 / k1 * (T(1.0) + s); }
  // The virgin curve g(u) (N).
  T virgin(const T& u) const {
    const T a = u < T(0.0) ? T(-u) : u;
    const T lo = r1(), hi = r2();
    T g;
    if (!(value_of(a) > value_of(lo))) g = k1 * a;
    else if (!(value_of(a) < value_of(hi))) g = T0;
    else {
      const T w = hi - lo, d = a - lo;
      g = k1 * (a - d * d / (T(2.0) * w));
    }
    return value_of(u) < 0 ? T(-g) : g;
  }
  // The displacement over which the virgin curve reaches y (0 <= y <= T0): g^-1.
  T virgin_inverse(const T& y) const {
    const T lo = r1(), hi = r2();
    if (!(value_of(y) > value_of(k1 * lo))) return y / k1;
    if (!(value_of(y) < value_of(T0))) return hi;
    using std::sqrt;
    const T w = hi - lo, q = w * w - T(2.0) * w * (y / k1 - lo);
    return lo + w - sqrt(value_of(q) > 0 ? q : T(0.0));
  }
};

// Masing's memory: the reversals still remembered above the virgin curve.
template <class T>
class MasingState {
 public:
  // The relaxed state: the virgin curve from u0.
  MasingState() = default;
  explicit MasingState(const T& u0) : u0_(u0) {}

  T force(const T& u, const MasingShape<T>& g) const {
    if (turns_.empty()) return g.virgin(T(u - u0_));
    const auto& [ur, fr] = turns_.back();
    return fr + T(2.0) * g.virgin(T((u - ur) / 2.0));
  }
  // The state moved from u_old to u_new (a monotone path between them).
  void move(const T& u_old, const T& u_new, const MasingShape<T>& g) {
    const double d = value_of(u_new) - value_of(u_old);
    if (d == 0) return;
    const int dir = d > 0 ? 1 : -1;
    if (dir_ == 0) {  // the first motion from the relaxed state: along the virgin curve
      dir_ = dir;
    } else if (dir != dir_) {
      turns_.push_back({u_old, force(u_old, g)});
      dir_ = dir;
    }
    wipe_out(u_new);
  }
  // A reversal at u (a decay's velocity zero): the motion turns to direction dir.
  void reverse(const T& u, int dir, const MasingShape<T>& g) {
    if (dir == dir_) return;
    turns_.push_back({u, force(u, g)});
    dir_ = dir;
  }
  void wipe_out(const T& u) {
    for (;;) {
      const double x = value_of(u);
      if (turns_.size() >= 2) {
        if (dir_ * (x - value_of(turns_[turns_.size() - 2].first)) >= 0) {
          turns_.resize(turns_.size() - 2);
          continue;
        }
      } else if (turns_.size() == 1) {
        const double ur = value_of(turns_[0].first), o = value_of(u0_);
        if (dir_ * (x - o) >= dir_ * -(ur - o)) {
          turns_.clear();
          continue;
        }
      }
      return;
    }
  }
  int direction() const { return dir_; }
  // Every element sticks: within 2 r1 of the last reversal (1 r1 on the virgin curve).
  bool stuck(const T& u, const MasingShape<T>& g) const {
    if (turns_.empty()) return std::abs(value_of(u) - value_of(u0_)) <= value_of(g.r1());
    return std::abs(value_of(u) - value_of(turns_.back().first)) <= 2 * value_of(g.r1());
  }

 private:
  int dir_ = 0;
  T u0_ = T(0.0);
  std::vector<std::pair<T, T>> turns_;
};

template <class T>
struct DistributedParams {
  T k, k1, T0, s, c;  // N/m, N/m, N, -, N s/m
};

// The decay test: mass m released at rest from x0, the continuum pulled out quasi-statically to it
// from the relaxed state (on its virgin curve), then m xddot + c xdot + k x + f(x) = 0 with f on
// its Masing branch, which is C1 between reversals: classical fourth-order Runge-Kutta at 1/80 of
// the stuck period, each step ending on a velocity zero (found by bisection on the values, one
// Newton step in T carrying its derivatives, as progressive.hpp), where the branch reverses.
template <class T>
class DistributedDecay {
 public:
  struct State {
    T x, v;
  };
  DistributedDecay(const T& m, const DistributedParams<T>& p, const T& x0) : m_(m), p_(p), g_{p.k1, p.T0, p.s} {
    if (!(value_of(m) > 0 && value_of(p.k) >= 0 && value_of(p.k1) > 0 && value_of(p.T0) > 0 && value_of(p.c) >= 0 && value_of(p.s) >= 0 &&
          value_of(p.s) < 1))
      throw NumericalError("rig model (iwan): expected m, k1, T0 > 0, k, c >= 0 and 0 <= s < 1");
    st_ = {x0, T(0.0)};
    mem_.move(T(0.0), x0, g_);  // the pull-out on the virgin curve
    mem_.reverse(x0, value_of(x0) > 0 ? -1 : 1, g_);
    h_ = 2 * std::numbers::pi * std::sqrt(value_of(m) / (value_of(p.k) + value_of(p.k1))) / 80;
  }
  const State& state() const { return st_; }
  T branch() const { return mem_.force(st_.x, g_); }
  bool stuck() const { return mem_.stuck(st_.x, g_); }
  int direction() const { return mem_.direction(); }

  void advance(const T& dt) {
    T left = dt;
    for (int guard = 0; value_of(left) > 0; ++guard) {
      if (guard > 10000000) throw NumericalError("rig model (iwan): no progress");
      const T h = value_of(left) > h_ ? T(h_) : left;
      const State next = step(st_, h);
      if (!(mem_.direction() * value_of(next.v) < 0)) {
        st_ = next;
        left -= h;
        continue;
      }
      const T tau = velocity_zero(value_of(h));
      st_ = step(st_, tau);
      mem_.reverse(st_.x, -mem_.direction(), g_);
      left -= tau;
    }
  }

 private:
  T m_;
  DistributedParams<T> p_;
  MasingShape<T> g_;
  MasingState<T> mem_;
  State st_;
  double h_;

  T accel(const T& x, const T& v) const { return -(p_.k * x + mem_.force(x, g_) + p_.c * v) / m_; }
  State step(const State& S, const T& h) const {
    const auto [x, v] = rk4_step(S.x, S.v, h, [&](const T& q, const T& w) { return accel(q, w); });
    return {x, v};
  }
  T velocity_zero(double h) const {
    const double b = event_bisection(h, [&](double t) { return mem_.direction() * value_of(step(st_, T(t)).v) < 0; });
    if constexpr (std::is_arithmetic_v<T>) {
      return T(b);
    } else {
      const State Q = step(st_, T(b));
      return newton_event_time(T(b), Q.v, accel(Q.x, Q.v));
    }
  }
};

}  // namespace uicfit
