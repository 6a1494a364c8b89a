#pragma once
// The model input of a forced test: the measured displacement smoothed, and its velocity, by
// one Savitzky-Golay filter (quadratic, 9 samples). Smoothing keeps sensor noise from
// chattering the stop operator (each noise reversal would unload the slider by k1 * noise).
// The fit and the report use this one definition.
#include <vector>

#include "fit/signal.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

struct ForcedInput {
  std::vector<double> x, v;  // m, m/s
};

// Rows a recording left out (gaps) break the even spacing the filter assumes: each run of evenly
// spaced samples is filtered on its own, and runs too short for the filter keep their samples
// with a central-difference velocity.
inline ForcedInput prepare_forced(const Measurement& m) {
  const double h = 1.0 / m.sample_rate;
  if (m.gaps.empty()) return {savitzky_golay(m.x, 4, 2, 0, h), savitzky_golay(m.x, 4, 2, 1, h)};
  ForcedInput in;
  const size_t n = m.x.size();
  for (size_t a = 0; a < n;) {
    size_t b = a + 1;
    while (b < n && m.t[b] - m.t[b - 1] < 1.5 * h) ++b;
    const std::span<const double> seg(m.x.data() + a, b - a);
    if (seg.size() >= 9) {
      const auto x = savitzky_golay(seg, 4, 2, 0, h), v = savitzky_golay(seg, 4, 2, 1, h);
      in.x.insert(in.x.end(), x.begin(), x.end()), in.v.insert(in.v.end(), v.begin(), v.end());
    } else {
      for (size_t i = 0; i < seg.size(); ++i) {
        const size_t lo = i > 0 ? i - 1 : i, hi = i + 1 < seg.size() ? i + 1 : i;
        in.x.push_back(seg[i]);
        in.v.push_back(hi > lo ? (seg[hi] - seg[lo]) / (static_cast<double>(hi - lo) * h) : 0.0);
      }
    }
    a = b;
  }
  return in;
}

}  // namespace uicfit::fit
