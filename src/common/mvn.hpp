#pragma once
// Draws from a multivariate normal N(mean, C), truncated to bounds, for carrying an estimate's
// covariance into simulations (noise bands of the loop comparison, studies).
#include <Eigen/Dense>
#include <random>
#include <utility>
#include <vector>

namespace uicfit {

// F with F F^T = C, the symmetric square root through the eigen decomposition: a correlation of
// +-1 to rounding (a nearly singular C) still gives a factor.
std::vector<std::vector<double>> covariance_factor(const Eigen::MatrixXd& C);

// mean + F z, z standard normal, drawn again until inside the bounds; throws Error after 1000
// tries (the distribution reaches far outside them).
std::vector<double> draw_mvn(const std::vector<double>& mean, const std::vector<std::vector<double>>& factor,
                             const std::vector<std::pair<double, double>>& bounds, std::mt19937_64& rng);

}  // namespace uicfit
