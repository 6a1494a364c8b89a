#pragma once
// Ceres reports through Google logging (glog), which by default writes its warnings and errors
// ("Terminating: Residual and Jacobian evaluation failed.", "Logging before InitGoogleLogging()")
// to the terminal between uicfit's own lines. uicfit turns them off: what they say that matters
// reaches the user through the solver summary, as uicfit's own message (a fit's termination).
// The level is process-wide because glog's is; it is set before the fits run (CLI --verbose,
// Python uicfit.set_verbosity).
namespace uicfit::fit {

// 0: uicfit's messages only (default); 1: the solvers' warnings and errors too; 2: also their
// informational lines.
void set_verbosity(int level);

// Initialises glog once (to standard error, never to log files) at the current level; every
// entry point that runs a Ceres solve calls it first.
void prepare_solver_logging();

}  // namespace uicfit::fit
