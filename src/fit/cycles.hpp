#pragma once
// A forced test's own cycles against the fitted element's along the same path (issue 45), and the
// outcome of a fit that no element describes sample by sample.
//
// The record is cut at its displacement maxima (turning points of the smoothed displacement that
// reverse by more than 2 % of its span, so that noise is no turning point). Over each cycle n,
// from one maximum to the next,
//
//   W_n = sum (F_i + F_{i+1}) / 2 (x_{i+1} - x_i)            (J)   the work of the force
//   K_n = (F(x_max) - F(x_min)) / (x_max - x_min)            (N/m) the secant stiffness
//
// of the measured force and of the fitted element's force, both along the smoothed measured
// displacement the fit drives the element with. The measured W_n has the standard error
// sigma_F sqrt(sum w_i^2) (w_i the trapezoid's weights, the force noise white), K_n has
// sigma_F sqrt(2) / (x_max - x_min).
//
// A cycle agrees when the fitted values lie within the band
//   |W_fit - W_meas| <= tol(A) |W_meas| + 2 SE(W_meas), the same for K,
// tol(A) = 5 % from 10 mm amplitude up and 10 % below: how close a link's loop must be for the
// wagon's running (the energy the link takes out of a hunting cycle, the stiffness it shows),
// which a statistical band alone (of a record with little noise) would make a test of the
// model's exactness instead. Cycles whose work is under 5 % of the record's largest are listed
// but not judged (the loop has barely opened there; a tolerance of a tiny number is no test).
#include <string>
#include <vector>

#include "fit/result.hpp"
#include "io/measurement.hpp"

namespace uicfit::fit {

inline constexpr double kCycleToleranceLarge = 0.05;  // -, relative band from kCycleToleranceAmplitude up
inline constexpr double kCycleToleranceSmall = 0.10;  // -, below it
inline constexpr double kCycleToleranceAmplitude = 10e-3;  // m
inline constexpr double kCycleJudgedFraction = 0.05;  // -, of the largest cycle's work

double cycle_tolerance(double amplitude);

// The cycles of one forced record: t (s), the smoothed displacement x (m), the measured and the
// fitted force (N), the force noise (N). Gaps (steps beyond 1.5 sampling steps) end a cycle
// without one being counted across them.
std::vector<CycleCheck> compare_cycles(const std::string& test, const std::vector<double>& t, const std::vector<double>& x,
                                       const std::vector<double>& F_meas, const std::vector<double>& F_fit, double noise_F);

// Every forced record's cycles into R.cycles (their fitted force from the result itself), then
// R.outcome and R.outcome_reason:
//   "converged"      the optimiser converged and the residuals are noise;
//   "approximate"    converged, the residuals show model mismatch, and every
//                    judged cycle of the records agrees with the element's within its band (or,
//                    for decays, which carry no force channel to measure a loop by: the mismatch
//                    is not judged by cycles, said so);
//   "mismatch"       converged, but a judged cycle disagrees: the element is not the record's
//                    loop;
//   "not converged"  the optimiser did not converge.
// The outcome judges the fit of the record; whether the values are a freight link's is
// R.implausible's (an implausible fit stays not converged for regen and the registry).
void judge_outcome(FitResult& R, const std::vector<Measurement>& tests);

// The outcome as the fit's line and the pages name it.
std::string outcome_label(const FitResult& R);

}  // namespace uicfit::fit
