#pragma once
// A small RAII wrapper around SUNDIALS CVODE for piecewise-smooth mechanical models: the caller
// supplies the right-hand side and root functions; the integrator stops at every root so that
// the model can switch modes (stick/slip of any number of friction elements) and restart.
// Every SUNDIALS return flag is checked; failures are thrown as NumericalError naming the flag,
// CVODE's own message, the time and the state.
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/error.hpp"

namespace uicfit::solve {

struct CvodeOptions {
  double rtol = 1e-8;
  double atol = 1e-10;       // absolute tolerance, in the units of each state
  // Per state (size n) instead of atol when not empty: for states of different units.
  std::vector<double> atol_per_state;
  bool stiff = false;        // BDF (stiff) or Adams (non-stiff)
  long max_steps = 500000;   // per call to advance()
  double max_step = 0.0;     // s, 0: no limit
};

// What an integration cost, summed over every restart (CVodeReInit zeroes CVODE's counters).
struct CvodeStats {
  long steps = 0;
  long rhs_evals = 0;         // right-hand sides for the steps
  long jac_evals = 0;         // Jacobians (difference quotients of the right-hand side)
  long jac_rhs_evals = 0;     // right-hand sides spent on those difference quotients
  long lin_setups = 0;        // LU factorisations
  long nonlin_iters = 0;      // Newton iterations
  long error_test_fails = 0;
  long root_evals = 0;        // root-function evaluations
  long restarts = 0;          // CVodeReInit after a root (a mode switch)
  CvodeStats& operator+=(const CvodeStats& o);
};

class Cvode {
 public:
  // ydot = rhs(t, y); g = roots(t, y) (nroots components).
  using Rhs = std::function<void(double t, std::span<const double> y, std::span<double> ydot)>;
  using Roots = std::function<void(double t, std::span<const double> y, std::span<double> g)>;
  // Names the state components in error messages (optional).
  using Describe = std::function<std::string(std::span<const double> y)>;

  Cvode(size_t n, Rhs rhs, size_t nroots, Roots roots, const CvodeOptions& opt = {});
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  // (Re)start at t0 from y0, e.g. after a mode switch. Root directions: +1 rising only,
  // -1 falling only, 0 both.
  void restart(double t0, std::span<const double> y0);
  void set_root_directions(std::span<const int> dirs);
  void set_describe(Describe d) { describe_ = std::move(d); }

  struct Result {
    double t;               // time reached
    bool root = false;      // stopped at a root before t_out
    std::vector<int> root_info;  // per root: +1 rising, -1 falling, 0 not found
  };
  // Integrates towards t_out; stops early at a root.
  Result advance(double t_out);

  std::span<const double> state() const;
  double time() const { return t_; }
  long steps() const;
  CvodeStats stats() const;  // accumulated over all restarts

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_ = 0;
  Describe describe_;
  void check(int flag, const char* call) const;
  CvodeStats current() const;  // since the last (re)start
  CvodeStats done_;            // of the segments before it
};

}  // namespace uicfit::solve
