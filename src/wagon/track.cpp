#include "wagon/track.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/error.hpp"

namespace uicfit::wagon {

namespace {
constexpr double kPi = std::numbers::pi;
// Smooth 0 -> 1 over [0, 1] with zero slope at both ends.
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
double smoothstep_d(double x) { return (x <= 0 || x >= 1) ? 0.0 : 6 * x * (1 - x); }
}  // namespace

double TrackSpectrum::density(IrregularityChannel c, TrackQuality q, double O) {
  const double O2 = O * O, Oc2 = Omega_c * Omega_c, Or2 = Omega_r * Omega_r, Os2 = Omega_s * Omega_s;
  const bool low = q == TrackQuality::low;
  switch (c) {
    case IrregularityChannel::alignment: return (low ? A_a_low : A_a_high) * Oc2 / ((O2 + Or2) * (O2 + Oc2));
    case IrregularityChannel::vertical: return (low ? A_v_low : A_v_high) * Oc2 / ((O2 + Or2) * (O2 + Oc2));
    case IrregularityChannel::cross_level:
      return 4.0 * (low ? A_v_low : A_v_high) * Oc2 * O2 / ((O2 + Or2) * (O2 + Oc2) * (O2 + Os2));
  }
  return 0.0;
}

namespace {
constexpr int kHarmonics = 600;
double band_lo() { return 2 * kPi / kLongestWavelength; }
double band_hi() { return 2 * kPi / kShortestWavelength; }
}  // namespace

double TrackSpectrum::rms(IrregularityChannel c, TrackQuality q) {
  // Simpson's rule on a fine grid: the density is smooth over the band.
  const int n = 4000;
  const double a = band_lo(), h = (band_hi() - a) / n;
  double sum = density(c, q, a) + density(c, q, band_hi());
  for (int k = 1; k < n; ++k) sum += (k % 2 ? 4.0 : 2.0) * density(c, q, a + k * h);
  return std::sqrt(sum * h / 3.0);
}

void Irregularity::prepare(double length) {
  harmonics_.clear();
  if (kind == IrregularityKind::measured) return;
  y_.clear(), d1_.clear(), d2_.clear();
  if (kind != IrregularityKind::random) return;
  const double dO = (band_hi() - band_lo()) / kHarmonics;
  std::mt19937_64 gen(seed);
  double var = 0;
  for (int k = 0; k < kHarmonics; ++k) {
    const double O = band_lo() + (k + 0.5) * dO;
    const double A = std::sqrt(2 * TrackSpectrum::density(channel, quality, O) * dO);
    // The phase from the raw 64-bit output: the distributions of <random> differ between libraries.
    const double theta = 2 * kPi * static_cast<double>(gen() >> 11) * 0x1.0p-53;
    harmonics_.push_back({O, A, theta});
    var += 0.5 * A * A;
  }
  const double scale = amplitude > 0 ? amplitude / std::sqrt(var) : 1.0;
  for (auto& h : harmonics_) h.A *= scale;
  drawn_rms_ = std::sqrt(var) * scale;
  s0_ = -50.0;
  for (double x = s0_; x <= length + 50.0 + ds_; x += ds_) {
    y_.push_back(sum(x, 0)), d1_.push_back(sum(x, 1)), d2_.push_back(sum(x, 2));
  }
}

double Irregularity::rms() const { return drawn_rms_; }

void Irregularity::set_samples(std::vector<double> s, std::vector<double> v) {
  if (s.size() != v.size() || s.size() < 2) throw Error("measured irregularity: needs at least two samples");
  for (size_t i = 1; i < s.size(); ++i)
    if (!(s[i] > s[i - 1])) throw Error("measured irregularity: positions must increase");
  kind = IrregularityKind::measured;
  ms_ = std::move(s), y_ = std::move(v);
  d1_.assign(y_.size(), 0.0);
  const size_t n = y_.size();
  d1_[0] = (y_[1] - y_[0]) / (ms_[1] - ms_[0]);
  d1_[n - 1] = (y_[n - 1] - y_[n - 2]) / (ms_[n - 1] - ms_[n - 2]);
  for (size_t i = 1; i + 1 < n; ++i) d1_[i] = (y_[i + 1] - y_[i - 1]) / (ms_[i + 1] - ms_[i - 1]);
}

double Irregularity::sum(double s, int derivative) const {
  double v = 0;
  for (const auto& h : harmonics_) {
    const double p = h.Omega * s + h.theta;
    v += derivative == 0 ? h.A * std::cos(p) : derivative == 1 ? -h.A * h.Omega * std::sin(p) : -h.A * h.Omega * h.Omega * std::cos(p);
  }
  return v;
}

namespace {
// Cubic Hermite between samples f[i], f[i+1] with slopes g[i], g[i+1], spacing h.
double hermite(const std::vector<double>& f, const std::vector<double>& g, double s0, double h, double s) {
  const double u = std::clamp((s - s0) / h, 0.0, static_cast<double>(f.size() - 1));
  const size_t i = std::min(static_cast<size_t>(u), f.size() - 2);
  const double t = u - static_cast<double>(i), t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * f[i] + (t3 - 2 * t2 + t) * h * g[i] + (-2 * t3 + 3 * t2) * f[i + 1] + (t3 - t2) * h * g[i + 1];
}
}  // namespace

namespace {
// Cubic Hermite on uneven positions x (values f, slopes g); constant beyond the ends. derivative:
// 0 the value, 1 the slope.
double hermite_uneven(const std::vector<double>& x, const std::vector<double>& f, const std::vector<double>& g, double s,
                      int derivative) {
  if (s <= x.front()) return derivative ? 0.0 : f.front();
  if (s >= x.back()) return derivative ? 0.0 : f.back();
  const size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), s) - x.begin()) - 1;
  const double h = x[i + 1] - x[i], t = (s - x[i]) / h, t2 = t * t, t3 = t2 * t;
  if (derivative)
    return ((6 * t2 - 6 * t) * f[i] + (3 * t2 - 4 * t + 1) * h * g[i] + (-6 * t2 + 6 * t) * f[i + 1] + (3 * t2 - 2 * t) * h * g[i + 1]) / h;
  return (2 * t3 - 3 * t2 + 1) * f[i] + (t3 - 2 * t2 + t) * h * g[i] + (-2 * t3 + 3 * t2) * f[i + 1] + (t3 - t2) * h * g[i + 1];
}
}  // namespace

double Irregularity::y(double s) const {
  switch (kind) {
    case IrregularityKind::none: return 0.0;
    case IrregularityKind::bump:
      if (s < start || s > start + wavelength) return 0.0;
      return 0.5 * amplitude * (1 - std::cos(2 * kPi * (s - start) / wavelength));
    case IrregularityKind::sine: return amplitude * smoothstep(s / wavelength) * std::sin(2 * kPi * s / wavelength);
    case IrregularityKind::random: return y_.empty() ? sum(s, 0) : hermite(y_, d1_, s0_, ds_, s);
    case IrregularityKind::measured: return hermite_uneven(ms_, y_, d1_, s, 0);
  }
  return 0.0;
}

double Irregularity::dy(double s) const {
  const double k = 2 * kPi / wavelength;
  switch (kind) {
    case IrregularityKind::none: return 0.0;
    case IrregularityKind::bump:
      if (s < start || s > start + wavelength) return 0.0;
      return 0.5 * amplitude * k * std::sin(k * (s - start));
    case IrregularityKind::sine:
      return amplitude * (smoothstep_d(s / wavelength) / wavelength * std::sin(k * s) +
                          smoothstep(s / wavelength) * k * std::cos(k * s));
    case IrregularityKind::random: return d1_.empty() ? sum(s, 1) : hermite(d1_, d2_, s0_, ds_, s);
    case IrregularityKind::measured: return hermite_uneven(ms_, y_, d1_, s, 1);
  }
  return 0.0;
}

Alignment::Alignment(double kappa, double cant) : s_{0.0}, kappa_{kappa}, cant_{cant} { integrate(); }

Alignment Alignment::curve(double start, double transition, double length, double R, double cant) {
  if (!(R != 0 && std::isfinite(R))) throw Error("curve: the radius must be non-zero");
  // A transition of zero length would be a jump in curvature, which the frame's kinematics (and
  // real track) do not have; a curve entered at its full curvature is Alignment(kappa, cant).
  if (!(transition > 0 && length > 0)) throw Error("curve: the transitions and the full curve must be longer than 0 m");
  Alignment a;
  const double k = 1.0 / R, e0 = start + transition, e1 = e0 + length;
  a.s_ = {start, e0, e1, e1 + transition};
  a.kappa_ = {0.0, k, k, 0.0};
  a.cant_ = {0.0, cant, cant, 0.0};
  a.integrate();
  a.full_ = {e0, e1};
  return a;
}

size_t Alignment::piece(double s) const {
  if (s_.size() == 1 || s < s_.front()) return 0;
  const size_t i = static_cast<size_t>(std::upper_bound(s_.begin(), s_.end(), s) - s_.begin()) - 1;
  return i;
}

namespace {
// Slope of a piecewise-linear quantity on piece i (0 before the first breakpoint and after the last).
double slope(const std::vector<double>& s, const std::vector<double>& v, size_t i, double x) {
  if (s.size() == 1 || x < s.front() || i + 1 >= s.size()) return 0.0;
  return (v[i + 1] - v[i]) / (s[i + 1] - s[i]);
}
}  // namespace

double Alignment::dkappa(double s) const { return slope(s_, kappa_, piece(s), s); }
double Alignment::dcant(double s) const { return slope(s_, cant_, piece(s), s); }
// Each looks its piece up once (the right-hand side calls them several times per step).
double Alignment::kappa(double s) const {
  const size_t i = piece(s);
  return s < s_.front() ? kappa_.front() : kappa_[i] + slope(s_, kappa_, i, s) * (s - s_[i]);
}
double Alignment::cant(double s) const {
  const size_t i = piece(s);
  return s < s_.front() ? cant_.front() : cant_[i] + slope(s_, cant_, i, s) * (s - s_[i]);
}

// On piece i, kappa = kappa_i + m d (d = s - s_i): K1 = K1_i + kappa_i d + m d^2 / 2 and
// K2 = K2_i + K1_i d + kappa_i d^2 / 2 + m d^3 / 6.
double Alignment::K1(double s) const {
  const size_t i = piece(s);
  const double d = s - s_[i], m = slope(s_, kappa_, i, s);
  return K1_[i] + kappa_[i] * d + 0.5 * m * d * d;
}
double Alignment::K2(double s) const {
  const size_t i = piece(s);
  const double d = s - s_[i], m = slope(s_, kappa_, i, s);
  return K2_[i] + K1_[i] * d + 0.5 * kappa_[i] * d * d + m * d * d * d / 6.0;
}

void Alignment::integrate() {
  K1_.assign(s_.size(), 0.0), K2_.assign(s_.size(), 0.0);
  for (size_t i = 0; i + 1 < s_.size(); ++i) {
    const double d = s_[i + 1] - s_[i], m = (kappa_[i + 1] - kappa_[i]) / d;
    K1_[i + 1] = K1_[i] + kappa_[i] * d + 0.5 * m * d * d;
    K2_[i + 1] = K2_[i] + K1_[i] * d + 0.5 * kappa_[i] * d * d + m * d * d * d / 6.0;
  }
}

Track::Under Track::under(double x_w, double s_ref) const {
  const double s_w = s_ref + x_w;
  const bool straight = irregularity.kind == IrregularityKind::none, level = cross_level.kind == IrregularityKind::none,
             flat = vertical.kind == IrregularityKind::none;
  const double y = straight ? 0.0 : irregularity.y(s_w), dy = straight ? 0.0 : irregularity.dy(s_w);
  Under u;
  if (design.constant()) {  // the closed forms of a constant curve (tangent: kappa = 0), no twist
    const double k = design.kappa(s_ref);
    u.lateral = 0.5 * k * x_w * x_w + y, u.heading = k * x_w + dy, u.lateral_rate = dy;
    u.roll = 0.0, u.roll_rate = 0.0;
  } else {
    const double K1_ref = design.K1(s_ref), K1_w = design.K1(s_w);
    u.lateral = design.K2(s_w) - design.K2(s_ref) - x_w * K1_ref + y;
    u.heading = K1_w - K1_ref + dy;
    u.lateral_rate = K1_w - K1_ref - x_w * design.kappa(s_ref) + dy;
    u.roll = -(design.cant(s_w) - design.cant(s_ref));
    u.roll_rate = -(design.dcant(s_w) - design.dcant(s_ref));
  }
  if (!level) u.roll -= cross_level.y(s_w) / (2 * TrackSpectrum::b), u.roll_rate -= cross_level.dy(s_w) / (2 * TrackSpectrum::b);
  u.z = flat ? 0.0 : vertical.y(s_w), u.dz = flat ? 0.0 : vertical.dy(s_w);
  return u;
}

void Track::set_seed(std::uint64_t seed) {
  irregularity.seed = seed, vertical.seed = seed + 1000, cross_level.seed = seed + 2000;
}

void Track::set_quality(TrackQuality q) { irregularity.quality = vertical.quality = cross_level.quality = q; }

void Track::set_random(std::uint64_t seed, TrackQuality q) {
  for (Irregularity* irr : {&irregularity, &vertical, &cross_level}) irr->kind = IrregularityKind::random;
  set_seed(seed);
  set_quality(q);
}

void Track::prepare(double length) {
  irregularity.prepare(length);
  vertical.prepare(length);
  cross_level.prepare(length);
}

double SpeedProfile::V(double t) const {
  if (t <= t_hold || decel <= 0) return V0;
  return std::max(V1, V0 - decel * (t - t_hold));
}

double SpeedProfile::dV(double t) const {
  if (t <= t_hold || decel <= 0) return 0.0;
  return V0 - decel * (t - t_hold) > V1 ? -decel : 0.0;
}

double SpeedProfile::s(double t) const {
  if (t <= t_hold || decel <= 0) return V0 * t;
  const double t_end = t_hold + (V0 - V1) / decel;  // when V1 is reached
  const double tr = std::min(t, t_end) - t_hold;
  double s = V0 * t_hold + V0 * tr - 0.5 * decel * tr * tr;
  if (t > t_end) s += V1 * (t - t_end);
  return s;
}

IrregularityKind irregularity_named(const std::string& n) {
  if (n == "none") return IrregularityKind::none;
  if (n == "bump") return IrregularityKind::bump;
  if (n == "sine") return IrregularityKind::sine;
  if (n == "random") return IrregularityKind::random;
  throw Error("irregularity '" + n + "': expected none | bump | sine | random");
}

}  // namespace uicfit::wagon
