// The result of a fit at its best start: estimates, uncertainty and identifiability from the
// Jacobian, the bound of a slider that never slipped, nuisances and per-test diagnostics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/element_fit.hpp"
#include "fit/problem.hpp"
#include "fit/signal.hpp"
#include "fit/uncertainty.hpp"
#include "friction/loop_quantities.hpp"
#include "friction/uic_link.hpp"
#include "io/text_file.hpp"

namespace uicfit::fit {

namespace {

// Samples whose residual exceeds 6 noise sigmas (p ~ 2e-9 each for Gaussian noise): isolated
// outliers or bursts (flagged samples at most 2 apart), named with their times; beyond this share
// of the record they are the model's mismatch and said so.
constexpr double kMismatchShare = 0.10;
std::optional<std::string> outlier_warning(const Block& B, const std::vector<double>& r, const std::string& loss, size_t& count) {
  std::vector<std::pair<size_t, size_t>> bursts;  // first, last sample
  for (size_t i = 0; i < r.size(); ++i) {
    if (!(std::abs(r[i]) > 6 * B.sigma)) continue;
    if (!bursts.empty() && i <= bursts.back().second + 2) bursts.back().second = i;
    else bursts.push_back({i, i});
  }
  if (bursts.empty()) return std::nullopt;
  size_t samples = 0;
  for (const auto& b : bursts) samples += b.second - b.first + 1;
  // Beyond a tenth of the record the "outliers" are the model's misfit, not the record's: a robust
  // loss would only hide that (issue 45).
  const double share = static_cast<double>(samples) / static_cast<double>(r.size());
  if (share > kMismatchShare)
    return std::to_string(samples) + " of " + std::to_string(r.size()) + " samples (" + num::plain(100 * share, 3) +
           " %) lie beyond 6 noise sigma: that is model mismatch, not outliers (the element does not describe the record there), "
           "and a robust loss would hide it rather than fit it";
  count += bursts.size();
  const std::vector<double>& tt = B.kind == TestKind::decay ? B.t : B.forced_t;
  std::string times;
  for (size_t k = 0; k < bursts.size() && k < 12; ++k)
    times += (k ? ", " : "") + (bursts[k].first < tt.size() ? num::plain(tt[bursts[k].first], 5) : std::to_string(bursts[k].first));
  if (bursts.size() > 12) times += ", ...";
  std::string msg = std::to_string(bursts.size()) + " outlier burst(s) (" + std::to_string(samples) + " samples beyond 6 noise sigma) at " +
                    (tt.empty() ? "samples " + times : "t = " + times + " s");
  msg += loss == "none" ? ": they pull the estimate and inflate the standard errors; refit with --loss huber:3"
                        : ": down-weighted by the robust loss (" + loss + ")";
  return msg;
}

// The tests, their files and warnings, the options and every start's outcome.
void describe_run(FitResult& R, const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs,
                  size_t best, const FitOptions& opt) {
  for (const auto& t : tests) {
    R.tests.push_back(t.name);
    R.masses.push_back(t.mass);
    // A record given as arrays (the library, the Python module) has no file behind it.
    Source src{t.csv_path.string(), t.toml_path.string(), t.csv_path.empty() ? "" : io::sha256_file(t.csv_path),
               t.toml_path.empty() ? "" : io::sha256_file(t.toml_path)};
    R.sources.push_back(src);
    for (const auto& w : t.warnings) R.warnings.push_back(w);
  }
  for (const auto& B : P.blocks)
    for (const auto& w : B.warnings) R.warnings.push_back(B.name + ": " + w);
  R.name = opt.name.empty() ? tests[0].name : opt.name;
  // Records of both kinds (a joint fit of decays and forced tests): residuals pooled in noise sigmas.
  const bool mixed = std::any_of(tests.begin(), tests.end(), [&](const Measurement& t) { return t.kind != tests[0].kind; });
  R.kind = mixed ? "decay+forced" : to_string(tests[0].kind);
  R.direction = to_string(tests[0].direction);
  R.data_unit = mixed ? "sigma" : tests[0].kind == TestKind::decay ? "m" : "N";
  const bool any_decay = std::any_of(tests.begin(), tests.end(), [](const Measurement& t) { return t.kind == TestKind::decay; });
  R.zero_shift = any_decay ? to_string(opt.zero_shift) : "n/a";
  R.loss = opt.loss;
  R.starts = static_cast<int>(runs.size());
  for (const auto& r : runs) R.start_outcomes.push_back(r.outcome);
  const RunOutput& B = runs[best];
  R.converged = B.outcome.converged;
  R.termination = B.outcome.termination;
  R.iterations = B.outcome.iterations;
  if (!R.converged) R.warnings.push_back("not converged: " + B.outcome.termination);
}

// Residuals, gradient and Jacobian at the optimum with every parameter free; columns: the
// n_phys physical parameters, then each block's nuisances, with their scales, names and values (SI).
struct AtOptimum {
  Eigen::MatrixXd J;
  std::vector<double> res, grad, scales, values;
  std::vector<bool> fixed;
  std::vector<std::string> names;
  size_t n_phys = 4;
};

// pb's residuals, gradient and Jacobian over `blocks` (the physical block first) into A.
void evaluate_jacobian(ceres::Problem& pb, const std::vector<double*>& blocks, AtOptimum& A) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  double cost = 0;
  ceres::CRSMatrix crs;
  if (!pb.Evaluate(eo, &cost, &A.res, &A.grad, &crs))
    throw NumericalError("fit: evaluating the Jacobian at the optimum failed");
  A.J = dense(crs);
}

// The nuisances' columns after the physical ones: scales, fixed, names and values (SI).
void append_nuisances(AtOptimum& A, const Problem& P, const std::vector<std::vector<double>>& nuis) {
  for (const auto& Bk : P.blocks)
    for (size_t j = 0; j < Bk.nuis_names.size(); ++j) {
      A.scales.push_back(Bk.nuis_scale[j]);
      A.fixed.push_back(Bk.nuis_fixed[j]);
      A.names.push_back(Bk.name + "." + Bk.nuis_names[j]);
    }
  for (size_t b = 0; b < P.blocks.size(); ++b)
    for (size_t j = 0; j < nuis[b].size(); ++j) A.values.push_back(nuis[b][j] * P.blocks[b].nuis_scale[j]);
}

std::vector<double*> block_pointers(double* phys, std::vector<std::vector<double>>& nuis) {
  std::vector<double*> blocks{phys};
  for (auto& n : nuis) blocks.push_back(n.data());
  return blocks;
}

AtOptimum evaluate_at(const Problem& P, const RunOutput& B) {
  AtOptimum A;
  std::array<double, 4> theta = B.theta;
  std::vector<std::vector<double>> nuis = B.nuis;
  ceres::Problem pb;
  add_residuals(pb, P, theta.data(), nuis);
  evaluate_jacobian(pb, block_pointers(theta.data(), nuis), A);
  A.scales.assign(P.scale.begin(), P.scale.end());
  A.fixed.assign(P.fixed.begin(), P.fixed.end());
  A.names.assign(kLinkNames.begin(), kLinkNames.end());
  for (int i = 0; i < 4; ++i) A.values.push_back(theta[i] * P.scale[i]);
  append_nuisances(A, P, nuis);
  return A;
}

// The same for an element's fit (element_fit.hpp), in the element's own parameters.
AtOptimum evaluate_element_at(const Problem& P, const ElementFit& f) {
  AtOptimum A;
  std::vector<double> theta;
  std::vector<std::vector<double>> nuis;
  ceres::Problem pb;
  A.scales = add_element_residuals(pb, P, f, theta, nuis);
  evaluate_jacobian(pb, block_pointers(theta.data(), nuis), A);
  A.n_phys = f.params.size();
  A.fixed = f.fixed.empty() ? std::vector<bool>(A.n_phys, false) : f.fixed;
  for (const auto& s : f.element.specs()) A.names.emplace_back(s.name);
  A.values = f.params;
  append_nuisances(A, P, nuis);
  return A;
}

// With a robust loss the covariance is Huber's sandwich A^+ B A^+ (A = sum psi'(r) J^T J,
// B = sum psi(r)^2 J^T J, r in noise sigmas): the outliers' rows count with their weight.
// The Newey-West covariance at the optimum, each test's residual rows on their own.
Uncertainty hac_at(const Problem& P, const AtOptimum& A, std::vector<size_t>& bandwidth) {
  std::vector<size_t> rows;
  size_t total = 0;
  for (const auto& b : P.blocks) rows.push_back(b.n()), total += b.n();
  if (total != A.res.size()) rows = {A.res.size()};
  return hac_uncertainty(A.J, Eigen::Map<const Eigen::VectorXd>(A.res.data(), static_cast<long>(A.res.size())), A.scales, A.fixed, A.values,
                         rows, bandwidth);
}

// Which covariance the fit reports: Newey-West where the residuals show model mismatch (the white
// errors would be overconfident there), else Wald; both standard errors kept per parameter.
const Uncertainty& reported(FitResult& R, const Uncertainty& wald, const Uncertainty& hac, const FitOptions& opt) {
  const bool robust = R.model_mismatch && parse_loss(opt.loss).kind == RobustLoss::none;
  R.interval = robust ? "newey-west" : "wald";
  return robust ? hac : wald;
}
void keep_both_errors(FitResult& R, const Uncertainty& wald, const Uncertainty& hac) {
  for (size_t i = 0; i < R.params.size() && i < wald.std_error.size(); ++i) {
    auto& p = R.params[i];
    if (!p.std_error) continue;
    if (std::isfinite(wald.std_error[i])) p.wald_se = wald.std_error[i];
    if (std::isfinite(hac.std_error[i])) p.hac_se = hac.std_error[i];
  }
}

Uncertainty uncertainty_at(const AtOptimum& A, const FitOptions& opt) {
  std::vector<double> dpsi, psi2;
  if (const RobustLoss L = parse_loss(opt.loss); L.kind != RobustLoss::none)
    for (double r : A.res) dpsi.push_back(L.psi_prime(r)), psi2.push_back(L.psi(r) * L.psi(r));
  return analyse_uncertainty(A.J, Eigen::Map<const Eigen::VectorXd>(A.res.data(), static_cast<long>(A.res.size())), A.scales,
                             A.fixed, A.values, dpsi.empty() ? nullptr : &dpsi, psi2.empty() ? nullptr : &psi2);
}

// A parameter at a bound: its interval ends at the bound (a Wald interval reaching past it, c =
// 0 +- 980 N s/m, would claim negative damping possible) and the note says the error is one-sided.
void clip_to_bounds(ParamEstimate& e, double lo, double hi) {
  if (!e.ci95) return;
  (*e.ci95)[0] = std::max((*e.ci95)[0], lo), (*e.ci95)[1] = std::min((*e.ci95)[1], hi);
  if (e.at_bound) e.note = "at its bound: the interval is cut there and the standard error is a one-sided guide";
}

// The four link parameters: value, standard error and 95 % interval where identifiable, active
// bounds, and T0's lower bound when the slider never slipped; the combinations and correlations.
void link_estimates(FitResult& R, const Problem& P, const AtOptimum& A, const Uncertainty& U) {
  const auto& values = A.values;
  const auto& fixed = A.fixed;
  static const char* units[4] = {"N/m", "N/m", "N", "N s/m"};
  for (int i = 0; i < 4; ++i) {
    ParamEstimate e;
    e.name = kLinkNames[i];
    e.unit = units[i];
    e.value = values[i];
    e.fixed = fixed[i];
    e.identifiable = !fixed[i] && U.identifiable[i];
    if (e.identifiable) {
      e.std_error = U.std_error[i];
      e.ci95 = std::array<double, 2>{e.value - 1.959964 * U.std_error[i], e.value + 1.959964 * U.std_error[i]};
    }
    const double lo = P.bounds[i].first, hi = P.bounds[i].second;
    if (!fixed[i] && (std::abs(e.value - lo) <= 1e-6 * P.scale[i] + 1e-12 ||
                      (std::isfinite(hi) && std::abs(e.value - hi) <= 1e-6 * P.scale[i]))) {
      e.at_bound = true;
      R.active_bounds.push_back(e.name);
    }
    clip_to_bounds(e, lo, hi);
    if (fixed[i]) e.note = "fixed by the user";
    R.params.push_back(e);
  }
  // A slider that never slipped: T0 is only bounded below by the largest branch force seen.
  const bool any_slip = std::any_of(P.blocks.begin(), P.blocks.end(), [](const Block& b) { return b.kind == TestKind::forced; }) ||
                        decay_slips(P, values);
  if (!any_slip && !fixed[2]) {
    ParamEstimate& T0 = R.params[2];
    T0.identifiable = false;
    T0.std_error.reset();
    T0.ci95.reset();
    const double Amax = max_branch_excursion(P, values);
    T0.lower_bound = values[1] * Amax;
    T0.note = "the slider never slipped: T0 >= k1 * max|x - s| = " + num::with_unit(T0.lower_bound.value(), "N") +
              " at the fitted k1; T0/k1 >= " + num::shown(Amax, "m");
    R.warnings.push_back("T0 not identifiable: the slider never slipped in the record(s); only a lower bound is reported");
  }
  for (int i = 0; i < 4; ++i)
    if (!R.params[i].identifiable && !R.params[i].fixed && i != 2)
      R.warnings.push_back(R.params[i].name + " not identifiable from these data (see the identifiable combinations)");
  R.combinations = U.combinations;
  if (!any_slip) {
    std::erase_if(R.combinations, [](const Combination& c) { return c.name != "k + k1"; });
  }
  R.corr_names = {"k", "k1", "T0", "c"};
  R.correlation.assign(4, std::vector<double>(4, std::numeric_limits<double>::quiet_NaN()));
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (R.params[i].identifiable && R.params[j].identifiable) R.correlation[i][j] = U.correlation(i, j);
}

// An element's parameters (element_fit.hpp): value, standard error and 95 % interval where
// identifiable, a parameter at its lower bound 0; the stuck stiffness k + sum k1 and, with
// several branches, the full slip force sum T0 as combinations; the correlations.
void element_estimates(FitResult& R, const Element& e, const AtOptimum& A, const Uncertainty& U) {
  const auto specs = e.specs();
  const size_t n = specs.size();
  for (size_t i = 0; i < n; ++i) {
    ParamEstimate p;
    p.name = specs[i].name, p.unit = specs[i].unit, p.value = A.values[i];
    p.fixed = A.fixed[i];
    p.identifiable = !p.fixed && U.identifiable[i];
    if (p.fixed) {
      p.note = "fixed by the user";
    } else if (p.identifiable) {
      p.std_error = U.std_error[i];
      p.ci95 = std::array<double, 2>{p.value - 1.959964 * U.std_error[i], p.value + 1.959964 * U.std_error[i]};
    } else {
      R.warnings.push_back(p.name + " not identifiable from these data with element " + e.name());
    }
    if (!p.fixed && std::abs(p.value) <= 1e-9 * A.scales[i]) p.at_bound = true, R.active_bounds.push_back(p.name);
    clip_to_bounds(p, 0.0, std::numeric_limits<double>::infinity());
    R.params.push_back(p);
  }
  // Gradients of the combinations over the element's parameters (SI).
  auto combine = [&](const std::string& name, const std::string& unit, const std::vector<double>& g) {
    double value = 0, var = 0;
    for (size_t i = 0; i < n; ++i) {
      if (g[i] != 0 && !U.identifiable[i]) return;
      value += g[i] * A.values[i];
      for (size_t j = 0; j < n; ++j) var += g[i] * g[j] * U.covariance(static_cast<long>(i), static_cast<long>(j));
    }
    R.combinations.push_back({name, unit, value, std::sqrt(std::max(0.0, var))});
  };
  std::vector<double> stuck(n, 0.0), slip(n, 0.0);
  std::string stuck_name = "k", slip_name;
  stuck[0] = 1;
  for (size_t i = 0; i < n; ++i)
    if (specs[i].name.rfind("k1", 0) == 0) stuck[i] = 1, stuck_name += " + " + std::string(specs[i].name);
    else if (e.kind == ElementKind::sliders && specs[i].name.rfind("T0", 0) == 0)
      slip[i] = 1, slip_name += (slip_name.empty() ? "" : " + ") + std::string(specs[i].name);
  combine(stuck_name, "N/m", stuck);
  if (!slip_name.empty()) combine(slip_name, "N", slip);
  for (size_t i = 0; i < n; ++i) R.corr_names.push_back(R.params[i].name);
  R.correlation.assign(n, std::vector<double>(n, std::numeric_limits<double>::quiet_NaN()));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
      if (U.identifiable[i] && U.identifiable[j]) R.correlation[i][j] = U.correlation(static_cast<long>(i), static_cast<long>(j));
}

// Each block's active window at the coulomb values `values` (problem.hpp's layout).
std::vector<ActiveWindow> active_windows(const Problem& P, const std::vector<double>& values) {
  std::vector<ActiveWindow> w;
  for (size_t b = 0; b < P.blocks.size(); ++b) w.push_back(active_window(P, values, b));
  return w;
}

// A test's residuals in the data unit without its saturated samples, with their times (decays):
// saturated samples are no residuals, out of the RMS, the counts and the tests.
struct UsedResiduals {
  std::vector<double> r, t;
};
UsedResiduals used_residuals(const Block& Bk, const std::vector<double>& r) {
  UsedResiduals u;
  for (size_t i = 0; i < r.size(); ++i)
    if (Bk.w.empty() || Bk.w[i] > 0) {
      u.r.push_back(r[i]);
      if (Bk.kind == TestKind::decay) u.t.push_back(Bk.t[i]);
    }
  return u;
}

// One test's residual diagnostics, with the noise estimate's sources and the model-mismatch
// warning.
TestDiagnostics test_diagnostics(FitResult& R, const Block& Bk, const ActiveWindow& aw, const UsedResiduals& u) {
  const std::vector<double>& r = u.r;
  TestDiagnostics d = residual_diagnostics(r, u.t, Bk.sigma, aw.lo, aw.hi, aw.block);
  d.test = Bk.name;
  if (Bk.kind == TestKind::decay) {
    d.noise_source = Bk.noise.source;
    d.noise_white = Bk.noise.white, d.quantum = Bk.noise.quantum;
    if (Bk.noise.hold) d.noise_hold = Bk.noise.hold->sigma;
    if (Bk.noise.final_oscillation) d.noise_final = Bk.noise.final_oscillation->sigma;
    if (Bk.noise.sigma == Bk.sigma)  // not re-estimated on block means
      if (auto w = check_against_residual(Bk.noise, d.residual_rms, r.size())) R.warnings.push_back(Bk.name + ": " + *w);
  }
  // A forced test's block test is no criterion (its residuals are coloured by the input's
  // smoothing, uncertainty.hpp) and has no window: not quoted.
  const std::string lowfreq = Bk.kind == TestKind::decay ? ", low-frequency excess z = " + num::plain(d.lowfreq_z, 3) + " over " +
                                                               num::plain(d.window_lo, 3) + " to " + num::with_unit(d.window_hi, "s", 3)
                                                         : "";
  if (d.systematic_misfit)
    R.warnings.push_back(Bk.name + ": model mismatch: residuals are systematic (runs test z = " + num::plain(d.runs_z, 3) + lowfreq +
                         ", lag-1 autocorrelation " + num::plain(d.lag1_autocorr, 3) + ", residual RMS / noise " +
                         num::ratio(d.residual_rms / Bk.sigma) + ")");
  return d;
}

// Nuisance values per test, outlier warnings, each test's diagnostics, and the residual RMS
// against the noise over all tests.
// `windows`: each block's active window.
void per_test_results(FitResult& R, const Problem& P, const AtOptimum& A, const FitOptions& opt, const std::vector<ActiveWindow>& windows) {
  size_t col = A.n_phys, row = 0;
  double ss = 0, ssn = 0;
  size_t ntot = 0;
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& Bk = P.blocks[b];
    NuisanceEstimate ne;
    ne.test = Bk.name;
    for (size_t j = 0; j < Bk.nuis_names.size(); ++j) ne.values.push_back({Bk.nuis_names[j], A.values[col + j]});
    col += Bk.nuis_names.size();
    R.nuisance.push_back(ne);
    const size_t n = Bk.n();
    std::vector<double> r(A.res.begin() + static_cast<long>(row), A.res.begin() + static_cast<long>(row + n));
    row += n;
    for (double& v : r) v *= Bk.sigma;  // back to the data unit
    if (auto w = outlier_warning(Bk, r, opt.loss, R.outlier_bursts)) R.warnings.push_back(Bk.name + ": " + *w);
    const UsedResiduals used = used_residuals(Bk, r);
    R.diagnostics.push_back(test_diagnostics(R, Bk, windows[b], used));
    // Pooled in the data unit, or in noise sigmas when the records' units differ.
    const double unit = R.data_unit == "sigma" ? 1.0 / Bk.sigma : 1.0;
    for (double v : used.r) ss += v * v * unit * unit;
    ssn += Bk.sigma * Bk.sigma * unit * unit * static_cast<double>(used.r.size());
    ntot += used.r.size();
  }
  for (const auto& d : R.diagnostics) R.model_mismatch = R.model_mismatch || d.systematic_misfit;
  R.residual_rms = std::sqrt(ss / static_cast<double>(ntot));
  R.noise_sigma = std::sqrt(ssn / static_cast<double>(ntot));
  R.residual_count = ntot;
}

// The loop quantities of element e at the fitted values (the first n_phys of A.values), their
// errors by the delta method on the fit's covariance (the named combinations' rule: none where the
// gradient reaches into the null space), at the standard amplitudes and the records' largest.
inline constexpr double kLoopAmplitudes[] = {1e-3, 2e-3, 5e-3, 10e-3, 20e-3};  // m, the running range and beyond
void loop_results(FitResult& R, const Problem& P, const Element& e, const AtOptimum& A, const Uncertainty& U) {
  const std::vector<double> p(A.values.begin(), A.values.begin() + static_cast<long>(A.n_phys));
  std::vector<double> amplitudes(std::begin(kLoopAmplitudes), std::end(kLoopAmplitudes));
  double own = 0;  // m, the records' largest excursion
  for (const auto& b : P.blocks)
    own = std::max(own, b.kind == TestKind::decay ? b.amplitude : std::max(*std::max_element(b.x.begin(), b.x.end()), -*std::min_element(b.x.begin(), b.x.end())));
  if (own > 0 && std::none_of(amplitudes.begin(), amplitudes.end(), [&](double a) { return std::abs(a - own) < 1e-6; })) amplitudes.push_back(own);
  std::vector<LoopQuantityRow> rows = loop_quantity_rows(e, p, amplitudes);
  rows.push_back(breakout_force_row(e, p));
  // A link that never slipped in the records bounds its slip displacement from below only: beyond
  // the records' own excursion its loop is not known (zero derivatives there say nothing).
  const bool never_slipped = R.params.size() > 2 && !R.params[2].identifiable && !R.params[2].fixed;
  for (const auto& row : rows) {
    std::optional<double> se = U.function_se(row.gradient);
    if (never_slipped && row.amplitude > own * (1 + 1e-9)) se.reset();
    R.loops.push_back({row.name, row.unit, row.amplitude, row.value, se});
  }
}

}  // namespace

// The result at the best start: estimates, uncertainty and identifiability from the Jacobian,
// nuisances and per-test diagnostics.
FitResult assemble(const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                   const FitOptions& opt) {
  FitResult R;
  describe_run(R, P, tests, runs, best, opt);
  const AtOptimum A = evaluate_at(P, runs[best]);
  const Uncertainty W = uncertainty_at(A, opt), H = hac_at(P, A, R.hac_bandwidth);
  R.gradient_norm = 0;
  for (size_t i = 0; i < A.grad.size(); ++i)
    if (!A.fixed[i]) R.gradient_norm = std::max(R.gradient_norm, std::abs(A.grad[i]));
  per_test_results(R, P, A, opt, active_windows(P, A.values));
  const Uncertainty& U = reported(R, W, H, opt);
  link_estimates(R, P, A, U);
  keep_both_errors(R, W, H);
  loop_results(R, P, Element::parse("coulomb"), A, U);
  return R;
}

FitResult assemble_element(const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                           const FitOptions& opt, const ElementFit& f) {
  FitResult R;
  describe_run(R, P, tests, runs, best, opt);
  std::erase_if(R.warnings, [](const std::string& w) { return w.rfind("not converged: ", 0) == 0; });
  R.element = f.element.name();
  R.converged = f.candidate.converged;
  R.termination = f.termination;
  if (!R.converged) R.warnings.push_back("not converged: the " + R.element + " fit ended " + f.termination);
  const AtOptimum A = evaluate_element_at(P, f);
  const Uncertainty W = uncertainty_at(A, opt), H = hac_at(P, A, R.hac_bandwidth);
  for (size_t i = 0; i < A.grad.size(); ++i) R.gradient_norm = std::max(R.gradient_norm, std::abs(A.grad[i]));
  // Where the friction is exercised is read from the coulomb fit (its release, its last slip).
  AtOptimum C = evaluate_at(P, runs[best]);
  per_test_results(R, P, A, opt, active_windows(P, C.values));
  const Uncertainty& U = reported(R, W, H, opt);
  element_estimates(R, f.element, A, U);
  keep_both_errors(R, W, H);
  loop_results(R, P, f.element, A, U);
  return R;
}

}  // namespace uicfit::fit
