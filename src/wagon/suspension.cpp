#include "wagon/suspension.hpp"

#include <algorithm>
#include <cmath>

namespace uicfit::wagon {

LinkElement::LinkElement(const LinkSet& set) : set_(set) {
  branches_.push_back({set.main.k1, set.main.T0});
  for (auto [k1, T0] : set.extra_branches) branches_.push_back({k1, T0});
}

void LinkElement::pull_out(double d, double N) {
  start_at(0.0, 0.0, N);
  follow(d, N);
}

void LinkElement::start_at(double d, double phi, double N) {
  for (auto& b : branches_) b.mode = Phase::stick, b.s = d - phi * T0(b, N) / b.k1;
}

void LinkElement::follow(double d, double N) {
  for (auto& b : branches_) {
    const double f = std::clamp(branch_force(b, d, N), -T0(b, N), T0(b, N));
    b.mode = Phase::stick;
    b.s = d - f / b.k1;
  }
}

void LinkElement::roots(double d, double ddot, double N, double* g) const {
  for (size_t i = 0; i < branches_.size(); ++i) {
    const Branch& b = branches_[i];
    if (b.mode == Phase::stick) {
      const double f = branch_force(b, d, N);
      g[2 * i] = f - T0(b, N);
      g[2 * i + 1] = f + T0(b, N);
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
