// Profile likelihood (fit --intervals profile): each free physical parameter held on a path
// away from the optimum, and T0 / k1 of a record that never slipped, everything else re-optimised.
#include "fit/problem.hpp"
#include "fit/element_fit.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "common/parallel.hpp"

namespace uicfit::fit {

namespace {

double cost_of(const RunOutput& r) { return r.outcome.cost; }
double cost_of(const ElementFit& f) { return f.candidate.cost; }

// One profile path from the optimum `best` (value v0, scaled) in both directions: steps of h0
// growing by 1.6 while the profile stays flat, at most 40 per side, within [lo_b, hi_b]; the
// threshold crossing refined by three bisection solves. solve_at(from, v) re-optimises at v from
// a neighbouring point. Returns the crossings (SI, by `scale`), absent where the side is unbounded.
template <class State, class LR, class Solve>
std::array<std::optional<double>, 2> profile_walk(const State& best, double v0, double h0, double lo_b, double hi_b,
                                                  double scale, const LR& lr, const Solve& solve_at) {
  std::array<std::optional<double>, 2> ends;
  for (int dir : {-1, +1}) {
    State cur = best;
    double v = v0, h = h0, prev_lr = 0;
    for (int k = 0; k < 40; ++k) {
      const double nv = std::clamp(v + dir * h, lo_b, hi_b);
      const bool at_bound = nv == lo_b || nv == hi_b;
      const State r = solve_at(cur, nv);
      if (!std::isfinite(cost_of(r))) break;
      const double l = lr(cost_of(r));
      if (l >= kProfileThreshold) {
        double a = v, b = nv, la = prev_lr, lb = l;
        State ra = cur;
        for (int it = 0; it < 3; ++it) {
          const double m = 0.5 * (a + b);
          const State rm = solve_at(ra, m);
          if (!std::isfinite(cost_of(rm))) break;
          const double lm = lr(cost_of(rm));
          if (lm < kProfileThreshold) a = m, la = lm, ra = rm;
          else b = m, lb = lm;
        }
        ends[dir < 0 ? 0 : 1] = (a + (kProfileThreshold - la) * (b - a) / (lb - la)) * scale;
        break;
      }
      if (at_bound || nv == v) break;
      if (l - prev_lr < 0.1 * kProfileThreshold) h *= 1.6;
      prev_lr = l, v = nv, cur = r;
    }
  }
  return ends;
}

}  // namespace

// The profile of T0 / k1 (k1, T0 free, T0 not identifiable: a record that never slipped), T0
// tied to k1 at each ratio and everything else re-optimised. A slider that must not slip bounds
// the ratio from below by its largest deflection; above, nothing changes (unbounded).
void profile_ratio(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R) {
  if (P.fixed[1] || P.fixed[2] || !(best.theta[1] > 0) || !(best.theta[2] > 0)) return;
  const double C0 = best.outcome.cost, N = static_cast<double>(R.residual_count);
  auto lr = [&](double c) { return N * std::log(c / C0); };
  Problem Q = P;
  Q.tie_T0_to_k1 = true;
  const double scale = P.scale[2] / P.scale[1];  // m per scaled ratio unit
  const double rho0 = best.theta[2] / best.theta[1], h0 = 0.05 * rho0;
  ProfiledCombination pc{"T0 / k1", "m", rho0 * scale, {}, {}, {{rho0 * scale, 0.0}}};
  auto solve_at = [&](const RunOutput& from, double rho) {
    RunOutput init = from;
    init.theta[2] = rho * init.theta[1];
    RunOutput r = solve_from(Q, init, opt);
    if (std::isfinite(r.outcome.cost)) pc.profile.push_back({rho * scale, std::max(0.0, lr(r.outcome.cost))});
    return r;
  };
  const auto ends = profile_walk(best, rho0, h0, 1e-3 * rho0, rho0 + 20 * rho0, scale, lr, solve_at);
  pc.lo = ends[0], pc.hi = ends[1];
  std::sort(pc.profile.begin(), pc.profile.end(), [](const ProfilePoint& a, const ProfilePoint& b) { return a.value < b.value; });
  R.profiled_combinations.push_back(std::move(pc));
}

// Profile likelihood of each free physical parameter: theta_i held on a path away from the
// optimum in both directions, everything else re-optimised from the previous point (a warm
// start); lr = N ln(C / C_min) against the chi-square(1) 95 % quantile. The noise variance is a
// parameter of the likelihood too, maximised out, which gives the N ln form (for small changes
// 2 dC / s^2 with s^2 = 2 C_min / N, so a misjudged noise level does not move the interval).
// Steps: half a Wald standard error (5 % of the value without one), growing by 1.6 while the
// profile stays flat, at most 40 per side and at most 20 times the estimate (or the step) away;
// a side that reaches the parameter's bound, that range or its last step below the threshold is
// unbounded. The crossing is refined by three bisection solves.
void profile_intervals(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R) {
  const double C0 = best.outcome.cost, N = static_cast<double>(R.residual_count);
  auto lr = [&](double c) { return N * std::log(c / C0); };
  std::vector<int> free;
  for (int i = 0; i < 4; ++i)
    if (!P.fixed[i]) free.push_back(i);
  std::vector<std::string> errors(4);
  std::vector<double> lowest(4, C0);
  auto one = [&](int i) {
    Problem Q = P;
    Q.fixed[i] = true;
    ParamEstimate& e = R.params[static_cast<size_t>(i)];
    std::vector<ProfilePoint> pts{{e.value, 0.0}};
    const double v0 = best.theta[i];
    const double h0 = e.std_error ? 0.5 * *e.std_error / P.scale[i] : 0.05 * std::max(std::abs(v0), 1e-3);
    const double lo_b = P.bounds[i].first / P.scale[i];
    const double hi_b = std::min(std::isfinite(P.bounds[i].second) ? P.bounds[i].second / P.scale[i] : std::numeric_limits<double>::infinity(),
                                 v0 + 20 * std::max(std::abs(v0), h0));
    auto solve_at = [&](const RunOutput& from, double v) {
      RunOutput init = from;
      init.theta[i] = v;
      RunOutput r = solve_from(Q, init, opt);
      // T0 moves along the ridge of a record that never slipped (T0 / k1 and k + k1 fixed): the
      // slip onset is a kink in the cost, where a plain warm start stalls. Both starts are
      // tried; the lower optimum is the profile's.
      if (i == 2 && !Q.fixed[0] && !Q.fixed[1] && from.theta[2] > 0) {
        RunOutput ridge = init;
        const double k1 = from.theta[1] * P.scale[1], k = from.theta[0] * P.scale[0];
        const double k1n = k1 * v / from.theta[2], kn = k + k1 - k1n;
        if (kn > 0 && k1n > 0) {
          ridge.theta[1] = k1n / P.scale[1], ridge.theta[0] = kn / P.scale[0];
          RunOutput r2 = solve_from(Q, std::move(ridge), opt);
          if (r2.outcome.cost < r.outcome.cost) r = std::move(r2);
        }
      }
      if (std::isfinite(r.outcome.cost)) {
        lowest[static_cast<size_t>(i)] = std::min(lowest[static_cast<size_t>(i)], r.outcome.cost);
        pts.push_back({v * P.scale[i], std::max(0.0, lr(r.outcome.cost))});
      }
      return r;
    };
    const auto ends = profile_walk(best, v0, h0, lo_b, hi_b, P.scale[i], lr, solve_at);
    e.profile_lo = ends[0], e.profile_hi = ends[1];
    std::sort(pts.begin(), pts.end(), [](const ProfilePoint& a, const ProfilePoint& b) { return a.value < b.value; });
    e.profile = std::move(pts);
    e.profiled = true;
  };
  // Each parameter's error is kept and reported by name below, in parameter order.
  parallel_for(free.size(), opt.threads, [&](size_t j) {
    try {
      one(free[j]);
    } catch (const std::exception& ex) {
      errors[static_cast<size_t>(free[j])] = ex.what();
    }
  });
  for (int i : free)
    if (!errors[static_cast<size_t>(i)].empty())
      throw NumericalError("profile of " + R.params[static_cast<size_t>(i)].name + " failed: " + errors[static_cast<size_t>(i)]);
  const double low = *std::min_element(lowest.begin(), lowest.end());
  if (low < C0 * (1 - 1e-9))
    R.warnings.push_back("the profile found a lower cost than the fit (" + std::to_string(low) + " against " + std::to_string(C0) +
                         "): the multi-start missed the optimum");
}

// The same walk for each parameter of an element fit (fit --element NAME --intervals profile): the
// parameter held, the others and the nuisances re-optimised (solve_element_held), in SI steps of
// half its Wald standard error; bounded by its declaration's range and 20 times its value (or
// step) away. A side that meets the element's labels' order (sliders: a branch's radius reaching
// its neighbour's) stays open: beyond it the branches swap their names.
void profile_element_intervals(const Problem& P, const ElementFit& f, const FitOptions& opt, FitResult& R) {
  const double C0 = f.candidate.cost, N = static_cast<double>(R.residual_count);
  auto lr = [&](double c) { return N * std::log(c / C0); };
  const auto specs = f.element.specs();
  const size_t n = specs.size();
  if (R.params.size() != n) throw Error("profile of element " + f.element.name() + ": the result has " + std::to_string(R.params.size()) +
                                        " parameters, the element " + std::to_string(n));
  std::vector<std::string> errors(n);
  std::vector<double> lowest(n, C0);
  parallel_for(n, opt.threads, [&](size_t i) {
    if (R.params[i].fixed) return;
    try {
      ParamEstimate& e = R.params[i];
      std::vector<ProfilePoint> pts{{e.value, 0.0}};
      const double v0 = f.params[i];
      const double h0 = e.std_error && *e.std_error > 0 ? 0.5 * *e.std_error : 0.05 * std::max(std::abs(v0), 1e-6);
      double lo_b = std::max(specs[i].min, 0.0), hi_b = std::min(specs[i].max, v0 + 20 * std::max(std::abs(v0), h0));
      if (const auto b = opt.bounds.find(std::string(specs[i].name)); b != opt.bounds.end()) {
        if (b->second.lo) lo_b = std::max(lo_b, *b->second.lo);
        if (b->second.hi) hi_b = std::min(hi_b, *b->second.hi);
      }
      auto solve_at = [&](const ElementFit& from, double v) {
        ElementFit r = solve_element_held(P, from, i, v, opt);
        if (std::isfinite(r.candidate.cost)) {
          lowest[i] = std::min(lowest[i], r.candidate.cost);
          pts.push_back({v, std::max(0.0, lr(r.candidate.cost))});
        }
        return r;
      };
      const auto ends = profile_walk(f, v0, h0, lo_b, hi_b, 1.0, lr, solve_at);
      e.profile_lo = ends[0], e.profile_hi = ends[1];
      std::sort(pts.begin(), pts.end(), [](const ProfilePoint& a, const ProfilePoint& b) { return a.value < b.value; });
      e.profile = std::move(pts);
      e.profiled = true;
    } catch (const std::exception& ex) {
      errors[i] = ex.what();
    }
  });
  for (size_t i = 0; i < n; ++i)
    if (!errors[i].empty()) throw NumericalError("profile of " + R.params[i].name + " failed: " + errors[i]);
  if (const double low = *std::min_element(lowest.begin(), lowest.end()); low < C0 * (1 - 1e-9))
    R.warnings.push_back("the profile found a lower cost than the " + f.element.name() + " fit (" + std::to_string(low) + " against " +
                         std::to_string(C0) + "): its starts missed the optimum");
}

}  // namespace uicfit::fit
