#pragma once
// Creep forces of one wheel-rail contact, templated on the scalar.
//   Kalker linear:  Fx = -G a b C11 xi_x,  Fy = -G a b C22 xi_y - G (ab)^{3/2} C23 phi
//   Shen-Hedrick-Elkins: u = |F_lin| / (mu N); F = mu N (u - u^2/3 + u^3/27) for u < 3, mu N
//   beyond; both components scaled by F / |F_lin|.
#include <cmath>
#include <numbers>

#include "contact/kalker.hpp"

namespace uicfit::contact {

template <class T>
struct CreepForce {
  T Fx, Fy;  // N
};

template <class T>
CreepForce<T> kalker_linear(const T& xi_x, const T& xi_y, const T& phi, double G, double a, double b,
                            const KalkerCoefficients& C) {
  const double ab = a * b, ab15 = std::pow(ab, 1.5);
  return {T(-G * ab * C.C11) * xi_x, T(-G * ab * C.C22) * xi_y - T(G * ab15 * C.C23) * phi};
}

template <class T>
CreepForce<T> shen_hedrick_elkins(const CreepForce<T>& lin, const T& mu_N) {
  using std::sqrt;
  const T F = sqrt(lin.Fx * lin.Fx + lin.Fy * lin.Fy);
  if (!(F > T(0))) return lin;
  const T u = F / mu_N;
  const T Fr = u < T(3) ? T(mu_N * (u - u * u / T(3) + u * u * u / T(27))) : mu_N;
  const T eps = Fr / F;
  return {lin.Fx * eps, lin.Fy * eps};
}

// Polach (1999), without spin: with the creep s = |xi| and the coefficient
//   C = sqrt((C11 xi_x/s)^2 + (C22 xi_y/s)^2),  eps = pi G a b C s / (4 Q f),
//   F = (2 Q f / pi) (eps / (1 + eps^2) + arctan eps),  along -xi.
// Small creep: F -> G a b C s (Kalker's linear force); large creep: F -> f Q.
template <class T>
CreepForce<T> polach(const T& xi_x, const T& xi_y, double G, double a, double b, const KalkerCoefficients& C, double Q,
                     double f) {
  using std::atan;
  using std::sqrt;
  const T s = sqrt(xi_x * xi_x + xi_y * xi_y);
  if (!(s > T(0))) return {T(0), T(0)};
  const T cx = C.C11 * xi_x / s, cy = C.C22 * xi_y / s;
  const T Cjj = sqrt(cx * cx + cy * cy);
  const T eps = T(std::numbers::pi * G * a * b / (4 * Q * f)) * Cjj * s;
  const T F = T(2 * Q * f / std::numbers::pi) * (eps / (T(1) + eps * eps) + atan(eps));
  return {-F * xi_x / s, -F * xi_y / s};
}

}  // namespace uicfit::contact
