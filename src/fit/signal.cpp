#include "fit/signal.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "common/error.hpp"

namespace uicfit::fit {

namespace {
// Weights w such that the order-p fit's `deriv`-th derivative at sample `at` (0..n-1) of a
// window of n samples is sum w_j y_j.
Eigen::VectorXd sg_weights(int n, int at, int order, int deriv, double h) {
  Eigen::MatrixXd A(n, order + 1);
  for (int j = 0; j < n; ++j)
    for (int p = 0; p <= order; ++p) A(j, p) = std::pow(static_cast<double>(j - at), p);
  // Row `deriv` of the pseudo-inverse, times deriv!, over h^deriv.
  const Eigen::MatrixXd pinv = (A.transpose() * A).ldlt().solve(A.transpose());
  double fact = 1;
  for (int q = 2; q <= deriv; ++q) fact *= q;
  return pinv.row(deriv).transpose() * fact / std::pow(h, deriv);
}
}  // namespace

std::vector<double> savitzky_golay(std::span<const double> y, int half, int order, int deriv, double h) {
  const int n = 2 * half + 1;
  if (order >= n || deriv > order) throw Error("Savitzky-Golay: order must be < window and >= derivative");
  const int N = static_cast<int>(y.size());
  std::vector<double> out(y.size(), 0.0);
  if (N < n) throw Error("Savitzky-Golay: signal shorter than the window");
  const Eigen::VectorXd wc = sg_weights(n, half, order, deriv, h);
  for (int i = half; i < N - half; ++i) {
    double s = 0;
    for (int j = 0; j < n; ++j) s += wc[j] * y[i - half + j];
    out[i] = s;
  }
  for (int i = 0; i < half; ++i) {
    const Eigen::VectorXd wl = sg_weights(n, i, order, deriv, h);
    const Eigen::VectorXd wr = sg_weights(n, n - 1 - i, order, deriv, h);
    double sl = 0, sr = 0;
    for (int j = 0; j < n; ++j) sl += wl[j] * y[j], sr += wr[j] * y[N - n + j];
    out[i] = sl;
    out[N - 1 - i] = sr;
  }
  return out;
}

std::vector<double> savitzky_golay_split(std::span<const double> y, size_t split, int half, int order, int deriv, double h) {
  std::vector<double> out(y.size(), 0.0);
  const size_t n = static_cast<size_t>(2 * half + 1);
  split = std::min(split, y.size());
  if (split >= n) {
    const auto a = savitzky_golay(y.first(split), half, order, deriv, h);
    std::copy(a.begin(), a.end(), out.begin());
  }
  if (y.size() - split >= n) {
    const auto b = savitzky_golay(y.subspan(split), half, order, deriv, h);
    std::copy(b.begin(), b.end(), out.begin() + static_cast<long>(split));
  }
  return out;
}

double savitzky_golay_noise_gain(int half, int order, int deriv) {
  return sg_weights(2 * half + 1, half, order, deriv, 1.0).norm();
}

double mean(std::span<const double> y) {
  double s = 0;
  for (double v : y) s += v;
  return y.empty() ? 0.0 : s / static_cast<double>(y.size());
}

std::vector<double> running_median(std::span<const double> y, int half) {
  const long N = static_cast<long>(y.size());
  std::vector<double> out(y.size()), w;
  for (long i = 0; i < N; ++i) {
    const long a = std::max(0L, i - half), b = std::min(N - 1, i + half);
    w.assign(y.begin() + a, y.begin() + b + 1);
    std::nth_element(w.begin(), w.begin() + static_cast<long>(w.size() / 2), w.end());
    out[static_cast<size_t>(i)] = w[w.size() / 2];
  }
  return out;
}

std::vector<double> smooth_for_turning_points(std::span<const double> y, double h) {
  return savitzky_golay(running_median(y, 3), 3, 2, 0, h);
}

double median(std::vector<double> y) {
  if (y.empty()) return 0.0;
  std::nth_element(y.begin(), y.begin() + y.size() / 2, y.end());
  return y[y.size() / 2];
}

double noise_sigma_second_differences(std::span<const double> y) {
  if (y.size() < 5) return 0.0;
  std::vector<double> d2(y.size() - 2);
  for (size_t i = 1; i + 1 < y.size(); ++i) d2[i - 1] = y[i + 1] - 2 * y[i] + y[i - 1];
  const double med = median(d2);
  for (double& v : d2) v = std::abs(v - med);
  return 1.4826 * median(d2) / std::sqrt(6.0);
}

std::vector<size_t> turning_points(std::span<const double> y, double hysteresis) {
  std::vector<size_t> tp;
  if (y.size() < 3) return tp;
  // dir: +1 looking for a maximum, -1 for a minimum, 0 undecided.
  int dir = 0;
  size_t cand = 0;
  for (size_t i = 1; i < y.size(); ++i) {
    if (dir == 0) {
      if (y[i] - y[cand] > hysteresis) dir = +1, cand = i;
      else if (y[cand] - y[i] > hysteresis) dir = -1, cand = i;
      else if (std::abs(y[i] - y[0]) < std::abs(y[cand] - y[0])) {
      }
      continue;
    }
    if (dir > 0) {
      if (y[i] > y[cand]) cand = i;
      else if (y[cand] - y[i] > hysteresis) tp.push_back(cand), dir = -1, cand = i;
    } else {
      if (y[i] < y[cand]) cand = i;
      else if (y[i] - y[cand] > hysteresis) tp.push_back(cand), dir = +1, cand = i;
    }
  }
  return tp;
}

}  // namespace uicfit::fit
