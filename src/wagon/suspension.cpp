#include "wagon/suspension.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uicfit::wagon {

LinkElement::LinkElement(const LinkSet& set) : set_(set) {
  if (has_play()) {
    // friction/clearance.hpp's play operator is the one element the wagon has with a play: the
    // file reader refuses the others naming the section (wagon/parameters.cpp); here a precondition.
    if (!set.extra_branches.empty() || set.spread > 0 || set.breakaway > 1 || std::isfinite(set.x_p))
      throw std::logic_error("a link with a play has one slider and a linear spring (element clearance)");
    play_ = Play::open;
  }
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
  if (has_play()) d_last_ = 0.0, set_play({0.0, 0.0, 0.0});  // relaxed: the play centred, the branch unloaded
  else start_at(0.0, 0.0, N);
  follow(d, N);
  for (auto& b : branches_) b.mode = Phase::stick;  // the pull ends at rest: a sliding branch sticks where it is
}

void LinkElement::start_at(double d, double phi, double N) {
  d_last_ = d;
  if (has_play()) return set_play(play_link(N).start(d, phi));
  for (auto& b : branches_) b.mode = Phase::stick, b.s = d - phi * T0(b, N) / b.k1;
}

// The play operator of friction/clearance.hpp at the box load N, from d_last_ to d.
void LinkElement::follow_play(double d, double N) {
  const Branch& br = branches_[0];
  const double y = link_displacement(d_last_);
  const PlayState<double> s = play_link(N).moved({d_last_, y, branch_force(br, y, N)}, d);
  d_last_ = d;
  set_play(s);
}

PlayLink<double> LinkElement::play_link(double N) const {
  return PlayLink<double>({k(N), branches_[0].k1, T0(branches_[0], N), set_.main.c, set_.gap});
}

// The play and the one branch as the play operator's state s: stuck at its force s.f (a stop
// operator at its limit sticks there), the play closed where y is d -+ b, else open.
void LinkElement::set_play(const PlayState<double>& s) {
  Branch& br = branches_[0];
  br.mode = Phase::stick, br.s = s.y - s.f / br.k1;
  if (s.y <= s.x - b()) play_ = Play::above;
  else if (s.y >= s.x + b()) play_ = Play::below;
  else play_ = Play::open, y_open_ = s.y;
}

void LinkElement::follow(double d, double N) {
  if (has_play()) return follow_play(d, N);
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
