#pragma once
// The fitted model along a measured test, for loops, figures and verification.
#include <string>
#include <vector>

#include "fit/result.hpp"
#include "friction/uic_link.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

struct FitSeries {
  std::string test, kind;
  std::vector<double> t;          // s (measurement clock)
  std::vector<double> x_meas;     // m, as measured (sensor zero)
  std::vector<double> x_fit;      // m, fitted trajectory in sensor coordinates (decay)
  std::vector<double> x_elem;     // m, measured displacement in element coordinates
  std::vector<double> x_elem_fit; // m, fitted displacement in element coordinates
  std::vector<double> v_fit;      // m/s
  std::vector<double> f_fit;      // N, slider-branch force of the fitted model
  std::vector<double> F_meas;     // N: decay -m a (Savitzky-Golay), forced: the load cell
  std::vector<double> F_fit;      // N: k x + f + c v of the fitted model
  // N, decay only: -m a of the fitted trajectory through the same differentiator as F_meas, so
  // that loop metrics compare like with like (the filter rounds the stick corners of both).
  std::vector<double> F_fit_filtered;
  std::vector<Phase> phase_fit;
  std::vector<double> residual;   // data unit (m or N)
  int sg_half = 0, sg_order = 0;  // differentiator window (decay)
  double stick_period = 0;        // s, 2 pi / sqrt((k + k1) / m)
  std::string note;               // how F_meas was obtained
};

// Mass, nuisance values and sources come from the fit; the measurement is re-read by the caller.
FitSeries evaluate_fit(const FitResult& fit, size_t test_index, const Measurement& m);

}  // namespace uicfit::fit
