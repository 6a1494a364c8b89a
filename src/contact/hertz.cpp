#include "contact/hertz.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace uicfit::contact {

namespace {
constexpr double kPi = std::numbers::pi;

// [E/(1 - e^2) - K] / [K - E] against the modulus e: 1 at e = 0, rising to infinity at e = 1.
double curvature_ratio(double e) {
  const double K = std::comp_ellint_1(e), E = std::comp_ellint_2(e);
  return (E / (1 - e * e) - K) / (K - E);
}

// The modulus e whose ellipse has curvature ratio rho >= 1: bisection on the complementary
// modulus k' = b/a in log scale (rho spans many decades as k' -> 0).
double eccentricity(double rho) {
  double lo = std::log(1e-12), hi = 0.0;  // log k'
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi), kp = std::exp(mid);
    const double e = std::sqrt(std::max(0.0, 1 - kp * kp));
    (curvature_ratio(e) > rho ? lo : hi) = mid;
  }
  const double kp = std::exp(0.5 * (lo + hi));
  return std::sqrt(1 - kp * kp);
}
}  // namespace

HertzSolution hertz(double A, double B, double N, double E, double nu) {
  if (!(A > 0 && B > 0 && N >= 0 && E > 0)) throw Error("Hertz: curvatures must be > 0, the load >= 0 and E > 0");
  const double Es = E / (2 * (1 - nu * nu));  // Pa, contact modulus of two equal bodies
  const double Amin = std::min(A, B), rho = std::max(A, B) / Amin;
  double a, b, delta;
  if (rho - 1 < 1e-9) {  // circular: the limits e -> 0 of the formulas
    a = b = std::cbrt(3 * N / (8 * Amin * Es));
    delta = 2 * Amin * a * a;
  } else {
    const double e = eccentricity(rho), K = std::comp_ellint_1(e), Ek = std::comp_ellint_2(e);
    a = std::cbrt(3 * N * (K - Ek) / (2 * kPi * Amin * Es * e * e));
    b = a * std::sqrt(1 - e * e);
    delta = Amin * a * a * e * e * K / (K - Ek);
  }
  // The semi-major axis lies along the direction of the smaller relative curvature.
  return A <= B ? HertzSolution{a, b, delta} : HertzSolution{b, a, delta};
}

Ellipse hertz_ellipse(double A, double B, double N, double E, double nu) {
  const auto h = hertz(A, B, N, E, nu);
  return {h.a, h.b};
}

double hertz_theta_deg(double A, double B) {
  return std::acos(std::min(1.0, std::abs(B - A) / (A + B))) * 180.0 / kPi;
}

void hertz_mn(double th, double& m, double& n) {
  if (!(th > 0 && th <= 90)) throw Error("Hertz: theta must lie in (0, 90] degrees");
  // Any pair with the ratio (1 + cos theta) / (1 - cos theta), a unit load and E* = 1/pi.
  const double c = std::cos(th * kPi / 180), A = 1 - c, B = 1 + c;
  const double nu = 0.0, E = 2.0 / kPi;  // E* = E / 2 = 1/pi, so k1 + k2 = 1 / (pi E*) = 1
  const auto h = hertz(A, B, 1.0, E, nu);
  const double scale = std::cbrt(3 * kPi * 1.0 * 1.0 / (4 * (A + B)));
  m = h.a / scale, n = h.b / scale;
}

bool clamp_hertz_curvatures(double A, double& B) {
  const double lim = 131.0;
  const double lo = A / lim, hi = A * lim;
  if (B >= lo && B <= hi) return false;
  B = std::clamp(B, lo, hi);
  return true;
}

}  // namespace uicfit::contact
