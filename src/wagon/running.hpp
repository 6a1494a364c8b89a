#pragma once
// Running studies on the whole wagon: the contact model from a parameter set, the summary of a
// run (amplitudes, Y/Q, track shift force, dominant frequency, hunting), and the critical speed
// by the speed-ramp method and a speed-step bifurcation diagram.
//
// Amplitude: half the peak-to-peak lateral displacement of a wheelset relative to the track over
// a window. Hunting: a self-sustained oscillation, i.e. over the last quarter of the run the
// amplitude of a wheelset is at least the threshold (default 0.3 mm: the limit cycles of the
// bundled sets are 0.5 to 1 mm, the decaying tails below their fold 0.1 mm and less), is not
// decaying (at least 0.8 times the third quarter's), and has a dominant frequency between 0.3
// and 10 Hz.
// Track shift force: sum Y of a wheelset; its RMS over a sliding 100 m of track is compared with
// half the Prud'homme limit alpha (10 + P0/3) kN (P0 static axle load in kN, alpha = 0.85 for
// freight wagons), the EN 14363 stability criterion.
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "contact/profiles.hpp"
#include "contact/table.hpp"
#include "wagon/freight_wagon.hpp"
#include "wagon/limit_cycle.hpp"

namespace uicfit::wagon {

ContactSettings contact_settings(const WagonParams& p);
contact::TrackSettings track_settings(const WagonParams& p);
// N, the vertical load on each wheel of the wagon at rest (the elastic contact table's load).
double static_wheel_load(const WagonParams& p);

struct ProfileChoice {
  std::filesystem::path wheel_csv, rail_csv;  // empty: the built-in S1002 / UIC60
};
// The contact table for this parameter set, from the cache when it holds one (cache_dir empty:
// no cache). `note` says where it came from.
std::shared_ptr<const contact::ContactTable> contact_table_for(const WagonParams& p, const ProfileChoice& prof,
                                                               const std::filesystem::path& cache_dir, int threads,
                                                               std::string* note = nullptr);

// CVODE settings of a running simulation: BDF (the creep forces are stiff at low speed), atol
// for states of order mm and mrad, steps of at most 10 ms so that no oscillation is skipped.
solve::CvodeOptions running_solver_options(double rtol = 1e-6);

// A run's starting settings for parameter set p: its contact model, the table and the solver
// (callers set speed, duration, track and disturbance).
RunSettings running_settings(const WagonParams& p, std::shared_ptr<const contact::ContactTable> table, double rtol = 1e-6);

// N, the static axle load of the leading wheelset (the Prud'homme limit's P0).
double static_axle_load(const FreightWagon& w);

// s, the start of a run excluded from its assessment (the start-up transient: the initial kick,
// the first contact of the links); the summary records the value used.
inline constexpr double kSettleTime = 3.0;
// s, the least assessed section after the settling time.
inline constexpr double kLeastAssessed = 2.0;
// (Y/Q)_2m limit of EN 14363 on tangent track and in curves of R >= 250 m.
inline constexpr double kYQLimit = 0.8;

// A run's assessment. The EN 14363 quantities (wagon/en14363.hpp) are taken over the assessed
// section, from settle_s on, and decide the one verdict: passed when the band-passed sum Y's 100 m
// sliding RMS, (sum Y)_2m and (Y/Q)_2m are within their limits. The wheelsets' amplitude is a
// diagnostic (a limit cycle named with its amplitude and frequency), not a second verdict.
struct RunSummary {
  double speed_kmh = 0, duration_s = 0, distance_m = 0;
  double settle_s = 0;                     // s, excluded from the start
  double assessed_from_m = 0, assessed_m = 0;  // m, where the assessed section starts and its length
  std::array<double, 2> u_max_mm{};        // max |u| per wheelset over the assessed section
  std::array<double, 2> amplitude_mm{};    // over the last quarter of the run
  std::array<double, 2> amplitude_q3_mm{}; // over the third quarter
  double body_y_max_mm = 0;  // relative to the chord of the wheelsets' track centre lines
  double body_roll_max_mrad = 0, body_yaw_max_mrad = 0;
  // Per wheel, in the order 1L 1R 2L 2R: 99.85 % of |Y| and of Q, 0.15 % of Q (kN), and the
  // largest (Y/Q)_2m (99.85 % of the 2 m sliding means); YQ_max the largest instantaneous Y/Q of
  // the 20 Hz low-passed forces (where Q > 0), the quantity Nadal's limit bounds.
  std::array<double, 4> Y_p9985_kN{}, Q_p9985_kN{}, Q_p015_kN{}, YQ_2m{}, YQ_max{};
  double YQ_2m_max = 0;
  std::string YQ_2m_wheel;
  // The wear number T gamma per wheel (N, the trace's Tgamma columns): its mean and its largest
  // value over the assessed section.
  std::array<double, 4> Tgamma_mean_N{}, Tgamma_max_N{};
  double dQ_Q = 0;  // -, the largest wheel unloading (Q0 - Q_min) / Q0, Q0 the static wheel load
  // Wheel lift: time over the assessed section with a wheel unloaded to Q = 0 by the roll balance
  // (WheelForces::lifted), and which wheels; any lift fails the verdict (derailment).
  double wheel_lift_s = 0;
  std::string wheel_lift_wheels;
  struct Lift {
    std::string wheel;            // "1L" ... "2R"
    double s_from, s_to;          // m, track position of the car body's reference point where the lift began and ended
    double t_from, duration;      // s
  };
  std::vector<Lift> lifts;        // every lift over the assessed section
  // (sum Y)_2m: the larger of |0.15 %| and |99.85 %| of the 2 m sliding means, over both
  // wheelsets, against alpha (10 + P0 / 3) kN with alpha = 0.85 (freight wagons).
  double sumY_2m_kN = 0, sumY_2m_limit_kN = 0;
  // Stability: the largest 100 m sliding RMS of sum Y band-passed about f0 (the leading
  // wheelset's dominant frequency) +- 2 Hz, against half the (sum Y)_2m limit.
  double sumY_rms_max_kN = 0, sumY_rms_limit_kN = 0, band_lo_hz = 0, band_hi_hz = 0;
  // Carbody accelerations on the floor above each wheelset (m/s^2), band-passed 0.4 to 10 Hz: the
  // larger of |0.15 %| and |99.85 %| and the RMS. Reported, not part of the verdict: their limits
  // for freight wagons could not be checked against the standard here.
  std::array<double, 2> acc_y_max{}, acc_y_rms{}, acc_z_max{}, acc_z_rms{};
  bool passed = false;
  bool passed_without_sumY_2m = false;     // every criterion but (sum Y)_2m holds (a curve zone that does not assess it)
  std::string criteria;                    // each criterion against its limit, in parentheses
  std::string verdict;                     // "EN 14363: passed " or "failed " and the criteria
  double frequency_hz = 0;                 // dominant frequency of the leading wheelset, last half
  bool hunting = false;                    // the diagnostic: a sustained limit cycle above the threshold
  LimitCycleCheck cycle;                   // whether the leading wheelset's motion settled (assessed section)
  std::string diagnostic;                  // the limit cycle (or its absence) and its settling, in words
  long steps = 0, events = 0;
  solve::CvodeStats cvode;                 // the integrator's work (see WagonTrace)
  long stick_slip_events = 0, stop_events = 0;
};

// Nadal's limit of a wheel's Y/Q against flange climbing, for the contact angle gamma (rad) of its
// flange contact and the wheel-rail friction coefficient mu:
//   (Y/Q)_lim = (tan gamma - mu) / (1 + mu tan gamma)
double nadal_limit(double gamma, double mu);

// A derailed run's verdict at its last row (the instant a wheelset reached the contact table's
// edge): the wheel of that wheelset with the larger Y/Q, its Y/Q, contact angle and Nadal's limit.
struct DerailmentVerdict {
  std::string wheel;                   // "1L" ... "2R"
  double t = 0, s = 0, V_kmh = 0;      // s, m, km/h
  double YQ = 0, gamma = 0, limit = 0;  // -, rad, -: Y/Q at the instant, the flange angle, Nadal's limit
  double YQ_peak = 0, t_peak = 0;       // -, s: that wheel's largest Y/Q over the last second before it
  std::string text;                    // "failed: derailment ..."
};
// gamma: the flange angle (rad) of Nadal's limit, flange_contact_angle of the run's table (the
// trace's delta columns are the angle of the wheel's more loaded point, not the flange's).
DerailmentVerdict derailment_verdict(const WagonTrace& tr, double mu, double gamma);

// rad, the steepest loaded contact angle over the whole table (the flange's steepest point that the
// wheelset's lateral range reaches), the flange angle of Nadal's limit.
double flange_contact_angle(const contact::ContactTable& T);

// A value's share of its limit in whole per cent, "52 %": how near a criterion is.
std::string percent_of_limit(double v, double limit);

// static_axle_load: N, for the EN 14363 limits' P0; threshold: m, the limit-cycle diagnostic's
// amplitude; settle_s: s excluded from the start (Error when less than kLeastAssessed remains).
RunSummary summarise(const WagonTrace& tr, double static_axle_load, double threshold, double settle_s = kSettleTime);

// The stability diagnostics of a summarised run redone over its times t0 to t1 (s) only (a curve's
// steady full curve, where the transitions' quasi-static shifts would read as motion): the
// wheelsets' amplitudes, the dominant frequency, the settling check, the stability band's sum Y
// 100 m RMS (sum Y band-passed over the whole run, then taken over the section), the verdict and
// the limit-cycle diagnostic.
void diagnose_section(RunSummary& S, const WagonTrace& tr, double t0, double t1, double threshold);

// Whether the record's lateral motion has settled after t_from (check_limit_cycle), judged on the
// wheelset with the larger amplitude over the last quarter of the record.
LimitCycleCheck settling(const WagonTrace& tr, double t_from);

// Runs rs and then continues it (continue_from) in steps of step_s until the leading wheelset's
// lateral motion has settled (check_limit_cycle, after settle_s) or the run has lasted max_s; one
// trace, its time running on. A run that reaches max_s unsettled is returned as it is (its
// summary says "not settled" with the trend).
WagonTrace run_until_settled(const FreightWagon& w, const RunSettings& rs, double max_s, double step_s = 10.0,
                             double settle_s = kSettleTime);

// Half peak-to-peak of x over samples [i0, i1).
double amplitude(const std::vector<double>& x, size_t i0, size_t i1);
// The power |X_k|^2 of x's deviations from its mean under a Hann window, zero-padded to at
// least four times its length (Eigen's FFT); bin k lies at k df Hz, up to half the rate.
struct Spectrum {
  double df;                 // Hz
  std::vector<double> power;
};
Spectrum hann_spectrum(const std::vector<double>& x, double rate);
// Dominant frequency (Hz) of x sampled at `rate` between f_lo and f_hi (Hann window, FFT).
double dominant_frequency(const std::vector<double>& x, double rate, double f_lo, double f_hi);

// base at constant speed V (km/h) for `duration` s, sampled at `rate` Hz, from the static
// equilibrium with the leading wheelset displaced laterally by y0 (m); no progress callback.
RunSettings at_speed(const RunSettings& base, double V_kmh, double duration, double y0, double rate);

struct CriticalSpeedSettings {
  double from_kmh = 160.0, to_kmh = 20.0;  // km/h, ramp and steps go from `from` down to `to`
  double step_kmh = 10.0;                  // km/h, speed step of the bifurcation diagram
  double decel_kmh_s = 1.0;                // km/h per s, speed ramp
  double settle_s = 10.0;                  // s at the start speed before the ramp
  double step_duration_s = 15.0;           // s, the least simulated time per speed step
  // s, the most per speed step: a step continues in 5 s pieces until the motion has settled
  // (check_limit_cycle) or this is reached; <= step_duration_s: fixed steps (as before issue #32)
  double step_max_s = 120.0;
  double disturbance = 0.006;              // m, initial lateral displacement of the leading wheelset
  double small_disturbance = 0.0005;       // m, for the branch from near the centre
  double threshold = 3e-4;                 // m, amplitude counted as hunting
  double rate = 100.0;                     // Hz, samples of each run
  int threads = 1;
  bool run_steps = true;                   // false: the ramp only (studies that need one number fast)
};

// One speed step. The amplitudes are those of the last settling window (kCycleWindow) of each
// branch's run, which lasted from step_duration_s until it settled or step_max_s.
struct BifurcationPoint {
  double speed_kmh;
  double amplitude_from_above_mm;   // continued from the step above (limit-cycle branch)
  double amplitude_from_small_mm;   // started near the centre
  double frequency_hz;              // of the branch from above
  double sumY_rms_kN;               // of the branch from above, max sliding 100 m RMS over its last third
  bool hunting_from_above, hunting_from_small;
  bool settled_from_above = true, settled_from_small = true;
  double duration_from_above_s = 0, duration_from_small_s = 0;  // s, simulated
  std::string settling_from_above, settling_from_small;       // LimitCycleCheck::text
};

struct RampPoint {
  double t, speed_kmh, amplitude_mm;  // amplitude of the leading wheelset over the last 2 s
};

struct CriticalSpeedResult {
  std::vector<RampPoint> ramp;
  bool ramp_hunting_at_start = false;
  std::optional<double> ramp_critical_kmh;   // where the ramp's hunting died out
  std::vector<BifurcationPoint> steps;
  // The lowest step with hunting on the branch from above and the step below it, where it died.
  std::optional<std::array<double, 2>> bracket_kmh;
  // Where the branch from above, having shrunk as the speed fell, grows again (to more than
  // kNonMonotoneGrowth times its smallest amplitude since it shrank, over one step or several) or
  // hunts again below a step where it had died out, in words; the verdict
  // then says the bracket is not to be read alone.
  std::vector<std::string> non_monotone;
  std::string verdict;
};

// -, a step's amplitude above this times the next faster step's counts as growing.
inline constexpr double kNonMonotoneGrowth = 1.2;

// The bracket, the non-monotone steps and the verdict from R.steps (called by critical_speed).
void bracket_steps(CriticalSpeedResult& R, const CriticalSpeedSettings& c);

// progress(message) reports each finished run.
CriticalSpeedResult critical_speed(const FreightWagon& w, const RunSettings& base, const CriticalSpeedSettings& c,
                                   const std::function<void(const std::string&)>& progress = {});

}  // namespace uicfit::wagon
