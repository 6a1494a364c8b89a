#pragma once
// The sensor noise of a decay record, from two places where the model is known without a fit:
// the hold (a constant) and the final stick oscillation (a damped harmonic), with the
// quantisation step of the recorder. One estimator for the fit's weights, its diagnostics and
// the loop comparison's noise realisations.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fit/decay_features.hpp"

namespace uicfit::fit {

struct SigmaEstimate {
  double sigma = 0;  // m
  double se = 0;     // m, sampling standard error of sigma
  size_t n = 0;      // samples behind it
};

struct NoiseEstimate {
  double sigma = 0;    // m, noise level of the record: white noise and quantisation together
  double white = 0;    // m, the white part (what noise realisations draw before quantising)
  double quantum = 0;  // m, recorder step found in the data (0: none)
  double se = 0;       // m, sampling error of sigma
  std::string source;  // which estimates sigma comes from
  std::optional<SigmaEstimate> hold, final_oscillation;
  std::vector<std::string> warnings;
};

// Smallest step q such that every sample is an integer multiple of q from the first (to 1e-3
// of q), found from the differences of the data; 0 when the data are not on a grid.
double detect_quantum(std::span<const double> x);

// White noise on a constant or slowly varying signal from second differences
// (sigma^2 = E[d^2] / 6), after trimming differences beyond 5 robust sigmas (outliers, steps).
// Standard error about sigma / sqrt(n) for Gaussian noise (the differences are correlated:
// var(mean d^2) = 140 sigma^4 / n).
SigmaEstimate sigma_second_differences(std::span<const double> y);

// From the held samples and the final oscillation's harmonic fit: their inverse-variance mean
// when they agree within 3 combined standard errors, else the larger with a warning (the
// smaller is the one likely to miss part of the noise). Both carry the quantisation error
// (q^2 / 12 as white noise in a dithered hold, in full in a fit's residual); a hold below half
// a step is not dithered and is not used. `white` is sigma without q^2 / 12.
NoiseEstimate estimate_noise(std::span<const double> hold, const DecayFeatures& features, double quantum);

// The estimate against the residual RMS of a fit over n samples: a warning when they differ by
// more than 3 combined standard errors; empty otherwise.
std::optional<std::string> check_against_residual(const NoiseEstimate& e, double residual_rms, size_t n);

}  // namespace uicfit::fit
