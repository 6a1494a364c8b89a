#include "fit/cycles.hpp"

#include <algorithm>
#include <cmath>

#include "common/format.hpp"
#include "fit/model_eval.hpp"

namespace uicfit::fit {

double cycle_tolerance(double amplitude) { return amplitude >= kCycleToleranceAmplitude ? kCycleToleranceLarge : kCycleToleranceSmall; }

namespace {

// Indices of the alternating extremes of x that reverse by more than `reversal` (m): the zigzag of
// the record, first extreme first. max[j] says whether extreme j is a maximum.
struct Extremes {
  std::vector<size_t> at;
  std::vector<bool> max;
};
Extremes zigzag(const std::vector<double>& x, double reversal) {
  Extremes E;
  if (x.empty()) return E;
  size_t lo = 0, hi = 0;  // the running extremes since the last confirmed one
  int dir = 0;            // +1 rising (looking for a maximum), -1 falling
  for (size_t i = 1; i < x.size(); ++i) {
    if (x[i] > x[hi]) hi = i;
    if (x[i] < x[lo]) lo = i;
    if (dir >= 0 && x[hi] - x[i] > reversal && (dir > 0 || hi > lo)) {
      E.at.push_back(hi), E.max.push_back(true);
      dir = -1, lo = i;
    } else if (dir <= 0 && x[i] - x[lo] > reversal && (dir < 0 || lo > hi)) {
      E.at.push_back(lo), E.max.push_back(false);
      dir = 1, hi = i;
    }
  }
  return E;
}

}  // namespace

std::vector<CycleCheck> compare_cycles(const std::string& test, const std::vector<double>& t, const std::vector<double>& x,
                                       const std::vector<double>& F_meas, const std::vector<double>& F_fit, double noise_F) {
  std::vector<CycleCheck> out;
  if (x.size() < 3) return out;
  const auto [xlo, xhi] = std::minmax_element(x.begin(), x.end());
  const Extremes E = zigzag(x, 0.02 * (*xhi - *xlo));
  double step = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  for (size_t j = 0; j + 2 < E.at.size(); ++j) {
    if (!E.max[j]) continue;
    const size_t a = E.at[j], m = E.at[j + 1], b = E.at[j + 2];
    bool gap = false;
    for (size_t i = a + 1; i <= b; ++i) gap = gap || t[i] - t[i - 1] > 1.5 * step;
    if (gap) continue;
    CycleCheck c;
    c.test = test;
    c.t_start = t[a], c.t_end = t[b];
    const double top = std::max(x[a], x[b]);
    const size_t top_i = x[a] >= x[b] ? a : b;
    c.amplitude = 0.5 * (top - x[m]);
    double var = 0;
    for (size_t i = a; i <= b; ++i) {
      const double dx_before = i > a ? x[i] - x[i - 1] : 0.0, dx_after = i < b ? x[i + 1] - x[i] : 0.0;
      if (i < b) {
        c.energy_measured += 0.5 * (F_meas[i] + F_meas[i + 1]) * dx_after;
        c.energy_fitted += 0.5 * (F_fit[i] + F_fit[i + 1]) * dx_after;
      }
      const double w = 0.5 * (dx_before + dx_after);
      var += w * w;
    }
    // The work along x from a maximum back to the next is the loop's area with the sign of its
    // direction of travel; a dissipating loop is traversed so that the area comes out positive.
    c.energy_se = noise_F * std::sqrt(var);
    const double span = top - x[m];
    c.secant_measured = (F_meas[top_i] - F_meas[m]) / span;
    c.secant_fitted = (F_fit[top_i] - F_fit[m]) / span;
    c.secant_se = noise_F * std::sqrt(2.0) / span;
    c.tolerance = cycle_tolerance(c.amplitude);
    out.push_back(c);
  }
  double largest = 0;
  for (const auto& c : out) largest = std::max(largest, std::abs(c.energy_measured));
  for (auto& c : out) {
    c.judged = std::abs(c.energy_measured) >= kCycleJudgedFraction * largest;
    const bool energy_ok = std::abs(c.energy_fitted - c.energy_measured) <= c.tolerance * std::abs(c.energy_measured) + 2 * c.energy_se;
    const bool secant_ok = std::abs(c.secant_fitted - c.secant_measured) <= c.tolerance * std::abs(c.secant_measured) + 2 * c.secant_se;
    c.agrees = energy_ok && secant_ok;
  }
  return out;
}

void judge_outcome(FitResult& R, const std::vector<Measurement>& tests) {
  R.cycles.clear();
  for (size_t i = 0; i < tests.size() && i < R.nuisance.size(); ++i) {
    if (tests[i].kind != TestKind::forced) continue;
    const FitSeries s = evaluate_fit(R, i, tests[i]);
    const double noise = i < R.diagnostics.size() ? R.diagnostics[i].noise_sigma : 0.0;
    auto c = compare_cycles(tests[i].name, s.t, s.x_elem_fit, s.F_meas, s.F_fit, noise);
    R.cycles.insert(R.cycles.end(), c.begin(), c.end());
  }
  // The fit as a fit of the record; whether its values are a freight link's is R.implausible's.
  if (!R.optimizer_converged || (R.implausible.empty() && !R.converged)) {
    R.outcome = "not converged", R.outcome_reason = R.termination;
    return;
  }
  if (!R.model_mismatch) {
    R.outcome = "converged", R.outcome_reason = "the residuals are consistent with the noise";
    return;
  }
  // The worst cycle: the largest excess over its band of either quantity.
  size_t judged = 0;
  const CycleCheck* worst = nullptr;
  double worst_excess = 0;
  auto excess = [](double fitted, double measured, double tol, double se) { return std::abs(fitted - measured) / (tol * std::abs(measured) + 2 * se); };
  for (const auto& c : R.cycles) {
    if (!c.judged) continue;
    ++judged;
    const double e = std::max(excess(c.energy_fitted, c.energy_measured, c.tolerance, c.energy_se),
                              excess(c.secant_fitted, c.secant_measured, c.tolerance, c.secant_se));
    if (!c.agrees && (!worst || e > worst_excess)) worst = &c, worst_excess = e;
  }
  const bool forced = std::any_of(tests.begin(), tests.end(), [](const Measurement& m) { return m.kind == TestKind::forced; });
  if (worst) {
    R.outcome = "mismatch";
    R.outcome_reason = "the element's loop is outside its band on a cycle of the record: at " + num::shown(worst->amplitude, "m") + " (" +
                       worst->test + ", " + num::plain(worst->t_start, 4) + " to " + num::with_unit(worst->t_end, "s", 4) + ") the work per cycle is " +
                       num::with_unit(worst->energy_fitted, "J", 4) + " fitted against " + num::with_unit(worst->energy_measured, "J", 4) +
                       " measured (" + num::signed_percent(worst->energy_fitted / worst->energy_measured - 1) + "), the secant stiffness " +
                       num::with_unit(worst->secant_fitted, "N/m") + " against " + num::with_unit(worst->secant_measured, "N/m") + " (" +
                       num::signed_percent(worst->secant_fitted / worst->secant_measured - 1) + "); the band is " +
                       num::plain(100 * worst->tolerance, 3) + " % and two standard errors of the measured value";
  } else if (forced && judged > 0) {
    R.outcome = "approximate";
    R.outcome_reason = "model mismatch sample by sample, but the element's work per cycle and secant stiffness agree with the record's own " +
                       std::to_string(judged) + " cycles within their bands (5 % from 10 mm, 10 % below)";
  } else {
    R.outcome = "approximate";
    R.outcome_reason = forced ? "model mismatch sample by sample; the record has no full cycle to judge the loop by"
                              : "model mismatch sample by sample; a decay's loop is not measured (no force channel in its model), so it is not "
                                "judged by cycles";
  }
}

std::string outcome_label(const FitResult& R) {
  std::string s;
  if (R.outcome.empty()) return R.converged ? "converged" : !R.implausible.empty() ? "IMPLAUSIBLE (not converged)" : "NOT CONVERGED";
  if (R.outcome == "approximate")
    s = std::any_of(R.cycles.begin(), R.cycles.end(), [](const CycleCheck& c) { return c.judged; })
            ? "APPROXIMATE (model mismatch; the record's cycles within their bands)"
            : "APPROXIMATE (model mismatch; loops not judged)";
  else if (R.outcome == "mismatch") s = "MISMATCH (loops outside their bands)";
  else if (R.outcome == "not converged") s = "NOT CONVERGED";
  else s = R.outcome;
  if (!R.implausible.empty()) s += ", IMPLAUSIBLE as a freight-wagon link";
  return s;
}

}  // namespace uicfit::fit
