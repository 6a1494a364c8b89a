#pragma once
// Preprocessing of a decay recording: noise level, release instant, trimming of the held part,
// and the zero-shift mode.
#include <string>
#include <vector>

#include "fit/noise.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

enum class ZeroShift {
  fit,         // sensor offset is a nuisance parameter fitted with the rest (default)
  final_mean,  // offset fixed at the mean of the final oscillation (classical zero shift)
  none,        // data taken as element coordinates (offset 0)
};
ZeroShift parse_zero_shift(const std::string& s);
const char* to_string(ZeroShift z);

struct PreparedDecay {
  std::string name;
  double mass = 0;            // kg
  std::vector<double> t, x;   // s, m: the samples fitted (a short stretch of the hold kept)
  double release_time = 0;    // s, estimated release instant (measurement clock)
  double hold_level = 0;      // m, mean of the held segment
  double noise_sigma = 0;     // m, estimated sensor noise (noise.sigma)
  NoiseEstimate noise;        // how it was found
  double final_mean = 0;      // m, mean of the last 20 % of the record
  size_t held_samples = 0;    // samples before release in the recording
  bool released = true;       // false: no release found (flat or pure noise)
  std::vector<std::string> warnings;
  // Sensor saturation: per sample of t/x, true where the sensor sat at the end of its range
  // (left out of the residuals); the samples of the recording so flagged.
  std::vector<bool> clipped;
  size_t clipped_samples = 0;
  DecayFeatures features;     // turning points, slipping half cycles, final oscillation
  double active_end = 0;      // s: the last slip plus two stick periods (where the decay is)
};

// Runs of 3 or more equal samples at the record's maximum or minimum: a sensor at the end of its
// range. Equal neighbours are improbable only where the noise dithers the recorder, so records
// whose step is not below the noise are not tested (and nothing is flagged).
std::vector<bool> saturated_samples(std::span<const double> x, double noise, double quantum);

PreparedDecay prepare_decay(const Measurement& m);

}  // namespace uicfit::fit
