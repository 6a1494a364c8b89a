#pragma once
// An independent simulator of the link elements for the tests (fixed time steps with explicit
// stick/slip states: no event location, not the solvers under test).
#include <algorithm>
#include <cmath>
#include <vector>

namespace uicfit::test {

// A link of main spring k, damper c and branches (k1, T0s, T0k): a stuck branch (f = k1 (x - s))
// breaks away when |f| exceeds its static limit T0s and slides at its kinetic limit T0k; a sliding
// branch sticks again when the velocity changes sign. Semi-implicit Euler at dt.
struct SimBranch {
  double k1, T0s, T0k;
};
// x_p (m): a progressive main spring k x (1 + (x / x_p)^2); 0: linear.
inline std::vector<double> simulate(double m, double k, double c, std::vector<SimBranch> br, double x0, const std::vector<double>& tau, double dt,
                                    double x_p = 0) {
  std::vector<double> f(br.size());
  std::vector<int> slip(br.size(), 0);
  for (size_t i = 0; i < br.size(); ++i) {  // pulled out quasi-statically: sliding at the kinetic limit where it broke
    const double lin = br[i].k1 * x0;
    f[i] = std::abs(lin) >= br[i].T0s ? std::copysign(br[i].T0k, x0) : lin;
  }
  std::vector<double> out(tau.size());
  double x = x0, v = 0, t = 0;
  size_t j = 0;
  while (j < tau.size() && tau[j] < 0) out[j++] = x0;
  while (j < tau.size()) {
    double F = (x_p > 0 ? k * x * (1 + (x / x_p) * (x / x_p)) : k * x) + c * v;
    for (double fi : f) F += fi;
    const double v_new = v - F / m * dt, dx = v_new * dt;
    for (size_t i = 0; i < br.size(); ++i) {
      if (slip[i] != 0 && v_new * slip[i] <= 0) slip[i] = 0;  // the velocity reversed: stick
      if (slip[i] == 0) {
        f[i] += br[i].k1 * dx;
        if (std::abs(f[i]) > br[i].T0s) slip[i] = f[i] > 0 ? 1 : -1, f[i] = slip[i] * br[i].T0k;
      }
    }
    x += dx, v = v_new, t += dt;
    while (j < tau.size() && tau[j] <= t) out[j++] = x;
  }
  return out;
}


// A forced test of the same link: the displacement x(t) prescribed (with its velocity v), each
// branch starting at the fraction phi of its kinetic limit, 20 substeps of a path linear
// between the samples, each branch stuck (f += k1 dx) until |f| exceeds T0s and then sliding at
// T0k until the motion reverses. Returns the link force at each sample (N).
inline std::vector<double> simulate_forced(double k, double c, const std::vector<SimBranch>& br, const std::vector<double>& x,
                                           const std::vector<double>& v, double phi, double x_p = 0) {
  std::vector<double> f, out;
  std::vector<int> slide(br.size(), 0);
  for (const auto& b : br) f.push_back(phi * b.T0k);
  for (size_t n = 0; n < x.size(); ++n) {
    if (n > 0)
      for (int sub = 0; sub < 20; ++sub) {
        const double dx = (x[n] - x[n - 1]) / 20;
        for (size_t i = 0; i < br.size(); ++i) {
          if (slide[i] != 0 && dx * slide[i] >= 0) continue;
          slide[i] = 0;
          f[i] += br[i].k1 * dx;
          if (std::abs(f[i]) > br[i].T0s) slide[i] = f[i] > 0 ? 1 : -1, f[i] = slide[i] * br[i].T0k;
        }
      }
    double F = (x_p > 0 ? k * x[n] * (1 + (x[n] / x_p) * (x[n] / x_p)) : k * x[n]) + c * v[n];
    for (double fi : f) F += fi;
    out.push_back(F);
  }
  return out;
}

// A link of main spring k and one branch (k1, T0) behind a play of free travel `gap`, the damper c
// across the whole, for the clearance element's tests: the play as a stiff contact spring K_c on
// the dead zone beyond +-gap / 2, and the link's displacement y found at each step by bisection on
// its equilibrium k y + f(y) = K_c dz(x - y), the branch a stop operator of y from the previous
// step. Neither the play operator nor its kinks (friction/clearance.hpp) are used. It tends to the
// rigid play as K_c grows (displacement errors of F / K_c).
struct PlayLinkSim {
  double k, k1, T0, gap, K_c;
  double y = 0, f = 0;  // m, N: relaxed, the play centred
  double dead_zone(double u) const {
    const double b = gap / 2;
    return u > b ? u - b : u < -b ? u + b : 0.0;
  }
  double branch(double y_new) const { return std::clamp(f + k1 * (y_new - y), -T0, T0); }
  // N, the force after the outer displacement moved to x (the branch stepped along y).
  double move(double x) {
    double lo = std::min(y, x) - gap - 1.0, hi = std::max(y, x) + gap + 1.0;
    for (int i = 0; i < 80; ++i) {  // 2 m / 2^80: below rounding
      const double mid = 0.5 * (lo + hi);
      (k * mid + branch(mid) - K_c * dead_zone(x - mid) > 0 ? hi : lo) = mid;
    }
    const double y_new = 0.5 * (lo + hi);
    f = branch(y_new), y = y_new;
    return k * y + f;
  }
};

// The forced test through PlayLinkSim, 50 substeps of a path linear between the samples, started
// relaxed at x[0] = 0 (the play centred, the branch at rest). Returns the force at each sample (N).
inline std::vector<double> simulate_play_forced(PlayLinkSim link, double c, const std::vector<double>& x, const std::vector<double>& v) {
  std::vector<double> out;
  for (size_t n = 0; n < x.size(); ++n) {
    double F = 0;
    if (n == 0) F = link.move(x[0]);
    for (int sub = 1; n > 0 && sub <= 50; ++sub) F = link.move(x[n - 1] + (x[n] - x[n - 1]) * sub / 50.0);
    out.push_back(F + c * v[n]);
  }
  return out;
}

// The decay test through PlayLinkSim: mass m pulled out quasi-statically to x0 from the relaxed
// state and released; semi-implicit Euler at dt.
inline std::vector<double> simulate_play(double m, double c, PlayLinkSim link, double x0, const std::vector<double>& tau, double dt) {
  double F = 0;
  for (int i = 1; i <= 1000; ++i) F = link.move(x0 * i / 1000.0);
  std::vector<double> out(tau.size());
  double x = x0, v = 0, t = 0;
  size_t j = 0;
  while (j < tau.size() && tau[j] < 0) out[j++] = x0;
  while (j < tau.size()) {
    v -= (F + c * v) / m * dt;
    x += v * dt, t += dt;
    F = link.move(x);
    while (j < tau.size() && tau[j] <= t) out[j++] = x;
  }
  return out;
}

}  // namespace uicfit::test
