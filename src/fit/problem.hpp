#pragma once
// Inside the fit (not a public interface): one test's data as a residual block, the problem of
// one fit (scales, blocks, fixed and bounded parameters), a solver run's output, and the entry
// points of the fit's rooms:
//   options.cpp   the options as typed (--fix, --bound, --start, --loss)
//   problem.cpp   blocks, residuals, the physics start, scales and bounds; the fitted decay along a block
//   start.cpp     start values from the physics, the local and global start designs
//   solve.cpp     Levenberg-Marquardt from a start, the multi-start, the robust refit
//   assemble.cpp  the result: estimates, uncertainty, identifiability, diagnostics
//   fit.cpp       fit_tests, which runs them in order; profile.cpp the profile-likelihood intervals
#include <array>
#include <future>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "fit/fit.hpp"
#include "fit/noise.hpp"
#include "friction/rig_exact.hpp"

namespace uicfit::fit {

// One test's data, scaled and ready for a residual block.
struct Block {
  std::string name;
  TestKind kind;
  double mass = 0;
  double sigma = 1;                  // noise level, data unit
  std::vector<double> t, x, v, F;    // decay: t, x; forced: x (smoothed), v, F
  std::vector<double> forced_t;      // s, forced: each sample's time (for messages; the model has no time)
  std::vector<double> nuis_scale;    // per nuisance parameter
  std::vector<double> nuis_start;    // SI
  std::vector<bool> nuis_fixed;
  std::vector<std::pair<double, double>> nuis_bounds;  // SI
  std::vector<std::string> nuis_names;
  std::vector<std::string> warnings;
  double final_mean = 0;
  bool slips = true;
  double amplitude = 0;
  double uniform_step = 0;  // s, when the decay's time axis is uniform to 1e-9 of the step
  NoiseEstimate noise;      // decay: how sigma was found
  std::vector<double> w;    // residual factors (empty: 1): 0 for saturated samples, sqrt(IRLS weight)
  double active_end = std::numeric_limits<double>::infinity();  // s, decay: end of the slipping part
  size_t n() const { return kind == TestKind::decay ? t.size() : F.size(); }
};

struct Problem {
  std::array<double, 4> scale{};  // physical scales (SI)
  std::vector<Block> blocks;
  std::array<bool, 4> fixed{};
  std::array<std::pair<double, double>, 4> bounds{};  // SI
  bool tie_T0_to_k1 = false;  // T0 / k1 held at its starting value (the ratio's profile)
};

struct RunOutput {
  std::array<double, 4> theta{};
  std::vector<std::vector<double>> nuis;  // scaled
  StartOutcome outcome;
};

// The problem of a fit of `tests` (one direction, decays and forced tests alike): validation, one block per test,
// the joint physics start (SI), scales and bounds. Defined in problem.cpp.
struct Setup {
  Problem P;
  std::array<double, 4> start{};  // SI
};
Setup setup_problem(const std::vector<Measurement>& tests, const FitOptions& opt);

// A block's nuisance parameters as the fit declares them: names, scales and which are held (decay:
// x0, offset, release time, drift; forced: force offset and the branches' initial fraction, the
// offset scaled by `force_scale`, N). Start values and bounds are the caller's. The fit's blocks
// (problem.cpp) and a planned test's (design/) both take them from here.
void declare_nuisances(Block& b, bool fit_offset, bool fit_drift, double force_scale);
// A Ceres Jacobian as a dense matrix.
Eigen::MatrixXd dense(const ceres::CRSMatrix& crs);
// A run's values in the layout of decay_solution below: the 4 physical parameters, then each block's nuisances (SI).
std::vector<double> run_values(const Problem& P, const RunOutput& run);

// A block's nuisance parameters in a Ceres problem: bounds, and the fixed ones held (SubsetManifold).
void configure_nuisances(ceres::Problem& pb, const Block& B, double* nuis);
// The fit's Levenberg-Marquardt settings (tolerances, no line search, silent).
ceres::Solver::Options solver_options(const FitOptions& opt);

// Stops a start once it is clearly dominated (fit.hpp, kDominatedAfter and kDominatedFactor): its
// cost where its last accepted step left it, still above kDominatedFactor times `reference` (the
// physics start's optimum; for an element refit, coulomb's, which every nesting element reaches).
// Ceres reports the stop as USER_SUCCESS. Defined in solve.cpp.
struct AbandonDominated final : ceres::IterationCallback {
  std::shared_future<double> reference;  // the reference cost (infinite: never)
  double accepted = std::numeric_limits<double>::infinity();
  explicit AbandonDominated(std::shared_future<double> r) : reference(std::move(r)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override;
};

// One residual block per test into pb, on the scaled physical block theta and the nuisances.
void add_residuals(ceres::Problem& pb, const Problem& P, double* theta, std::vector<std::vector<double>>& nuis);

// The fitted model along the records. Values layout: the 4 physical parameters (SI), then each
// block's nuisance parameters (x0 first for decays). decay_solution: the fitted decay of block
// `which` (a decay) and its release time; decay_slips: whether any fitted decay slips;
// max_branch_excursion: the largest |f| / k1 along the fitted decays (the slip displacement
// T0 / k1 of a slider that never slipped must exceed it).
std::pair<RigDecaySolution<double>, double> decay_solution(const Problem& P, const std::vector<double>& values, size_t which);
bool decay_slips(const Problem& P, const std::vector<double>& values);
double max_branch_excursion(const Problem& P, const std::vector<double>& values);
// Where the friction model is exercised: from the release to two stick periods after the last
// slip, at least four stick periods; blocks of a quarter stick period. Forced tests: the whole
// record in blocks of 10 samples.
struct ActiveWindow {
  double lo = 0, hi = 0;
  size_t block = 10;
};
ActiveWindow active_window(const Problem& P, const std::vector<double>& values, size_t which);

// The robust loss's psi(r) / r (the IRLS weight) and psi'(r), r in noise sigmas.
struct RobustLoss {
  enum Kind { none, huber, cauchy } kind = none;
  double delta = 0;  // noise sigmas
  double weight(double r) const {
    const double a = std::abs(r);
    if (kind == huber) return a <= delta ? 1.0 : delta / a;
    if (kind == cauchy) return 1.0 / (1.0 + (r / delta) * (r / delta));
    return 1.0;
  }
  double psi(double r) const { return weight(r) * r; }
  double psi_prime(double r) const {
    if (kind == huber) return std::abs(r) <= delta ? 1.0 : 0.0;
    if (kind == cauchy) {
      const double u = (r / delta) * (r / delta);
      return (1 - u) / ((1 + u) * (1 + u));
    }
    return 1.0;
  }
};
RobustLoss parse_loss(const std::string& loss);  // after validate_loss (options.cpp)

// Start designs (start.cpp): deterministic perturbations of the physics start, and a coarse
// Halton design over the physical ranges for when the physics start's basin is the wrong one.
std::vector<std::array<double, 4>> start_design(const std::array<double, 4>& s, int n);
std::vector<std::array<double, 4>> global_design(const std::array<double, 4>& s, double mass, int n);

// A residual this far above the noise is not a fit: the search widens, and if it stays, the
// result is reported as not converged.
inline constexpr double kFarAboveNoise = 2.0;

// Levenberg-Marquardt from `out`'s scaled values (the physics start, or the neighbouring point of
// a profile), with P's fixed parameters held; abandoned (not converged) when dominated by the
// physics start's optimum cost `reference` (infinite, or no future: never). The future lets a
// start run beside the physics start: it waits for that cost only when its own iteration count
// reaches kDominatedAfter, so the outcome does not depend on the threads' timing. Defined in solve.cpp.
RunOutput solve_from(const Problem& P, RunOutput out, const FitOptions& opt, std::shared_future<double> reference = {});
// From SI start values, every nuisance at its block's start (solve.cpp).
RunOutput run_start(const Problem& P, const std::array<double, 4>& start_si, const FitOptions& opt,
                    std::shared_future<double> reference = {});
// Every start of `design` (clamped to the bounds, fixed values held) on all cores; with
// physics_first, design[0] is the reference that abandons the dominated others. best_run: the
// lowest cost (ties to the lower index); throws NumericalError when no start is usable.
std::vector<RunOutput> run_starts(const Problem& P, const std::array<double, 4>& start, const FitOptions& opt,
                                  std::vector<std::array<double, 4>> design, bool physics_first);
size_t best_run(const std::vector<RunOutput>& runs);
// The residuals of a run in noise sigmas, all blocks in order; their robust scale (1.4826 MAD)
// over the decays' active parts, saturated samples out.
std::vector<double> residuals_at(const Problem& P, const RunOutput& run);
double robust_over_noise(const Problem& P, const RunOutput& run);
// The M-estimate of a robust loss by iteratively reweighted least squares from `run`.
RunOutput robust_refit(const Problem& base, RunOutput run, const FitOptions& opt, const RobustLoss& L);

// The result at the best start (assemble.cpp).
FitResult assemble(const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                   const FitOptions& opt);

// Profile-likelihood intervals of each free physical parameter into R (profile.cpp), and the
// profile of T0 / k1 of a record that never slipped.
void profile_intervals(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R);
void profile_ratio(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R);

}  // namespace uicfit::fit
