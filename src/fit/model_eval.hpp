#pragma once
// The fitted model along a measured test, for loops, figures and verification.
#include <Eigen/Dense>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "fit/result.hpp"
#include "friction/element.hpp"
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
  double mass = 0;                // kg
  double step = 0;                // s, sampling step
  double offset = 0, drift = 0, release_time = 0;  // decay nuisances: m, m/s, s
  size_t release_index = 0;       // decay: the first sample after the release
  LinkParams<double> link{};      // the fitted element
  // N, decay: the record's own force channel when it has one (else empty), as recorded.
  std::vector<double> F_channel;
  // Noise of the data channel (m for decays, N for forced tests): level, white part, recorder
  // step, from the fit's diagnostics.
  double noise_sigma = 0, noise_white = 0, quantum = 0;
  // Decay: the fitted trajectory (sensor coordinates) with the link parameters drawn from the
  // fit's covariance, for predictive noise bands; empty when the fit has no covariance or the
  // series is not the fitted rig model.
  std::function<std::vector<double>(std::mt19937_64&)> draw_trajectory;
};

// x(t) in sensor coordinates: offset + drift (t - t_rel) + the decay of the fit's element with
// parameters p (SI, in the element's order) pulled out to x0 and released at t_rel (nuisances of
// test i of the fit).
std::vector<double> decay_trajectory(const FitResult& fit, size_t i, std::span<const double> p, double mass, const std::vector<double>& t);

// The covariance (SI) of the identifiable free link parameters with a standard error, from
// their standard errors and correlations (an undefined correlation counts as 0); `which`
// receives their indices in fit.params (coulomb: 0 k, 1 k1, 2 T0, 3 c), in order.
Eigen::MatrixXd identified_covariance(const FitResult& fit, std::vector<int>& which);

// The element's parameters drawn from N(estimate, covariance), the covariance from the standard
// errors and correlations of the identifiable free parameters (the others held at their values);
// a draw below a parameter's declared lower bound is drawn again (common/mvn.hpp), and so is one
// that breaks the element's order (sliders' radii, two-level's T0s >= T0k), up to 1000 times.
class ParameterDraws {
 public:
  explicit ParameterDraws(const FitResult& fit);
  bool empty() const { return free_.empty(); }
  std::vector<double> operator()(std::mt19937_64& rng) const;

 private:
  Element element_;
  std::vector<double> value_;
  std::vector<int> free_;
  std::vector<std::vector<double>> chol_;  // factor F F^T of the free parameters' covariance
};

// Mass, nuisance values and sources come from the fit; the measurement is re-read by the caller.
FitSeries evaluate_fit(const FitResult& fit, size_t test_index, const Measurement& m);

}  // namespace uicfit::fit
