#pragma once
// What a free decay shows in its displacement alone, without a derivative: the turning points,
// the half cycles between them, which of them slip, and the final stick oscillation. Used for
// the loop comparison's decay metrics and for the noise estimate of the final oscillation, so
// that measured records and noise realisations go through the same rules.
#include <cstddef>
#include <span>
#include <vector>

namespace uicfit::fit {

// x(tau) = centre + slope tau + exp(-decay tau) (a cos(omega tau) + b sin(omega tau)),
// tau = t - t_start: the stuck element's motion (m x'' + c x' + (k + k1) x = k1 s with the
// slider s fixed), seen by a sensor that drifts.
struct DampedHarmonic {
  double t_start = 0;                // s
  double centre = 0, a = 0, b = 0;   // m
  double slope = 0;                  // m/s, sensor drift
  double omega = 0;                  // rad/s, damped angular frequency
  double decay = 0;                  // 1/s
  double rss = 0;                    // m^2, residual sum of squares
  size_t n = 0;                      // samples fitted
  size_t dof = 0;                    // n minus the parameters fitted
  bool oscillates = false;           // false: only the centre and a slope were fitted
  double amplitude() const;          // m, at t_start
  double sigma() const;              // m, residual standard deviation
};

// Least squares (Ceres) from omega0, decay0. Where the oscillation is below `visible` (m,
// e.g. 3 noise sigma) the frequency cannot be determined: centre and slope only. Throws Error
// when Ceres fails.
// scan: first search +-10 % around omega0 for the best linear fit (a start from half periods
// may be a few per cent off, which averages a long tail out); off when omega0 is already a
// fitted frequency of a similar record.
DampedHarmonic fit_damped_harmonic(std::span<const double> t, std::span<const double> x, double omega0,
                                   double decay0, double visible, bool scan = true);

struct HalfCycleSpan {
  double t0 = 0, t1 = 0;  // s, turning-point times
  double x0 = 0, x1 = 0;  // m, turning-point values
  bool slipping = false;  // longer than the stick half period by more than kSlipExcess
  double amplitude() const { return 0.5 * (x1 > x0 ? x1 - x0 : x0 - x1); }
  double duration() const { return t1 - t0; }
};

// A half cycle slips when it lasts this much longer than the stick half period: the slipping
// element swings at sqrt(k / m) for part of the half cycle, the stuck one at sqrt((k + k1) / m).
inline constexpr double kSlipExcess = 0.03;

struct DecayFeatures {
  std::vector<HalfCycleSpan> half;  // from the release, in order
  size_t slipping = 0;              // half cycles up to and including the last slipping one
  double stick_half_period = 0;     // s
  DampedHarmonic final;             // the final stick oscillation (from the end of the last slip)
  bool has_final = false;
  double last_slip_end() const { return slipping > 0 ? half[slipping - 1].t1 : 0.0; }  // s
};

// t, x: the record (any coordinates); release_time: s; noise_sigma: m (turning points need a
// rise of 10 sigma). Turning points are found on a lightly smoothed copy and refined by a
// parabola through the raw samples about each extreme. `guess` (features of a similar record)
// starts the final-oscillation fit.
DecayFeatures decay_features(std::span<const double> t, std::span<const double> x, double release_time,
                             double noise_sigma, const DecayFeatures* guess = nullptr);

}  // namespace uicfit::fit
