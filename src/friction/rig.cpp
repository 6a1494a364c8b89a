#include "friction/rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace uicfit {

std::vector<double> uniform_times(double duration, double rate) {
  if (!(duration > 0) || !(rate > 0)) throw Error("duration and rate must be > 0");
  const auto n = static_cast<size_t>(std::floor(duration * rate + 1e-9)) + 1;
  std::vector<double> t(n);
  for (size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) / rate;
  return t;
}

RigTrace simulate_decay_exact(const RigDecaySetup<double>& setup, std::span<const double> times) {
  const double t_end = times.empty() ? 0.0 : times.back();
  RigDecaySolution<double> sol(setup, t_end);
  UicLink<double> el{setup.link};
  RigTrace tr;
  const size_t N = times.size();
  const double h = N > 1 ? (times.back() - times.front()) / static_cast<double>(N - 1) : 0.0;
  bool uniform = N > 1 && h > 0;
  for (size_t i = 0; uniform && i < N; ++i)
    uniform = std::abs(times[i] - (times.front() + static_cast<double>(i) * h)) <= 1e-12 * std::max(1.0, std::abs(times[i]));
  if (uniform) {
    tr.t.assign(times.begin(), times.end());
    tr.x.resize(N), tr.v.resize(N), tr.F.resize(N), tr.f.resize(N), tr.phase.resize(N);
    const auto& P = sol.pieces();
    sol.sample_uniform<true>(times.front(), h, N, [&](size_t n, double x, double v, size_t pi) {
      const bool held = pi >= P.size();
      const Phase ph = held ? Phase::stick : P[pi].phase;
      double f;
      if (held) f = setup.f0;
      else if (ph == Phase::stick) f = setup.link.k1 * (x - P[pi].s);
      else f = ph == Phase::slip_pos ? setup.link.T0 : -setup.link.T0;
      tr.x[n] = x, tr.v[n] = v, tr.f[n] = f, tr.F[n] = el.force(x, v, f), tr.phase[n] = ph;
    });
    return tr;
  }
  size_t hint = 0;
  for (double t : times) {
    double x, v, f;
    const Phase ph = sol.eval(t, x, v, f, &hint);
    tr.push(t, x, v, el.force(x, v, f), f, ph);
  }
  return tr;
}


// State y = [x, v, s]. Stick: sdot = 0, roots f - T0 (rising) and f + T0 (falling).
// Slip(sigma): f = sigma T0 held exactly, sdot = v, root v (falling for slip+, rising for slip-).
RigTrace simulate_decay_cvode(const RigDecaySetup<double>& su, std::span<const double> times,
                              const solve::CvodeOptions& opt, CvodeRigStats* stats, double x_p) {
  const auto& L = su.link;
  auto spring = [&](double x) { return std::isfinite(x_p) ? L.k * x * (1 + (x / x_p) * (x / x_p)) : L.k * x; };
  Phase phase = Phase::stick;
  auto branch = [&](std::span<const double> y) {
    if (phase == Phase::stick) return L.k1 * (y[0] - y[2]);
    return phase == Phase::slip_pos ? L.T0 : -L.T0;
  };
  auto rhs = [&](double, std::span<const double> y, std::span<double> yd) {
    yd[0] = y[1];
    yd[1] = -(spring(y[0]) + branch(y) + L.c * y[1]) / su.m;
    yd[2] = phase == Phase::stick ? 0.0 : y[1];
  };
  auto roots = [&](double, std::span<const double> y, std::span<double> g) {
    if (phase == Phase::stick) {
      const double f = L.k1 * (y[0] - y[2]);
      g[0] = f - L.T0;
      g[1] = f + L.T0;
    } else {
      g[0] = y[1];
      g[1] = 1.0;  // unused in slip
    }
  };
  solve::Cvode cv(3, rhs, 2, roots, opt);
  cv.set_describe([](std::span<const double> y) {
    return "x = " + std::to_string(y[0]) + " m, v = " + std::to_string(y[1]) + " m/s, s = " +
           std::to_string(y[2]) + " m";
  });
  auto enter = [&](Phase p, double t, std::vector<double> y) {
    phase = p;
    if (p != Phase::stick) y[2] = y[0] - (p == Phase::slip_pos ? L.T0 : -L.T0) / L.k1;
    cv.restart(t, y);
    const int stick_dirs[2] = {+1, -1};
    const int slip_dirs[2] = {p == Phase::slip_pos ? -1 : +1, 0};
    cv.set_root_directions(p == Phase::stick ? std::span<const int>(stick_dirs) : std::span<const int>(slip_dirs));
  };
  enter(Phase::stick, 0.0, {su.x0, 0.0, su.x0 - su.f0 / L.k1});
  RigTrace tr;
  long events = 0;
  for (double t_out : times) {
    if (t_out < 0) {
      tr.push(t_out, su.x0, 0.0, spring(su.x0) + su.f0, su.f0, Phase::stick);
      continue;
    }
    while (t_out > cv.time()) {
      const auto r = cv.advance(t_out);
      if (!r.root) break;
      ++events;
      std::vector<double> y(cv.state().begin(), cv.state().end());
      if (phase == Phase::stick) {
        const Phase next = r.root_info[0] != 0 ? Phase::slip_pos : Phase::slip_neg;
        enter(next, r.t, y);
      } else {
        y[1] = 0.0;
        enter(Phase::stick, r.t, y);
      }
    }
    auto y = cv.state();
    const double f = branch(y);
    tr.push(t_out, y[0], y[1], spring(y[0]) + f + L.c * y[1], f, phase);
  }
  if (stats) stats->steps = cv.steps(), stats->events = events;
  return tr;
}

RigTrace simulate_forced(const LinkParams<double>& link, std::span<const double> times,
                         std::span<const double> x, std::span<const double> v, double f_init) {
  if (times.size() != x.size() || x.size() != v.size()) throw Error("simulate_forced: size mismatch");
  UicLink<double> el{link};
  RigTrace tr;
  double f = clamp_scalar(f_init, -link.T0, link.T0);
  for (size_t n = 0; n < x.size(); ++n) {
    Phase ph = Phase::stick;
    if (n > 0) {
      const double dx = x[n] - x[n - 1];
      f = el.update_branch_force(f, dx);
      if (f == link.T0 && dx > 0) ph = Phase::slip_pos;
      else if (f == -link.T0 && dx < 0) ph = Phase::slip_neg;
    }
    tr.push(times[n], x[n], v[n], el.force(x[n], v[n], f), f, ph);
  }
  return tr;
}

RigTrace simulate_forced_sine(const LinkParams<double>& link, double amplitude, double freq,
                              double duration, double rate) {
  if (!(freq > 0)) throw Error("forced frequency must be > 0 Hz");
  std::vector<double> t = uniform_times(duration, rate);
  const double w = 2 * std::numbers::pi * freq;
  for (double tr = 0.25 / freq; tr < duration; tr += 0.5 / freq) t.push_back(tr);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }), t.end());
  std::vector<double> x(t.size()), v(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    x[i] = amplitude * std::sin(w * t[i]);
    v[i] = amplitude * w * std::cos(w * t[i]);
  }
  return simulate_forced(link, t, x, v, 0.0);
}

}  // namespace uicfit
