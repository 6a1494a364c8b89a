#include "contact/hertz.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace uicfit::contact {

namespace {
constexpr double kTheta[] = {10, 20, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90};
constexpr double kM[] = {6.612, 3.778, 2.731, 2.397, 2.136, 1.926, 1.754, 1.611, 1.486, 1.378, 1.284, 1.202, 1.128, 1.061, 1.0};
constexpr double kN[] = {0.319, 0.408, 0.493, 0.530, 0.567, 0.604, 0.641, 0.678, 0.717, 0.759, 0.802, 0.846, 0.893, 0.944, 1.0};
}  // namespace

double hertz_theta_deg(double A, double B) {
  return std::acos(std::min(1.0, std::abs(B - A) / (A + B))) * 180.0 / std::numbers::pi;
}

void hertz_mn(double th, double& m, double& n) {
  if (th < 10.0) throw Error("Hertz: theta below 10 degrees (a very elongated ellipse) is outside the table");
  size_t i = 0;
  while (i + 2 < std::size(kTheta) && th > kTheta[i + 1]) ++i;
  const double w = std::clamp((th - kTheta[i]) / (kTheta[i + 1] - kTheta[i]), 0.0, 1.0);
  m = (1 - w) * kM[i] + w * kM[i + 1];
  n = (1 - w) * kN[i] + w * kN[i + 1];
}

Ellipse hertz_ellipse(double A, double B, double N, double E, double nu) {
  if (!(A > 0 && B > 0 && N >= 0)) throw Error("Hertz: curvatures must be > 0 and the load >= 0");
  double m, n;
  hertz_mn(hertz_theta_deg(A, B), m, n);
  const double k = (1 - nu * nu) / (std::numbers::pi * E);  // per body; two identical bodies
  const double c = std::cbrt(3 * std::numbers::pi * N * 2 * k / (4 * (A + B)));
  // The semi-major axis lies along the direction of the smaller relative curvature.
  return A <= B ? Ellipse{m * c, n * c} : Ellipse{n * c, m * c};
}

}  // namespace uicfit::contact
