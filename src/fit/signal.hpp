#pragma once
// Signal utilities for preprocessing and loop reconstruction.
#include <span>
#include <vector>

namespace uicfit::fit {

// Savitzky-Golay filter: least-squares polynomial of `order` over a window of 2*half+1 samples
// (uniform step h), evaluated at the centre: derivative 0 (smoothing), 1 or 2. Ends use the
// asymmetric window of the same length.
std::vector<double> savitzky_golay(std::span<const double> y, int half, int order, int deriv, double h);

// Noise gain of that filter at the window centre: the standard deviation of its output for
// unit white noise at unit step, i.e. the 2-norm of the central weights (divide by h^deriv).
double savitzky_golay_noise_gain(int half, int order, int deriv);
// The same on [0, split) and [split, N) separately, so that no window straddles the release of a
// decay (where the acceleration jumps from 0 to -F0 / m and a straddling window halves the
// release peak). A side shorter than the window gets 0.
std::vector<double> savitzky_golay_split(std::span<const double> y, size_t split, int half, int order, int deriv, double h);

// Robust noise standard deviation of white noise on a smooth signal, from the MAD of the
// second differences (which remove offset and slope): sigma = 1.4826 MAD / sqrt(6).
double noise_sigma_second_differences(std::span<const double> y);

// Running median over 2*half+1 samples (shrinking at the ends): removes isolated outliers and
// bursts of up to `half` samples while keeping turning points.
std::vector<double> running_median(std::span<const double> y, int half);

// Smoothed copy for turning-point search: running median (outliers out), then a quadratic
// Savitzky-Golay over 7 samples (noise down).
std::vector<double> smooth_for_turning_points(std::span<const double> y, double h);

double mean(std::span<const double> y);
double median(std::vector<double> y);

// Turning points of a (smoothed) signal: indices of alternating local maxima and minima whose
// rise or fall from the previous one exceeds `hysteresis`.
std::vector<size_t> turning_points(std::span<const double> y, double hysteresis);

}  // namespace uicfit::fit
