#include "fit/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/noise.hpp"
#include "fit/signal.hpp"

namespace uicfit::fit {

ZeroShift parse_zero_shift(const std::string& s) {
  if (s == "fit") return ZeroShift::fit;
  if (s == "final-mean") return ZeroShift::final_mean;
  if (s == "none") return ZeroShift::none;
  throw Error("unknown --zero-shift '" + s + "': expected fit | final-mean | none");
}
const char* to_string(ZeroShift z) {
  return z == ZeroShift::fit ? "fit" : (z == ZeroShift::final_mean ? "final-mean" : "none");
}

namespace {
size_t first_index_before(const std::vector<double>& t, double when) {
  size_t i = 0;
  while (i + 1 < t.size() && t[i + 1] <= when) ++i;
  return i;
}
}  // namespace

// The held segment is where the body is pulled out and held: the signal sits at one level with
// sensor noise only. The release is the first sample from which the signal leaves that level
// for good (beyond 6 sigma and still moving away 5 samples later). Sub-sample accuracy comes
// from the fit itself (release time is a nuisance parameter); here a parabola through the first
// samples after departure, x = hold - a/2 (t - t_r)^2, gives the start value.
std::vector<bool> saturated_samples(std::span<const double> x, double noise, double quantum) {
  std::vector<bool> out(x.size(), false);
  if (x.size() < 3 || !(noise > quantum)) return out;
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  for (const double level : {*lo, *hi}) {
    for (size_t i = 0; i < x.size();) {
      size_t j = i;
      while (j < x.size() && x[j] == level) ++j;
      if (j - i >= 3)
        for (size_t k = i; k < j; ++k) out[k] = true;
      i = j > i ? j : i + 1;
    }
  }
  return out;
}

namespace {

// Samples at the record's extreme where the recorder saturated (left out of the residuals and
// of the hold), with a warning naming them; more than half the record saturated is an error.
std::vector<bool> mark_saturation(const Measurement& m, double sigma_all, double quantum, PreparedDecay& p) {
  const size_t N = m.x.size();
  std::vector<bool> clip = saturated_samples(m.x, std::max(sigma_all, sigma_second_differences(m.x).sigma), quantum);
  for (bool c : clip) p.clipped_samples += c ? 1 : 0;
  if (p.clipped_samples > 0) {
    double first = -1, last = 0;
    for (size_t i = 0; i < N; ++i)
      if (clip[i]) last = m.t[i], first = first < 0 ? m.t[i] : first;
    char b[300];
    std::snprintf(b, sizeof b, "sensor saturation: %zu samples sit at the record's extreme value %.6g mm (between t = %.3f and %.3f s); "
                  "they are left out of the residuals and of the hold", p.clipped_samples,
                  m.x[static_cast<size_t>(std::find(clip.begin(), clip.end(), true) - clip.begin())] * 1e3, first, last);
    p.warnings.push_back(b);
    if (N - p.clipped_samples < N / 2)
      throw Error(Location{m.csv_path.string()}, "sensor saturated on " + std::to_string(p.clipped_samples) + " of " +
                                                     std::to_string(N) + " samples: too little of the decay is left to fit");
  }
  return clip;
}

// The release instant from a parabola x - hold = -a/2 (t - tr)^2 through the departure, where
// sqrt|x - hold| is linear in t; the samples span the departure up to 30 noise sigma (at least 6),
// so that the fit sees the curve whatever the sample rate, and no further than 0.6 of the
// pull-out `reach` (|hold - final level|): beyond, the swing's cosine is no parabola (a 1 mm
// pull-out in 0.07 mm noise placed its release 58 ms early, outside the fit's bounds on the
// release time, and the fit explained the rest by a slip: tests/design/design_study_test.cpp).
// `fallback` (the last held sample) stands when the line does not cross before the departure.
double refined_release(const Measurement& m, size_t dep, double fallback, double hold_level, double noise_sigma, double reach) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  const double window = std::min(30 * noise_sigma, 0.6 * reach);
  for (size_t i = dep; i < m.x.size() && (n < 6 || std::abs(m.x[i] - hold_level) < window) && n < 5000; ++i) {
    const double y = std::sqrt(std::abs(m.x[i] - hold_level));
    sx += m.t[i], sy += y, sxx += m.t[i] * m.t[i], sxy += m.t[i] * y, ++n;
  }
  const double den = n * sxx - sx * sx;
  if (n >= 3 && den > 0) {
    const double b = (n * sxy - sx * sy) / den, a = (sy - b * sx) / n;
    if (b > 0) {
      const double cand = -a / b;
      if (cand > m.t[first_index_before(m.t, m.t[dep] - 0.2)] && cand < m.t[dep]) return cand;
    }
  }
  return fallback;
}

// The hold pins x0 and the release instant, the first swing the slider limit: a sample missing
// there is not left out but refused (issue 46).
void refuse_gaps_at_release(const Measurement& m, double release) {
  constexpr double kAfterRelease = 0.1;  // s: the first swing of a link in stick at 0.3 to 30 Hz begins here
  for (const auto& g : m.gaps)
    if (g.t <= release + kAfterRelease)
      throw Error(Location{m.csv_path.string(), g.row},
                  "a gap in the " + g.channel + " at t = " + num::plain(g.t, 6) + " s ('" + g.marker + "') lies " +
                      (g.t < release ? "in the hold" : "across the release") + " (released at " + num::plain(release, 6) +
                      " s): the hold and the first " + num::plain(kAfterRelease * 1e3, 3) +
                      " ms after the release carry the start of the decay; a record with a gap there cannot be fitted");
}

}  // namespace

PreparedDecay prepare_decay(const Measurement& m) {
  if (m.kind != TestKind::decay) throw Error(Location{m.csv_path.string()}, "not a decay test");
  PreparedDecay p;
  p.name = m.name;
  p.mass = m.mass;
  const size_t N = m.x.size();
  const double sigma_all = noise_sigma_second_differences(m.x);
  const double quantum = detect_quantum(m.x);
  // Saturation first: a clipped hold carries neither the hold level nor the noise.
  const std::vector<bool> clip = mark_saturation(m, sigma_all, quantum, p);
  // Hold level from the first samples, robustly.
  const size_t n0 = std::min<size_t>(N, 20);
  std::vector<double> head(m.x.begin(), m.x.begin() + n0);
  const double level0 = median(head);
  const double thr = 6.0 * std::max(sigma_all, 1e-12);
  size_t dep = N;
  for (size_t i = 0; i + 5 < N; ++i) {
    if (std::abs(m.x[i] - level0) > thr && std::abs(m.x[i + 5] - level0) > std::abs(m.x[i] - level0)) {
      dep = i;
      break;
    }
  }
  const size_t tail0 = N - std::max<size_t>(N / 5, 1);
  p.final_mean = mean(std::span(m.x).subspan(tail0));
  if (dep == N) {
    // Nothing moves: flat line or pure noise. Keep the data so the fit can say so.
    p.released = false;
    p.hold_level = level0;
    p.release_time = m.t.front();
    p.noise_sigma = sigma_all > 0 ? sigma_all : 1e-9;
    p.t = m.t, p.x = m.x, p.clipped = clip;
    p.warnings.push_back("no release found: the signal never leaves its initial level by more than 6 noise sigma");
    return p;
  }
  // Samples within 3 sigma of the level before departure are the hold.
  size_t last_hold = dep;
  while (last_hold > 0 && std::abs(m.x[last_hold] - level0) > 3 * sigma_all) --last_hold;
  p.held_samples = last_hold + 1;
  std::vector<double> hold(m.x.begin(), m.x.begin() + static_cast<long>(p.held_samples));
  p.hold_level = mean(hold);
  // A first noise level from the hold (or the whole record) places the release; the final
  // estimate below adds the final oscillation once the release is known.
  // Saturated samples are not noise: they leave the hold, and so does a hold they dominate.
  std::vector<double> hold_free;
  for (size_t i = 0; i < p.held_samples; ++i)
    if (!clip[i]) hold_free.push_back(m.x[i]);
  if (hold_free.size() < hold.size()) hold = hold_free;
  const SigmaEstimate s_hold = sigma_second_differences(hold);
  p.noise_sigma = hold.size() >= 20 && s_hold.sigma > 0 ? s_hold.sigma : sigma_all;
  if (p.held_samples < 20) p.warnings.push_back("held segment shorter than 20 samples: the hold gives no noise estimate");
  if (!(p.noise_sigma > 0)) p.noise_sigma = 1e-9;  // quantised noiseless data
  // The release instant from a parabola through the departure.
  const double tr = refined_release(m, dep, m.t[last_hold], p.hold_level, p.noise_sigma, std::abs(p.hold_level - p.final_mean));
  p.release_time = tr;
  refuse_gaps_at_release(m, tr);
  DecayFeatures& features = p.features;
  try {
    features = decay_features(m.t, m.x, tr, p.noise_sigma);
  } catch (const Error& e) {
    p.warnings.push_back(std::string("final oscillation not used for the noise: ") + e.what());
  }
  p.active_end = features.stick_half_period > 0 ? std::max(features.last_slip_end(), tr) + 4 * features.stick_half_period
                                                 : m.t.back();
  // A clipped hold is no hold: the noise comes from the final oscillation alone.
  p.noise = estimate_noise(hold, features, quantum);
  if (p.noise.sigma > 0) p.noise_sigma = std::max(p.noise.sigma, 1e-9);
  else p.noise.sigma = p.noise.white = p.noise_sigma, p.noise.source = "whole record (second differences)";
  for (const auto& w : p.noise.warnings) p.warnings.push_back(w);
  // Keep up to 10 held samples before the release: they pin x0 + offset and the release time.
  const size_t first = last_hold >= 10 ? last_hold - 10 : 0;
  p.t.assign(m.t.begin() + static_cast<long>(first), m.t.end());
  p.x.assign(m.x.begin() + static_cast<long>(first), m.x.end());
  p.clipped.assign(clip.begin() + static_cast<long>(first), clip.end());
  return p;
}

}  // namespace uicfit::fit
