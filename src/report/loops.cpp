#include "report/loops.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fit/signal.hpp"

namespace uicfit::report {

// The path integral from a to b, closed by the chord from b back to a. For a periodic loop the
// chord is empty; for a free decay (F = -m a, so the open integral between rest points is 0)
// the chord term 1/2 (F_a + F_b)(x_a - x_b) is the loss of stored energy between the two
// turning points, exact when the restoring force is linear there.
double loop_work(std::span<const double> x, std::span<const double> F, size_t a, size_t b) {
  double w = 0;
  for (size_t i = a; i < b; ++i) w += 0.5 * (F[i] + F[i + 1]) * (x[i + 1] - x[i]);
  return w + 0.5 * (F[a] + F[b]) * (x[a] - x[b]);
}

std::optional<Line> line_in(std::span<const double> x, std::span<const double> F, size_t a, size_t b, double lo, double hi) {
  const double x_from = x[a], x_to = x[b], travel = x_to - x_from;
  if (travel == 0) return std::nullopt;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = a; i <= b; ++i) {
    const double q = (x[i] - x_from) / travel;
    if (q < lo || q > hi) continue;
    sx += x[i], sy += F[i], sxx += x[i] * x[i], sxy += x[i] * F[i], ++n;
  }
  const double den = n * sxx - sx * sx;
  if (n < 3 || den <= 0) return std::nullopt;
  const double slope = (n * sxy - sx * sy) / den;
  return Line{slope, (sy - slope * sx) / n};
}

namespace {

std::optional<double> slope_in(std::span<const double> x, std::span<const double> F, size_t a, size_t b, double lo, double hi) {
  const auto l = line_in(x, F, a, b, lo, hi);
  return l ? std::optional<double>(l->slope) : std::nullopt;
}

struct HalfCycle {
  std::optional<double> stick, slip;
  double slip_mx = 0, slip_mF = 0;  // mean point of the slip window
};

// One monotonic half cycle from reversal a to reversal b.
HalfCycle half_cycle(std::span<const double> x, std::span<const double> F, size_t a, size_t b) {
  HalfCycle h;
  h.stick = slope_in(x, F, a, b, 0.0, 0.10);
  h.slip = slope_in(x, F, a, b, 0.40, 0.90);
  if (!h.stick || !h.slip || !(*h.stick > 1.3 * *h.slip)) {
    h.slip.reset();
    return h;
  }
  int n = 0;
  const double travel = x[b] - x[a];
  for (size_t i = a; i <= b; ++i) {
    const double q = (x[i] - x[a]) / travel;
    if (q >= 0.40 && q <= 0.90) h.slip_mx += x[i], h.slip_mF += F[i], ++n;
  }
  h.slip_mx /= n, h.slip_mF /= n;
  return h;
}

// Half the height between the two slip branches at mid travel: T0 for the ideal element
// (T0 + c v there with a damper).
std::optional<double> breakout(const HalfCycle& down, const HalfCycle& up, double x_mid) {
  if (!down.slip || !up.slip) return std::nullopt;
  const double Fd = down.slip_mF + *down.slip * (x_mid - down.slip_mx);
  const double Fu = up.slip_mF + *up.slip * (x_mid - up.slip_mx);
  return 0.5 * std::abs(Fd - Fu);
}

}  // namespace

LoopMetrics loop_metrics(std::span<const double> t, std::span<const double> x, std::span<const double> F,
                         double hysteresis) {
  LoopMetrics L;
  const auto tp = fit::turning_points(x, hysteresis);
  std::vector<size_t> maxima;
  for (size_t i : tp)
    if (i > 0 && x[i] >= x[i - 1]) maxima.push_back(i);
  double wsum = 0, ws_stick = 0, ws_slip = 0, ws_break = 0, w_slip = 0, w_stick = 0, ws_c = 0;
  for (size_t c = 0; c + 1 < maxima.size(); ++c) {
    const size_t a = maxima[c], b = maxima[c + 1];
    const size_t mn = static_cast<size_t>(std::min_element(x.begin() + a, x.begin() + b) - x.begin());
    CycleMetrics m;
    m.t_start = t[a], m.t_end = t[b];
    m.amplitude = 0.5 * (x[a] - x[mn]);
    m.energy = loop_work(x, F, a, b);
    for (size_t i = a; i <= b; ++i) m.peak_force = std::max(m.peak_force, std::abs(F[i]));
    const double omega = 2 * std::numbers::pi / (t[b] - t[a]);
    m.c_eq = m.amplitude > 0 ? m.energy / (std::numbers::pi * omega * m.amplitude * m.amplitude) : 0.0;
    const HalfCycle down = half_cycle(x, F, a, mn), up = half_cycle(x, F, mn, b);
    auto avg = [](std::optional<double> p, std::optional<double> q) -> std::optional<double> {
      if (p && q) return 0.5 * (*p + *q);
      return p ? p : q;
    };
    m.stick_stiffness = avg(down.stick, up.stick);
    m.slip_stiffness = avg(down.slip, up.slip);
    m.breakout_force = breakout(down, up, 0.5 * (x[a] + x[mn]));
    L.cycles.push_back(m);
    L.energy += m.energy;
    L.peak_force = std::max(L.peak_force, m.peak_force);
    const double w = m.amplitude;
    wsum += w;
    ws_c += w * m.c_eq;
    // Slopes of small cycles are noise: the overall slopes use cycles of amplitude above five
    // times the detection hysteresis (50 noise sigma for the reports).
    if (m.amplitude < 5 * hysteresis) continue;
    if (m.stick_stiffness) ws_stick += w * *m.stick_stiffness, w_stick += w;
    if (m.slip_stiffness && m.breakout_force) ws_slip += w * *m.slip_stiffness, ws_break += w * *m.breakout_force, w_slip += w;
  }
  if (wsum > 0) L.c_eq = ws_c / wsum;
  if (w_stick > 0) L.stick_stiffness = ws_stick / w_stick;
  if (w_slip > 0) L.slip_stiffness = ws_slip / w_slip, L.breakout_force = ws_break / w_slip;
  return L;
}

}  // namespace uicfit::report
