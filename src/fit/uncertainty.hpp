#pragma once
// Uncertainty and identifiability from the Jacobian at the optimum.
//
//   Cov(theta) = s^2 (J^T J)^+,   s^2 = |r|^2 / (N - rank)
//
// with the pseudo-inverse taken on the numerically non-zero singular values of J (columns of
// fixed parameters removed). A parameter with a component in the null space of J is not
// identifiable; a linear combination with gradient g is identifiable when g is orthogonal to
// that null space, and its variance is g^T Cov g.
#include <Eigen/Dense>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fit/result.hpp"

namespace uicfit::fit {

struct Uncertainty {
  std::vector<double> std_error;  // per column (SI); NaN when not identifiable or fixed
  std::vector<bool> identifiable;
  Eigen::MatrixXd correlation;    // per column
  Eigen::MatrixXd covariance;     // SI
  int rank = 0;
  double residual_variance = 0;   // s^2 (residuals in noise sigmas)
  std::vector<Combination> combinations;  // of the four link parameters
  // The parameters' null space in the free columns' scaled coordinates (free_columns: which
  // columns are free), for functions of the parameters beyond the named combinations.
  Eigen::MatrixXd null_space;
  std::vector<long> free_columns;
  std::vector<double> scales;
  // The standard error of a function with SI gradient g over the columns (zero beyond g's
  // size), or none when g has a component in the null space (the function is not identified).
  std::optional<double> function_se(const Eigen::VectorXd& g) const;
};

// psi_prime, psi_sq (per residual, both or neither): the sandwich A^+ B A^+ of an M-estimate
// with A = J^T diag(psi') J and B = J^T diag(psi^2) J N / (N - rank), in place of s^2 (J^T J)^+.
Uncertainty analyse_uncertainty(const Eigen::MatrixXd& J_scaled, const Eigen::VectorXd& residuals,
                                const std::vector<double>& scales, const std::vector<bool>& fixed,
                                const std::vector<double>& values, const std::vector<double>* psi_prime = nullptr,
                                const std::vector<double>* psi_sq = nullptr);

// Standard errors that hold when the residuals are correlated (model error, issue 45): the
// sandwich with a Newey-West middle,
//   Cov = A^+ Omega A^+ N / (N - rank),  A = J^T J,  Omega = sum_l w_l sum_t g_t g_{t-l}^T,  g_t = J_t^T r_t,
// Bartlett weights w_l = 1 - |l| / (L + 1), lags only within one test's rows (rows_per_test), and
// each test's bandwidth L by Andrews' (1991) AR(1) plug-in for the Bartlett kernel,
//   L = ceil(1.1447 (alpha n)^(1/3)),  alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2),
// rho the residuals' lag-1 autocorrelation (0 to 0.999), at most n / 4; bandwidth receives L per
// test. For white residuals (rho ~ 0, L ~ 0) it is White's sandwich, near s^2 (J^T J)^+.
Uncertainty hac_uncertainty(const Eigen::MatrixXd& J_scaled, const Eigen::VectorXd& residuals, const std::vector<double>& scales,
                            const std::vector<bool>& fixed, const std::vector<double>& values, const std::vector<size_t>& rows_per_test,
                            std::vector<size_t>& bandwidth);
size_t newey_west_bandwidth(std::span<const double> residuals);

// The same for a planned test (design/): the noise known, so s^2 = 1 with the residuals in noise
// sigmas, and no residuals needed; J_scaled may be any factor R with R^T R the information.
Uncertainty predicted_uncertainty(const Eigen::MatrixXd& J_scaled, const std::vector<double>& scales, const std::vector<bool>& fixed,
                                  const std::vector<double>& values);

// Residual checks for systematic misfit.
// - Over the whole record: Wald-Wolfowitz runs test on the signs (white: z ~ N(0,1), a missed
//   feature leaves long runs, z << 0) and the lag-1 autocorrelation.
// - In the active window (where the link slips, so where the friction model is exercised; a
//   long stick tail would dilute any misfit): the residuals are cut into blocks of `block`
//   samples; for white residuals of standard deviation s the block means m_j satisfy
//   sum (m_j sqrt(block) / s)^2 ~ chi^2_K. Its Wilson-Hilferty normal score z_lf measures
//   excess low-frequency power; z_lf > 4 (p < 3e-5) is flagged as systematic misfit.
// `t` may be empty (whole record active).
TestDiagnostics residual_diagnostics(const std::vector<double>& r, const std::vector<double>& t, double noise_sigma,
                                     double window_lo, double window_hi, size_t block);

}  // namespace uicfit::fit
