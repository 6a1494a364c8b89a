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

inline ForcedInput prepare_forced(const Measurement& m) {
  const double h = 1.0 / m.sample_rate;
  return {savitzky_golay(m.x, 4, 2, 0, h), savitzky_golay(m.x, 4, 2, 1, h)};
}

}  // namespace uicfit::fit
