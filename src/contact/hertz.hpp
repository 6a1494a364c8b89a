#pragma once
// Hertz contact of two elastic bodies of the same material whose gap near the first touch is
// h = A x^2 + B y^2 (A, B > 0 the relative principal curvatures, 1/m; x the rolling direction).
// The pressure p0 sqrt(1 - (x/a)^2 - (y/b)^2) over the ellipse with semi-axes a >= b (a along the
// smaller curvature) and eccentricity e = sqrt(1 - (b/a)^2) follow from the complete elliptic
// integrals K(e), E(e) (Johnson, Contact Mechanics, section 4.2):
//   B_max / A_min = [E(e) / (1 - e^2) - K(e)] / [K(e) - E(e)]      (solved for e)
//   a^3   = 3 N [K(e) - E(e)] / (2 pi A_min E* e^2),   b = a sqrt(1 - e^2)
//   delta = A_min a^2 e^2 K(e) / [K(e) - E(e)]                      (approach of the bodies)
// with E* = E / (2 (1 - nu^2)). For A = B (sphere on plane) a = b = (3 N R / (4 E*))^(1/3),
// R = 1 / (2A), delta = a^2 / R. So a, b scale with N^(1/3) and delta with N^(2/3):
// N = K delta^(3/2) with K = delta(1 N)^(-3/2).
// The classical form a, b = (m, n) [3 pi N (k1 + k2) / (4 (A + B))]^(1/3) with
// cos(theta) = |B - A| / (A + B), k_i = (1 - nu^2) / (pi E), gives the exact m(theta), n(theta).
namespace uicfit::contact {

struct Ellipse {
  double a, b;  // m, semi-axes (a along the rolling direction, the direction of A)
};

struct HertzSolution {
  double a, b;   // m, semi-axes (a along the direction of A)
  double delta;  // m, normal approach
};

HertzSolution hertz(double A, double B, double N, double E, double nu);
Ellipse hertz_ellipse(double A, double B, double N, double E, double nu);

double hertz_theta_deg(double A, double B);
// m >= 1 >= n at the angle theta (degrees, 0 < theta <= 90), from the exact solution.
void hertz_mn(double theta_deg, double& m, double& n);

// Very elongated ellipses near conformal contact (B -> 0 on a hollow tread) are kept within the
// curvature ratio 131 (theta >= 10 degrees, the classical table's range, where Kalker's tables
// still hold); returns whether B was clamped.
bool clamp_hertz_curvatures(double A, double& B);

}  // namespace uicfit::contact
