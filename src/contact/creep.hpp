#pragma once
// Creep forces and spin moment of one wheel-rail contact, templated on the scalar.
//   Kalker linear:  Fx = -G a b C11 xi_x,
//                   Fy = -G a b C22 xi_y - G (ab)^{3/2} C23 phi,
//                   Mz =  G (ab)^{3/2} C23 xi_y - G (ab)^2 C33 phi    (about the contact normal)
//   Shen-Hedrick-Elkins: u = |F_lin| / (mu N); F = mu N (u - u^2/3 + u^3/27) for u < 3, mu N
//   beyond; both components scaled by F / |F_lin|, and the spin moment by the same factor (the
//   usual treatment: it has no saturation law of its own).
//   Polach: below, with spin; the spin moment is Kalker's, scaled by |F_Polach| / |F_lin|.
#include <cmath>
#include <numbers>

#include "contact/kalker.hpp"
#include "friction/scalar.hpp"

namespace uicfit::contact {

template <class T>
struct CreepForce {
  T Fx, Fy;  // N
  T Mz;      // N m, spin moment about the contact normal
};

template <class T>
CreepForce<T> kalker_linear(const T& xi_x, const T& xi_y, const T& phi, double G, const T& a, const T& b,
                            const KalkerT<T>& C) {
  using std::sqrt;
  const T ab = a * b, ab15 = ab * sqrt(ab);
  return {-G * ab * C.C11 * xi_x, -G * ab * C.C22 * xi_y - G * ab15 * C.C23 * phi,
          G * ab15 * C.C23 * xi_y - G * ab * ab * C.C33 * phi};
}

template <class T>
CreepForce<T> shen_hedrick_elkins(const CreepForce<T>& lin, const T& mu_N) {
  using std::sqrt;
  const T F = sqrt(lin.Fx * lin.Fx + lin.Fy * lin.Fy);
  if (!(value_of(F) > 0)) return lin;
  const T u = F / mu_N;
  const T Fr = value_of(u) < 3 ? T(mu_N * (u - u * u / 3.0 + u * u * u / 27.0)) : mu_N;
  const T eps = Fr / F;
  return {lin.Fx * eps, lin.Fy * eps, lin.Mz * eps};
}

// Polach (1999), with his spin term. Creepages xi_x, xi_y (-), spin phi (1/m), semi-axes a
// (rolling direction), b (m), normal load Q (N), friction coefficient f:
//   s = |xi|,  xi_yc = xi_y + phi a  where that is larger in magnitude than xi_y,
//   s_c = sqrt(xi_x^2 + xi_yc^2),  C = sqrt((C11 xi_x/s)^2 + (C22 xi_y/s)^2),
//   eps = pi G a b C s_c / (4 Q f),  mu = (2 f / pi) (eps / (1 + eps^2) + arctan eps),
//   spin: K_S = 1 + 6.3 (1 - e^{-a/b}),  eps_S = 8 b sqrt(ab) G C23 |xi_yc| / (3 K_S Q f),
//         d = (eps_S^2 - 1) / (eps_S^2 + 1),
//         F_yS = (9/16) a f K_S [eps_S (-d^3/3 + d^2/2 - 1/6) + (1/3) (1 - d^2)^{3/2}],
//   Fx = -Q mu xi_x / s_c,  Fy = -Q (mu xi_y + F_yS phi) / s_c.
// Small creep: Kalker's linear forces (the spin part -G (ab)^{3/2} C23 phi when xi_x = 0);
// large creep: |F| -> f Q.
template <class T>
CreepForce<T> polach(const T& xi_x, const T& xi_y, const T& phi, double G, const T& a, const T& b,
                     const KalkerT<T>& C, const T& Q, double f) {
  using std::abs;
  using std::atan;
  using std::exp;
  using std::sqrt;
  const T s = sqrt(xi_x * xi_x + xi_y * xi_y);
  const T with_spin = xi_y + phi * a;
  const T xi_yc = value_of(abs(with_spin)) > value_of(abs(xi_y)) ? with_spin : xi_y;
  const T s_c = sqrt(xi_x * xi_x + xi_yc * xi_yc);
  if (!(value_of(s_c) > 0)) return {T(0.0), T(0.0), T(0.0)};
  T Cjj = C.C22;
  if (value_of(s) > 0) {
    const T cx = C.C11 * xi_x / s, cy = C.C22 * xi_y / s;
    Cjj = sqrt(cx * cx + cy * cy);
  }
  const T eps = std::numbers::pi * G * a * b / (4.0 * Q * f) * Cjj * s_c;
  const T mu = (2 * f / std::numbers::pi) * (eps / (1.0 + eps * eps) + atan(eps));
  const T K_S = 1.0 + 6.3 * (1.0 - exp(-a / b));
  const T eS = 8.0 * b * sqrt(a * b) * G * C.C23 / (3.0 * K_S * Q * f) * abs(xi_yc);
  const T d = (eS * eS - 1.0) / (eS * eS + 1.0);
  const T one_d2 = 1.0 - d * d;
  const T F_yS = (9.0 / 16.0 * f) * a * K_S * (eS * (-d * d * d / 3.0 + d * d / 2.0 - 1.0 / 6.0) + one_d2 * sqrt(one_d2) / 3.0);
  const T Fx = -Q * mu * xi_x / s_c, Fy = -Q * (mu * xi_y + F_yS * phi) / s_c;
  const CreepForce<T> lin = kalker_linear(xi_x, xi_y, phi, G, a, b, C);
  const T F_lin = sqrt(lin.Fx * lin.Fx + lin.Fy * lin.Fy);
  const T ratio = value_of(F_lin) > 0 ? T(sqrt(Fx * Fx + Fy * Fy) / F_lin) : T(1.0);
  return {Fx, Fy, lin.Mz * ratio};
}

}  // namespace uicfit::contact
