#include "wagon/suspension.hpp"

#include <algorithm>
#include <cmath>

namespace uicfit::wagon {

LinkElement::LinkElement(const LinkSet& set) : set_(set) {
  if (set.spread > 0) {  // the iwan continuum as equal branches (parameters.hpp, kContinuumBranches)
    const int n = kContinuumBranches;
    const double r = set.main.T0 / set.main.k1, r1 = r * (1 - set.spread), r2 = r * (1 + set.spread);
    for (int i = 0; i < n; ++i) branches_.push_back({set.main.k1 / n, set.main.k1 / n * (r1 + (r2 - r1) * (i + 0.5) / n)});
    return;
  }
  branches_.push_back({set.main.k1, set.main.T0});
  for (auto [k1, T0] : set.extra_branches) branches_.push_back({k1, T0});
}

void LinkElement::pull_out(double d, double N) {
  start_at(0.0, 0.0, N);
  follow(d, N);
  for (auto& b : branches_) b.mode = Phase::stick;  // the pull ends at rest: a sliding branch sticks where it is
}

void LinkElement::start_at(double d, double phi, double N) {
  for (auto& b : branches_) b.mode = Phase::stick, b.s = d - phi * T0(b, N) / b.k1;
}

void LinkElement::follow(double d, double N) {
  for (auto& b : branches_) {
    const double lim = T0(b, N);
    if (b.mode != Phase::stick) {  // sliding: it goes on while the displacement keeps its direction
      const double at = b.mode == Phase::slip_pos ? lim : -lim;
      if ((d - b.s) * (b.mode == Phase::slip_pos ? 1 : -1) >= at / b.k1 * (b.mode == Phase::slip_pos ? 1 : -1)) {
        b.s = d - at / b.k1;
        continue;
      }
      b.mode = Phase::stick;  // reversed: stuck from the sliding anchor
    }
    const double f = branch_force(b, d, N), top = breakout(b, N);
    if (std::abs(f) <= top) continue;
    // Beyond the breakout: the seed's element (breakout T0) sticks at its limit as the stop
    // operator; two-level slides at T0 below its breakout.
    const double at = f > 0 ? lim : -lim;
    b.s = d - at / b.k1;
    if (set_.breakaway > 1) b.mode = f > 0 ? Phase::slip_pos : Phase::slip_neg;
  }
}

void LinkElement::roots(double d, double ddot, double N, double* g) const {
  for (size_t i = 0; i < branches_.size(); ++i) {
    const Branch& b = branches_[i];
    if (b.mode == Phase::stick) {
      const double f = branch_force(b, d, N);
      g[2 * i] = f - breakout(b, N);
      g[2 * i + 1] = f + breakout(b, N);
    } else {
      g[2 * i] = ddot;
      g[2 * i + 1] = 1.0;
    }
  }
}

void LinkElement::root_directions(int* dirs) const {
  for (size_t i = 0; i < branches_.size(); ++i) {
    const Branch& b = branches_[i];
    if (b.mode == Phase::stick) dirs[2 * i] = +1, dirs[2 * i + 1] = -1;
    else dirs[2 * i] = b.mode == Phase::slip_pos ? -1 : +1, dirs[2 * i + 1] = 0;
  }
}

void LinkElement::switch_mode(size_t i, int which, double d, double N) {
  Branch& b = branches_[i];
  if (b.mode == Phase::stick) {
    b.mode = which == 0 ? Phase::slip_pos : Phase::slip_neg;
  } else {
    const double f = branch_force(b, d, N);
    b.mode = Phase::stick;
    b.s = d - f / b.k1;
  }
}

double VerticalSpring::loading_slope(double delta) const {
  switch (model) {
    case VerticalModel::linear: return k;
    case VerticalModel::parabolic: return delta <= knee ? k : k2;
    case VerticalModel::leaf: return k_env - (k_env * beta - F_c) / beta * std::exp(-delta / beta);
  }
  return k;
}

}  // namespace uicfit::wagon
