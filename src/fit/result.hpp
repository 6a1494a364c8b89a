#pragma once
// What a fit returns: estimates with honest uncertainty, identifiability, diagnostics,
// provenance. Values in SI.
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace uicfit::fit {

// One point of a profile likelihood: the parameter held at `value` (SI), every other parameter
// and nuisance re-optimised; lr = N ln(C / C_min), the likelihood-ratio statistic with the noise
// variance profiled out.
struct ProfilePoint {
  double value, lr;
};

struct ParamEstimate {
  std::string name, unit;
  double value = 0;
  std::optional<double> std_error;           // absent when fixed or not identifiable
  std::optional<std::array<double, 2>> ci95;
  bool fixed = false;
  bool identifiable = true;
  bool at_bound = false;
  std::optional<double> lower_bound;  // for a parameter only bounded from below
  std::string note;
  // Profile-likelihood interval (fit --intervals profile): where lr crosses the 95 % chi-square
  // threshold on each side; a side that never crosses is unbounded (absent).
  bool profiled = false;
  std::optional<double> profile_lo, profile_hi;
  std::vector<ProfilePoint> profile;  // sorted by value
  // Both standard errors (issue 45): white-noise Wald, s^2 (J^T J)^+, and Newey-West (robust to
  // correlated residuals, fit/uncertainty.hpp); std_error and ci95 are the reported one's
  // (FitResult::interval).
  std::optional<double> wald_se, hac_se;
};

// A loop quantity of the fitted element (friction/loop_quantities.hpp): energy per cycle and secant
// stiffness at an amplitude, or the breakout force, with its delta-method standard error from the
// fit's covariance (none where the fit does not identify it).
struct LoopResult {
  std::string name, unit;
  double amplitude = 0;  // m (0: the breakout force)
  double value = 0;      // SI
  std::optional<double> std_error;
};

// One cycle of a forced record (fit/cycles.hpp): its work and secant stiffness measured and of the
// fitted element along the same path.
struct CycleCheck {
  std::string test;
  double t_start = 0, t_end = 0;               // s
  double amplitude = 0;                        // m, half the cycle's displacement range
  double energy_measured = 0, energy_fitted = 0, energy_se = 0;  // J
  double secant_measured = 0, secant_fitted = 0, secant_se = 0;  // N/m
  double tolerance = 0;                        // -, the relative band
  bool judged = false, agrees = true;
};

struct Combination {  // an identifiable function of the parameters, e.g. k + k1
  std::string name, unit;
  double value = 0, std_error = 0;
};

// A function of the parameters profiled on its own (fit --intervals profile): T0 / k1 of a record
// that never slipped, which the data bound from below only.
struct ProfiledCombination {
  std::string name, unit;
  double value = 0;
  std::optional<double> lo, hi;       // 95 % profile crossings; absent: unbounded on that side
  std::vector<ProfilePoint> profile;  // sorted by value
};

struct NuisanceEstimate {
  std::string test;
  std::vector<std::pair<std::string, double>> values;  // name -> SI value
  // Throws Error when the fit has no such nuisance value for this test.
  double get(const std::string& name) const;
};

struct StartOutcome {
  std::array<double, 4> start{};  // k, k1, T0, c
  double cost = 0;
  int iterations = 0;
  bool converged = false;
  bool abandoned = false;  // stopped as dominated by the physics start (fit.hpp, kDominatedFactor)
  std::string termination;
};

struct TestDiagnostics {
  std::string test;
  double residual_rms = 0;   // in the test's measurement unit (m or N)
  double noise_sigma = 0;
  double runs_z = 0;         // Wald-Wolfowitz runs test of residual signs (negative: too few runs)
  double lag1_autocorr = 0;
  double window_lo = 0, window_hi = 0;  // s, active window of the low-frequency test
  size_t block = 0;                     // samples per block
  double lowfreq_z = 0;                 // Wilson-Hilferty score of the block-mean chi^2
  bool systematic_misfit = false;
  // Decay: where noise_sigma comes from (fit/noise.hpp), its white part, the recorder step and
  // the two estimates behind it (NaN: not available). Forced tests leave them empty.
  std::string noise_source;
  double noise_white = 0, quantum = 0;                 // m
  double noise_hold = std::nan(""), noise_final = std::nan("");  // m
};

struct Source {
  std::string csv, toml, csv_sha256, toml_sha256;
};

// A decay's force channel against the fitted link force along the fitted motion (fit/plausibility.hpp).
struct ForceCheck {
  std::string test;
  double ratio = 1, ratio_se = 0;  // F_meas = ratio F_link + offset
  double offset = 0;               // N
  bool agrees = true;
};

struct FitResult {
  std::vector<std::string> tests;
  std::string name;  // output file stem
  std::string kind, direction;
  // The link element (friction/element.hpp) and its parameters in its order: coulomb's k, k1, T0, c;
  // sliders:N's k, k1, T0, k1_2, T0_2, ..., c; two-level's k, k1, T0s, T0k, c.
  std::string element = "coulomb";
  std::vector<ParamEstimate> params;
  std::vector<Combination> combinations;
  std::vector<ProfiledCombination> profiled_combinations;
  std::vector<NuisanceEstimate> nuisance;
  std::vector<std::string> corr_names;
  std::vector<std::vector<double>> correlation;  // NaN where undefined
  double residual_rms = 0, noise_sigma = 0;       // pooled, in the data unit
  size_t residual_count = 0;                      // residuals of all tests together
  std::string data_unit;                          // "m" (decay) or "N" (forced)
  bool converged = false;
  std::string termination;
  int iterations = 0;
  int starts = 0;
  double seconds = 0;
  double gradient_norm = 0;
  std::vector<std::string> active_bounds;
  std::vector<TestDiagnostics> diagnostics;
  std::vector<StartOutcome> start_outcomes;
  std::vector<std::string> warnings;
  std::vector<Source> sources;
  std::string zero_shift, loss;
  std::vector<double> masses;  // kg, per test
  std::vector<double> loads;   // N, per test: the vertical load it was tested at (vertical_load, else mass x g)
  bool model_mismatch = false;
  // Which standard errors the fit reports (issue 45): "wald" while the residuals are white, else
  // "newey-west" (its bandwidth per test, in residual samples).
  std::string interval = "wald";
  std::vector<size_t> hac_bandwidth;
  // The loop quantities the wagon feels (issue #45): at 1, 2, 5, 10 and 20 mm and the records' own
  // largest amplitude, and the breakout force.
  std::vector<LoopResult> loops;
  // A forced record's own cycles beside the element's (fit/cycles.hpp), and the fit's outcome:
  // "converged", "approximate" (mismatch sample by sample, the loops within their bands),
  // "mismatch" (a loop outside its band), "implausible", "not converged"; the reason in words.
  std::vector<CycleCheck> cycles;
  std::string outcome, outcome_reason;
  // Physical plausibility (fit/plausibility.hpp): what is outside the declared ranges or
  // disagrees with the record's force channel, with the slip it most likely is. Non-empty:
  // not converged, whatever the optimiser said (optimizer_converged).
  std::vector<std::string> implausible;
  std::vector<ForceCheck> force_checks;
  bool optimizer_converged = false;
  size_t outlier_bursts = 0;  // residual bursts beyond 6 noise sigma (all tests)
  // fit --element, --compare-elements (issue #30): every candidate element refitted to the decays,
  // with its parameters (name, SI value), cost, AIC, BIC, likelihood ratio against coulomb and the
  // choice; the result above is `element`'s.
  struct ElementCandidate {
    std::string element;
    std::vector<std::pair<std::string, double>> params;
    int free_parameters = 0;
    double cost = 0, aic = 0, bic = 0;
    std::optional<double> lr, lr_p_value;
    bool converged = false;
    std::string termination;
    std::vector<NuisanceEstimate> nuisance;  // per test, at the candidate's own optimum
  };
  std::vector<ElementCandidate> element_candidates;
  std::string element_chosen;           // empty: not compared
  std::optional<double> element_delta_bic;  // coulomb's BIC minus the chosen one's
};

}  // namespace uicfit::fit
