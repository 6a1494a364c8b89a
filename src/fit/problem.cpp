// The problem of a fit: one residual block per test (preprocessed, decimated, with its
// nuisances), the joint physics start, scales and bounds; and the fitted decay along a block.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

#include "common/error.hpp"
#include "fit/costs.hpp"
#include "fit/forced_input.hpp"
#include "fit/problem.hpp"
#include "fit/tests_in_record.hpp"
#include "fit/signal.hpp"
#include "friction/uic_link.hpp"

namespace uicfit::fit {

namespace {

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
  refuse_several_tests(m);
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
    declare_nuisances(b, opt.zero_shift == ZeroShift::fit, opt.fit_drift, 0.0);
    b.nuis_start = {p.hold_level - offset, offset, s.t_rel, 0.0};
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
    b.forced_t = m.t;
    b.sigma = std::max(noise_sigma_second_differences(m.force), 1e-6);
    double F_off;
    phys_start = forced_start(b, F_off);
    declare_nuisances(b, true, true, std::max(phys_start[2], 1.0));
    b.nuis_start = {F_off, 0.0};
    const double inf = std::numeric_limits<double>::infinity();
    b.nuis_bounds = {{-inf, inf}, {-1.0, 1.0}};
  }
  return b;
}

template <class F>
void for_each_decay_solution(const Problem& P, const std::vector<double>& values, F&& fn) {
  for (size_t b = 0; b < P.blocks.size(); ++b)
    if (P.blocks[b].kind == TestKind::decay) {
      const auto [sol, t_rel] = decay_solution(P, values, b);
      fn(P.blocks[b], sol, t_rel);
    }
}

}  // namespace

void declare_nuisances(Block& b, bool fit_offset, bool fit_drift, double force_scale) {
  if (b.kind == TestKind::decay) {
    b.nuis_names = {"x0", "offset", "release_time", "drift"};
    b.nuis_scale = {0.01, 0.01, 0.1, 1e-3};
    b.nuis_fixed = {false, !fit_offset, false, !fit_drift};
  } else {
    b.nuis_names = {"force_offset", "f_init_fraction"};
    b.nuis_scale = {force_scale, 1.0};
    b.nuis_fixed = {false, false};
  }
}

Eigen::MatrixXd dense(const ceres::CRSMatrix& crs) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  return J;
}

std::vector<double> run_values(const Problem& P, const RunOutput& run) {
  std::vector<double> v;
  for (int i = 0; i < 4; ++i) v.push_back(run.theta[i] * P.scale[i]);
  for (size_t b = 0; b < P.blocks.size(); ++b)
    for (size_t j = 0; j < run.nuis[b].size(); ++j) v.push_back(run.nuis[b][j] * P.blocks[b].nuis_scale[j]);
  return v;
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

// (declared in fit/problem.hpp)
Setup setup_problem(const std::vector<Measurement>& tests, const FitOptions& opt) {
  if (tests.empty()) throw Error("no tests to fit");
  for (const auto& t : tests) {
    if (t.direction != tests[0].direction)
      throw Error("cannot fit '" + t.name + "' (" + to_string(t.direction) + ") jointly with '" + tests[0].name +
                  "' (" + to_string(tests[0].direction) + "): tests of different direction do not share parameters");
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
  // The damping scale's mass: a decay's (a forced test's model has none), else the first record's.
  double m_ref = P.blocks[0].mass;
  for (const auto& b : P.blocks)
    if (b.kind == TestKind::decay && b.mass > 0) {
      m_ref = b.mass;
      break;
    }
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

}  // namespace uicfit::fit
