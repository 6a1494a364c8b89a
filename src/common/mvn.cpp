#include "common/mvn.hpp"

#include "common/error.hpp"

namespace uicfit {

std::vector<std::vector<double>> covariance_factor(const Eigen::MatrixXd& C) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
  const Eigen::MatrixXd F = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  std::vector<std::vector<double>> out(static_cast<size_t>(C.rows()), std::vector<double>(static_cast<size_t>(C.rows())));
  for (Eigen::Index a = 0; a < C.rows(); ++a)
    for (Eigen::Index b = 0; b < C.rows(); ++b) out[static_cast<size_t>(a)][static_cast<size_t>(b)] = F(a, b);
  return out;
}

std::vector<double> draw_mvn(const std::vector<double>& mean, const std::vector<std::vector<double>>& F,
                             const std::vector<std::pair<double, double>>& bounds, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  const size_t n = mean.size();
  std::vector<double> v(n), e(n);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    for (double& q : e) q = z(rng);
    bool inside = true;
    for (size_t a = 0; a < n; ++a) {
      v[a] = mean[a];
      for (size_t b = 0; b < n; ++b) v[a] += F[a][b] * e[b];
      inside = inside && v[a] >= bounds[a].first && v[a] <= bounds[a].second;
    }
    if (inside) return v;
  }
  throw Error("no draw inside the parameter bounds in 1000 tries (the uncertainty reaches far outside them)");
}

}  // namespace uicfit
