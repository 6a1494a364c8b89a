#pragma once
// Track and speed for a running simulation.
//
// The equations are written in a frame that follows the design centre line at the car body's
// reference point s_ref (its centre of mass) with speed V(t): it turns at Omega = V kappa(s_ref)
// and lies in the track plane there, rolled by the cant phi(s_ref). The design alignment has a
// curvature kappa(s) (1/m, positive to the left) and a cant angle phi(s) (rad, cant height /
// 1.5 m, positive raising the right rail), both piecewise linear in s: a clothoid with a linear
// cant ramp in each transition. With the heading K1(s) = int kappa ds and K2(s) = int K1 ds
// (closed forms on each piece), a wheelset at x_w ahead of s_ref sees the centre line at
//   y_c = K2(s_w) - K2(s_ref) - x_w K1(s_ref) + y_t(s_w),   heading = K1(s_w) - K1(s_ref) + y_t'(s_w)
// with s_w = s_ref + x_w and the lateral alignment irregularity y_t; on a curve of constant
// kappa these are kappa x_w^2 / 2 and kappa x_w. The centre line moves in the frame at
//   dy_c/dt = V (K1(s_w) - K1(s_ref) - x_w kappa(s_ref) + y_t'(s_w)).
// A body at x_i in the frame feels the unbalanced lateral acceleration
//   a_i = V^2 kappa(s_ref) + (V^2 kappa'(s_ref) + Vdot kappa(s_ref)) x_i - g phi(s_ref + x_i)
// (the frame's acceleration and its yaw acceleration Omegadot = V^2 kappa' + Vdot kappa, which
// also acts on every yaw inertia; gravity in each body's own track plane). The frame's roll rate
// V phi' is not an inertia force here: it is a few mrad/s on a cant ramp, and its jumps at the
// ramp ends are rounded on real track.
// A wheelset sits on its own track plane: rolled relative to the frame by
//   -(phi(s_w) - phi(s_ref)) - h_c(s_w) / 1.5 m        (the ramp's twist and the cross-level h_c)
// and raised by the vertical irregularity z_t(s_w), both rails together.
//
// Irregularities (each of y_t, z_t, h_c; m):
//   bump:     A/2 (1 - cos(2 pi (s - s0) / L)) for s0 <= s <= s0 + L, else 0
//   sine:     A w(s) sin(2 pi s / L), w rising smoothly from 0 to 1 over the first wavelength
//   random:   sum_k A_k cos(Omega_k s + theta_k) with the spectral shape of the kind (see
//             TrackSpectrum), for wavelengths 3..120 m, at the spectrum's own level or scaled to
//             a requested RMS; the phases come from a seeded mt19937_64 (portable)
//   measured: samples read from a track-geometry file, interpolated (cubic Hermite, slopes by
//             central differences)
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace uicfit::wagon {

enum class IrregularityKind { none, bump, sine, random, measured };

// Which irregularity of the track an Irregularity describes: it picks the random spectrum's shape.
enum class IrregularityChannel { alignment, vertical, cross_level };

// The ORE B176 / "German" track spectra as widely reproduced in the vehicle-dynamics literature:
//   alignment, vertical:  S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))
//   cross-level angle:    S(Omega) = (A_v / b^2) Omega_c^2 Omega^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)(Omega^2 + Omega_s^2))
//                         (b = 0.75 m; uicfit's h_c is the rail-height difference 2b times that angle,
//                         so its density is (2b)^2 times this)
// with Omega_c = 0.8246, Omega_r = 0.0206, Omega_s = 0.4380 rad/m and, for the low (good track) and
// high (poor track) levels, A_a = 2.119e-7 / 6.125e-7 m rad and A_v = 4.032e-7 / 1.080e-6 m rad.
// S is taken as one-sided in m^2 / (rad/m). These constants could not be checked against ORE B176
// itself here (docs/running.md says so); the shapes and levels are those of the secondary sources.
enum class TrackQuality { low, high };
struct TrackSpectrum {
  static constexpr double Omega_c = 0.8246, Omega_r = 0.0206, Omega_s = 0.4380;  // rad/m
  static constexpr double A_a_low = 2.119e-7, A_a_high = 6.125e-7;                // m rad
  static constexpr double A_v_low = 4.032e-7, A_v_high = 1.080e-6;                // m rad
  static constexpr double b = 0.75;                                               // m, half the rail spacing
  static double density(IrregularityChannel c, TrackQuality q, double Omega);      // m^2 / (rad/m)
  // m, the RMS over the wavelengths the random irregularity draws (3..120 m).
  static double rms(IrregularityChannel c, TrackQuality q);
};
inline constexpr double kShortestWavelength = 3.0, kLongestWavelength = 120.0;  // m

struct Irregularity {
  Irregularity() = default;
  explicit Irregularity(IrregularityChannel c) : channel(c) {}
  IrregularityKind kind = IrregularityKind::none;
  IrregularityChannel channel = IrregularityChannel::alignment;
  TrackQuality quality = TrackQuality::low;  // random: the spectrum's level
  // m (bump, sine: amplitude; random: RMS, 0 for the spectrum's own level; measured: unused)
  double amplitude = 0.0;
  double wavelength = 20.0; // m (bump length, sine wavelength)
  double start = 20.0;      // m, where the bump begins
  std::uint64_t seed = 1;

  // Draws the random harmonics and samples them every 0.1 m over [-50 m, length + 50 m]: the
  // simulation interpolates (cubic Hermite with the exact slopes) instead of summing 600 cosines.
  void prepare(double length);
  // measured: the samples (positions increasing, m; values m).
  void set_samples(std::vector<double> s, std::vector<double> v);
  double y(double s) const;   // m
  double dy(double s) const;  // -, d y_t / ds
  double rms() const;         // m, random: the RMS drawn (after prepare)

 private:
  struct Harmonic {
    double Omega, A, theta;  // rad/m, m, rad
  };
  std::vector<Harmonic> harmonics_;
  double s0_ = 0, ds_ = 0.1;
  std::vector<double> y_, d1_, d2_;  // samples of y_t and its first two derivatives
  std::vector<double> ms_;           // measured: sample positions (m), values in y_, slopes in d1_
  double drawn_rms_ = 0;
  double sum(double s, int derivative) const;
};

// The design alignment: curvature and cant piecewise linear between breakpoints, constant
// beyond the first and the last.
class Alignment {
 public:
  Alignment() : Alignment(0.0, 0.0) {}
  // The same curvature (1/m) and cant (rad) everywhere: the run starts on the full curve.
  Alignment(double kappa, double cant);
  // Tangent up to `start` (m), a transition of `transition` m (clothoid, linear cant ramp), the full
  // curve of radius R (m, positive curving left) and cant (rad) over `length` m, the same transition
  // out, and tangent after.
  static Alignment curve(double start, double transition, double length, double R, double cant);
  double kappa(double s) const;   // 1/m
  double dkappa(double s) const;  // 1/m^2, on the piece s lies in (the right-hand one at a breakpoint)
  double cant(double s) const;    // rad
  double dcant(double s) const;   // rad/m
  double K1(double s) const;      // rad, heading from the first breakpoint
  double K2(double s) const;      // m, int K1 ds from the first breakpoint
  // Where the full curve begins and ends (m; the whole line when the curvature is constant).
  double full_from() const { return full_[0]; }
  double full_to() const { return full_[1]; }
  bool constant() const { return s_.size() == 1; }

 private:
  std::vector<double> s_, kappa_, cant_, K1_, K2_;  // at the breakpoints
  std::array<double, 2> full_{-1e300, 1e300};
  size_t piece(double s) const;  // i with s_i <= s < s_{i+1}; 0 before the first, last after
  void integrate();
};

struct Track {
  Alignment design;
  Irregularity irregularity;  // lateral alignment y_t
  Irregularity vertical{IrregularityChannel::vertical};        // z_t
  Irregularity cross_level{IrregularityChannel::cross_level};  // h_c, right rail up
  // The track under a wheelset at x_w ahead of the frame's origin at s_ref, in one pass (the
  // right-hand side's hot path): the centre line in the frame (m), its heading (rad) and its rate
  // of change per metre run (-); the roll of the track plane relative to the frame (rad) and its
  // rate per metre; the vertical irregularity's height (m) and slope (-).
  struct Under {
    double lateral, heading, lateral_rate, roll, roll_rate, z, dz;
  };
  Under under(double x_w, double s_ref) const;
  double lateral(double x_w, double s_ref) const { return under(x_w, s_ref).lateral; }
  double heading(double x_w, double s_ref) const { return under(x_w, s_ref).heading; }
  double lateral_rate(double x_w, double s_ref) const { return under(x_w, s_ref).lateral_rate; }
  double roll(double x_w, double s_ref) const { return under(x_w, s_ref).roll; }
  double roll_rate(double x_w, double s_ref) const { return under(x_w, s_ref).roll_rate; }
  // The random draws' seeds, apart so that the three irregularities are independent: the
  // alignment's `seed`, the vertical's seed + 1000, the cross-level's seed + 2000.
  void set_seed(std::uint64_t seed);
  void set_quality(TrackQuality q);  // every random irregularity's spectrum level
  // All three irregularities random (alignment, vertical, cross-level) at level q from `seed`.
  void set_random(std::uint64_t seed, TrackQuality q);
  // Prepares every irregularity over `length` m of track (Irregularity::prepare).
  void prepare(double length);
};

// Speed: constant V0 until t_hold, then falling at `decel` (m/s^2) down to V1 and constant after.
struct SpeedProfile {
  double V0 = 0, V1 = 0, t_hold = 0, decel = 0;
  static SpeedProfile constant(double V) { return {V, V, 0, 0}; }
  double V(double t) const;
  double dV(double t) const;  // m/s^2
  double s(double t) const;   // distance run since t = 0 (closed form)
};

IrregularityKind irregularity_named(const std::string& name);

}  // namespace uicfit::wagon
