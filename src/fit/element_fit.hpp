#pragma once
// The element choice on a fit's decay records (issue #30, `fit --compare-elements`): the records
// of a coulomb fit refitted with each richer element, by the same residuals (the blocks' samples,
// noise levels and weights; each decay's nuisances), the physical block the element's, started
// from the coulomb solution; then fit/model_selection.hpp's choice by BIC, with the likelihood
// ratio against coulomb refitted the same way. Inside the fit (not a public interface).
#include <string>
#include <vector>

#include "fit/model_selection.hpp"
#include "fit/problem.hpp"
#include "friction/element.hpp"

namespace uicfit::fit {

struct ElementFit {
  Element element;
  std::vector<double> params;  // SI, in element.specs() order
  Candidate candidate;
  std::string termination;
  std::vector<std::vector<double>> nuis;  // each block's nuisances at the optimum (scaled as the blocks')
  std::vector<bool> fixed;                // per parameter: held by --fix (empty: none)
};

// f's residual blocks in pb (every block of P), on f's parameters in their own coordinates scaled
// by their values (theta, out: ones) and its nuisances (nuis, out); returns the scales (SI). For
// the Jacobian at the optimum (assemble.cpp).
std::vector<double> add_element_residuals(ceres::Problem& pb, const Problem& P, const ElementFit& f, std::vector<double>& theta,
                                          std::vector<std::vector<double>>& nuis);

// `coulomb` is the coulomb fit's run (its scaled values). Each element is fitted from a few
// splits of the coulomb solution; the best converged start counts. abandon_dominated: a start
// still above kDominatedFactor times coulomb's cost after kDominatedAfter iterations is stopped
// (the family's comparison, where speed counts; a named element's starts run to the end).
std::vector<ElementFit> refit_elements(const Problem& P, const RunOutput& coulomb, const std::vector<Element>& elements,
                                       const FitOptions& opt, bool abandon_dominated);

// The result of a fit whose element is f's (fit --element): the coulomb fit's records, runs and
// options with f's estimates, uncertainty from the Jacobian at f's optimum, nuisances and residual
// diagnostics (the active windows are the coulomb fit's). Defined in assemble.cpp.
FitResult assemble_element(const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                           const FitOptions& opt, const ElementFit& f);

// f re-optimised with its parameter `held` at `value` (SI), warm-started from f: the profile's
// step (fit/profile.cpp). Two-level's partner limit moves along where the held one would cross it;
// a value that breaks the branches' order gives an infinite cost (the profile's side ends there).
ElementFit solve_element_held(const Problem& P, const ElementFit& f, size_t held, double value, const FitOptions& opt);

// Profile-likelihood intervals of each parameter of the element fit f into R (its result, in
// f's parameter order), as profile_intervals does for coulomb's. Defined in profile.cpp.
void profile_element_intervals(const Problem& P, const ElementFit& f, const FitOptions& opt, FitResult& R);

// The candidates of the default comparison: coulomb, sliders:2, two-level, progressive, iwan. Not
// clearance: on the measured damper (issue 45) the play wins the pointwise likelihood while its
// work per cycle misses the record's by more than sliders:2's, so a play is compared only where
// the user names it (fit --candidates).
std::vector<Element> default_candidates();

}  // namespace uicfit::fit
