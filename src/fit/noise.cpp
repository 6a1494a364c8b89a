#include "fit/noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fit/signal.hpp"

namespace uicfit::fit {

namespace {
std::string um(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f um", v * 1e6);
  return b;
}
}  // namespace

double detect_quantum(std::span<const double> x) {
  if (x.size() < 20) return 0.0;
  std::vector<double> d;
  for (size_t i = 1; i < x.size(); ++i)
    if (const double s = std::abs(x[i] - x[i - 1]); s > 0) d.push_back(s);
  if (d.size() < 5) return 0.0;
  double scale = 0;
  for (double v : x) scale = std::max(scale, std::abs(v));
  const double q = *std::min_element(d.begin(), d.end());
  if (!(q > 1e-12 * scale)) return 0.0;  // differences at rounding level: no grid
  size_t off = 0;
  for (double v : x) {
    const double k = (v - x[0]) / q;
    if (std::abs(k - std::round(k)) > 1e-3) ++off;
  }
  return off <= x.size() / 1000 ? q : 0.0;
}

SigmaEstimate sigma_second_differences(std::span<const double> y) {
  SigmaEstimate e;
  if (y.size() < 5) return e;
  std::vector<double> d2(y.size() - 2);
  for (size_t i = 1; i + 1 < y.size(); ++i) d2[i - 1] = y[i + 1] - 2 * y[i] + y[i - 1];
  const double robust = noise_sigma_second_differences(y) * std::sqrt(6.0);
  double ss = 0;
  for (double v : d2)
    if (robust == 0 || std::abs(v) <= 5 * robust) ss += v * v, ++e.n;
  if (e.n == 0) return e;
  // Trimming at 5 sigma removes 6e-7 of Gaussian differences: no correction needed.
  e.sigma = std::sqrt(ss / static_cast<double>(e.n) / 6.0);
  e.se = e.sigma / std::sqrt(static_cast<double>(e.n));
  return e;
}

NoiseEstimate estimate_noise(std::span<const double> hold, const DecayFeatures& f, double quantum) {
  NoiseEstimate e;
  e.quantum = quantum;
  if (hold.size() >= 20) {
    SigmaEstimate h = sigma_second_differences(hold);
    if (quantum > 0 && h.sigma < 0.5 * quantum)
      e.warnings.push_back("hold not used for the noise: its " + um(h.sigma) + " are below half the recorder step " +
                           um(quantum) + ", so the still signal does not dither the quantiser");
    else if (h.n > 0)
      e.hold = h;
  }
  if (f.has_final && f.final.dof >= 20) {
    const double s = f.final.sigma();
    e.final_oscillation = SigmaEstimate{s, s / std::sqrt(2.0 * static_cast<double>(f.final.dof)), f.final.n};
  }
  const auto& H = e.hold;
  const auto& F = e.final_oscillation;
  if (H && F) {
    const double se = std::hypot(H->se, F->se);
    if (H->se > 0 && F->se > 0 && std::abs(H->sigma - F->sigma) <= 3 * se) {
      const double wh = 1 / (H->se * H->se), wf = 1 / (F->se * F->se);
      e.sigma = (wh * H->sigma + wf * F->sigma) / (wh + wf);
      e.se = 1 / std::sqrt(wh + wf);
      e.source = "hold and final oscillation";
    } else {
      const bool hold_larger = H->sigma > F->sigma;
      e.sigma = hold_larger ? H->sigma : F->sigma, e.se = hold_larger ? H->se : F->se;
      e.source = hold_larger ? "hold (the larger)" : "final oscillation (the larger)";
      e.warnings.push_back("noise estimates disagree beyond their sampling error: hold " + um(H->sigma) + " (" +
                           std::to_string(H->n) + " samples), final oscillation " + um(F->sigma) + " (" +
                           std::to_string(F->n) + " samples); the larger is used");
    }
  } else if (H || F) {
    const SigmaEstimate& one = H ? *H : *F;
    e.sigma = one.sigma, e.se = one.se;
    e.source = H ? "hold" : "final oscillation";
  }
  // The harmonic fit's residual carries the quantisation error in full (the fit cannot follow
  // the staircase), and a dithered hold carries it as white noise: sigma holds both. The white
  // part is what is left after the uniform error's q^2 / 12; where the signal moves, the step
  // alone leaves q / sqrt(12), the floor of sigma.
  if (quantum > 0) {
    const double q2 = quantum * quantum / 12;
    if (e.sigma * e.sigma < q2) {
      e.sigma = std::sqrt(q2);
      e.source += (e.source.empty() ? "" : ", ") + std::string("raised to the recorder step's q/sqrt(12)");
    }
    e.white = std::sqrt(std::max(e.sigma * e.sigma - q2, 0.01 * e.sigma * e.sigma));
  } else {
    e.white = e.sigma;
  }
  return e;
}

std::optional<std::string> check_against_residual(const NoiseEstimate& e, double rms, size_t n) {
  if (!(e.sigma > 0) || n < 10) return std::nullopt;
  const double se = std::hypot(e.se, e.sigma / std::sqrt(2.0 * static_cast<double>(n)));
  if (std::abs(rms - e.sigma) <= 3 * se) return std::nullopt;
  char b[320];
  std::snprintf(b, sizeof b,
                "residual RMS %.1f um differs from the noise estimate %.1f um (%s) by more than 3 combined standard "
                "errors (%.1f um)%s",
                rms * 1e6, e.sigma * 1e6, e.source.c_str(), se * 1e6,
                rms > e.sigma ? ": the model leaves structure the noise does not explain, or the noise is not white"
                              : ": the noise estimate is too high (a moving hold?)");
  return std::string(b);
}

}  // namespace uicfit::fit
