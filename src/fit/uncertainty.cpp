#include "fit/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

namespace uicfit::fit {

namespace {

// The Newey-West middle of the sandwich over the scores g_t = (J V_r)_t r_t, each test's rows on
// their own (no lag across two records), Bartlett weights to the test's bandwidth L:
//   Omega = sum_tests [ G_0 + sum_{l=1..L} (1 - l / (L + 1)) (G_l + G_l^T) ],  G_l = sum_t g_t g_{t-l}^T.
Eigen::MatrixXd newey_west_middle(const Eigen::MatrixXd& JV, const Eigen::VectorXd& r, const std::vector<size_t>& rows,
                                  std::vector<size_t>& bandwidth) {
  const long F = JV.cols();
  Eigen::MatrixXd Omega = Eigen::MatrixXd::Zero(F, F);
  bandwidth.clear();
  size_t at = 0;
  for (size_t n : rows) {
    const Eigen::MatrixXd G = JV.middleRows(static_cast<long>(at), static_cast<long>(n)).array().colwise() *
                              r.segment(static_cast<long>(at), static_cast<long>(n)).array();
    const size_t L = newey_west_bandwidth(std::span<const double>(r.data() + at, n));
    bandwidth.push_back(L);
    Omega += G.transpose() * G;
    for (size_t l = 1; l <= L && l < n; ++l) {
      const long m = static_cast<long>(n - l);
      const Eigen::MatrixXd Gl = G.bottomRows(m).transpose() * G.topRows(m);
      Omega += (1.0 - static_cast<double>(l) / static_cast<double>(L + 1)) * (Gl + Gl.transpose());
    }
    at += n;
  }
  return Omega;
}

// known_s2: the residual variance when the noise is known (a planned test); else |r|^2 / (N - rank).
// hac_rows: rows per test, for the Newey-West covariance in place of s^2 (J^T J)^+ (bandwidths out).
Uncertainty analyse(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const std::vector<double>& scales, const std::vector<bool>& fixed,
                    const std::vector<double>& values, const std::vector<double>* psi_prime, const std::vector<double>* psi_sq,
                    std::optional<double> known_s2, const std::vector<size_t>* hac_rows = nullptr, std::vector<size_t>* hac_bandwidth = nullptr) {
  const long P = J.cols(), N = J.rows();
  std::vector<long> free;
  for (long j = 0; j < P; ++j)
    if (!fixed[j]) free.push_back(j);
  Eigen::MatrixXd Jf(N, static_cast<long>(free.size()));
  for (size_t j = 0; j < free.size(); ++j) Jf.col(static_cast<long>(j)) = J.col(free[j]);
  // J = Q R and R = U S V^T give J's singular values and right vectors from the small R (a
  // Householder QR of the tall Jacobian, then Jacobi on F x F).
  Eigen::MatrixXd Rf = Eigen::MatrixXd::Zero(Jf.cols(), Jf.cols());
  if (Jf.rows() >= Jf.cols()) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Jf);
    Rf = qr.matrixQR().topRows(Jf.cols()).triangularView<Eigen::Upper>();
  } else {
    Rf = Jf;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Rf, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double tol = s.size() ? s[0] * 1e-9 : 0;
  int rank = 0;
  for (long i = 0; i < s.size(); ++i) rank += s[i] > tol;
  const Eigen::MatrixXd V = svd.matrixV();
  const long F = static_cast<long>(free.size());
  Eigen::MatrixXd Vr = V.leftCols(rank), Vn = V.rightCols(F - rank);
  Eigen::VectorXd sinv2(rank);
  for (int i = 0; i < rank; ++i) sinv2[i] = 1.0 / (s[i] * s[i]);
  Uncertainty U;
  U.rank = rank;
  const double dof = std::max<double>(1.0, static_cast<double>(N - rank));
  U.residual_variance = known_s2 ? *known_s2 : r.squaredNorm() / dof;
  U.null_space = Vn;
  U.free_columns = free;
  U.scales = scales;
  Eigen::MatrixXd Cf = U.residual_variance * Vr * sinv2.asDiagonal() * Vr.transpose();
  if (psi_prime && psi_sq) {
    // In the identifiable subspace: Cov = Vr A_r^-1 B_r A_r^-1 Vr^T.
    const Eigen::MatrixXd JV = Jf * Vr;
    const Eigen::Map<const Eigen::VectorXd> a(psi_prime->data(), N), b(psi_sq->data(), N);
    const Eigen::MatrixXd A = JV.transpose() * a.asDiagonal() * JV;
    const Eigen::MatrixXd B = JV.transpose() * b.asDiagonal() * JV * (static_cast<double>(N) / dof);
    const Eigen::MatrixXd Ainv = A.completeOrthogonalDecomposition().pseudoInverse();
    Cf = Vr * Ainv * B * Ainv * Vr.transpose();
  } else if (hac_rows) {
    const Eigen::MatrixXd JV = Jf * Vr;
    const Eigen::MatrixXd Ainv = (JV.transpose() * JV).completeOrthogonalDecomposition().pseudoInverse();
    std::vector<size_t> L;
    const Eigen::MatrixXd Omega = newey_west_middle(JV, r, *hac_rows, L);
    Cf = Vr * Ainv * Omega * Ainv * Vr.transpose() * (static_cast<double>(N) / dof);
    if (hac_bandwidth) *hac_bandwidth = L;
  }
  // Back to SI: Cov(p) = D Cov(theta) D.
  U.covariance = Eigen::MatrixXd::Zero(P, P);
  U.std_error.assign(P, std::numeric_limits<double>::quiet_NaN());
  U.identifiable.assign(P, false);
  for (long a = 0; a < F; ++a) {
    for (long b = 0; b < F; ++b) U.covariance(free[a], free[b]) = Cf(a, b) * scales[free[a]] * scales[free[b]];
    const double null_part = Vn.rows() ? Vn.row(a).norm() : 0.0;
    U.identifiable[free[a]] = null_part < 1e-6;
    if (U.identifiable[free[a]]) U.std_error[free[a]] = std::sqrt(U.covariance(free[a], free[a]));
  }
  U.correlation = Eigen::MatrixXd::Constant(P, P, std::numeric_limits<double>::quiet_NaN());
  for (long a = 0; a < P; ++a)
    for (long b = 0; b < P; ++b)
      if (U.identifiable[a] && U.identifiable[b])
        U.correlation(a, b) = U.covariance(a, b) / std::sqrt(U.covariance(a, a) * U.covariance(b, b));

  // Named combinations of (k, k1, T0, c); gradients in SI, mapped to theta by the scales.
  if (P >= 4) {
    const double k = values[0], k1 = values[1], T0 = values[2];
    struct Cand { const char* name; const char* unit; double value; Eigen::Vector4d g; };
    const Cand cands[] = {
        {"k + k1", "N/m", k + k1, {1, 1, 0, 0}},
        {"T0 / k1", "m", T0 / k1, {0, -T0 / (k1 * k1), 1 / k1, 0}},
        {"T0 / k", "m", T0 / k, {-T0 / (k * k), 0, 1 / k, 0}},
    };
    for (const auto& c : cands) {
      Eigen::VectorXd gt = Eigen::VectorXd::Zero(F), gs = Eigen::VectorXd::Zero(P);
      bool touches_fixed = false;
      for (int i = 0; i < 4; ++i) {
        gs[i] = c.g[i];
        if (c.g[i] != 0 && fixed[i]) touches_fixed = true;
      }
      if (touches_fixed) continue;
      for (long a = 0; a < F; ++a) gt[a] = free[a] < 4 ? c.g[free[a]] * scales[free[a]] : 0.0;
      const double along_null = Vn.cols() ? (Vn.transpose() * gt).norm() : 0.0;
      if (along_null > 1e-6 * gt.norm()) continue;
      U.combinations.push_back({c.name, c.unit, c.value, std::sqrt(std::max(0.0, gs.dot(U.covariance * gs)))});
    }
  }
  return U;
}

}  // namespace

Uncertainty analyse_uncertainty(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const std::vector<double>& scales,
                                const std::vector<bool>& fixed, const std::vector<double>& values, const std::vector<double>* psi_prime,
                                const std::vector<double>* psi_sq) {
  return analyse(J, r, scales, fixed, values, psi_prime, psi_sq, std::nullopt);
}

size_t newey_west_bandwidth(std::span<const double> r) {
  double c0 = 0, c1 = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    c0 += r[i] * r[i];
    if (i) c1 += r[i] * r[i - 1];
  }
  const double rho = c0 > 0 ? std::clamp(c1 / c0, 0.0, 0.999) : 0.0;
  const double alpha = 4 * rho * rho / ((1 - rho) * (1 - rho) * (1 + rho) * (1 + rho));
  const double L = std::ceil(1.1447 * std::cbrt(alpha * static_cast<double>(r.size())));
  return std::min(static_cast<size_t>(L), r.size() / 4);
}

Uncertainty hac_uncertainty(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const std::vector<double>& scales, const std::vector<bool>& fixed,
                            const std::vector<double>& values, const std::vector<size_t>& rows_per_test, std::vector<size_t>& bandwidth) {
  return analyse(J, r, scales, fixed, values, nullptr, nullptr, std::nullopt, &rows_per_test, &bandwidth);
}

Uncertainty predicted_uncertainty(const Eigen::MatrixXd& J, const std::vector<double>& scales, const std::vector<bool>& fixed,
                                  const std::vector<double>& values) {
  return analyse(J, Eigen::VectorXd::Zero(J.rows()), scales, fixed, values, nullptr, nullptr, 1.0);
}

std::optional<double> Uncertainty::function_se(const Eigen::VectorXd& g) const {
  const long P = covariance.rows();
  Eigen::VectorXd gs = Eigen::VectorXd::Zero(P), gt = Eigen::VectorXd::Zero(static_cast<long>(free_columns.size()));
  for (long i = 0; i < std::min(P, g.size()); ++i) gs[i] = g[i];
  for (size_t a = 0; a < free_columns.size(); ++a) gt[static_cast<long>(a)] = gs[free_columns[a]] * scales[static_cast<size_t>(free_columns[a])];
  for (long i = 0; i < P; ++i)
    if (gs[i] != 0 && std::find(free_columns.begin(), free_columns.end(), i) == free_columns.end()) gs[i] = 0;  // a fixed column: no error
  if (null_space.cols() && (null_space.transpose() * gt).norm() > 1e-6 * gt.norm()) return std::nullopt;
  return std::sqrt(std::max(0.0, gs.dot(covariance * gs)));
}

TestDiagnostics residual_diagnostics(const std::vector<double>& r, const std::vector<double>& t, double noise_sigma,
                                     double window_lo, double window_hi, size_t block) {
  TestDiagnostics d;
  d.noise_sigma = noise_sigma;
  const double n = static_cast<double>(r.size());
  double ss = 0, mean = 0;
  for (double v : r) ss += v * v, mean += v;
  mean /= std::max(n, 1.0);
  d.residual_rms = std::sqrt(ss / std::max(n, 1.0));
  double npos = 0, nneg = 0, runs = 0;
  int prev = 0;
  for (double v : r) {
    const int sgn = v > mean ? 1 : -1;
    (sgn > 0 ? npos : nneg) += 1;
    if (sgn != prev) runs += 1, prev = sgn;
  }
  const double mu = 2 * npos * nneg / std::max(n, 1.0) + 1;
  const double var = (mu - 1) * (mu - 2) / std::max(n - 1, 1.0);
  d.runs_z = var > 0 ? (runs - mu) / std::sqrt(var) : 0.0;
  double c0 = 0, c1 = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    c0 += (r[i] - mean) * (r[i] - mean);
    if (i > 0) c1 += (r[i] - mean) * (r[i - 1] - mean);
  }
  d.lag1_autocorr = c0 > 0 ? c1 / c0 : 0.0;

  // Low-frequency excess power in the active window.
  std::vector<double> w;
  for (size_t i = 0; i < r.size(); ++i)
    if (t.empty() || (t[i] >= window_lo && t[i] <= window_hi)) w.push_back(r[i]);
  d.window_lo = window_lo, d.window_hi = window_hi, d.block = block;
  const size_t K = block > 0 ? w.size() / block : 0;
  if (K >= 4) {
    double wm = 0, wss = 0;
    for (double v : w) wm += v;
    wm /= static_cast<double>(w.size());
    for (double v : w) wss += (v - wm) * (v - wm);
    const double s = std::sqrt(wss / static_cast<double>(w.size() - 1));
    double chi2 = 0;
    for (size_t j = 0; j < K; ++j) {
      double m = 0;
      for (size_t i = 0; i < block; ++i) m += w[j * block + i];
      m /= static_cast<double>(block);
      chi2 += std::pow(m * std::sqrt(static_cast<double>(block)) / s, 2);
    }
    const double k = static_cast<double>(K), a = 2.0 / (9.0 * k);
    d.lowfreq_z = (std::cbrt(chi2 / k) - (1 - a)) / std::sqrt(a);
  }
  // The block test needs white residuals under a correct model; forced-test residuals are
  // coloured by the smoothing of the measured displacement, so there (t empty) only the runs
  // test with a clear excess over the noise counts.
  const bool block_test = !t.empty() && d.lowfreq_z > 4.0;
  d.systematic_misfit = block_test || (d.runs_z < -6.0 && d.residual_rms > 1.2 * noise_sigma);
  return d;
}

}  // namespace uicfit::fit
