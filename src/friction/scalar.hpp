#pragma once
// Scalar helpers shared by the templated model code. Model code is written once for `double`
// and for automatic-differentiation scalars (ceres::Jet); it never names Ceres: Jets are
// recognised by their value member `.a`, and math functions are called unqualified so that
// argument-dependent lookup picks the Jet overloads.
#include <cmath>
#include <type_traits>

namespace uicfit {

template <class T>
double value_of(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) return static_cast<double>(x);
  else return value_of(x.a);
}

template <class T>
T clamp_scalar(const T& v, const T& lo, const T& hi) {
  if (value_of(v) < value_of(lo)) return lo;
  if (value_of(v) > value_of(hi)) return hi;
  return v;
}

}  // namespace uicfit
