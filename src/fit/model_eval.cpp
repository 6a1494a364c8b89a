#include "fit/model_eval.hpp"

#include "common/format.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Dense>

#include "common/error.hpp"
#include "common/mvn.hpp"
#include "fit/forced_input.hpp"
#include "fit/signal.hpp"
#include "friction/element.hpp"
#include "friction/rig_exact.hpp"

namespace uicfit::fit {

double NuisanceEstimate::get(const std::string& name) const {
  for (const auto& [n, v] : values)
    if (n == name) return v;
  throw Error("the fit has no nuisance value '" + name + "' for " + test);
}

std::vector<double> decay_trajectory(const FitResult& fit, size_t i, std::span<const double> p, double mass, const std::vector<double>& t) {
  const double x0 = fit.nuisance.at(i).get("x0"), off = fit.nuisance.at(i).get("offset");
  const double t_rel = fit.nuisance.at(i).get("release_time"), drift = fit.nuisance.at(i).get("drift");
  std::vector<double> x(t.size());
  decay_states(Element::parse(fit.element), p, mass, x0, t_rel, t,
               [&](size_t n, const ElementState& st) { x[n] = off + drift * (t[n] - t_rel) + st.x; });
  return x;
}

Eigen::MatrixXd identified_covariance(const FitResult& fit, std::vector<int>& which) {
  which.clear();
  for (int j = 0; j < static_cast<int>(fit.params.size()); ++j)
    if (fit.params[j].std_error && fit.params[j].identifiable && !fit.params[j].fixed && *fit.params[j].std_error > 0)
      which.push_back(j);
  const auto n = static_cast<Eigen::Index>(which.size());
  Eigen::MatrixXd C(n, n);
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b) {
      const int i = which[static_cast<size_t>(a)], j = which[static_cast<size_t>(b)];
      double rho = a == b ? 1.0 : 0.0;
      if (a != b && i < static_cast<int>(fit.correlation.size()) && j < static_cast<int>(fit.correlation[i].size()) &&
          std::isfinite(fit.correlation[i][j]))
        rho = fit.correlation[i][j];
      C(a, b) = rho * *fit.params[i].std_error * *fit.params[j].std_error;
    }
  return C;
}

ParameterDraws::ParameterDraws(const FitResult& fit) : element_(Element::parse(fit.element)) {
  for (const auto& p : fit.params) value_.push_back(p.value);
  const Eigen::MatrixXd C = identified_covariance(fit, free_);
  if (!free_.empty()) chol_ = covariance_factor(C);
}

std::vector<double> ParameterDraws::operator()(std::mt19937_64& rng) const {
  std::vector<double> mean;
  for (int j : free_) mean.push_back(value_[j]);
  // Each parameter on its side of its declared lower bound (k, k1, T0 > 0, c >= 0, ...), as the
  // fit's bounds; the upper ones are a file's sanity limits, which a slipped unit may exceed.
  const auto specs = element_.specs();
  std::vector<std::pair<double, double>> bounds;
  for (int j : free_) {
    const ParamSpec& s = specs[static_cast<size_t>(j)];
    bounds.push_back({s.min_exclusive ? std::numeric_limits<double>::min() : s.min, std::numeric_limits<double>::infinity()});
  }
  std::vector<double> v = value_;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const std::vector<double> d = draw_mvn(mean, chol_, bounds, rng);
    for (size_t a = 0; a < free_.size(); ++a) v[static_cast<size_t>(free_[a])] = d[a];
    if (element_.ordered(v)) return v;
  }
  throw NumericalError("parameter draws of element " + element_.name() + ": 1000 draws from the fit's covariance broke the element's order");
}

namespace {

// Restoring force from the measured motion, F = -m a, with a Savitzky-Golay (quartic) second
// derivative. The window is the shortest (from 7 samples) whose noise in F,
// m sigma_x gain / h^2, stays below 2 % of the peak model force, and at most a third of the
// stick period (a quartic follows a third of a period of a sinusoid to about 0.3 % in its
// second derivative). Short windows keep the kinks of the loop at stick-slip events sharp;
// noisy records need longer ones.
void decay_forces(FitSeries& s, const Measurement& m) {
  s.sg_order = 4;
  double peak = 0;
  for (double F : s.F_fit) peak = std::max(peak, std::abs(F));
  const double h = s.step, sigma = s.noise_sigma;
  const int half_max = std::max(3, static_cast<int>(std::lround(s.stick_period * m.sample_rate / 6.0)));
  s.sg_half = 3;
  while (s.sg_half < half_max && m.mass * sigma * savitzky_golay_noise_gain(s.sg_half, 4, 2) / (h * h) > 0.02 * peak)
    ++s.sg_half;
  const double F_noise = m.mass * sigma * savitzky_golay_noise_gain(s.sg_half, 4, 2) / (h * h);
  const auto a = savitzky_golay_split(m.x, s.release_index, s.sg_half, s.sg_order, 2, 1.0 / m.sample_rate);
  for (double an : a) s.F_meas.push_back(-m.mass * an);
  const auto af = savitzky_golay_split(s.x_fit, s.release_index, s.sg_half, s.sg_order, 2, 1.0 / m.sample_rate);
  for (double an : af) s.F_fit_filtered.push_back(-m.mass * an);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "measured restoring force -m a, a from a Savitzky-Golay differentiator of order 4 over %d samples "
                "(%.0f ms; the fitted stick period is %.0f ms): the shortest window that brings the force noise "
                "(%.0f N from %.0f um sensor noise) under 2 %% of the peak force, capped at a third of the stick period; "
                "held and released parts filtered apart, so that no window straddles the release",
                2 * s.sg_half + 1, (2 * s.sg_half + 1) * h * 1e3, s.stick_period * 1e3, F_noise, sigma * 1e6);
  s.note = buf;
}

// A forced test: the fitted element driven along the smoothed measured displacement.
void forced_series(FitSeries& s, const FitResult& fit, size_t i, const Measurement& m, const Element& e, const std::vector<double>& p) {
  const size_t N = m.t.size();
  const double F_off = fit.nuisance.at(i).get("force_offset"), phi = fit.nuisance.at(i).get("f_init_fraction");
  const ForcedInput in = prepare_forced(m);
  const double limit = s.link.T0;  // the lumped branch's full slip force
  sample_forced<double>(e, p.data(), in.x, in.v, phi, [&](size_t, double F, double f) {
    s.f_fit.push_back(f);
    s.F_fit.push_back(F + F_off);
  });
  for (size_t n = 0; n < N; ++n) {
    s.x_elem.push_back(m.x[n]);
    s.x_elem_fit.push_back(in.x[n]);
    s.v_fit.push_back(in.v[n]);
    s.F_meas.push_back(m.force[n]);
    s.residual.push_back(m.force[n] - s.F_fit[n]);
    const bool slip = std::abs(s.f_fit[n]) >= limit * (1 - 1e-12);
    s.phase_fit.push_back(!slip ? Phase::stick : (s.f_fit[n] > 0 ? Phase::slip_pos : Phase::slip_neg));
  }
  s.note = "measured force from the load cell (force offset " + num::with_unit(F_off, "N", 4) + " removed from the fit)";
}

}  // namespace

FitSeries evaluate_fit(const FitResult& fit, size_t i, const Measurement& m) {
  const Element element = Element::parse(fit.element);
  std::vector<double> values;
  for (const auto& q : fit.params) values.push_back(q.value);
  const LinkParams<double> L = element.lumped(values);
  FitSeries s;
  s.test = m.name;
  s.kind = to_string(m.kind);
  s.t = m.t;
  s.x_meas = m.x;
  // A forced test's mass is optional (its model has none): no stick period without one.
  s.stick_period = m.mass > 0 ? 2 * std::numbers::pi / std::sqrt((L.k + L.k1) / m.mass) : std::nan("");
  s.mass = m.mass;
  s.link = L;
  s.step = 1.0 / m.sample_rate;
  const TestDiagnostics* diag = i < fit.diagnostics.size() ? &fit.diagnostics[i] : nullptr;
  s.noise_sigma = diag ? diag->noise_sigma : fit.noise_sigma;
  s.noise_white = diag && diag->noise_white > 0 ? diag->noise_white : s.noise_sigma;
  s.quantum = diag ? diag->quantum : 0.0;
  const size_t N = m.t.size();
  if (m.kind == TestKind::decay) {
    const double x0 = fit.nuisance.at(i).get("x0"), off = fit.nuisance.at(i).get("offset");
    const double t_rel = fit.nuisance.at(i).get("release_time"), drift = fit.nuisance.at(i).get("drift");
    s.offset = off, s.drift = drift, s.release_time = t_rel;
    while (s.release_index < N && m.t[s.release_index] <= t_rel) ++s.release_index;
    if (m.force.size() == N) s.F_channel = m.force;
    if (const ParameterDraws draws(fit); !draws.empty())
      s.draw_trajectory = [draws, fit, i, mass = m.mass, t = m.t](std::mt19937_64& rng) {
        return decay_trajectory(fit, i, draws(rng), mass, t);  // the element's own decay
      };
    decay_states(element, values, m.mass, x0, t_rel, m.t, [&](size_t n, const ElementState& st) {
      const double tau = m.t[n] - t_rel;
      s.x_fit.push_back(off + drift * tau + st.x);
      s.x_elem.push_back(m.x[n] - off - drift * tau);
      s.x_elem_fit.push_back(st.x);
      s.v_fit.push_back(st.v);
      s.f_fit.push_back(st.f);
      s.F_fit.push_back(st.spring + st.f + L.c * st.v);
      s.phase_fit.push_back(st.phase);
      s.residual.push_back(m.x[n] - s.x_fit.back());
    });
    decay_forces(s, m);
  } else {
    forced_series(s, fit, i, m, element, values);
  }
  return s;
}

}  // namespace uicfit::fit
