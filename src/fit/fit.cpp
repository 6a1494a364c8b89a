#include "fit/fit.hpp"

#include "common/format.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <chrono>
#include <limits>
#include <optional>
#include <cmath>
#include <memory>
#include <numbers>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/param_spec.hpp"
#include "fit/costs.hpp"
#include "fit/forced_input.hpp"
#include "fit/load_law.hpp"
#include "fit/plausibility.hpp"
#include "fit/problem.hpp"
#include "fit/solver_log.hpp"
#include "fit/signal.hpp"
#include "fit/uncertainty.hpp"
#include "friction/uic_link.hpp"
#include "io/text_file.hpp"

namespace uicfit::fit {

namespace {

int phys_index(const std::string& name, const std::string& option) {
  for (int i = 0; i < 4; ++i)
    if (name == kLinkNames[i]) return i;
  throw Error("--" + option + ": unknown parameter '" + name + "': expected k | k1 | T0 | c");
}

double parse_number(const std::string& s, const std::string& option) {
  size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (...) {
    pos = 0;
  }
  if (pos != s.size() || s.empty() || !std::isfinite(v))
    throw Error("--" + option + ": '" + s + "' is not a number (SI units: N/m, N, N s/m)");
  return v;
}

std::pair<std::string, std::string> split_eq(const std::string& item, const std::string& option) {
  const auto eq = item.find('=');
  if (eq == std::string::npos) throw Error("--" + option + ": expected NAME=VALUE, got '" + item + "'");
  return {item.substr(0, eq), item.substr(eq + 1)};
}

}  // namespace

void parse_fix(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "fix");
  phys_index(n, "fix");
  o.fix[n] = parse_number(v, "fix");
}
void parse_start(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "start");
  phys_index(n, "start");
  o.start[n] = parse_number(v, "start");
  if (!(o.start[n] > 0) && n != "c") throw Error("--start " + n + ": must be > 0");
}
void parse_bound(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "bound");
  phys_index(n, "bound");
  const auto colon = v.find(':');
  if (colon == std::string::npos) throw Error("--bound: expected NAME=LO:HI (either side may be empty), got '" + item + "'");
  Bound b;
  if (colon > 0) b.lo = parse_number(v.substr(0, colon), "bound");
  if (colon + 1 < v.size()) b.hi = parse_number(v.substr(colon + 1), "bound");
  if (b.lo && b.hi && !(*b.lo < *b.hi)) throw Error("--bound " + n + ": expected LO < HI");
  o.bounds[n] = b;
}
void validate_loss(const std::string& loss) {
  if (loss == "none") return;
  const auto colon = loss.find(':');
  const std::string kind = loss.substr(0, colon);
  if ((kind != "huber" && kind != "cauchy") || colon == std::string::npos)
    throw Error("--loss: expected none | huber:DELTA | cauchy:DELTA, got '" + loss + "'");
  if (!(parse_number(loss.substr(colon + 1), "loss") > 0)) throw Error("--loss: DELTA must be > 0 (noise sigmas)");
}

namespace {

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
RobustLoss parse_loss(const std::string& loss) {
  validate_loss(loss);
  RobustLoss L;
  if (loss == "none") return L;
  L.kind = loss.rfind("huber", 0) == 0 ? RobustLoss::huber : RobustLoss::cauchy;
  L.delta = std::stod(loss.substr(loss.find(':') + 1));
  return L;
}

// Forced start: for each (k1, T0) on a log grid the model is linear in (k, c, F_offset); keep
// the grid point with the least squared error.
std::array<double, 4> forced_start(const Block& b, double& F_off) {
  const size_t N = b.F.size();
  const auto [fmin, fmax] = std::minmax_element(b.F.begin(), b.F.end());
  const auto [xmin, xmax] = std::minmax_element(b.x.begin(), b.x.end());
  const double Frange = *fmax - *fmin, xrange = std::max(*xmax - *xmin, 1e-6);
  double best = std::numeric_limits<double>::infinity();
  std::array<double, 4> out{Frange / xrange, 10 * Frange / xrange, 0.1 * Frange, 0};
  F_off = 0;
  for (int a = 0; a < 16; ++a) {
    const double T0 = Frange * 0.02 * std::pow(25.0, a / 15.0);  // 2 % .. 50 % of the range
    for (int bk = 0; bk < 16; ++bk) {
      const double k1 = (Frange / xrange) * std::pow(10.0, -0.5 + 3.0 * bk / 15.0);
      UicLink<double> el{{0, k1, T0, 0}};
      Eigen::MatrixXd A(N, 3);
      Eigen::VectorXd y(N);
      el.branch_forces(b.x, 0.0, [&](size_t n, double f) {
        A(n, 0) = b.x[n], A(n, 1) = b.v[n], A(n, 2) = 1.0;
        y[n] = b.F[n] - f;
      });
      const Eigen::Vector3d sol = A.colPivHouseholderQr().solve(y);
      const double sse = (A * sol - y).squaredNorm();
      if (sse < best && sol[0] > 0) {
        best = sse;
        out = {sol[0], k1, T0, std::max(sol[1], 0.0)};
        F_off = sol[2];
      }
    }
  }
  return out;
}

// The grid step when t_n = t_0 + n h holds to 1e-6 h (time stamps are rounded in the file; a
// model-time error of 1e-6 of a step is nanometres of displacement, far below sensor noise).
double uniform_step(const std::vector<double>& t) {
  if (t.size() < 2) return 0;
  const double h = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  for (size_t i = 0; i < t.size(); ++i)
    if (std::abs(t[i] - (t.front() + static_cast<double>(i) * h)) > 1e-6 * h) return 0;
  return h;
}

// Records sampled far above the dynamics (more than kMaxFitSamples) are fitted on block means
// of q samples: a low-pass that keeps the oscillation (q is far below a stick period) and
// bounds time and memory. The noise level is re-estimated on the decimated record.
constexpr size_t kMaxFitSamples = 20000;
void decimate(Block& b, const PreparedDecay& p) {
  if (b.t.size() <= kMaxFitSamples) return;
  const size_t q = (b.t.size() + kMaxFitSamples - 1) / kMaxFitSamples;
  std::vector<double> t, x;
  for (size_t i = 0; i + q <= b.t.size(); i += q) {
    double st = 0, sx = 0;
    for (size_t j = i; j < i + q; ++j) st += b.t[j], sx += b.x[j];
    t.push_back(st / static_cast<double>(q)), x.push_back(sx / static_cast<double>(q));
  }
  b.warnings.push_back("record of " + std::to_string(b.t.size()) + " samples fitted on block means of " + std::to_string(q) +
                       " samples (" + std::to_string(t.size()) + " points)");
  if (!b.w.empty()) {
    // A block with a saturated sample is left out as a whole.
    std::vector<double> w;
    for (size_t i = 0; i + q <= b.w.size(); i += q)
      w.push_back(*std::min_element(b.w.begin() + static_cast<long>(i), b.w.begin() + static_cast<long>(i + q)));
    b.w = std::move(w);
  }
  b.t = std::move(t), b.x = std::move(x);
  const double s = noise_sigma_second_differences(b.x);
  b.sigma = s > 0 ? s : p.noise_sigma / std::sqrt(static_cast<double>(q));
}

Block make_block(const Measurement& m, const FitOptions& opt, std::array<double, 4>& phys_start) {
  Block b;
  b.name = m.name;
  b.kind = m.kind;
  b.mass = m.mass;
  if (m.kind == TestKind::decay) {
    const PreparedDecay p = prepare_decay(m);
    b.warnings = p.warnings;
    b.t = p.t, b.x = p.x;
    b.sigma = p.noise_sigma;
    b.noise = p.noise;
    b.active_end = p.active_end;
    if (p.clipped_samples > 0) {
      b.w.resize(p.clipped.size());
      for (size_t i = 0; i < b.w.size(); ++i) b.w[i] = p.clipped[i] ? 0.0 : 1.0;
    }
    decimate(b, p);
    b.uniform_step = uniform_step(b.t);
    b.final_mean = p.final_mean;
    const DecayStart s = decay_start(p);
    b.slips = s.slips;
    b.amplitude = s.amplitude;
    phys_start = {s.k, s.k1, s.T0, s.c};
    const double dt = 1.0 / m.sample_rate;
    double offset = s.offset;
    if (opt.zero_shift == ZeroShift::none) offset = 0.0;
    b.nuis_names = {"x0", "offset", "release_time", "drift"};
    b.nuis_start = {p.hold_level - offset, offset, s.t_rel, 0.0};
    b.nuis_scale = {0.01, 0.01, 0.1, 1e-3};
    b.nuis_fixed = {false, opt.zero_shift != ZeroShift::fit, false, !opt.fit_drift};
    const double inf = std::numeric_limits<double>::infinity();
    // s: the release estimate's uncertainty is time, not samples; a saturated hold hides the
    // release itself, up to a quarter of the first half cycle before the signal reappears.
    double dt_rel = std::max(10 * dt, 0.05);
    if (!p.clipped.empty() && p.clipped.front() && !p.features.half.empty())
      dt_rel = std::max(dt_rel, 0.5 * p.features.half.front().duration());
    b.nuis_bounds = {{-inf, inf}, {-inf, inf}, {s.t_rel - dt_rel, s.t_rel + dt_rel}, {-inf, inf}};
    if (!p.released)
      throw Error(Location{m.csv_path.string()},
                  "no decay to fit: the displacement never leaves its initial level by more than 6 noise sigma "
                  "(a flat line, pure noise, or a recording that ends before the release)");
  } else {
    const ForcedInput in = prepare_forced(m);
    b.x = in.x, b.v = in.v;
    b.F = m.force;
    b.sigma = std::max(noise_sigma_second_differences(m.force), 1e-6);
    double F_off;
    phys_start = forced_start(b, F_off);
    b.nuis_names = {"force_offset", "f_init_fraction"};
    b.nuis_start = {F_off, 0.0};
    b.nuis_scale = {std::max(phys_start[2], 1.0), 1.0};
    b.nuis_fixed = {false, false};
    const double inf = std::numeric_limits<double>::infinity();
    b.nuis_bounds = {{-inf, inf}, {-1.0, 1.0}};
  }
  return b;
}

// One residual block per test, every sample a residual in noise sigmas (times its factor).
// Robust losses are not Ceres loss functions here: those act on a block's whole squared norm,
// which for a test-sized block only rescales the cost; they run as IRLS weights per sample.
void add_residuals(ceres::Problem& pb, const Problem& P, double* theta, std::vector<std::vector<double>>& nuis) {
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& B = P.blocks[b];
    ceres::CostFunction* cf;
    if (B.kind == TestKind::decay) {
      cf = new ceres::AutoDiffCostFunction<DecayResidual, ceres::DYNAMIC, kPhys, kDecayNuis>(
          new DecayResidual{B.t, B.x, B.mass, B.sigma, P.scale.data(), B.nuis_scale.data(), B.uniform_step, B.w},
          static_cast<int>(B.n()));
    } else {
      cf = new ceres::AutoDiffCostFunction<ForcedResidual, ceres::DYNAMIC, kPhys, kForcedNuis>(
          new ForcedResidual{B.x, B.v, B.F, B.sigma, P.scale.data(), B.nuis_scale.data(), B.w},
          static_cast<int>(B.n()));
    }
    pb.AddResidualBlock(cf, nullptr, theta, nuis[b].data());
  }
}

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

struct AbandonDominated final : ceres::IterationCallback {
  std::shared_future<double> reference;  // the physics start's optimum cost (infinite: none)
  explicit AbandonDominated(std::shared_future<double> r) : reference(std::move(r)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration < kDominatedAfter) return ceres::SOLVER_CONTINUE;
    return s.cost > kDominatedFactor * reference.get() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }
};

}  // namespace

// (declared in fit/problem.hpp)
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

namespace {

RunOutput run_start(const Problem& P, const std::array<double, 4>& start_si, const FitOptions& opt,
                    std::shared_future<double> reference = {}) {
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

// Values layout: 4 physical, then each block's nuisance parameters (x0 first for decays).
// The fitted decay solution of block `which` (a decay) and its release time.
std::pair<RigDecaySolution<double>, double> decay_solution(const Problem& P, const std::vector<double>& values,
                                                          size_t which) {
  size_t col = 4;
  for (size_t b = 0; b < which; ++b) col += P.blocks[b].nuis_names.size();
  const Block& B = P.blocks[which];
  const LinkParams<double> L{values[0], values[1], values[2], values[3]};
  const double x0 = values[col], t_rel = values[col + 2];
  return {RigDecaySolution<double>(pulled_out_setup(B.mass, L, x0), std::max(B.t.back() - t_rel, 1e-9)), t_rel};
}

template <class F>
void for_each_decay_solution(const Problem& P, const std::vector<double>& values, F&& fn) {
  for (size_t b = 0; b < P.blocks.size(); ++b)
    if (P.blocks[b].kind == TestKind::decay) {
      const auto [sol, t_rel] = decay_solution(P, values, b);
      fn(P.blocks[b], sol, t_rel);
    }
}

bool decay_slips(const Problem& P, const std::vector<double>& values) {
  bool slips = false;
  for_each_decay_solution(P, values, [&](const Block&, const RigDecaySolution<double>& sol, double) {
    for (const auto& pc : sol.pieces()) slips = slips || pc.phase != Phase::stick;
  });
  return slips;
}

// Largest |f| / k1 along the fitted trajectories: the slip displacement r = T0/k1 must exceed it.
double max_branch_excursion(const Problem& P, const std::vector<double>& values) {
  double A = 0;
  for_each_decay_solution(P, values, [&](const Block& B, const RigDecaySolution<double>& sol, double t_rel) {
    size_t hint = 0;
    for (double t : B.t) {
      double x, v, f;
      sol.eval(t - t_rel, x, v, f, &hint);
      A = std::max(A, std::abs(f) / values[1]);
    }
  });
  return A;
}

// Where the friction model is exercised: from the release to two stick periods after the last
// slip, at least four stick periods; blocks of a quarter stick period. Forced tests: the whole
// record in blocks of 10 samples.
struct ActiveWindow {
  double lo = 0, hi = 0;
  size_t block = 10;
};
ActiveWindow active_window(const Problem& P, const std::vector<double>& values, size_t which) {
  ActiveWindow w;
  const Block& B = P.blocks[which];
  if (B.kind != TestKind::decay) return w;
  const auto [sol, t_rel] = decay_solution(P, values, which);
  const LinkParams<double> L{values[0], values[1], values[2], values[3]};
  const auto& pcs = sol.pieces();
  double last_slip_end = 0;
  for (size_t i = 0; i + 1 < pcs.size(); ++i)
    if (pcs[i].phase != Phase::stick) last_slip_end = pcs[i + 1].t0;
  const double T_stick = 2 * std::numbers::pi / std::sqrt((L.k + L.k1) / B.mass);
  w.lo = t_rel;
  w.hi = t_rel + std::max(last_slip_end + 2 * T_stick, 4 * T_stick);
  const double dt = (B.t.back() - B.t.front()) / static_cast<double>(B.t.size() - 1);
  w.block = std::max<size_t>(5, static_cast<size_t>(std::lround(0.25 * T_stick / dt)));
  return w;
}

std::vector<std::array<double, 4>> start_design(const std::array<double, 4>& s, int n) {
  // Deterministic perturbations around the physics start (k, k1, T0, c factors).
  static const double f[][4] = {{1, 1, 1, 1},     {1, 0.5, 1, 1}, {1, 2, 1, 1},     {1, 1, 0.7, 1},
                                {1, 1, 1.4, 1},   {1, 1, 1, 0.2}, {1, 1, 1, 5},     {0.8, 1, 1.2, 1},
                                {1.25, 0.7, 0.8, 1}, {1, 1.5, 1.2, 0.5}, {0.9, 3, 1, 1}, {1.1, 0.35, 1, 2}};
  std::vector<std::array<double, 4>> out;
  const int m = std::min<int>(n, static_cast<int>(std::size(f)));
  for (int i = 0; i < m; ++i) out.push_back({s[0] * f[i][0], s[1] * f[i][1], s[2] * f[i][2], s[3] * f[i][3]});
  return out;
}

// Radical inverse of i in `base`: the Halton sequence, a deterministic space-filling design.
double halton(int i, int base) {
  double f = 1, r = 0;
  for (; i > 0; i /= base) f /= base, r += f * (i % base);
  return r;
}

// A coarse global design over the physical ranges, for when the physics start's basin is the
// wrong one: with K = k + k1 from the start (the stick frequency, which the final oscillation
// fixes well), k / K log-uniform in [0.03, 0.7], the breakout displacement T0 / k1 in
// [0.1, 10] mm and the damping ratio c / (2 sqrt(K m)) in [0.003, 0.3], on Halton points.
std::vector<std::array<double, 4>> global_design(const std::array<double, 4>& s, double mass, int n) {
  const double K = s[0] + s[1], c_crit = 2 * std::sqrt(K * mass);
  auto logu = [](double u, double lo, double hi) { return lo * std::pow(hi / lo, u); };
  std::vector<std::array<double, 4>> out;
  for (int i = 1; i <= n; ++i) {
    const double k = K * logu(halton(i, 2), 0.03, 0.7), k1 = K - k;
    out.push_back({k, k1, k1 * logu(halton(i, 3), 1e-4, 1e-2), c_crit * logu(halton(i, 5), 0.003, 0.3)});
  }
  return out;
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

// Samples whose residual exceeds 6 noise sigmas (p ~ 2e-9 each for Gaussian noise): isolated
// outliers or bursts (flagged samples at most 2 apart), named with their times.
std::optional<std::string> outlier_warning(const Block& B, const std::vector<double>& r, const std::string& loss, size_t& count) {
  std::vector<std::pair<size_t, size_t>> bursts;  // first, last sample
  for (size_t i = 0; i < r.size(); ++i) {
    if (!(std::abs(r[i]) > 6 * B.sigma)) continue;
    if (!bursts.empty() && i <= bursts.back().second + 2) bursts.back().second = i;
    else bursts.push_back({i, i});
  }
  if (bursts.empty()) return std::nullopt;
  count += bursts.size();
  size_t samples = 0;
  std::string times;
  for (size_t k = 0; k < bursts.size(); ++k) {
    samples += bursts[k].second - bursts[k].first + 1;
    if (k < 12) {
      char b[48];
      std::snprintf(b, sizeof b, "%s%.3f", k ? ", " : "", B.kind == TestKind::decay ? B.t[bursts[k].first] : static_cast<double>(bursts[k].first));
      times += b;
    }
  }
  if (bursts.size() > 12) times += ", ...";
  std::string msg = std::to_string(bursts.size()) + " outlier burst(s) (" + std::to_string(samples) +
                    " samples beyond 6 noise sigma) at " + (B.kind == TestKind::decay ? "t = " + times + " s" : "samples " + times);
  msg += loss == "none" ? ": they pull the estimate and inflate the standard errors; refit with --loss huber:3"
                        : ": down-weighted by the robust loss (" + loss + ")";
  return msg;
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

// A residual this far above the noise is not a fit: the search widens, and if it stays, the
// result is reported as not converged.
constexpr double kFarAboveNoise = 2.0;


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

// The result at the best start: estimates, uncertainty and identifiability from the Jacobian,
// nuisances and per-test diagnostics.
FitResult assemble(const Problem& P, const std::vector<Measurement>& tests, const std::vector<RunOutput>& runs, size_t best,
                   const FitOptions& opt) {
  FitResult R;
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
  R.kind = to_string(tests[0].kind);
  R.direction = to_string(tests[0].direction);
  R.data_unit = tests[0].kind == TestKind::decay ? "m" : "N";
  R.zero_shift = tests[0].kind == TestKind::decay ? to_string(opt.zero_shift) : "n/a";
  R.loss = opt.loss;
  R.starts = static_cast<int>(runs.size());
  for (const auto& r : runs) R.start_outcomes.push_back(r.outcome);
  const RunOutput& B = runs[best];
  R.converged = B.outcome.converged;
  R.termination = B.outcome.termination;
  R.iterations = B.outcome.iterations;
  if (!R.converged) R.warnings.push_back("not converged: " + B.outcome.termination);

  // Jacobian and residuals at the optimum, every parameter free, for the uncertainty.
  std::array<double, 4> theta = B.theta;
  std::vector<std::vector<double>> nuis = B.nuis;
  ceres::Problem pb;
  add_residuals(pb, P, theta.data(), nuis);
  std::vector<double*> blocks{theta.data()};
  for (auto& n : nuis) blocks.push_back(n.data());
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  double cost = 0;
  std::vector<double> res, grad;
  ceres::CRSMatrix crs;
  if (!pb.Evaluate(eo, &cost, &res, &grad, &crs))
    throw NumericalError("fit: evaluating the Jacobian at the optimum failed");
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];

  // Columns: 4 physical, then each block's nuisance parameters.
  std::vector<double> scales(P.scale.begin(), P.scale.end());
  std::vector<bool> fixed(P.fixed.begin(), P.fixed.end());
  std::vector<std::string> names(kLinkNames.begin(), kLinkNames.end());
  for (const auto& Bk : P.blocks)
    for (size_t j = 0; j < Bk.nuis_names.size(); ++j) {
      scales.push_back(Bk.nuis_scale[j]);
      fixed.push_back(Bk.nuis_fixed[j]);
      names.push_back(Bk.name + "." + Bk.nuis_names[j]);
    }
  std::vector<double> values;
  for (int i = 0; i < 4; ++i) values.push_back(theta[i] * P.scale[i]);
  for (size_t b = 0; b < P.blocks.size(); ++b)
    for (size_t j = 0; j < nuis[b].size(); ++j) values.push_back(nuis[b][j] * P.blocks[b].nuis_scale[j]);

  // With a robust loss the covariance is Huber's sandwich A^+ B A^+ (A = sum psi'(r) J^T J,
  // B = sum psi(r)^2 J^T J, r in noise sigmas): the outliers' rows count with their weight.
  std::vector<double> dpsi, psi2;
  if (const RobustLoss L = parse_loss(opt.loss); L.kind != RobustLoss::none)
    for (double r : res) dpsi.push_back(L.psi_prime(r)), psi2.push_back(L.psi(r) * L.psi(r));
  const Uncertainty U = analyse_uncertainty(J, Eigen::Map<const Eigen::VectorXd>(res.data(), static_cast<long>(res.size())),
                                            scales, fixed, values, dpsi.empty() ? nullptr : &dpsi,
                                            psi2.empty() ? nullptr : &psi2);
  R.gradient_norm = 0;
  for (size_t i = 0; i < grad.size(); ++i)
    if (!fixed[i]) R.gradient_norm = std::max(R.gradient_norm, std::abs(grad[i]));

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
    const double A = max_branch_excursion(P, values);
    T0.lower_bound = values[1] * A;
    T0.note = "the slider never slipped: T0 >= k1 * max|x - s| = " + num::with_unit(T0.lower_bound.value(), "N") +
              " at the fitted k1; T0/k1 >= " + num::shown(A, "m");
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

  // Nuisance values and per-test diagnostics.
  size_t col = 4, row = 0;
  double ss = 0, ssn = 0;
  size_t ntot = 0;
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    const Block& Bk = P.blocks[b];
    NuisanceEstimate ne;
    ne.test = Bk.name;
    for (size_t j = 0; j < Bk.nuis_names.size(); ++j) ne.values.push_back({Bk.nuis_names[j], values[col + j]});
    col += Bk.nuis_names.size();
    R.nuisance.push_back(ne);
    const size_t n = Bk.n();
    std::vector<double> r(res.begin() + static_cast<long>(row), res.begin() + static_cast<long>(row + n));
    row += n;
    for (double& v : r) v *= Bk.sigma;  // back to the data unit
    if (auto w = outlier_warning(Bk, r, opt.loss, R.outlier_bursts)) R.warnings.push_back(Bk.name + ": " + *w);
    std::vector<double> t_used = Bk.kind == TestKind::decay ? Bk.t : std::vector<double>{};
    if (!Bk.w.empty()) {
      // Saturated samples are no residuals: out of the RMS, the counts and the tests.
      std::vector<double> rk, tk;
      for (size_t i = 0; i < r.size(); ++i)
        if (Bk.w[i] > 0) rk.push_back(r[i]), tk.push_back(t_used.empty() ? 0.0 : t_used[i]);
      r = std::move(rk);
      if (!t_used.empty()) t_used = std::move(tk);
    }
    const ActiveWindow aw = active_window(P, values, b);
    TestDiagnostics d = residual_diagnostics(r, t_used, Bk.sigma, aw.lo, aw.hi, aw.block);
    d.test = Bk.name;
    if (Bk.kind == TestKind::decay) {
      d.noise_source = Bk.noise.source;
      d.noise_white = Bk.noise.white, d.quantum = Bk.noise.quantum;
      if (Bk.noise.hold) d.noise_hold = Bk.noise.hold->sigma;
      if (Bk.noise.final_oscillation) d.noise_final = Bk.noise.final_oscillation->sigma;
      if (Bk.noise.sigma == Bk.sigma)  // not re-estimated on block means
        if (auto w = check_against_residual(Bk.noise, d.residual_rms, r.size())) R.warnings.push_back(Bk.name + ": " + *w);
    }
    for (double v : r) ss += v * v;
    ssn += Bk.sigma * Bk.sigma * static_cast<double>(r.size());
    ntot += r.size();
    if (d.systematic_misfit)
      R.warnings.push_back(Bk.name + ": model mismatch: residuals are systematic (runs test z = " + num::plain(d.runs_z, 3) +
                           ", low-frequency excess z = " + num::plain(d.lowfreq_z, 3) + " over " + num::plain(d.window_lo, 3) + " to " +
                           num::with_unit(d.window_hi, "s", 3) + ", lag-1 autocorrelation " + num::plain(d.lag1_autocorr, 3) +
                           ", residual RMS / noise " + num::ratio(d.residual_rms / Bk.sigma) + ")");
    R.diagnostics.push_back(d);
  }
  for (const auto& d : R.diagnostics) R.model_mismatch = R.model_mismatch || d.systematic_misfit;
  R.residual_rms = std::sqrt(ss / static_cast<double>(ntot));
  R.noise_sigma = std::sqrt(ssn / static_cast<double>(ntot));
  R.residual_count = ntot;
  return R;
}


}  // namespace

// (declared in fit/problem.hpp)
Setup setup_problem(const std::vector<Measurement>& tests, const FitOptions& opt) {
  if (tests.empty()) throw Error("no tests to fit");
  for (const auto& t : tests) {
    if (t.direction != tests[0].direction)
      throw Error("cannot fit '" + t.name + "' (" + to_string(t.direction) + ") jointly with '" + tests[0].name +
                  "' (" + to_string(tests[0].direction) + "): tests of different direction do not share parameters");
    if (t.kind != tests[0].kind)
      throw Error("cannot fit '" + t.name + "' (" + to_string(t.kind) + ") jointly with '" + tests[0].name + "' (" +
                  to_string(tests[0].kind) + "): join tests of one kind");
  }
  validate_loss(opt.loss);
  if (opt.profile && opt.loss != "none")
    throw Error("--intervals profile is the plain least-squares likelihood's; with --loss " + opt.loss +
                " use the Wald intervals (Huber's sandwich covariance)");
  Setup S;
  Problem& P = S.P;
  std::array<double, 4>& start = S.start;
  std::vector<std::array<double, 4>> starts_per_test;
  for (const auto& m : tests) {
    std::array<double, 4> s{};
    P.blocks.push_back(make_block(m, opt, s));
    starts_per_test.push_back(s);
  }
  // Joint start: the geometric mean over tests (the same physics).
  for (int i = 0; i < 4; ++i) {
    double lg = 0;
    for (const auto& s : starts_per_test) lg += std::log(std::max(s[i], 1e-12));
    start[i] = std::exp(lg / static_cast<double>(starts_per_test.size()));
  }
  for (int i = 0; i < 4; ++i) {
    const std::string n = kLinkNames[i];
    if (opt.start.count(n)) start[i] = opt.start.at(n);
    if (opt.fix.count(n)) start[i] = opt.fix.at(n), P.fixed[i] = true;
  }
  // Scales and bounds (SI): k, k1, T0 > 0; c >= 0.
  double K_ref = start[0] + start[1];
  double m_ref = P.blocks[0].mass;
  for (int i = 0; i < 4; ++i) P.scale[i] = std::max(std::abs(start[i]), i == 3 ? 0.02 * 2 * std::sqrt(K_ref * m_ref) : 1e-6);
  for (int i = 0; i < 4; ++i) {
    P.bounds[i] = {i == 3 ? 0.0 : 1e-4 * P.scale[i], std::numeric_limits<double>::infinity()};
    const std::string n = kLinkNames[i];
    if (opt.bounds.count(n)) {
      const Bound& b = opt.bounds.at(n);
      if (b.lo) P.bounds[i].first = std::max(P.bounds[i].first, *b.lo);
      if (b.hi) P.bounds[i].second = *b.hi;
      start[i] = std::clamp(start[i], P.bounds[i].first, std::isfinite(P.bounds[i].second) ? P.bounds[i].second : start[i]);
    }
  }
  if (P.fixed[3] && start[3] == 0) P.scale[3] = 1.0;
  return S;
}

FitResult fit_tests(const std::vector<Measurement>& tests, const FitOptions& opt) {
  const auto t_begin = std::chrono::steady_clock::now();
  const Setup S = setup_problem(tests, opt);
  std::vector<RunOutput> runs = run_starts(S.P, S.start, opt, start_design(S.start, std::max(opt.starts, 1)), true);
  size_t best = best_run(runs);
  const double first = robust_over_noise(S.P, runs[best]);
  const bool decays = tests[0].kind == TestKind::decay;
  std::string widened;
  if (decays && first > kFarAboveNoise && !opt.fix.size()) {
    auto more = run_starts(S.P, S.start, opt, global_design(S.start, tests[0].mass, 24), false);
    for (auto& r : more) runs.push_back(std::move(r));
    best = best_run(runs);
    char b[200];
    std::snprintf(b, sizeof b, "the physics start's best residual was %.3g x the noise: the search widened to a 24-point "
                  "global design over the physical ranges; best now %.3g x the noise", first, robust_over_noise(S.P, runs[best]));
    widened = b;
  }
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
  if (R.outlier_bursts > 0 && opt.loss == "none" && R.converged) {
    const RunOutput rob = robust_refit(S.P, runs[best], opt, parse_loss("huber:3"));
    std::string moved;
    for (int i = 0; i < 4; ++i)
      if (R.params[i].std_error && *R.params[i].std_error > 0) {
        const double d = (rob.theta[i] - runs[best].theta[i]) * S.P.scale[i] / *R.params[i].std_error;
        if (std::abs(d) > 2) moved += (moved.empty() ? "" : ", ") + R.params[i].name + " by " + format_double(std::round(d * 10) / 10) + " SE";
      }
    if (!moved.empty()) {
      R.converged = false;
      R.termination = "the outlier bursts move the estimate (a robust refit moves " + moved +
                      "): refit with --loss huber:3; the plain least-squares result is not reported as fitted";
      R.warnings.insert(R.warnings.begin(), "not converged: " + R.termination);
    }
  }
  if (!widened.empty()) R.warnings.insert(R.warnings.begin(), widened);
  if (const double q = robust_over_noise(S.P, runs[best]); decays && q > kFarAboveNoise && opt.fix.size() < 4) {
    char b[300];
    std::snprintf(b, sizeof b, "residuals %.3g x the noise level (robust scale, 1.4826 MAD): the optimiser did not reach the data (a start outside "
                  "the basin, a record the model cannot describe, or a wrong noise level); no result is reported as fitted", q);
    R.converged = false;
    R.termination = b;
    if (std::any_of(R.warnings.begin(), R.warnings.end(), [](const std::string& w) { return w.find("outlier burst") != std::string::npos; }))
      R.termination += "; the record has outlier bursts (see the warnings): --loss huber:3 may reach it";
    R.warnings.insert(R.warnings.begin(), std::string("not converged: ") + b);
  }
  for (const auto& m : tests) R.loads.push_back(record_load(m));
  check_plausibility(R, tests);
  if (opt.profile) {
    profile_intervals(S.P, runs[best], opt, R);
    if (!R.params[2].identifiable) profile_ratio(S.P, runs[best], opt, R);
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
  return R;
}

}  // namespace uicfit::fit
