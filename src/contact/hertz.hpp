#pragma once
// Hertz contact ellipse from the relative principal curvatures A, B (1/m) and the normal load
// N (N): cos(theta) = |B - A| / (A + B), m and n from the table against theta (linear between
// entries), and
//   a, b = (m, n) [3 pi N (k1 + k2) / (4 (A + B))]^(1/3),   k_i = (1 - nu_i^2) / (pi E_i).
// For A = B (sphere on plane, m = n = 1) this is a = (3 N R (1 - nu^2) / (2 E))^(1/3) with
// R = 1 / (2A) for identical materials.
namespace uicfit::contact {

struct Ellipse {
  double a, b;  // m, semi-axes (a along the direction of the smaller curvature sum term)
};

double hertz_theta_deg(double A, double B);
void hertz_mn(double theta_deg, double& m, double& n);
Ellipse hertz_ellipse(double A, double B, double N, double E, double nu);

}  // namespace uicfit::contact
