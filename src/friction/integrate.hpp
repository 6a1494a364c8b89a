#pragma once
// What the integrated elements share (progressive.hpp, masing.hpp, clearance.hpp): their forces
// are smooth between events, so each advances by classical fourth-order Runge-Kutta steps that
// end on the next event, found by bisection on the values and carried to the parameters' scalar
// by one Newton step.
#include <utility>

#include "friction/scalar.hpp"

namespace uicfit {

// One step of length h of x' = v, v' = a(x, v) from (x, v): the new (x, v).
template <class T, class Accel>
std::pair<T, T> rk4_step(const T& x, const T& v, const T& h, Accel&& a) {
  const T k1x = v, k1v = a(x, v);
  const T k2x = v + T(0.5) * h * k1v, k2v = a(T(x + T(0.5) * h * k1x), k2x);
  const T k3x = v + T(0.5) * h * k2v, k3v = a(T(x + T(0.5) * h * k2x), k3x);
  const T k4x = v + h * k3v, k4v = a(T(x + h * k3x), k4x);
  return {x + h / T(6.0) * (k1x + T(2.0) * k2x + T(2.0) * k3x + k4x), v + h / T(6.0) * (k1v + T(2.0) * k2v + T(2.0) * k3v + k4v)};
}

// s, the first time in (0, h] at which past(t) holds, by bisection to 1e-15 h (past(h) holds).
template <class Past>
double event_bisection(double h, Past&& past) {
  double a = 0, b = h;
  for (int i = 0; i < 200 && b - a > 1e-15 * h; ++i) {
    const double mid = 0.5 * (a + b);
    (past(mid) ? b : a) = mid;
  }
  return b;
}

// The event time tau found on the values as a function of the parameters: one Newton step on the
// event function g (about 0 at tau in value) with its time derivative dg (the implicit function
// theorem; for doubles tau itself).
template <class T>
T newton_event_time(const T& tau, const T& g, const T& dg) {
  return tau - (g - T(value_of(g))) / dg;
}

}  // namespace uicfit
