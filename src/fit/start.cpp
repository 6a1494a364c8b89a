// Start values from the physics of the record, so that no user tuning is needed.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "fit/fit.hpp"
#include "fit/problem.hpp"
#include "fit/signal.hpp"

namespace uicfit::fit {

// Turning points of the released motion give half periods and amplitudes:
//   slip half period  ~ pi / sqrt(k / m)          (the large-amplitude half cycles)
//   stick half period =  pi / sqrt((k + k1) / m)  (the final oscillation)
//   Coulomb drop of the peak-to-peak swing per half cycle: P_i - P_{i+1} ~ 4 T0 / k
//   damping of the final oscillation: P_{j+1} / P_j = exp(-c / (2 m) * half period)
DecayStart decay_start(const PreparedDecay& p) {
  DecayStart s{};
  const double m = p.mass;
  s.t_rel = p.release_time;
  s.offset = p.final_mean;
  s.x0 = p.hold_level - s.offset;
  s.drift = 0;
  // Released part, lightly smoothed.
  std::vector<double> t, x;
  for (size_t i = 0; i < p.t.size(); ++i)
    if (p.t[i] >= p.release_time) t.push_back(p.t[i] - p.release_time), x.push_back(p.x[i]);
  const double pi = std::numbers::pi;
  if (x.size() < 30) {
    s.k = 1e5, s.k1 = 1e6, s.T0 = 1e3, s.c = 100, s.slips = false;
    return s;
  }
  const double h = t.size() > 1 ? (t.back() - t.front()) / static_cast<double>(t.size() - 1) : 1.0;
  const auto xs = smooth_for_turning_points(x, h);
  const auto tp = turning_points(xs, std::max(10 * p.noise_sigma, 1e-7));
  std::vector<double> T{0.0}, X{p.hold_level};
  for (size_t i : tp) T.push_back(t[i]), X.push_back(xs[i]);
  s.amplitude = std::abs(p.hold_level - p.final_mean);
  if (X.size() < 4) {
    // Fewer than three half cycles: a rough guess from the record length.
    const double half = X.size() >= 2 ? T[1] - T[0] : 0.5 * (t.back() - t.front());
    const double K = m * std::pow(pi / half, 2);
    s.k = 0.2 * K, s.k1 = 0.8 * K, s.T0 = 0.5 * s.k1 * s.amplitude, s.c = 0.02 * 2 * std::sqrt(K * m);
    s.slips = false;
    return s;
  }
  std::vector<double> half, P;
  for (size_t i = 0; i + 1 < X.size(); ++i) half.push_back(T[i + 1] - T[i]), P.push_back(std::abs(X[i + 1] - X[i]));
  const size_t n = half.size();
  const double K_first = m * std::pow(pi / half[0], 2);
  std::vector<double> tail(half.end() - static_cast<long>(std::min<size_t>(3, n)), half.end());
  const double K_stick = m * std::pow(pi / median(tail), 2);
  // Damping of the final oscillation (log decrement over the last half cycles).
  std::vector<double> alphas;
  for (size_t j = n >= 6 ? n - 5 : 1; j + 1 < n; ++j)
    if (P[j] > 0 && P[j + 1] > 0 && P[j + 1] < P[j]) alphas.push_back(-std::log(P[j + 1] / P[j]) / half[j + 1]);
  double K_stick_used = K_stick;
  double c = alphas.empty() ? -1.0 : 2 * m * median(alphas);
  // The final oscillation's damped-harmonic fit (preprocessing) knows the stick frequency and
  // decay from all of the tail, not three half periods: (k + k1) / m = w^2 + d^2, c = 2 m d.
  if (p.features.has_final && p.features.final.oscillates) {
    const auto& F = p.features.final;
    K_stick_used = m * (F.omega * F.omega + F.decay * F.decay);
    c = 2 * m * F.decay;
  }
  const double c_crit = 2 * std::sqrt(K_stick_used * m);
  if (c < 0) c = 0.01 * c_crit;
  s.c = std::clamp(c, 1e-3 * c_crit, 0.5 * c_crit);
  s.slips = K_stick_used > 1.3 * K_first;
  if (!s.slips) {
    // Stick only: k + k1 is all the record shows. Split it arbitrarily (it is not identifiable)
    // and put the slider limit well above the largest branch force.
    s.k = 0.2 * K_stick_used, s.k1 = 0.8 * K_stick_used;
    s.T0 = 2.0 * s.k1 * std::max(s.amplitude, 10 * p.noise_sigma);
    return s;
  }
  s.k = K_first;
  s.k1 = std::max(K_stick_used - K_first, 0.5 * K_first);
  const double drop = n >= 2 ? std::max(P[0] - P[1], 0.0) : 0.0;
  // The drop also contains viscous losses; the slip limit carries the rest.
  s.T0 = std::max(0.25 * s.k * drop, 0.02 * s.k * s.amplitude);
  // The slider must be able to stick at the final amplitude: T0 / k1 >= final swing / 2.
  s.T0 = std::max(s.T0, 0.5 * s.k1 * 0.5 * P.back());
  return s;
}

std::vector<std::array<double, 4>> start_design(const std::array<double, 4>& s, int n) {
  // Deterministic perturbations around the physics start (k, k1, T0, c factors).
  static const double f[][4] = {{1, 1, 1, 1},     {1, 0.5, 1, 1}, {1, 2, 1, 1},     {1, 1, 0.7, 1},
                                {1, 1, 1.4, 1},   {1, 1, 1, 0.2}, {1, 1, 1, 5},     {0.8, 1, 1.2, 1},
                                {1.25, 0.7, 0.8, 1}, {1, 1.5, 1.2, 0.5}, {0.9, 3, 1, 1}, {1.1, 0.35, 1, 2}};
  std::vector<std::array<double, 4>> out;
  const int m = std::min<int>(n, static_cast<int>(std::size(f)));
  for (int i = 0; i < m; ++i) out.push_back({s[0] * f[i][0], s[1] * f[i][1], s[2] * f[i][2], s[3] * f[i][3]});
  return out;
}

// Radical inverse of i in `base`: the Halton sequence, a deterministic space-filling design.
double halton(int i, int base) {
  double f = 1, r = 0;
  for (; i > 0; i /= base) f /= base, r += f * (i % base);
  return r;
}

// A coarse global design over the physical ranges, for when the physics start's basin is the
// wrong one: with K = k + k1 from the start (the stick frequency, which the final oscillation
// fixes well), k / K log-uniform in [0.03, 0.7], the breakout displacement T0 / k1 in
// [0.1, 10] mm and the damping ratio c / (2 sqrt(K m)) in [0.003, 0.3], on Halton points.
std::vector<std::array<double, 4>> global_design(const std::array<double, 4>& s, double mass, int n) {
  const double K = s[0] + s[1], c_crit = 2 * std::sqrt(K * mass);
  auto logu = [](double u, double lo, double hi) { return lo * std::pow(hi / lo, u); };
  std::vector<std::array<double, 4>> out;
  for (int i = 1; i <= n; ++i) {
    const double k = K * logu(halton(i, 2), 0.03, 0.7), k1 = K - k;
    out.push_back({k, k1, k1 * logu(halton(i, 3), 1e-4, 1e-2), c_crit * logu(halton(i, 5), 0.003, 0.3)});
  }
  return out;
}

}  // namespace uicfit::fit
