#pragma once
// A second rig simulator, independent of the fitter's exact piecewise solution: explicit
// time stepping (semi-implicit Euler, 10 us) of m x'' = -(k x + sum_j f_j + c x') with each
// slider branch f_j integrated as an elastic-plastic spring, df_j = k1_j dx clipped to its
// limits. Richer elements than the fitted one: asymmetric limits (-T_neg, +T_pos), a static
// peak (a branch at rest holds up to T_static; once slipping the limit drops to its T until
// the motion reverses), several branches in parallel.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "test_util.hpp"

namespace uicfit::test {

struct Branch {
  double k1;           // N/m
  double T_pos, T_neg; // N, slip limits in the + and - directions (both > 0)
  double T_static = 0; // N, breakout after a stick (0: none beyond T)
};

struct BruteDecay {
  std::string name;
  double m, k, c;               // kg, N/m, N s/m
  std::vector<Branch> branches;
  double x0;                    // m, pull-out displacement (the branches slipped there)
  double noise = 50e-6, offset = 2e-3, hold = 0.5, rate = 200, duration = 9.0;
};

class BruteRig {
 public:
  explicit BruteRig(const BruteDecay& d) : d_(d), f_(d.branches.size(), 0.0), slipping_(d.branches.size(), false) {}

  // Quasi-static pull-out from rest to x0, then release.
  void pull_out() {
    const int n = 20000;
    for (int i = 1; i <= n; ++i) advance_branches(d_.x0 / n, d_.x0 > 0 ? 1 : -1);
    x_ = d_.x0, v_ = 0;
    released_ = true;
  }
  double x() const { return x_; }
  double v() const { return v_; }
  // N, the element's restoring force k x + sum f_j + c v.
  double force() const {
    double F = d_.k * x_ + d_.c * v_;
    for (double f : f_) F += f;
    return F;
  }
  // J, energy dissipated since the release, by the rig's own bookkeeping (not from the stored
  // energy): each slider's |f| times its slip, and the damper's c v^2 dt.
  double dissipated() const { return dissipated_; }

  void step(double dt) {
    v_ += -force() / d_.m * dt;
    const double dx = v_ * dt;
    x_ += dx;
    dissipated_ += d_.c * v_ * v_ * dt;
    advance_branches(dx, v_ > 0 ? 1 : (v_ < 0 ? -1 : 0));
  }

 private:
  void advance_branches(double dx, int dir) {
    for (size_t j = 0; j < f_.size(); ++j) {
      const Branch& b = d_.branches[j];
      if (dir != last_dir_) slipping_[j] = false;  // a reversal sticks every branch
      const double hi_lim = !slipping_[j] && b.T_static > 0 ? b.T_static : b.T_pos;
      const double lo_lim = !slipping_[j] && b.T_static > 0 ? b.T_static : b.T_neg;
      const double trial = f_[j] + b.k1 * dx;
      double f = trial;
      if (f > hi_lim) f = b.T_pos, slipping_[j] = true;
      else if (f < -lo_lim) f = -b.T_neg, slipping_[j] = true;
      if (released_) dissipated_ += std::abs(f) * std::abs(trial - f) / b.k1;  // slip = (trial - f) / k1
      f_[j] = f;
    }
    last_dir_ = dir;
  }

  BruteDecay d_;
  std::vector<double> f_;
  std::vector<bool> slipping_;
  double x_ = 0, v_ = 0;
  int last_dir_ = 0;
  bool released_ = false;
  double dissipated_ = 0;
};

// CSV (s, mm, and kN when with_force: the element's force, noise 20 N) and sidecar of a decay
// recorded from the brute-force rig.
inline std::filesystem::path write_brute_decay(const std::filesystem::path& dir, const BruteDecay& d, unsigned seed,
                                               bool with_force = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, d.noise);
  BruteRig rig(d);
  rig.pull_out();
  const double dt = 1e-5, h = 1.0 / d.rate;
  const double t_rel = d.hold + 0.0013;
  std::normal_distribution<double> nF(0.0, 20.0);
  std::string csv = with_force ? "t,x,F\n" : "t,x\n";
  char buf[96];
  double t_sim = t_rel;
  const size_t N = static_cast<size_t>(std::lround(d.duration * d.rate));
  for (size_t i = 0; i < N; ++i) {
    const double t = static_cast<double>(i) * h;
    while (t_sim + dt <= t) rig.step(dt), t_sim += dt;
    std::snprintf(buf, sizeof buf, "%.6f,%.5f", t, (rig.x() + d.offset + n(rng)) * 1e3);
    csv += buf;
    if (with_force) {
      // Held at the pull-out before the release: the holding force is the element's.
      std::snprintf(buf, sizeof buf, ",%.5f", (rig.force() + nF(rng)) * 1e-3);
      csv += buf;
    }
    csv += "\n";
  }
  const auto path = write_decay_recording(dir, d.name, d.m, csv);
  if (with_force) {
    const auto toml = path.parent_path() / (d.name + ".toml");
    std::string s = slurp(toml);
    const std::string key = "displacement = \"x\"\n";
    s.replace(s.find(key), key.size(), key + "force = \"F\"\n");
    s += "force = \"kN\"\n";
    write(toml.string(), s);
  }
  return path;
}

}  // namespace uicfit::test
