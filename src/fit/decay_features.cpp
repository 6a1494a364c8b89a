#include "fit/decay_features.hpp"
#include "fit/solver_log.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/error.hpp"
#include "fit/signal.hpp"

namespace uicfit::fit {

double DampedHarmonic::amplitude() const { return std::hypot(a, b); }
double DampedHarmonic::sigma() const { return dof > 0 ? std::sqrt(rss / static_cast<double>(dof)) : 0.0; }

namespace {

// The damped phasors e^{-d tau_i} (cos w tau_i, sin w tau_i), tau_i = t_i - t0. On a uniform grid
// (every t_i within 1e-9 h of t_0 + i h) by the recurrence z_{i+1} = z_i e^{(-d + i w) h},
// re-seeded from the direct value every 64 samples so that the round-off stays at 1e-14; the
// scan of the final oscillation and its Ceres fit otherwise spend their time in exp and sincos.
struct Phasors {
  std::vector<double> c, s;  // e^{-d tau} cos(w tau), e^{-d tau} sin(w tau)
};

struct TimeGrid {
  bool uniform = false;
  double h = 0;  // s, the step when uniform
};

TimeGrid time_grid(std::span<const double> t) {
  if (t.size() < 2) return {};
  const double h = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (!(h > 0)) return {};
  for (size_t i = 0; i < t.size(); ++i)
    if (std::abs(t[i] - (t.front() + static_cast<double>(i) * h)) > 1e-9 * h) return {};
  return {true, h};
}

void damped_phasors(std::span<const double> t, const TimeGrid& grid, double t0, double w, double d, Phasors& P) {
  const size_t n = t.size();
  P.c.resize(n), P.s.resize(n);
  const auto direct = [&](size_t i) {
    const double tau = t[i] - t0, E = std::exp(-d * tau);
    P.c[i] = E * std::cos(w * tau), P.s[i] = E * std::sin(w * tau);
  };
  if (!grid.uniform) {
    for (size_t i = 0; i < n; ++i) direct(i);
    return;
  }
  const double h = grid.h, q = std::exp(-d * h), rc = q * std::cos(w * h), rs = q * std::sin(w * h);
  for (size_t i = 0; i < n; ++i) {
    if (i % 64 == 0) {
      direct(i);
      continue;
    }
    P.c[i] = P.c[i - 1] * rc - P.s[i - 1] * rs;
    P.s[i] = P.c[i - 1] * rs + P.s[i - 1] * rc;
  }
}

// r_i = x_i - [c + s tau + e^{-d tau}(a cos w tau + b sin w tau)] over all samples; blocks (c, s, a, b)
// and (w, d), so that the frequency can be held when the oscillation is not visible.
class HarmonicResidual final : public ceres::CostFunction {
 public:
  HarmonicResidual(std::span<const double> t, std::span<const double> x, double t0) : t_(t), x_(x), t0_(t0) {
    set_num_residuals(static_cast<int>(t.size()));
    mutable_parameter_block_sizes()->push_back(4);
    mutable_parameter_block_sizes()->push_back(2);
    grid_ = time_grid(t);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double c = p[0][0], sl = p[0][1], a = p[0][2], b = p[0][3], w = p[1][0], d = p[1][1];
    Phasors P;
    damped_phasors(t_, grid_, t0_, w, d, P);
    for (size_t i = 0; i < t_.size(); ++i) {
      const double tau = t_[i] - t0_, ec = P.c[i], es = P.s[i];
      r[i] = x_[i] - (c + sl * tau + a * ec + b * es);
      if (J && J[0]) J[0][4 * i] = -1, J[0][4 * i + 1] = -tau, J[0][4 * i + 2] = -ec, J[0][4 * i + 3] = -es;
      if (J && J[1]) J[1][2 * i] = -tau * (b * ec - a * es), J[1][2 * i + 1] = tau * (a * ec + b * es);
    }
    return true;
  }

 private:
  std::span<const double> t_, x_;
  double t0_;
  TimeGrid grid_;
};

// Linear least squares of x on the columns (1, tau, e^{-d tau} cos, e^{-d tau} sin), or on
// (1, tau) only, through the normal equations G l = g (4 x 4, LDLT; the columns are of order one
// on the records' time scale), accumulated in one pass; *rss (if given) the residual sum of
// squares sum x^2 - l^T g (the scan compares rss between frequencies that differ far more than
// the round-off of that difference).
Eigen::VectorXd linear_fit(std::span<const double> t, std::span<const double> x, const TimeGrid& grid, double t0, double w,
                           double d, bool oscillating, double* rss = nullptr) {
  const int cols = oscillating ? 4 : 2;
  Phasors P;
  if (oscillating) damped_phasors(t, grid, t0, w, d, P);
  Eigen::Matrix4d G = Eigen::Matrix4d::Zero();
  Eigen::Vector4d g = Eigen::Vector4d::Zero();
  double xx = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Eigen::Vector4d a(1.0, t[i] - t0, oscillating ? P.c[i] : 0.0, oscillating ? P.s[i] : 0.0);
    G.noalias() += a * a.transpose();
    g += a * x[i];
    xx += x[i] * x[i];
  }
  const Eigen::VectorXd l = G.topLeftCorner(cols, cols).ldlt().solve(g.head(cols));
  if (rss) *rss = xx - l.dot(g.head(cols));
  return l;
}

// Residual sum of squares without outliers: residuals beyond 5 robust sigmas (MAD) are left
// out of the sum and of the degrees of freedom (an outlier is not noise).
void robust_rss(std::span<const double> t, std::span<const double> x, DampedHarmonic& h, size_t params) {
  std::vector<double> r(t.size()), a(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const double tau = t[i] - h.t_start;
    r[i] = x[i] - (h.centre + h.slope * tau + std::exp(-h.decay * tau) * (h.a * std::cos(h.omega * tau) + h.b * std::sin(h.omega * tau)));
    a[i] = std::abs(r[i]);
  }
  const double lim = 5 * 1.4826 * median(a);
  h.rss = 0;
  size_t n = 0;
  for (double v : r)
    if (lim == 0 || std::abs(v) <= lim) h.rss += v * v, ++n;
  h.dof = n > params ? n - params : 0;
}

}  // namespace

DampedHarmonic fit_damped_harmonic(std::span<const double> t, std::span<const double> x, double omega0,
                                   double decay0, double visible, bool scan) {
  DampedHarmonic h;
  h.t_start = t.empty() ? 0.0 : t.front();
  h.n = t.size();
  if (t.size() < 8) throw Error("damped-harmonic fit: fewer than 8 samples");
  const TimeGrid grid = time_grid(t);  // once for the scan's 41 linear fits
  // A frequency a few per cent off averages the oscillation out over a long tail: scan +-10 %
  // in 0.5 % steps for the best linear fit before the nonlinear one.
  double best_rss = std::numeric_limits<double>::infinity();
  Eigen::VectorXd lin;
  for (int j = scan ? -20 : 0; j <= (scan ? 20 : 0) && omega0 > 0; ++j) {
    const double w = omega0 * (1 + 0.005 * j);
    double rss = 0;
    const Eigen::VectorXd l = linear_fit(t, x, grid, h.t_start, w, decay0, true, &rss);
    if (rss < best_rss) best_rss = rss, lin = l, h.omega = w;
  }
  if (lin.size() == 0) lin = linear_fit(t, x, grid, h.t_start, omega0, decay0, true), h.omega = omega0;
  h.centre = lin(0), h.slope = lin(1), h.a = lin(2), h.b = lin(3), h.decay = decay0;
  omega0 = h.omega;
  h.oscillates = omega0 > 0 && std::hypot(h.a, h.b) > visible && t.size() >= 12;
  if (!h.oscillates) {
    // Centre and slope: the stuck element at rest, or an oscillation drowned in the noise.
    const Eigen::VectorXd cl = linear_fit(t, x, grid, h.t_start, 0, 0, false);
    h.centre = cl(0), h.slope = cl(1), h.a = h.b = 0;
    robust_rss(t, x, h, 2);
    return h;
  }
  double lp[4] = {h.centre, h.slope, h.a, h.b}, np[2] = {h.omega, h.decay};
  ceres::Problem problem;
  problem.AddResidualBlock(new HarmonicResidual(t, x, h.t_start), nullptr, lp, np);
  problem.SetParameterLowerBound(np, 0, 0.5 * omega0);
  problem.SetParameterUpperBound(np, 0, 2.0 * omega0);
  prepare_solver_logging();
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 50;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary s;
  ceres::Solve(o, &problem, &s);
  if (!s.IsSolutionUsable() || s.termination_type == ceres::NO_CONVERGENCE)
    throw Error("damped-harmonic fit of the final oscillation failed: " + s.BriefReport());
  h.centre = lp[0], h.slope = lp[1], h.a = lp[2], h.b = lp[3], h.omega = np[0], h.decay = np[1];
  robust_rss(t, x, h, 6);
  return h;
}

namespace {

// Parabola through the raw samples i-w..i+w; the vertex when it lies inside the window.
void refine_extreme(std::span<const double> t, std::span<const double> x, size_t i, size_t w, double& te,
                    double& xe) {
  te = t[i], xe = x[i];
  if (i < w || i + w >= t.size() || w < 1) return;
  double S[5] = {0, 0, 0, 0, 0}, R[3] = {0, 0, 0};
  for (size_t j = i - w; j <= i + w; ++j) {
    const double u = t[j] - t[i];
    double p = 1;
    for (int k = 0; k < 5; ++k) S[k] += p, p *= u;
    R[0] += x[j], R[1] += x[j] * u, R[2] += x[j] * u * u;
  }
  Eigen::Matrix3d M;
  M << S[0], S[1], S[2], S[1], S[2], S[3], S[2], S[3], S[4];
  const Eigen::Vector3d c = M.ldlt().solve(Eigen::Vector3d(R[0], R[1], R[2]));
  if (c(2) == 0) return;
  const double u = -c(1) / (2 * c(2));
  if (std::abs(u) > t[i + w] - t[i]) return;
  te = t[i] + u, xe = c(0) + c(1) * u + c(2) * u * u;
}

size_t first_at_or_after(std::span<const double> t, double when) {
  return static_cast<size_t>(std::lower_bound(t.begin(), t.end(), when) - t.begin());
}

// The slipping half cycles are the leading run: once the plain element sticks in a free decay
// its amplitude only falls, so a later long half cycle is noise in the turning-point times.
void classify(DecayFeatures& f) {
  f.slipping = 0;
  for (size_t i = 0; i < f.half.size(); ++i) {
    f.half[i].slipping = f.slipping == i && f.half[i].duration() > (1 + kSlipExcess) * f.stick_half_period;
    if (f.half[i].slipping) f.slipping = i + 1;
  }
}

// Start of the final-oscillation fit from its half cycles: the mean half period over all of
// them (far more precise than any one), the decay from the log amplitudes against time.
void final_start(const DecayFeatures& f, size_t from, double& w0, double& d0) {
  const size_t n = f.half.size() - from;
  if (n < 2) return;
  // The median half period: a missed or doubled turning point does not move it.
  std::vector<double> d;
  for (size_t i = from; i < f.half.size(); ++i) d.push_back(f.half[i].duration());
  w0 = std::numbers::pi / median(d);
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (size_t i = from; i < f.half.size(); ++i) {
    const double tm = 0.5 * (f.half[i].t0 + f.half[i].t1), y = std::log(std::max(f.half[i].amplitude(), 1e-12));
    st += tm, sy += y, stt += tm * tm, sty += tm * y;
  }
  const double den = static_cast<double>(n) * stt - st * st;
  if (den > 0) d0 = std::max(0.0, -(static_cast<double>(n) * sty - st * sy) / den);
}

}  // namespace

DecayFeatures decay_features(std::span<const double> t, std::span<const double> x, double release_time,
                             double noise_sigma, const DecayFeatures* guess) {
  DecayFeatures f;
  const size_t r0 = first_at_or_after(t, release_time);
  if (t.size() < r0 + 30) return f;
  const std::span<const double> tr = t.subspan(r0), xr = x.subspan(r0);
  const double h = (tr.back() - tr.front()) / static_cast<double>(tr.size() - 1);
  const auto xs = smooth_for_turning_points(xr, h);
  const auto tp = turning_points(xs, std::max(10 * noise_sigma, 1e-9));
  // The release is the first turning point: the level of the held samples just before it.
  double x_rel = xr.front();
  if (r0 > 0) {
    const size_t from = r0 > 10 ? r0 - 10 : 0;
    x_rel = mean(x.subspan(from, r0 - from));
  }
  std::vector<double> T{release_time}, X{x_rel};
  for (size_t k = 0; k < tp.size(); ++k) {
    const size_t prev = k == 0 ? 0 : tp[k - 1], next = k + 1 < tp.size() ? tp[k + 1] : xr.size() - 1;
    const size_t w = std::max<size_t>(2, static_cast<size_t>(0.25 * static_cast<double>(std::min(tp[k] - prev, next - tp[k]))));
    double te, xe;
    refine_extreme(tr, xr, tp[k], w, te, xe);
    T.push_back(te), X.push_back(xe);
  }
  for (size_t i = 0; i + 1 < T.size(); ++i) f.half.push_back({T[i], T[i + 1], X[i], X[i + 1], false});
  if (f.half.empty()) return f;
  // Stick half period: first from the last half cycles, then from the final oscillation's fit.
  std::vector<double> last;
  for (size_t i = f.half.size() >= 3 ? f.half.size() - 3 : 0; i < f.half.size(); ++i) last.push_back(f.half[i].duration());
  f.stick_half_period = guess && guess->stick_half_period > 0 ? guess->stick_half_period : median(last);
  classify(f);
  for (int pass = 0; pass < 2; ++pass) {
    // The first half cycle after the last slip may still carry the end of the transition:
    // the fit starts one half cycle later when three or more follow.
    const size_t skip = f.slipping > 0 && f.half.size() >= f.slipping + 3 ? 1 : 0;
    const size_t from = first_at_or_after(t, f.slipping > 0 ? f.half[f.slipping - 1 + skip].t1 : release_time);
    if (t.size() < from + 12) break;
    double w0 = std::numbers::pi / f.stick_half_period, d0 = 0;
    if (guess && guess->has_final && guess->final.oscillates) w0 = guess->final.omega, d0 = guess->final.decay;
    else final_start(f, f.slipping + skip, w0, d0);
    const bool guessed = guess && guess->has_final && guess->final.oscillates;
    f.final = fit_damped_harmonic(t.subspan(from), x.subspan(from), w0, d0, 3 * noise_sigma, !guessed);
    f.has_final = true;
    if (!f.final.oscillates) break;
    const size_t before = f.slipping;
    f.stick_half_period = std::numbers::pi / f.final.omega;
    classify(f);
    if (f.slipping == before) break;
  }
  return f;
}

}  // namespace uicfit::fit
