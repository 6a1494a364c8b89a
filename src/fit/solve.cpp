// Solving a fit: Levenberg-Marquardt from a start (bounds, fixed parameters, the T0 / k1 tie of a
// profile, the abandoning of dominated starts), the multi-start on all cores, the residuals of a
// run and the robust refit by iteratively reweighted least squares.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "fit/problem.hpp"
#include "fit/signal.hpp"
#include "fit/solver_log.hpp"

namespace uicfit::fit {

namespace {

// The link parameters (k, k1, T0, c), scaled, with T0 / k1 = rho held: T0 follows k1,
//   Plus(x, d) = (k + d_k, k1 + d_k1, rho (k1 + d_k1), c + d_c),  rho = T0 / k1 of x,
// the tangent space being the free ones among k, k1, c (k1 always).
class RatioTied final : public ceres::Manifold {
 public:
  explicit RatioTied(std::vector<int> free) : free_(std::move(free)) {}
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return static_cast<int>(free_.size()); }
  bool Plus(const double* x, const double* d, double* y) const override {
    const double rho = x[2] / x[1];
    std::copy(x, x + 4, y);
    for (size_t j = 0; j < free_.size(); ++j) y[free_[j]] += d[j];
    y[2] = rho * y[1];
    return true;
  }
  bool PlusJacobian(const double* x, double* J) const override {  // 4 x tangent, row-major
    const size_t t = free_.size();
    std::fill(J, J + 4 * t, 0.0);
    for (size_t j = 0; j < t; ++j) {
      J[static_cast<size_t>(free_[j]) * t + j] = 1.0;
      if (free_[j] == 1) J[2 * t + j] = x[2] / x[1];
    }
    return true;
  }
  bool Minus(const double* y, const double* x, double* d) const override {
    for (size_t j = 0; j < free_.size(); ++j) d[j] = y[free_[j]] - x[free_[j]];
    return true;
  }
  bool MinusJacobian(const double*, double* J) const override {  // tangent x 4
    std::fill(J, J + 4 * free_.size(), 0.0);
    for (size_t j = 0; j < free_.size(); ++j) J[j * 4 + static_cast<size_t>(free_[j])] = 1.0;
    return true;
  }

 private:
  std::vector<int> free_;
};

}  // namespace

// (declared in fit/problem.hpp)
ceres::CallbackReturnType AbandonDominated::operator()(const ceres::IterationSummary& s) {
  // A rejected step reports its trial's cost; the start stands where its last accepted step left it.
  if (s.step_is_successful) accepted = s.cost;
  if (s.iteration < kDominatedAfter) return ceres::SOLVER_CONTINUE;
  return accepted > kDominatedFactor * reference.get() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
}

void configure_nuisances(ceres::Problem& pb, const Block& B, double* nuis) {
  std::vector<int> cn;
  for (size_t j = 0; j < B.nuis_fixed.size(); ++j) {
    if (B.nuis_fixed[j]) cn.push_back(static_cast<int>(j));
    else {
      if (std::isfinite(B.nuis_bounds[j].first)) pb.SetParameterLowerBound(nuis, static_cast<int>(j), B.nuis_bounds[j].first / B.nuis_scale[j]);
      if (std::isfinite(B.nuis_bounds[j].second)) pb.SetParameterUpperBound(nuis, static_cast<int>(j), B.nuis_bounds[j].second / B.nuis_scale[j]);
    }
  }
  if (!cn.empty()) pb.SetManifold(nuis, new ceres::SubsetManifold(static_cast<int>(B.nuis_fixed.size()), cn));
}

ceres::Solver::Options solver_options(const FitOptions& opt) {
  prepare_solver_logging();
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  // No projected line search after each trust-region step: with bounds Ceres runs one by default,
  // and its first trial (the full step, which Armijo accepts here) evaluates residuals and
  // Jacobian once more than the step itself needs: half of every fit's Jacobians (issue #17).
  // The bounds still hold (Ceres projects every step onto them); on the bundled records the
  // estimates are the same to 4e-6 standard errors, most to the bit.
  so.max_num_line_search_step_size_iterations = 0;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  return so;
}

RunOutput solve_from(const Problem& P, RunOutput out, const FitOptions& opt, std::shared_future<double> reference) {
  ceres::Problem::Options po;
  ceres::Problem pb(po);
  add_residuals(pb, P, out.theta.data(), out.nuis);
  std::vector<int> const_phys;
  for (int i = 0; i < 4; ++i) {
    if (P.fixed[i]) const_phys.push_back(i);
    else {
      pb.SetParameterLowerBound(out.theta.data(), i, P.bounds[i].first / P.scale[i]);
      if (std::isfinite(P.bounds[i].second)) pb.SetParameterUpperBound(out.theta.data(), i, P.bounds[i].second / P.scale[i]);
    }
  }
  if (P.tie_T0_to_k1) {
    std::vector<int> tangent;
    for (int i : {0, 1, 3})
      if (!P.fixed[i]) tangent.push_back(i);
    pb.SetManifold(out.theta.data(), new RatioTied(tangent));
  } else if (const_phys.size() == 4) {
    pb.SetParameterBlockConstant(out.theta.data());
  } else if (!const_phys.empty()) {
    pb.SetManifold(out.theta.data(), new ceres::SubsetManifold(4, const_phys));
  }
  for (size_t b = 0; b < P.blocks.size(); ++b) configure_nuisances(pb, P.blocks[b], out.nuis[b].data());
  ceres::Solver::Options so = solver_options(opt);
  AbandonDominated dominated(reference);
  if (reference.valid()) so.callbacks.push_back(&dominated);
  ceres::Solver::Summary sum;
  ceres::Solve(so, &pb, &sum);
  out.outcome.cost = sum.final_cost;
  out.outcome.iterations = static_cast<int>(sum.iterations.size()) - 1;
  out.outcome.converged = sum.termination_type == ceres::CONVERGENCE && sum.IsSolutionUsable();
  out.outcome.termination = std::string(ceres::TerminationTypeToString(sum.termination_type)) + ": " + sum.message;
  if (sum.termination_type == ceres::USER_SUCCESS) {
    char b[200];
    std::snprintf(b, sizeof b, "ABANDONED: dominated, cost %.6g after %d iterations above %g x the physics start's optimum %.6g",
                  sum.final_cost, out.outcome.iterations, kDominatedFactor, reference.get());
    out.outcome.termination = b;
    out.outcome.abandoned = true;
  }
  if (!sum.IsSolutionUsable()) out.outcome.cost = std::numeric_limits<double>::infinity();
  return out;
}

RunOutput run_start(const Problem& P, const std::array<double, 4>& start_si, const FitOptions& opt,
                    std::shared_future<double> reference) {
  RunOutput init;
  init.outcome.start = start_si;
  for (int i = 0; i < 4; ++i) init.theta[i] = start_si[i] / P.scale[i];
  for (const auto& B : P.blocks) {
    std::vector<double> n(B.nuis_start.size());
    for (size_t j = 0; j < n.size(); ++j) n[j] = B.nuis_start[j] / B.nuis_scale[j];
    init.nuis.push_back(n);
  }
  return solve_from(P, std::move(init), opt, std::move(reference));
}

// The residuals of a run in noise sigmas, all blocks in order.
std::vector<double> residuals_at(const Problem& P, const RunOutput& run) {
  std::array<double, 4> theta = run.theta;
  std::vector<std::vector<double>> nuis = run.nuis;
  ceres::Problem pb;
  add_residuals(pb, P, theta.data(), nuis);
  std::vector<double> res;
  double cost = 0;
  if (!pb.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &res, nullptr, nullptr))
    throw NumericalError("fit: evaluating the residuals failed");
  return res;
}

// Robust residual scale over the noise level (1.4826 MAD of the residuals in sigmas) where the
// decay is (release to two stick periods after the last slip; saturated samples out): what
// the bulk of the residuals does there, so that a few outliers do not make a good fit look far
// off and a long still tail does not make a wrong basin look good.
double robust_over_noise(const Problem& P, const RunOutput& run) {
  const std::vector<double> r = residuals_at(P, run);
  std::vector<double> a;
  size_t k = 0;
  for (const Block& B : P.blocks)
    for (size_t i = 0; i < B.n(); ++i, ++k)
      if ((B.kind != TestKind::decay || B.t[i] <= B.active_end) && (B.w.empty() || B.w[i] > 0)) a.push_back(std::abs(r[k]));
  return 1.4826 * median(a);
}

// A robust loss by iteratively reweighted least squares: sample weights w = psi(r) / r from the
// plain residuals (noise sigmas) at the current values, the fit re-solved from there, until no
// weight moves by more than 1e-4 (at most 30 rounds); the result is the M-estimate.
RunOutput robust_refit(const Problem& base, RunOutput run, const FitOptions& opt, const RobustLoss& L) {
  Problem weighted = base;
  for (int it = 0; it < 30; ++it) {
    const std::vector<double> r = residuals_at(base, run);
    double change = 0;
    size_t k = 0;
    for (size_t b = 0; b < weighted.blocks.size(); ++b) {
      Block& B = weighted.blocks[b];
      const std::vector<double>& f = base.blocks[b].w;
      const std::vector<double> old = B.w;
      B.w.assign(B.n(), 1.0);
      for (size_t i = 0; i < B.n(); ++i, ++k) {
        B.w[i] = (f.empty() ? 1.0 : f[i]) * std::sqrt(L.weight(r[k]));
        change = std::max(change, std::abs(B.w[i] - (old.empty() ? 1.0 : old[i])));
      }
    }
    if (change < 1e-4) break;
    run = solve_from(weighted, run, opt);
  }
  return run;
}

// Multi-start on all cores; each start is deterministic, so the result does not depend on
// the thread count (ties go to the lower start index). With `physics_first`, design[0] (the
// physics start) runs alone first and its converged cost is the reference that abandons the
// dominated others.
std::vector<RunOutput> run_starts(const Problem& P, const std::array<double, 4>& start, const FitOptions& opt,
                                  std::vector<std::array<double, 4>> design, bool physics_first) {
  for (auto& d : design)
    for (int i = 0; i < 4; ++i) {
      if (P.fixed[i]) d[i] = start[i];
      d[i] = std::max(d[i], P.bounds[i].first);
      if (std::isfinite(P.bounds[i].second)) d[i] = std::min(d[i], P.bounds[i].second);
    }
  std::vector<RunOutput> runs(design.size());
  // The physics start is item 0, claimed first: the other starts run beside it and wait for its
  // cost only when they reach the dominance test (no deadlock: item 0 waits for nothing).
  std::promise<double> physics_cost;
  std::shared_future<double> reference;
  if (physics_first && design.size() > 1) reference = physics_cost.get_future().share();
  try {
    parallel_for(design.size(), opt.threads, [&](size_t k) {
      if (k > 0 || !reference.valid()) {
        runs[k] = run_start(P, design[k], opt, reference);
        return;
      }
      try {
        runs[0] = run_start(P, design[0], opt);
      } catch (...) {
        physics_cost.set_value(std::numeric_limits<double>::infinity());  // release the waiting starts
        throw;
      }
      physics_cost.set_value(runs[0].outcome.converged ? runs[0].outcome.cost : std::numeric_limits<double>::infinity());
    });
  } catch (const std::exception& e) {
    throw NumericalError(std::string("fit failed: ") + e.what());
  }
  return runs;
}

size_t best_run(const std::vector<RunOutput>& runs) {
  size_t best = 0;
  for (size_t i = 1; i < runs.size(); ++i)
    if (runs[i].outcome.cost < runs[best].outcome.cost) best = i;
  if (!std::isfinite(runs[best].outcome.cost))
    throw NumericalError("fit failed: no start reached a usable solution (" + runs[best].outcome.termination + ")");
  return best;
}

}  // namespace uicfit::fit
