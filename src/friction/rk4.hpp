#pragma once
// The classical fourth-order Runge-Kutta step the integrated elements share (progressive.hpp,
// masing.hpp, clearance.hpp): their forces are smooth between the events at which each step ends.
#include <utility>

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

}  // namespace uicfit
