// Fitting the link to rig tests: the multi-start, the widened search, the continuation at the
// iteration limit, the robust refit and the checks that decide whether a result is "fitted".
#include "fit/fit.hpp"

#include "fit/cycles.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/format.hpp"
#include "common/param_spec.hpp"
#include "fit/cycles.hpp"
#include "fit/element_fit.hpp"
#include "fit/load_law.hpp"
#include "fit/plausibility.hpp"
#include "fit/problem.hpp"

namespace uicfit::fit {

namespace {
// The candidates' fits and their scores (element_fit.hpp, model_selection.hpp), recorded in R.
struct Choice {
  std::vector<ElementFit> fits;
  Selection selection;
};
Choice choose_element(const Problem& P, const RunOutput& best, const std::vector<Element>& candidates, const FitOptions& opt,
                      FitResult& R, bool family) {
  Choice C{refit_elements(P, best, candidates, opt, family), {}};
  std::vector<Candidate> c;
  for (const auto& f : C.fits) c.push_back(f.candidate);
  C.selection = select_element(c);
  const Selection& S = C.selection;
  for (size_t i = 0; i < C.fits.size(); ++i) {
    const ElementFit& f = C.fits[i];
    FitResult::ElementCandidate e{f.element.name(), {}, f.candidate.parameters, f.candidate.cost, S.scores[i].aic, S.scores[i].bic,
                                  S.scores[i].lr, S.scores[i].p_value, f.candidate.converged, f.termination, {}};
    const auto specs = f.element.specs();
    for (size_t j = 0; j < f.params.size(); ++j) e.params.push_back({std::string(specs[j].name), f.params[j]});
    for (size_t b = 0; b < P.blocks.size() && b < f.nuis.size(); ++b) {
      NuisanceEstimate ne{P.blocks[b].name, {}};
      for (size_t k = 0; k < f.nuis[b].size(); ++k) ne.values.push_back({P.blocks[b].nuis_names[k], f.nuis[b][k] * P.blocks[b].nuis_scale[k]});
      e.nuisance.push_back(std::move(ne));
    }
    R.element_candidates.push_back(std::move(e));
  }
  R.element_chosen = S.chosen, R.element_delta_bic = S.delta_bic;
  return C;
}

// The candidates of --element: auto, the family's; a named element, coulomb beside it (the
// likelihood ratio's reference). Refused for what is not written yet.
std::vector<Element> element_candidates(const FitOptions& opt) {
  if (opt.element == "auto" && !opt.candidates.empty()) {
    std::vector<Element> c{Element::parse("coulomb")};
    for (const std::string& n : opt.candidates) {
      Element e = Element::parse(n);
      if (std::any_of(c.begin() + 1, c.end(), [&](const Element& o) { return o.name() == e.name(); }))
        throw Error("--candidates: " + e.name() + " is named twice");
      if (e.kind != ElementKind::coulomb) c.push_back(e);
    }
    return c;
  }
  if (!opt.candidates.empty()) throw Error("--candidates: the elements auto compares; with --element " + opt.element + " there is no comparison");
  if (opt.element == "auto") return default_candidates();
  const Element e = Element::parse(opt.element);
  if (e.kind == ElementKind::coulomb) return {e};
  return {Element::parse("coulomb"), e};
}

// --fix, --bound and --start name parameters of the fit's element: coulomb's four, or those of
// the element --element names; auto compares elements with different parameters.
void check_option_names(const FitOptions& opt) {
  std::vector<std::pair<std::string, std::string>> named;  // (option, parameter)
  for (const auto& [n, v] : opt.fix) named.push_back({"fix", n});
  for (const auto& [n, v] : opt.bounds) named.push_back({"bound", n});
  for (const auto& [n, v] : opt.start) named.push_back({"start", n});
  if (named.empty()) return;
  if (opt.element == "auto")
    throw Error("--element auto: --" + named[0].first + " " + named[0].second + " names one element's parameter, and auto compares elements "
                "with different ones: name the element (--element sliders:2, two-level, progressive ...)");
  const Element e = Element::parse(opt.element);
  const auto specs = e.specs();
  for (const auto& [option, n] : named)
    if (!find_spec(specs, n))
      throw Error("--" + option + " " + n + ": not a parameter of element " + e.name() + " (" + spec_names(specs) + ")");
}

// The fit of the element chosen by --element (auto: by BIC) as the result, judged plausible by its
// own parameters; coulomb chosen: R as it is.
FitResult fit_with_element(const Setup& S, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                           const FitOptions& opt, FitResult R) {
  const Choice C = choose_element(S.P, runs[best], element_candidates(opt), opt, R, opt.element == "auto");
  const std::string wanted = opt.element == "auto" ? C.selection.chosen : Element::parse(opt.element).name();
  if (wanted == "coulomb") return R;
  const auto it = std::find_if(C.fits.begin(), C.fits.end(), [&](const ElementFit& f) { return f.element.name() == wanted; });
  FitResult E = assemble_element(S.P, tests, runs, best, opt, *it);
  if (opt.profile) profile_element_intervals(S.P, *it, opt, E);
  E.element_candidates = R.element_candidates, E.element_chosen = R.element_chosen, E.element_delta_bic = R.element_delta_bic;
  E.loads = R.loads;
  // Plausible as the element that is reported, by its own parameters (issue 45), not the
  // coulomb fit's it started from.
  check_plausibility(E, tests);
  if (const double q = robust_over_noise(S.P, runs[best]); q > kFarAboveNoise)
    E.warnings.push_back("the coulomb fit it started from had residuals " + num::plain(q, 4) + " x the noise level");
  return E;
}

// The physics start missed the data by far (its best run at `first` times the noise): a 24-point
// global design over the physical ranges joins the runs. Returns the warning that says so.
std::string widen_search(const Setup& S, double mass, double first, const FitOptions& opt, std::vector<RunOutput>& runs, size_t& best) {
  auto more = run_starts(S.P, S.start, opt, global_design(S.start, mass, 24), false);
  for (auto& r : more) runs.push_back(std::move(r));
  best = best_run(runs);
  char b[200];
  std::snprintf(b, sizeof b, "the physics start's best residual was %.3g x the noise: the search widened to a 24-point "
                "global design over the physical ranges; best now %.3g x the noise", first, robust_over_noise(S.P, runs[best]));
  return b;
}

// Outliers in a plain fit: the Huber estimate (D = 3) of the same data shows whether they moved
// the result; beyond 2 standard errors the plain estimate is not reported as fitted.
void check_outlier_influence(const Problem& P, const RunOutput& run, const FitOptions& opt, FitResult& R) {
  const RunOutput rob = robust_refit(P, run, opt, parse_loss("huber:3"));
  std::string moved;
  // Against the white-noise precision: outliers lift the residuals' correlation (a spike lifts its
  // neighbourhood's fit), which widens the Newey-West errors by the very effect being measured.
  for (int i = 0; i < 4; ++i)
    if (const auto se = R.params[i].wald_se ? R.params[i].wald_se : R.params[i].std_error; se && *se > 0) {
      const double d = (rob.theta[i] - run.theta[i]) * P.scale[i] / *se;
      if (std::abs(d) > 2) moved += (moved.empty() ? "" : ", ") + R.params[i].name + " by " + format_double(std::round(d * 10) / 10) + " SE";
    }
  if (moved.empty()) return;
  R.converged = false;
  R.termination = "the outlier bursts move the estimate (a robust refit moves " + moved +
                  "): refit with --loss huber:3; the plain least-squares result is not reported as fitted";
  R.warnings.insert(R.warnings.begin(), "not converged: " + R.termination);
}

// A decay fit whose residuals stay far above the noise has not reached the data, whatever the
// optimiser's own verdict.
void check_reached_data(const Problem& P, const RunOutput& run, FitResult& R) {
  const double q = robust_over_noise(P, run);
  if (!(q > kFarAboveNoise)) return;
  char b[300];
  std::snprintf(b, sizeof b, "residuals %.3g x the noise level (robust scale, 1.4826 MAD): the optimiser did not reach the data (a start outside "
                "the basin, a record the model cannot describe, or a wrong noise level); no result is reported as fitted", q);
  R.converged = false;
  R.termination = b;
  if (std::any_of(R.warnings.begin(), R.warnings.end(), [](const std::string& w) { return w.find("outlier burst") != std::string::npos; }))
    R.termination += "; the record has outlier bursts (see the warnings): --loss huber:3 may reach it";
  R.warnings.insert(R.warnings.begin(), std::string("not converged: ") + b);
}

// Decays in which the physics saw no slip are explained by the stuck link (k + k1 and c). A run that
// slips just inside the record's excursion fits the noise a little better: one fit in five of a
// 1 mm pull-out below T0 / k1 = 1.3 mm did so and reported k, k1 and T0 as identified
// (tests/design/design_study_test.cpp). A slip is kept only when it lowers the sum of squared
// residuals (noise sigmas) by more than chi^2_2(0.999) = 13.8 (two parameters more than the stuck
// link's) against the same run re-solved with its slider limit beyond reach. Asked only where the
// fitted slip displacement T0 / k1 is more than a third of the largest excursion (the physics
// start's slip detection sees such slips in noise too), so a record that slips over most of its
// travel costs no second solve.
inline constexpr double kSlipEvidence = 13.8, kMarginalSlip = 3.0, kNegligibleSlider = 0.01;
void prefer_stuck_link(const Problem& P, const FitOptions& opt, std::vector<RunOutput>& runs, size_t& best) {
  if (std::any_of(P.blocks.begin(), P.blocks.end(), [](const Block& b) { return b.kind != TestKind::decay; })) return;
  if (P.fixed[2] || !decay_slips(P, run_values(P, runs[best]))) return;
  double reach = 0;  // m, the largest excursion
  for (const auto& b : P.blocks) reach = std::max(reach, b.amplitude);
  const double r = runs[best].theta[2] * P.scale[2] / (runs[best].theta[1] * P.scale[1]);  // m, fitted T0 / k1
  const double T0_fit = runs[best].theta[2] * P.scale[2], stuck_k = (runs[best].theta[0] * P.scale[0] + runs[best].theta[1] * P.scale[1]);
  // A slip over most of the excursion with a slider that carries its share: the records demand it.
  // (A slider of a hundredth of the stuck spring's force at the excursion that slips throughout
  // is the stuck link in disguise.)
  if (reach > kMarginalSlip * r && T0_fit > kNegligibleSlider * stuck_k * reach) return;
  // The stuck link from the best run's values with the slider limit beyond reach, its release times
  // moved by up to 15 ms: a slip at the release trades against an early release time (8 of the
  // 200 records above), and from that release the stuck link's descent does not find the later one.
  const double T0 = std::min(P.bounds[2].second, 3 * std::max(runs[best].theta[2] * P.scale[2], runs[best].theta[1] * P.scale[1] * reach));
  RunOutput stuck;
  stuck.outcome.cost = std::numeric_limits<double>::infinity();
  for (double shift : {0.0, -0.015, -0.0075, 0.0075, 0.015}) {  // s
    RunOutput from = runs[best];
    from.theta[2] = T0 / P.scale[2];
    for (size_t b = 0; b < P.blocks.size(); ++b) {
      const auto& B = P.blocks[b];
      const double t = std::clamp(from.nuis[b][2] * B.nuis_scale[2] + shift, B.nuis_bounds[2].first, B.nuis_bounds[2].second);
      from.nuis[b][2] = t / B.nuis_scale[2];
    }
    if (RunOutput run = solve_from(P, from, opt); run.outcome.cost < stuck.outcome.cost) stuck = std::move(run);
  }
  stuck.outcome.start = runs[best].outcome.start;
  if (!std::isfinite(stuck.outcome.cost) || decay_slips(P, run_values(P, stuck))) return;
  if (2 * (stuck.outcome.cost - runs[best].outcome.cost) > kSlipEvidence) return;
  runs.push_back(std::move(stuck));
  best = runs.size() - 1;
}
}  // namespace

FitResult fit_tests(const std::vector<Measurement>& tests, const FitOptions& asked) {
  const auto t_begin = std::chrono::steady_clock::now();
  check_option_names(asked);
  // With another element the coulomb fit is its start, free; the element's fit takes the user's
  // --fix, --bound and --start (fit_with_element).
  FitOptions opt = asked;
  if (opt.element != "coulomb") opt.fix.clear(), opt.bounds.clear(), opt.start.clear();
  const Setup S = setup_problem(tests, opt);
  std::vector<RunOutput> runs = run_starts(S.P, S.start, opt, start_design(S.start, std::max(opt.starts, 1)), true);
  size_t best = best_run(runs);
  const double first = robust_over_noise(S.P, runs[best]);
  // With records of both kinds (a joint fit), the decays' checks run and a decay's mass scales the search.
  const auto first_decay = std::find_if(tests.begin(), tests.end(), [](const Measurement& m) { return m.kind == TestKind::decay; });
  const bool decays = first_decay != tests.end();
  const std::string widened =
      decays && first > kFarAboveNoise && !opt.fix.size() ? widen_search(S, first_decay->mass, first, opt, runs, best) : "";
  if (decays) prefer_stuck_link(S.P, opt, runs, best);
  // The iteration limit is no verdict on a start that was still descending: one continuation.
  if (!runs[best].outcome.converged && runs[best].outcome.termination.rfind("NO_CONVERGENCE", 0) == 0) {
    RunOutput more = solve_from(S.P, runs[best], opt);
    more.outcome.start = runs[best].outcome.start;
    more.outcome.iterations += runs[best].outcome.iterations;
    runs[best] = std::move(more);
  }
  if (const RobustLoss L = parse_loss(opt.loss); L.kind != RobustLoss::none) runs[best] = robust_refit(S.P, runs[best], opt, L);
  FitResult R = assemble(S.P, tests, runs, best, opt);
  // Outliers in a plain fit: the Huber estimate (D = 3) of the same data shows whether they
  // moved the result; beyond 2 standard errors the plain estimate is not reported as fitted.
  if (R.outlier_bursts > 0 && opt.loss == "none" && R.converged) check_outlier_influence(S.P, runs[best], opt, R);
  if (!widened.empty()) R.warnings.insert(R.warnings.begin(), widened);
  if (decays && opt.fix.size() < 4) check_reached_data(S.P, runs[best], R);
  for (const auto& m : tests) R.loads.push_back(record_load(m));
  check_plausibility(R, tests);
  if (opt.element != "coulomb") {
    R = fit_with_element(S, tests, runs, best, asked, std::move(R));
    if (R.element != "coulomb") {
      judge_outcome(R, tests);
      R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
      return R;
    }
  } else if (opt.compare_elements || R.model_mismatch) {
    // A plain fit whose residuals are systematic asks the family whether a richer element
    // explains the record; with --compare-elements the choice is shown whatever the residuals.
    try {
      if (const Choice C = choose_element(S.P, runs[best], default_candidates(), opt, R, true); !C.selection.hint.empty())
        R.warnings.push_back(C.selection.hint + ": refit with --element auto");
    } catch (const Error& e) {
      if (opt.compare_elements) throw;
      R.warnings.push_back(std::string("the element choice on the mismatched record failed: ") + e.what());
    }
  }
  if (opt.profile) {
    profile_intervals(S.P, runs[best], opt, R);
    if (!R.params[2].identifiable) profile_ratio(S.P, runs[best], opt, R);
  }
  judge_outcome(R, tests);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
  return R;
}

}  // namespace uicfit::fit
