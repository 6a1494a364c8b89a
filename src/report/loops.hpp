#pragma once
// Hysteresis-loop metrics of a force-displacement record, model-independent so that measured
// and fitted loops are judged by the same rules.
//
// A cycle runs from one displacement maximum to the next. For each cycle:
//   W     = integral F dx (trapezoid) closed by the chord back to the start, the dissipated
//           energy (J); for a free decay the chord carries it all (see loop_work)
//   A     = (x_max - x_min) / 2, amplitude (m); omega = 2 pi / cycle duration
//   c_eq  = W / (pi omega A^2), equivalent viscous damping (N s/m)
//   stick stiffness: F-x slope over the first 10 % of travel after each reversal
//   slip stiffness:  F-x slope over 40-90 % of the travel of each half cycle
//   breakout force:  half the height between the two slip branches (their lines) at mid
//                    travel; equals T0 for the three-parameter element (T0 + c v with a damper)
// Slip quantities are reported only when the slopes differ by more than 30 % (a cycle that
// stayed stuck has no knee).
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace uicfit::report {

struct CycleMetrics {
  double t_start = 0, t_end = 0;  // s
  double amplitude = 0;           // m
  double energy = 0;              // J
  double peak_force = 0;          // N
  double c_eq = 0;                // N s/m
  std::optional<double> stick_stiffness, slip_stiffness, breakout_force;  // N/m, N/m, N
};

struct LoopMetrics {
  std::vector<CycleMetrics> cycles;
  double energy = 0;      // J, all complete cycles
  double peak_force = 0;  // N
  // Amplitude-weighted means over the cycles where they exist (slopes and breakout only over
  // cycles with amplitude >= 5 x hysteresis, where the force is not noise).
  std::optional<double> stick_stiffness, slip_stiffness, breakout_force, c_eq;
};

LoopMetrics loop_metrics(std::span<const double> t, std::span<const double> x, std::span<const double> F,
                         double hysteresis);

// Least-squares line F = slope x + intercept over samples [a, b] whose travel fraction from x[a]
// towards x[b] lies in [lo, hi] (N/m, N); none with fewer than 3 samples.
struct Line {
  double slope, intercept;
};
std::optional<Line> line_in(std::span<const double> x, std::span<const double> F, size_t a, size_t b, double lo, double hi);

// Integral of F dx over samples [a, b] (trapezoid), closed by the chord from b to a.
double loop_work(std::span<const double> x, std::span<const double> F, size_t a, size_t b);

struct MetricRow {
  std::string name, unit;
  std::optional<double> measured, fitted;
  // Noise band (report/compare.hpp): 2.5 / 50 / 97.5 % of the noise realisations.
  std::optional<double> lo, median, hi;
  double scale = 0;                 // what "too wide to say anything" is measured against
  bool informative = false;         // judged
  std::optional<bool> within;       // measured inside the band (judged metrics only)
  bool far = false;                 // beyond twice the band's half-width
  std::string note;                 // why not judged, or what is missing
  std::optional<double> relative_difference() const {
    if (!measured || !fitted || *measured == 0) return std::nullopt;
    return (*fitted - *measured) / std::abs(*measured);
  }
};

}  // namespace uicfit::report
