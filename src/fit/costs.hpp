#pragma once
// Ceres cost functors. Parameters are optimised in scaled form theta = p / scale (all of order
// one), so that the trust region sees a well-conditioned problem whatever the units.
#include <span>
#include <vector>

#include "friction/rig_exact.hpp"

namespace uicfit::fit {

// Physical block: theta_phys = (k, k1, T0, c) / scale_phys.
// Decay nuisance block: (x0 [m], offset [m], release time [s], drift [m/s]) / scale_nuis.
inline constexpr int kPhys = 4, kDecayNuis = 4, kForcedNuis = 2;

// Decay test residual, one per sample:
//   r_i = ( offset + drift tau_i + x_model(tau_i; k, k1, T0, c, x0) - x_i ) / sigma,
//   tau_i = t_i - t_release,   x_model = x0 for tau < 0 (held), exact solution after release.
struct DecayResidual {
  std::span<const double> t, x;  // s, m (measurement clock, sensor units converted to SI)
  double mass;                   // kg
  double sigma;                  // m, noise level (residuals come out in units of sigma)
  const double* scale_phys;      // 4
  const double* scale_nuis;      // 4
  double uniform_step = 0;       // s, > 0 when t is a uniform grid (fast recurrence path)
  // Per-sample factors on the residuals (empty: all 1): 0 leaves a sample out (sensor
  // saturation), sqrt(w) carries the robust loss's IRLS weight w.
  std::span<const double> weight = {};

  template <class T>
  bool operator()(const T* phys, const T* nuis, T* r) const {
    const LinkParams<T> L{phys[0] * scale_phys[0], phys[1] * scale_phys[1], phys[2] * scale_phys[2],
                          phys[3] * scale_phys[3]};
    const T x0 = nuis[0] * scale_nuis[0], offset = nuis[1] * scale_nuis[1];
    const T t_rel = nuis[2] * scale_nuis[2], drift = nuis[3] * scale_nuis[3];
    if (!(value_of(L.k) > 0 && value_of(L.k1) > 0 && value_of(L.T0) > 0 && value_of(L.c) >= 0))
      return false;
    try {
      const double t_end = t.back() - value_of(t_rel) + 1e-9;
      RigDecaySolution<T> sol(pulled_out_setup(T(mass), L, x0), std::max(t_end, 1e-9));
      if (uniform_step > 0) {
        sol.sample_uniform(T(t[0]) - t_rel, uniform_step, t.size(), [&](size_t i, const T& xm) {
          r[i] = (offset + drift * (T(t[i]) - t_rel) + xm - T(x[i])) * (weight.empty() ? 1.0 : weight[i]) / sigma;
        });
      } else {
        size_t hint = 0;
        T xm, v, f;
        for (size_t i = 0; i < t.size(); ++i) {
          const T tau = T(t[i]) - t_rel;
          sol.eval(tau, xm, v, f, &hint);
          r[i] = (offset + drift * tau + xm - T(x[i])) * (weight.empty() ? 1.0 : weight[i]) / sigma;
        }
      }
    } catch (const NumericalError&) {
      return false;  // e.g. an overdamped phase: the step is rejected, the trust region shrinks
    }
    return true;
  }
};

// Forced test residual: F_model = k x + f + c v + F_offset, with the branch force f from the
// stop operator along the (smoothed) measured displacement, starting from f_init = phi T0.
// Nuisance block: (F_offset [N], phi [-]) / scale.
struct ForcedResidual {
  std::span<const double> x, v, F;  // m, m/s, N
  double sigma;                      // N
  const double* scale_phys;
  const double* scale_nuis;
  std::span<const double> weight = {};  // as DecayResidual's

  template <class T>
  bool operator()(const T* phys, const T* nuis, T* r) const {
    const LinkParams<T> L{phys[0] * scale_phys[0], phys[1] * scale_phys[1], phys[2] * scale_phys[2],
                          phys[3] * scale_phys[3]};
    if (!(value_of(L.T0) > 0)) return false;
    const T F_off = nuis[0] * scale_nuis[0], phi = nuis[1] * scale_nuis[1];
    const UicLink<T> el{L};
    el.branch_forces(x, T(phi * L.T0), [&](size_t n, const T& f) {
      r[n] = (el.force(T(x[n]), T(v[n]), f) + F_off - T(F[n])) * (weight.empty() ? 1.0 : weight[n]) / sigma;
    });
    return true;
  }
};

}  // namespace uicfit::fit
