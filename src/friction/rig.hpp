#pragma once
// The rig experiments on one UIC link position: free decay (exact and CVODE solvers) and the
// forced test (prescribed displacement, stop operator).
#include <limits>
#include <span>
#include <vector>

#include "friction/rig_exact.hpp"
#include "solve/cvode.hpp"

namespace uicfit {

// Sampled time histories, SI: F is the element's total restoring force k x + f + c v,
// f the slider-branch force.
struct RigTrace {
  std::vector<double> t, x, v, F, f;
  std::vector<Phase> phase;
  void push(double t_, double x_, double v_, double F_, double f_, Phase p) {
    t.push_back(t_), x.push_back(x_), v.push_back(v_), F.push_back(F_), f.push_back(f_), phase.push_back(p);
  }
};

std::vector<double> uniform_times(double duration, double rate);

RigTrace simulate_decay_exact(const RigDecaySetup<double>& setup, std::span<const double> times);

struct CvodeRigStats {
  long steps = 0;
  long events = 0;
};
// x_p (m): a progressive main spring k x (1 + (x / x_p)^2) (friction/progressive.hpp); infinite:
// the linear spring of the seed. F in the trace is then the progressive spring's.
RigTrace simulate_decay_cvode(const RigDecaySetup<double>& setup, std::span<const double> times,
                              const solve::CvodeOptions& opt, CvodeRigStats* stats = nullptr,
                              double x_p = std::numeric_limits<double>::infinity());

// Forced test: displacement x(t) prescribed (samples with velocities), branch force by the
// stop operator from f_init.
RigTrace simulate_forced(const LinkParams<double>& link, std::span<const double> times,
                         std::span<const double> x, std::span<const double> v, double f_init = 0.0);
// x = A sin(2 pi freq t); the sample grid gets the reversal instants added so that the stop
// operator sees every turning point exactly.
RigTrace simulate_forced_sine(const LinkParams<double>& link, double amplitude, double freq,
                              double duration, double rate);

}  // namespace uicfit
