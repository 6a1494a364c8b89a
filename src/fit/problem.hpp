#pragma once
// Inside the fit (not a public interface): one test's data as a residual block, the problem of
// one fit (scales, blocks, fixed and bounded parameters), a solver run's output, and the solver
// and profile entry points that src/fit/fit.cpp and src/fit/profile.cpp share.
#include <array>
#include <future>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "fit/fit.hpp"
#include "fit/noise.hpp"

namespace uicfit::fit {

// One test's data, scaled and ready for a residual block.
struct Block {
  std::string name;
  TestKind kind;
  double mass = 0;
  double sigma = 1;                  // noise level, data unit
  std::vector<double> t, x, v, F;    // decay: t, x; forced: x (smoothed), v, F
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

// The problem of a fit of `tests` (one kind, one direction): validation, one block per test,
// the joint physics start (SI), scales and bounds. Defined in fit.cpp.
struct Setup {
  Problem P;
  std::array<double, 4> start{};  // SI
};
Setup setup_problem(const std::vector<Measurement>& tests, const FitOptions& opt);

// A block's nuisance parameters in a Ceres problem: bounds, and the fixed ones held (SubsetManifold).
void configure_nuisances(ceres::Problem& pb, const Block& B, double* nuis);
// The fit's Levenberg-Marquardt settings (tolerances, no line search, silent).
ceres::Solver::Options solver_options(const FitOptions& opt);

// Levenberg-Marquardt from `out`'s scaled values (the physics start, or the neighbouring point of
// a profile), with P's fixed parameters held; abandoned (not converged) when dominated by the
// physics start's optimum cost `reference` (infinite, or no future: never). The future lets a
// start run beside the physics start: it waits for that cost only when its own iteration count
// reaches kDominatedAfter, so the outcome does not depend on the threads' timing. Defined in fit.cpp.
RunOutput solve_from(const Problem& P, RunOutput out, const FitOptions& opt, std::shared_future<double> reference = {});

// Profile-likelihood intervals of each free physical parameter into R (profile.cpp), and the
// profile of T0 / k1 of a record that never slipped.
void profile_intervals(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R);
void profile_ratio(const Problem& P, const RunOutput& best, const FitOptions& opt, FitResult& R);

}  // namespace uicfit::fit
