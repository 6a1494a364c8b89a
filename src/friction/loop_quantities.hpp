#pragma once
// The loop quantities the wagon feels, of any element of the family at a displacement amplitude A:
// the steady quasi-static cycle x: 0 -> A (from the virgin state, every branch at f = 0), then
// A -> -A -> A, along which
//   E(A)   = closed integral of (F - c v) dx   (J)     energy dissipated per cycle by the dry friction
//   K_s(A) = (F(A) - F(-A)) / (2 A)            (N/m)   secant stiffness at the turning points
// with F - c v the element's force without its damper (the viscous part adds pi c omega A^2 per
// cycle at a frequency omega, which the rig, not the link, sets). For coulomb, A > r = T0 / k1:
//   E = 4 T0 (A - r),  K_s = k + T0 / A;   A <= r: E = 0, K_s = k + k1,
// and sliders:N sum their branches so (Masing's rule: the stop operators' loops). Templated on
// the scalar so that a design's delta method takes the derivatives by Jets.
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "friction/element.hpp"

namespace uicfit {

template <class T>
struct LoopQuantities {
  T energy;   // J per cycle
  T secant;   // N/m
};

// steps: samples per cycle (the stop operators are exact along the linear pieces; the trapezoid
// of F dx errs only in the pieces where a branch starts to slip, O(1 / steps^2) of E).
template <class T>
LoopQuantities<T> loop_quantities(const Element& e, const T* p, double A, int steps = 4000) {
  const int quarter = steps / 4;
  std::vector<double> x, v;
  for (int i = 0; i <= quarter; ++i) x.push_back(A * std::sin(0.5 * std::numbers::pi * i / quarter));
  for (int i = 1; i <= steps; ++i) x.push_back(A * std::cos(2 * std::numbers::pi * i / steps));
  v.assign(x.size(), 0.0);  // quasi-static: the damper carries nothing
  std::vector<T> F(x.size());
  sample_forced<T>(e, p, x, v, T(0.0), [&](size_t n, const T& f_total, const T&) { F[n] = f_total; });
  const size_t top = static_cast<size_t>(quarter), bottom = top + static_cast<size_t>(steps / 2), end = x.size() - 1;
  T W(0.0);
  for (size_t n = top + 1; n <= end; ++n) W += T(0.5) * (F[n] + F[n - 1]) * (x[n] - x[n - 1]);
  // A -> -A on the lower branch, back on the upper one: clockwise in (x, F), W > 0 the area. A
  // cycle that never slipped encloses nothing: its sum is rounding, of 1e-15 of the stored energy.
  const T secant = (F[end] - F[bottom]) / (2 * A);
  if (std::abs(value_of(W)) < 1e-12 * std::abs(value_of(secant)) * A * A) W = T(0.0);
  return {W, secant};
}

// The loop quantities at each amplitude (m) with their gradients over the element's parameters
// (SI, by Jets), energy per cycle then secant stiffness per amplitude; and the breakout force, the
// force at which the stuck element first slips through (coulomb and progressive: T0; sliders: the
// sum of the limits; two-level: the static T0s), whose gradient is a sum of unit vectors.
struct LoopQuantityRow {
  std::string name, unit;  // "energy per cycle" J, "secant stiffness" N/m, "breakout force" N
  double amplitude = 0;    // m (0 for the breakout force)
  double value = 0;        // SI
  Eigen::VectorXd gradient;
};
std::vector<LoopQuantityRow> loop_quantity_rows(const Element& e, std::span<const double> p, std::span<const double> amplitudes);
LoopQuantityRow breakout_force_row(const Element& e, std::span<const double> p);

}  // namespace uicfit
