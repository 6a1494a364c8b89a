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
  if (has_play()) play_ = Play::open;
}

void LinkElement::pull_out(double d, double N) {
  start_at(0.0, 0.0, N);
  if (has_play()) play_ = Play::open, y_open_ = 0.0, d_last_ = 0.0;  // relaxed: the play centred
  follow(d, N);
  for (auto& b : branches_) b.mode = Phase::stick;  // the pull ends at rest: a sliding branch sticks where it is
}

void LinkElement::start_at(double d, double phi, double N) {
  d_last_ = d;
  auto at = [&](double y) {
    for (auto& b : branches_) b.mode = Phase::stick, b.s = y - phi * T0(b, N) / b.k1;
  };
  if (!has_play()) return at(d);
  // As friction/clearance.hpp's start: the play closed on the side the link's force pushes, or
  // open with the link at its zero-force position.
  at(d - b());
  if (elastic(d - b(), N) >= 0) return void(play_ = Play::above);
  at(d + b());
  if (elastic(d + b(), N) <= 0) return void(play_ = Play::below);
  double f = 0;
  for (const auto& b : branches_) f += phi * T0(b, N);
  y_open_ = -f / k(N);  // k > 0: G changes sign inside the play
  at(y_open_);
  play_ = Play::open;
}

void LinkElement::follow(double d, double N) {
  if (has_play()) return follow_play(d, N);
  follow_branches(d, N);
}

// The play operator of the link's zero-force position (friction/clearance.hpp) for any branches:
// moving up, y rises to where G vanishes (bisection along the branches' stop operators; G rises
// with y along a monotone path), but never below d - b nor above d + b; down, mirrored.
void LinkElement::follow_play(double d, double N) {
  const double y = link_displacement(d_last_), dir = d > d_last_ ? 1.0 : d < d_last_ ? -1.0 : 0.0;
  d_last_ = d;
  if (dir == 0) return;
  double y_rest = y;
  if (dir * elastic(y, N) < 0) {
    auto G_at = [&](double q) {
      LinkElement trial = *this;
      trial.follow_branches(q, N);
      return dir * trial.elastic(q, N);
    };
    double lo = y, hi = y;
    for (double step = b() + 1e-6; G_at(hi) < 0; step *= 2) hi = y + dir * step;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (G_at(mid) < 0 ? lo : hi) = mid;
    }
    y_rest = hi;
  }
  const double y_new = std::clamp(y_rest, d - b(), d + b());
  follow_branches(y_new, N);
  close_or_open(y_new, d);
}

void LinkElement::close_or_open(double y, double d) {
  if (y <= d - b()) play_ = Play::above;
  else if (y >= d + b()) play_ = Play::below;
  else play_ = Play::open, y_open_ = y;
}

void LinkElement::follow_branches(double d, double N) {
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
  const double y = link_displacement(d);
  if (has_play()) {
    double* p = g + 2 * branches_.size();
    if (play_ == Play::open) p[0] = d - y_open_ - b(), p[1] = d - y_open_ + b();
    else p[0] = elastic(y, N), p[1] = 1.0;
  }
  for (size_t i = 0; i < branches_.size(); ++i) {
    const Branch& b = branches_[i];
    if (b.mode == Phase::stick) {
      const double f = branch_force(b, y, N);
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
  if (!has_play()) return;
  int* p = dirs + 2 * branches_.size();
  if (play_ == Play::open) p[0] = +1, p[1] = -1;
  else p[0] = play_ == Play::above ? -1 : +1, p[1] = 0;
}

void LinkElement::switch_mode(size_t i, int which, double d, double N) {
  if (i == branches_.size()) {  // the play: it closes above or below, or opens where G reached 0
    if (play_ == Play::open) {
      play_ = which == 0 ? Play::above : Play::below;
      // A branch that stopped at its limit when the play opened slips on at once if the closing
      // pushes it further (its breakout root would start at zero, which the root finder does not see).
      const double sign = which == 0 ? 1.0 : -1.0;
      for (auto& br : branches_)
        if (sign * branch_force(br, y_open_, N) >= breakout(br, N) * (1 - 1e-9)) br.mode = which == 0 ? Phase::slip_pos : Phase::slip_neg;
      return;
    }
    if (which != 0) return;
    y_open_ = link_displacement(d);
    play_ = Play::open;
    for (auto& br : branches_)  // the link stops: a slipping branch sticks where it is
      if (br.mode != Phase::stick) br.s = y_open_ - branch_force(br, y_open_, N) / br.k1, br.mode = Phase::stick;
    return;
  }
  d = link_displacement(d);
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
