#pragma once
// Kalker's linear-theory creep coefficients C11, C22, C23 (Kalker's table E.3, as in CONTACT's
// `linrol`): tabulated against g = min(a/b, b/a) from 0.1 to 1 for nu = 0, 0.25, 0.5, separately
// for a <= b and a > b; linear in g between rows, a parabola in 1/C through the three Poisson
// ratios, and the closed-form asymptotes for g < 0.1. (CONTACT's typo C23(0.8, nu = 0.25) = 1.15
// is corrected to 1.25, which restores the monotone trend.)
namespace uicfit::contact {

struct KalkerCoefficients {
  double C11, C22, C23;
};

// a: semi-axis in the rolling direction, b: lateral semi-axis (any unit), nu: Poisson ratio.
KalkerCoefficients kalker(double a, double b, double nu);

}  // namespace uicfit::contact
