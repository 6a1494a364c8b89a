#pragma once
// Planning a rig test before it is run (issue #48): the standard errors a fit of planned records
// will have, from the information matrix of the exact model's own derivatives.
//
// A planned record i (a decay released from x0 after a hold, or a forced sine) gives residuals
// r = (model(p, q_i) - data) / sigma in noise sigmas, p the link's parameters, q_i its own
// nuisances as `uicfit fit` fits them (decay: x0, zero offset, release time, drift; forced: force
// offset, the branches' initial fraction). With J_i = dr / d(q_i, p) at the expected values,
//   J_i = Q [R_qq R_qp; 0 R_pp]   (Householder QR, the nuisance columns first),
// the information on p with q_i profiled out is R_pp^T R_pp (the Schur complement), and a plan's
//   I(plan) = sum_i R_pp,i^T R_pp,i,   Cov(p) = I^+   (fit/uncertainty.hpp, noise known),
// with the parameters along I's null space reported as not identifiable and the named
// combinations (k + k1, T0 / k1, ...) that stay identifiable. A function g(p) (the loop
// quantities: friction/loop_quantities.hpp) has variance grad g^T Cov grad g, when grad g is
// orthogonal to the null space. The prediction is the fit's white-noise Wald interval at the
// expected link: it holds where the fit is near linear over its standard errors (checked by
// simulation, tests/design/).
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json_fwd.hpp>

#include "fit/result.hpp"
#include "friction/element.hpp"
#include "friction/loop_quantities.hpp"
#include "io/measurement.hpp"

namespace uicfit::design {

// A candidate rig test.
struct Candidate {
  TestKind kind = TestKind::decay;
  double x0 = 0;         // m, decay: pull-out (release displacement)
  double length = 0;     // s, decay: the whole record, the hold before the release included
  double amplitude = 0;  // m, forced: sine amplitude
  double frequency = 0;  // Hz, forced
  double cycles = 0;     // forced: number of cycles recorded
  double load = 0;       // N, vertical load of the test (0: the expected link's own), for a load law
  double mass = 0;       // kg, moving mass at that load (0: the rig's, Setup::mass)
  // "48@8": pull-out in mm @ record length in s; "25@0.5@6": amplitude in mm @ frequency in Hz @
  // cycles; either followed by "@LOAD_KN" (and a decay's "@MASS_KG") for a load law's plan.
  // Error naming the option and what is expected.
  static Candidate parse_decay(const std::string& text);
  static Candidate parse_forced(const std::string& text);
  std::string label() const;  // "decay 48 mm, 8 s"
  std::string spec() const;   // as typed: "48@8", "25@0.5@6"
  double duration() const;    // s, the record's length
};

// "decay", "forced", or "decay+forced" for a plan of both kinds (uicfit fit --joint fits them together).
std::string plan_kind(const std::vector<Candidate>& candidates, const std::vector<size_t>& plan);

// The expected link, the rig and the acquisition.
struct Setup {
  Element element;
  std::vector<double> link;  // SI, in element.specs() order
  std::string link_source;   // where the values came from
  std::vector<std::string> warnings;  // about the link's source (a fit far from its record)
  double mass = 0;           // kg, moving mass (decays)
  double noise_x = 0;        // m, displacement noise of a decay record (1 sigma)
  double noise_F = 0;        // N, force noise of a forced record (1 sigma)
  double rate = 200;         // Hz, sampling rate
  double hold = 0.5;         // s, held before the release
  bool fit_drift = true;     // the fit's drift nuisance (fit --no-drift: held at 0)
  std::vector<double> loop_amplitudes{1e-3, 2e-3, 5e-3, 10e-3, 20e-3};  // m
  // A load law's plan (fit --load-law; coulomb only), on when a candidate names its load: the link
  // at load N is p(N) = link (N / link_load)^exponent, the plan's parameters the law's, each
  // p_ref at N_ref (the geometric mean of the plan's loads, as the law's fit takes it) and the free
  // exponents (k1's and c's; with free_exponents k's and T0's too).
  bool law = false;
  double link_load = 0;                      // N, the load at which `link` holds
  std::vector<double> exponents{1, 1, 1, 1};  // the expected law's, per link parameter
  bool free_exponents = false;
  // The parameters a prediction reports: the element's, or the law's (k, k1, T0, c at N_ref, then
  // alpha_k1, alpha_c, or all four alpha_*).
  std::vector<std::string> parameter_names() const;
  // The setup at candidate c's load and mass (the link by the law).
  Setup at(const Candidate& c) const;
  void check() const;  // Error naming the value that is out of range
};

// A target on one parameter: a relative (value, 0.01 for 1 %) or an absolute standard error (SI).
struct Target {
  std::string param;
  double value = 0;
  bool relative = true;
  double standard_error(double estimate) const { return relative ? value * std::abs(estimate) : value; }
};
// "T0=1%,k1=5%", "T0=20" (SI): Error naming a parameter the plan does not have (Setup::parameter_names).
std::vector<Target> parse_targets(const std::string& text, const Setup& s);

// One candidate's information on the link parameters, its nuisances profiled out.
struct TestInformation {
  Candidate test;
  std::vector<double> link;  // SI, the expected link at the test's load
  double load = 0;           // N, the test's load (law plans)
  Eigen::MatrixXd factor;  // R_pp: factor^T factor the information in the scaled coordinates p / |p|
  bool slips = true;       // a branch slips in the expected record
  size_t samples = 0;
  std::vector<std::string> notes;
};
TestInformation information(const Setup& s, const Candidate& c);

// The slip displacement of the expected link: the smallest branch radius T0_i / k1_i (two-level:
// the static breakout T0s / k1), below which no branch slips (m).
double slip_displacement(const Element& e, const std::vector<double>& p);

struct QuantityError {
  std::string name, unit;  // "energy per cycle", "J"
  double amplitude = 0;    // m
  double value = 0;        // SI
  std::optional<double> std_error;  // none: not identified by the plan
};

struct Prediction {
  std::vector<size_t> tests;  // candidate indices, repeats allowed (a test run twice)
  std::vector<std::string> names, units;         // the parameters (Setup::parameter_names)
  std::vector<double> values;                    // their expected values (a law's: at N_ref)
  double N_ref = 0;                              // N, a law plan's reference load
  std::vector<std::optional<double>> std_error;  // per parameter (SI); none: not identifiable
  std::vector<fit::Combination> combinations;    // identifiable where a parameter is not
  std::vector<QuantityError> loops;
  double rig_time = 0;          // s, the records' lengths summed
  std::optional<double> worst;  // largest standard error / target over the targets; none: a target not identified
  std::string worst_param;      // the target that sets `worst`
  bool meets = false;
  // The largest relative change of an identified parameter's standard error when the link moves by
  // two of its predicted standard errors along any parameter (both ways): the prediction is a
  // linearisation, and a plan whose errors change by more than kMaxNonlinearity within that
  // neighbourhood (a record that barely slips) does not get the errors it predicts.
  std::optional<double> nonlinearity;
  bool reliable() const { return !nonlinearity || *nonlinearity <= kMaxNonlinearity; }
  static constexpr double kMaxNonlinearity = 0.2;
};

// A test that slips, but reaches less than this many times T0 / k1, makes its plan's prediction
// unreliable (Prediction::nonlinearity infinite): the study of tests/design/ found its spread far
// beyond the prediction although the linearised errors hardly move within two standard errors.
inline constexpr double kMinSlipMargin = 3.0;
// Prediction::nonlinearity of plan p, in place.
void check_linearity(const Setup& s, const std::vector<Candidate>& candidates, Prediction& p);

// The loop quantities' values and SI gradients at the expected link (friction/loop_quantities.hpp),
// once per design.
std::vector<LoopQuantityRow> loop_gradients(const Setup& s);

Prediction predict(const Setup& s, const std::vector<TestInformation>& info, const std::vector<size_t>& plan,
                   const std::vector<Target>& targets, const std::vector<LoopQuantityRow>& loops);

struct SearchOptions {
  int max_tests = 4;  // the largest plan the search builds
  int beam = 24;      // plans of each size kept for the next (sizes 3 and up)
};

struct Design {
  Setup setup;
  std::vector<Candidate> candidates;  // those planned
  std::vector<std::string> skipped;   // candidates of a kind whose noise is not known, with the option that gives it
  std::vector<TestInformation> info;
  std::vector<Target> targets;
  std::vector<Prediction> each;      // each candidate alone
  std::vector<Prediction> together;  // all candidates of one kind together (one per kind present), then all of both kinds
  std::optional<Prediction> plan;    // the recommended plan (with targets), or the nearest
  bool targets_met = false;
  std::string limit;                 // with targets unmet: what limits the plan
  size_t plans_evaluated = 0;
  size_t unreliable = 0;             // plans that met the targets on paper but failed the linearity check
  static std::string criterion();    // the search's rule, for the JSON, terminal and page
};

Design run_design(const Setup& s, const std::vector<Candidate>& candidates, const std::vector<Target>& targets,
                  const SearchOptions& search = {});

nlohmann::json design_json(const Design& d);
std::string design_table(const Design& d);  // the terminal's table

}  // namespace uicfit::design
