#pragma once
// Fitting the UIC link parameters (k, k1, T0, c) to rig tests with Ceres: automatic start
// values from the physics, multi-start Levenberg-Marquardt on all cores, covariance and
// identifiability from the Jacobian at the optimum, and misfit diagnostics.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fit/preprocess.hpp"
#include "fit/result.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

struct Bound {
  std::optional<double> lo, hi;
};

struct FitOptions {
  ZeroShift zero_shift = ZeroShift::fit;
  bool fit_drift = true;
  std::string loss = "none";  // none | huber:DELTA | cauchy:DELTA (DELTA in noise sigmas)
  std::map<std::string, double> fix;    // parameter -> fixed value (SI)
  std::map<std::string, Bound> bounds;  // parameter -> bounds (SI)
  std::map<std::string, double> start;  // parameter -> start value override (SI)
  int threads = 0;       // 0: all cores
  int max_iterations = 200;
  int starts = 8;
  std::string name;      // joint fits: output stem
  bool profile = false;  // also profile-likelihood intervals (fit --intervals profile)
  bool compare_elements = false;  // decays: refit with the richer link elements and choose by BIC, keep coulomb
  // The link element to fit (friction/element.hpp): a name, or "auto" (the family's candidates, chosen by BIC).
  std::string element = "coulomb";
  // auto: the elements compared (coulomb always among them, as the reference); empty: the default
  // candidates (element_fit.hpp), which leave out clearance.
  std::vector<std::string> candidates;
};

// The 95 % threshold of the profile: the chi-square quantile with one degree of freedom.
inline constexpr double kProfileThreshold = 3.841458820694124;

// A start of the multi-start is abandoned once it is clearly dominated: after kDominatedAfter
// iterations its cost is still above kDominatedFactor times the physics start's optimum (an RMS
// residual above 3.2 times that optimum's). On the bundled records such starts crawl along a valley
// at 10 to 100 times the optimum for 20 to 40 iterations and then reach the same optimum; a start
// that heads for a lower optimum falls below the bar within those iterations. The element refits
// (fit/element_fit.cpp) take coulomb's optimum as the bar, which every richer element reaches.
inline constexpr int kDominatedAfter = 5;
inline constexpr double kDominatedFactor = 10.0;

// Parses "name=value", "name=lo:hi" items; throws Error naming the option on bad input.
void parse_fix(const std::string& item, FitOptions& o);
void parse_bound(const std::string& item, FitOptions& o);
void parse_start(const std::string& item, FitOptions& o);
void validate_loss(const std::string& loss);

// One or several tests of the same kind and direction sharing (k, k1, T0, c).
FitResult fit_tests(const std::vector<Measurement>& tests, const FitOptions& opt);

// Start values from the physics of a decay record (exposed for tests and reports).
struct DecayStart {
  double k, k1, T0, c;         // SI
  double x0, offset, t_rel, drift;
  bool slips = true;           // false: the record looks stick-only (no slip phase seen)
  double amplitude = 0;        // m, largest excursion about the final centre
};
DecayStart decay_start(const PreparedDecay& p);

}  // namespace uicfit::fit
