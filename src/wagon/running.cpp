#include "wagon/running.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <thread>
#include <unsupported/Eigen/FFT>

#include "contact/profile_files.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/param_spec.hpp"
#include "wagon/en14363.hpp"

namespace uicfit::wagon {

ContactSettings contact_settings(const WagonParams& p) {
  ContactSettings s;
  s.mu = p.mu_wr;
  s.material = {p.E, p.nu};
  s.law = p.creep_law == "polach" ? CreepLaw::polach : (p.creep_law == "linear" ? CreepLaw::linear : CreepLaw::she);
  return s;
}

double static_wheel_load(const WagonParams& p) {
  return loaded_inertia(p, p.freight_mass, p.freight_density).mass * WagonParams::g / 4 + 0.5 * p.wheelset_mass * WagonParams::g;
}

contact::TrackSettings track_settings(const WagonParams& p) { return {p.gauge, p.flange_back, p.rail_cant, p.r0}; }

std::shared_ptr<const contact::ContactTable> contact_table_for(const WagonParams& p, const ProfileChoice& prof,
                                                               const std::filesystem::path& cache_dir, int threads,
                                                               std::string* note) {
  std::shared_ptr<const contact::Profile> wheel = std::make_shared<contact::S1002Wheel>();
  std::shared_ptr<const contact::Profile> rail = std::make_shared<contact::Uic60Rail>();
  if (!prof.wheel_csv.empty()) wheel = std::make_shared<contact::TableProfile>(contact::read_profile_file(prof.wheel_csv, contact::ProfileRole::wheel));
  if (!prof.rail_csv.empty()) rail = std::make_shared<contact::TableProfile>(contact::read_profile_file(prof.rail_csv, contact::ProfileRole::rail));
  const std::string names = wheel->name() + " on " + rail->name();
  const double Q = p.normal_contact == "rigid" ? 0.0 : static_wheel_load(p);
  auto c = contact::cached_contact_table(wheel, rail, track_settings(p), {p.E, p.nu}, p.table_y_max, p.table_step,
                                         cache_dir, threads, Q);
  if (note)
    *note = "contact table of " + names + " (|y| <= " + format_double(p.table_y_max * 1e3) + " mm, step " +
            format_double(p.table_step * 1e3) + " mm, " +
            (Q > 0 ? "elastic at " + format_double(std::round(Q) * 1e-3) + " kN per wheel" : std::string("rigid")) + "): " +
            (c.from_cache ? "from the cache " + c.file.string()
                          : (c.file.empty() ? std::string("built (no cache folder)") : "built, cached in " + c.file.string()));
  return std::make_shared<const contact::ContactTable>(std::move(c.table));
}

solve::CvodeOptions running_solver_options(double rtol) {
  solve::CvodeOptions o;
  o.rtol = rtol;
  o.atol = 1e-3 * rtol;
  o.stiff = true;
  o.max_step = 0.01;
  return o;
}

RunSettings running_settings(const WagonParams& p, std::shared_ptr<const contact::ContactTable> table, double rtol) {
  RunSettings rs;
  rs.table = std::move(table);
  rs.contact = contact_settings(p);
  rs.opt = running_solver_options(rtol);
  return rs;
}

double static_axle_load(const FreightWagon& w) {
  const auto S = w.static_equilibrium();
  return S.wheel_load[0] + S.wheel_load[1];
}

double amplitude(const std::vector<double>& x, size_t i0, size_t i1) {
  i1 = std::min(i1, x.size());
  if (i0 >= i1) return 0.0;
  const auto [lo, hi] = std::minmax_element(x.begin() + static_cast<long>(i0), x.begin() + static_cast<long>(i1));
  return 0.5 * (*hi - *lo);
}

Spectrum hann_spectrum(const std::vector<double>& x, double rate) {
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  size_t n = 1;
  while (n < 4 * x.size()) n <<= 1;  // zero padding: finer bins for the peak
  std::vector<double> w(n, 0.0);
  for (size_t i = 0; i < x.size(); ++i)
    w[i] = (x[i] - mean) * (0.5 - 0.5 * std::cos(2 * M_PI * static_cast<double>(i) / static_cast<double>(x.size() - 1)));
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> X;
  fft.fwd(X, w);
  Spectrum S{rate / static_cast<double>(n), std::vector<double>(n / 2)};
  for (size_t k = 0; k < n / 2; ++k) S.power[k] = std::norm(X[k]);
  return S;
}

double dominant_frequency(const std::vector<double>& x, double rate, double f_lo, double f_hi) {
  if (x.size() < 16) return 0.0;
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double spread = 0;
  for (double v : x) spread = std::max(spread, std::abs(v - mean));
  if (spread < 1e-9) return 0.0;  // no motion (below a nanometre): no frequency
  const Spectrum S = hann_spectrum(x, rate);
  size_t best = 0;
  double pmax = 0;
  for (size_t k = 1; k + 1 < S.power.size(); ++k) {
    const double f = static_cast<double>(k) * S.df;
    if (f < f_lo || f > f_hi) continue;
    if (S.power[k] > pmax) pmax = S.power[k], best = k;
  }
  if (best == 0 || pmax == 0) return 0.0;
  // A peak at the band's edge with a neighbour outside it above it is no peak of the band (the
  // power still rising out of it: a drift or a quasi-static step, as a curve's transitions make);
  // its parabola would put the "frequency" outside the band, even below zero.
  if (S.power[best - 1] > pmax || S.power[best + 1] > pmax) return 0.0;
  // Parabola through the log power of the peak and its neighbours (|shift| <= 1/2 at a true peak).
  const double a = std::log(S.power[best - 1] + 1e-300), b = std::log(pmax), c = std::log(S.power[best + 1] + 1e-300);
  const double den = a - 2 * b + c;
  const double shift = den < 0 ? 0.5 * (a - c) / den : 0.0;
  return (static_cast<double>(best) + shift) * S.df;
}

namespace {
double max_abs(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m = std::max(m, std::abs(v));
  return m;
}

// The samples of a trace's column from index i0 on (the assessed section).
struct Section {
  const WagonTrace& tr;
  size_t i0;
  std::vector<double> operator()(const std::string& column) const {
    const auto x = tr.series(column);
    return {x.begin() + static_cast<long>(i0), x.end()};
  }
};

constexpr const char* kWheels[4] = {"1L", "1R", "2L", "2R"};

// The wheels' EN 14363 forces over the section: Y, Q, ratios and unloading (see RunSummary).
void assess_wheels(const Section& sec, const std::vector<double>& s, double rate, double axle_load, RunSummary& S) {
  const double Q0 = 0.5 * axle_load;
  const auto ts = sec("t");
  for (size_t k = 0; k < 4; ++k) {
    const auto Y = en14363::standard_low_pass(sec(std::string("Y_") + kWheels[k]), rate);
    const auto Q = en14363::standard_low_pass(sec(std::string("Q_") + kWheels[k]), rate);
    std::vector<double> absY(Y.size());
    for (size_t i = 0; i < Y.size(); ++i) absY[i] = std::abs(Y[i]);
    S.Y_p9985_kN[k] = 1e-3 * en14363::percentile(absY, en14363::kPercentileHigh);
    S.Q_p9985_kN[k] = 1e-3 * en14363::percentile(Q, en14363::kPercentileHigh);
    S.Q_p015_kN[k] = 1e-3 * en14363::percentile(Q, en14363::kPercentileLow);
    S.dQ_Q = std::max(S.dQ_Q, (Q0 - 1e3 * S.Q_p015_kN[k]) / Q0);
    S.YQ_2m[k] = en14363::yq_2m(Y, Q, s);
    for (size_t i = 0; i < Y.size(); ++i)
      if (Q[i] > 0) S.YQ_max[k] = std::max(S.YQ_max[k], Y[i] / Q[i]);
    const auto Tg = sec(std::string("Tgamma_") + kWheels[k]);
    double sum = 0;
    for (double v : Tg) sum += v, S.Tgamma_max_N[k] = std::max(S.Tgamma_max_N[k], v);
    S.Tgamma_mean_N[k] = Tg.empty() ? 0.0 : sum / static_cast<double>(Tg.size());
    const auto L = sec(std::string("lift_") + kWheels[k]);
    size_t lifted = 0;  // this wheel's lifted samples
    for (size_t i = 0; i < L.size();) {  // each lift: where it began and ended, how long
      if (L[i] != 1.0) {
        ++i;
        continue;
      }
      size_t j = i;
      while (j + 1 < L.size() && L[j + 1] == 1.0) ++j;
      S.lifts.push_back({kWheels[k], s[i], s[j], ts[i], (static_cast<double>(j - i) + 1) / rate});
      lifted += j - i + 1;
      i = j + 1;
    }
    const double lifted_s = static_cast<double>(lifted) / rate;
    if (lifted_s > 0) S.wheel_lift_wheels += (S.wheel_lift_wheels.empty() ? "" : " ") + std::string(kWheels[k]);
    S.wheel_lift_s = std::max(S.wheel_lift_s, lifted_s);
    if (S.YQ_2m[k] > S.YQ_2m_max || S.YQ_2m_wheel.empty()) S.YQ_2m_max = S.YQ_2m[k], S.YQ_2m_wheel = kWheels[k];
  }
}

// The stability band about the leading wheelset's frequency f0 +- kBandHalfWidth (any band when
// there is no motion: it gives a zero RMS), below the rate's Nyquist margin.
void set_stability_band(RunSummary& S, double rate) {
  const double f0 = S.frequency_hz > 0 ? S.frequency_hz : 2.0;
  S.band_lo_hz = std::max(f0 - en14363::kBandHalfWidth, en14363::kBandLowest);
  S.band_hi_hz = std::min(f0 + en14363::kBandHalfWidth, 0.45 * rate);
}

// The wheelsets' track shift forces: (sum Y)_2m and the band-passed 100 m sliding RMS.
void assess_track_shift(const Section& sec, const std::vector<double>& s, double rate, double axle_load, RunSummary& S) {
  set_stability_band(S, rate);
  for (int w = 1; w <= 2; ++w) {
    const auto H = sec("sumY_" + std::to_string(w));
    const auto m = en14363::sliding_mean(en14363::standard_low_pass(H, rate), s);
    if (!m.empty())
      S.sumY_2m_kN = std::max({S.sumY_2m_kN, 1e-3 * std::abs(en14363::percentile(m, en14363::kPercentileLow)),
                               1e-3 * std::abs(en14363::percentile(m, en14363::kPercentileHigh))});
    S.sumY_rms_max_kN = std::max(S.sumY_rms_max_kN,
                                 1e-3 * en14363::sliding_rms_max(en14363::band_pass(H, rate, S.band_lo_hz, S.band_hi_hz), s));
  }
  S.sumY_2m_limit_kN = 0.85 * (10.0 + axle_load * 1e-3 / 3.0);
  S.sumY_rms_limit_kN = 0.5 * S.sumY_2m_limit_kN;
}

// The carbody accelerations on the floor above each wheelset, band-passed 0.4 to 10 Hz (the whole
// run filtered, then the assessed section taken, so that the filter's start is not assessed).
void assess_carbody(const WagonTrace& tr, size_t i0, double rate, RunSummary& S) {
  const double hi = std::min(en14363::kAccelerationBand[1], 0.45 * rate);
  if (hi <= en14363::kAccelerationBand[0]) return;  // sampled too slowly to hold the band
  for (size_t w = 0; w < 2; ++w)
    for (int axis = 0; axis < 2; ++axis) {
      const auto x = tr.series(std::string(axis == 0 ? "acc_y_" : "acc_z_") + std::to_string(w + 1));
      const auto f = en14363::band_pass(x, rate, en14363::kAccelerationBand[0], hi);
      const std::vector<double> a(f.begin() + static_cast<long>(i0), f.end());
      const double peak = std::max(std::abs(en14363::percentile(a, en14363::kPercentileLow)),
                                   std::abs(en14363::percentile(a, en14363::kPercentileHigh)));
      double ss = 0;
      for (double v : a) ss += v * v;
      (axis == 0 ? S.acc_y_max : S.acc_z_max)[w] = peak;
      (axis == 0 ? S.acc_y_rms : S.acc_z_rms)[w] = std::sqrt(ss / static_cast<double>(a.size()));
    }
}

// v to the given resolution, printed by the project's rules (common/format.hpp).
std::string rounded(double v, double unit) {
  const double r = std::round(v / unit) * unit;
  return num::plain(r, std::max(1, static_cast<int>(std::ceil(std::log10(std::max(std::abs(r) / unit, 1.0) + 1)))));
}

// The one verdict, from the EN 14363 criteria.
void assess_verdict(RunSummary& S) {
  const bool rms = S.sumY_rms_max_kN <= S.sumY_rms_limit_kN, peak = S.sumY_2m_kN <= S.sumY_2m_limit_kN,
             ratio = S.YQ_2m_max <= kYQLimit;
  const bool lift = S.wheel_lift_s > 0;
  S.passed_without_sumY_2m = rms && ratio && !lift;
  S.passed = S.passed_without_sumY_2m && peak;
  // How near each is: the value in per cent of its limit.
  auto used = [](double v, double limit) { return " (" + percent_of_limit(v, limit) + ")"; };
  S.criteria = "(sum Y 100 m RMS " + rounded(S.sumY_rms_max_kN, 0.01) +
              (rms ? " <= " : " > ") + rounded(S.sumY_rms_limit_kN, 0.01) + " kN" + used(S.sumY_rms_max_kN, S.sumY_rms_limit_kN) +
              ", (sum Y)_2m " + rounded(S.sumY_2m_kN, 0.01) + (peak ? " <= " : " > ") + rounded(S.sumY_2m_limit_kN, 0.01) + " kN" +
              used(S.sumY_2m_kN, S.sumY_2m_limit_kN) + ", (Y/Q)_2m " + rounded(S.YQ_2m_max, 0.001) + (ratio ? " <= " : " > ") +
              format_double(kYQLimit) + used(S.YQ_2m_max, kYQLimit) + " at wheel " + S.YQ_2m_wheel + "; assessed from " +
              rounded(S.assessed_from_m, 0.1) + " m, after " + num::plain(S.settle_s) + " s" +
              (lift ? "; wheel lift " + rounded(S.wheel_lift_s, 0.01) + " s at " + S.wheel_lift_wheels : "") + ")";
  S.verdict = std::string("EN 14363: ") + (S.passed ? "passed " : "failed ") + S.criteria;
}

}  // namespace

double nadal_limit(double gamma, double mu) {
  const double tg = std::tan(gamma);
  return (tg - mu) / (1 + mu * tg);
}

double flange_contact_angle(const contact::ContactTable& T) {
  double gamma = 0;
  const auto n = static_cast<long>(std::lround(2 * T.y_max() / T.step()));
  for (long i = 0; i <= n; ++i) {
    const double y = std::min(-T.y_max() + static_cast<double>(i) * T.step(), T.y_max());
    contact::WheelsetContact c{};
    T.lookup(y, &c, nullptr);
    for (const contact::WheelContact* w : {&c.left, &c.right})
      for (const auto& p : w->p)
        if (p.share > 0) gamma = std::max(gamma, std::abs(p.delta));
  }
  return gamma;
}

DerailmentVerdict derailment_verdict(const WagonTrace& tr, double mu, double gamma) {
  if (!tr.derailment || tr.rows.empty()) throw std::logic_error("derailment_verdict: the run did not derail");
  const auto& d = *tr.derailment;
  const auto& row = tr.rows.back();
  DerailmentVerdict v;
  v.t = d.t, v.s = d.s, v.V_kmh = d.V * 3.6;
  for (const char* side : {"L", "R"}) {
    const std::string wheel = std::to_string(d.wheelset + 1) + side;
    const double yq = row[tr.column("YQ_" + wheel)];
    if (v.wheel.empty() || yq > v.YQ) v.wheel = wheel, v.YQ = yq;
  }
  v.gamma = gamma;
  v.limit = nadal_limit(v.gamma, mu);
  // The climb: the wheel's Y/Q over the last second (unloaded as it climbs, it peaks before the
  // wheelset reaches the table's edge).
  const size_t c_t = tr.column("t"), c_yq = tr.column("YQ_" + v.wheel);
  for (auto it = tr.rows.rbegin(); it != tr.rows.rend() && (*it)[c_t] >= d.t - 1.0; ++it)
    if ((*it)[c_yq] > v.YQ_peak) v.YQ_peak = (*it)[c_yq], v.t_peak = (*it)[c_t];
  v.text = "failed: derailment: wheelset " + std::to_string(d.wheelset + 1) + " reached the edge of the contact table (flange climbing) at t = " +
           num::with_unit(v.t, "s", 4) + ", s = " + num::with_unit(v.s, "m", 4) + ", V = " + num::with_unit(v.V_kmh, "km/h", 4) + "; wheel " +
           v.wheel + ": Y/Q = " + num::plain(v.YQ, 3) + " there, " + num::plain(v.YQ_peak, 3) + " at most over the last second (t = " +
           num::with_unit(v.t_peak, "s", 4) + "), against Nadal's limit " + num::plain(v.limit, 3) + " (flange contact angle " +
           num::with_unit(v.gamma * 180 / std::numbers::pi, "deg", 3) + ", mu = " + num::plain(mu, 3) + ")";
  return v;
}

std::string percent_of_limit(double v, double limit) { return num::plain(std::round(100 * v / limit)) + " %"; }

namespace {
size_t leading(const RunSummary& S) { return S.amplitude_mm[1] > S.amplitude_mm[0] ? 1 : 0; }

// The limit-cycle diagnostic from the wheelsets' amplitudes over the last two quarters, and
// whether the leading wheelset's motion settled.
void limit_cycle_diagnostic(double threshold, RunSummary& S) {
  const size_t lead = leading(S);
  const double A4 = S.amplitude_mm[lead], A3 = S.amplitude_q3_mm[lead];
  const bool big = A4 >= threshold * 1e3, sustained = A4 >= 0.8 * A3, periodic = S.frequency_hz > 0.3;
  S.hunting = big && sustained && periodic;
  // One message per reason, each with the numbers that decide it.
  if (S.hunting)
    S.diagnostic = "limit cycle: wheelset " + std::to_string(lead + 1) + " oscillates with " + rounded(A4, 0.01) + " mm at " +
                   rounded(S.frequency_hz, 0.01) + " Hz over the last quarter, not decaying";
  else if (!big)
    S.diagnostic = "no limit cycle: the wheelsets' lateral amplitude over the last quarter is " + rounded(A4, 0.001) + " mm, below " +
                   num::plain(threshold * 1e3) + " mm";
  else if (!sustained)
    S.diagnostic = "no limit cycle: the lateral motion decays (last quarter " + rounded(A4, 0.01) + " mm against " + rounded(A3, 0.01) +
                   " mm in the third)";
  else
    S.diagnostic = "no limit cycle: wheelset " + std::to_string(lead + 1) + " moves " + rounded(A4, 0.01) +
                   " mm over the last quarter without a dominant frequency in 0.3 to 10 Hz (a drift or a quasi-static offset, not an oscillation)";
  S.diagnostic += "; " + S.cycle.text;
}
}  // namespace

void diagnose_section(RunSummary& S, const WagonTrace& tr, double t0, double t1, double threshold) {
  const auto t_all = tr.series("t");
  const auto i0 = static_cast<size_t>(std::lower_bound(t_all.begin(), t_all.end(), t0) - t_all.begin());
  const auto i1 = static_cast<size_t>(std::upper_bound(t_all.begin(), t_all.end(), t1) - t_all.begin());
  if (i1 < i0 + 16) throw Error("run diagnostics: the section " + num::plain(t0, 4) + " to " + num::plain(t1, 4) + " s holds fewer than 16 samples");
  auto slice = [&](const std::vector<double>& x) { return std::vector<double>(x.begin() + static_cast<long>(i0), x.begin() + static_cast<long>(i1)); };
  const auto t = slice(t_all);
  const double rate = static_cast<double>(t.size() - 1) / (t.back() - t.front());
  const size_t n = t.size(), q2 = n / 2, q3 = n / 2 + n / 4;
  std::array<std::vector<double>, 2> u{slice(tr.series("ws_u_1")), slice(tr.series("ws_u_2"))};
  for (size_t w = 0; w < 2; ++w) S.amplitude_mm[w] = 1e3 * amplitude(u[w], q3, n), S.amplitude_q3_mm[w] = 1e3 * amplitude(u[w], q2, q3);
  const size_t lead = leading(S);
  S.frequency_hz = dominant_frequency({u[lead].begin() + static_cast<long>(q2), u[lead].end()}, rate, 0.3, 10.0);
  S.cycle = check_limit_cycle(t, u[lead], t.front());
  // The stability band about the section's own frequency, on sum Y filtered over the whole run.
  const double rate_all = static_cast<double>(t_all.size() - 1) / (t_all.back() - t_all.front());
  set_stability_band(S, rate_all);
  S.sumY_rms_max_kN = 0;
  const auto s = slice(tr.series("s"));
  for (int w = 1; w <= 2; ++w)
    S.sumY_rms_max_kN = std::max(S.sumY_rms_max_kN, 1e-3 * en14363::sliding_rms_max(slice(en14363::band_pass(tr.series("sumY_" + std::to_string(w)),
                                                                                                              rate_all, S.band_lo_hz, S.band_hi_hz)),
                                                                                   s));
  assess_verdict(S);
  limit_cycle_diagnostic(threshold, S);
}

RunSummary summarise(const WagonTrace& tr, double axle_load, double threshold, double settle_s) {
  if (tr.rows.size() < 8) throw Error("run summary: fewer than 8 samples");
  RunSummary S;
  const auto t = tr.series("t"), s_all = tr.series("s"), V = tr.series("V");
  const size_t n = t.size();
  const double rate = static_cast<double>(n - 1) / (t.back() - t.front());
  S.speed_kmh = V.back() * 3.6;
  S.duration_s = t.back() - t.front();
  S.distance_m = s_all.back() - s_all.front();
  if (!(settle_s >= 0) || S.duration_s - settle_s < kLeastAssessed)
    throw Error("run summary: the run of " + format_double(S.duration_s) + " s leaves less than " + format_double(kLeastAssessed) +
                " s to assess after the settling time of " + format_double(settle_s) + " s (lengthen the run or shorten the settling)");
  S.settle_s = settle_s;
  const size_t i0 = static_cast<size_t>(std::lower_bound(t.begin(), t.end(), t.front() + settle_s) - t.begin());
  const Section sec{tr, i0};
  const auto s = sec("s");
  S.assessed_from_m = s.front() - s_all.front(), S.assessed_m = s.back() - s.front();
  const size_t q2 = n / 2, q3 = n / 2 + n / 4, q4 = n;
  for (size_t w = 0; w < 2; ++w) {
    const auto u = tr.series("ws_u_" + std::to_string(w + 1));
    S.u_max_mm[w] = 1e3 * max_abs(sec("ws_u_" + std::to_string(w + 1)));
    S.amplitude_mm[w] = 1e3 * amplitude(u, q3, q4);
    S.amplitude_q3_mm[w] = 1e3 * amplitude(u, q2, q3);
  }
  {  // relative to the chord between the wheelsets' track centre lines (a curve's versine removed)
    auto b = sec("body_y");
    const auto y1 = sec("ws_y_1"), u1 = sec("ws_u_1"), y2 = sec("ws_y_2"), u2 = sec("ws_u_2");
    for (size_t i = 0; i < b.size(); ++i) b[i] -= 0.5 * ((y1[i] - u1[i]) + (y2[i] - u2[i]));
    S.body_y_max_mm = 1e3 * max_abs(b);
  }
  S.body_roll_max_mrad = 1e3 * max_abs(sec("roll"));
  S.body_yaw_max_mrad = 1e3 * max_abs(sec("yaw"));
  const auto u1 = tr.series("ws_u_1");
  S.frequency_hz = dominant_frequency({u1.begin() + static_cast<long>(std::max(q2, i0)), u1.end()}, rate, 0.3, 10.0);
  S.cycle = settling(tr, t.front() + settle_s);
  assess_wheels(sec, s, rate, axle_load, S);
  assess_track_shift(sec, s, rate, axle_load, S);
  assess_carbody(tr, i0, rate, S);
  assess_verdict(S);
  limit_cycle_diagnostic(threshold, S);
  S.steps = tr.steps, S.events = tr.events;
  S.cvode = tr.cvode, S.stick_slip_events = tr.stick_slip_events, S.stop_events = tr.stop_events;
  return S;
}

namespace {
double kmh(double v) { return v / 3.6; }

// b continued from a's end (its first row repeats a's last state) appended to a, its time running on.
void append(WagonTrace& a, WagonTrace&& b) {
  const double t_end = a.rows.back()[0];
  for (size_t i = 1; i < b.rows.size(); ++i) {
    b.rows[i][0] += t_end;
    a.rows.push_back(std::move(b.rows[i]));
  }
  a.steps += b.steps, a.events += b.events, a.cvode += b.cvode;
  a.stick_slip_events += b.stick_slip_events, a.stop_events += b.stop_events;
  a.y_end = std::move(b.y_end), a.suspension_end = std::move(b.suspension_end), a.s_end = b.s_end;
  if (b.derailment) {
    a.derailment = b.derailment;
    a.derailment->t += t_end;
  }
}

}  // namespace

LimitCycleCheck settling(const WagonTrace& tr, double t_from) {
  const auto t = tr.series("t"), u1 = tr.series("ws_u_1"), u2 = tr.series("ws_u_2");
  const size_t n = t.size(), q3 = n / 2 + n / 4;
  const bool second = amplitude(u2, q3, n) > amplitude(u1, q3, n);
  return check_limit_cycle(t, second ? u2 : u1, t_from);
}

WagonTrace run_until_settled(const FreightWagon& w, const RunSettings& rs, double max_s, double step_s, double settle_s) {
  if (!(step_s > 0) || !(max_s >= rs.duration)) throw Error("run until settled: expected a step > 0 s and a longest run >= the run's duration");
  WagonTrace tr = w.run(rs);
  while (!tr.derailment && !settling(tr, tr.rows.front()[0] + settle_s).settled && tr.rows.back()[0] + 1e-9 < max_s) {
    RunSettings next = rs;
    next.duration = std::min(step_s, max_s - tr.rows.back()[0]);
    next.continue_from = &tr;
    append(tr, w.run(next));
  }
  return tr;
}

RunSettings at_speed(const RunSettings& base, double V_kmh, double duration, double y0, double rate) {
  RunSettings r = base;
  r.speed = SpeedProfile::constant(kmh(V_kmh));
  r.duration = duration;
  r.rate = rate;
  r.y0 = {y0, 0.0};
  r.progress = {};
  r.continue_from = nullptr;
  return r;
}

namespace {

// A speed step run: its trace and the leading wheelset's settling.
struct StepRun {
  WagonTrace tr;
  LimitCycleCheck cycle;
  double amplitude = 0;  // m, over the last settling window (fixed steps: the last third)
  double duration = 0;   // s, simulated
};

StepRun step_run(const FreightWagon& w, const RunSettings& r, const CriticalSpeedSettings& c) {
  StepRun S;
  S.tr = c.step_max_s > c.step_duration_s ? run_until_settled(w, r, c.step_max_s, 5.0, 0.0) : w.run(r);
  const auto t = S.tr.series("t"), u = S.tr.series("ws_u_1");
  S.cycle = settling(S.tr, t.front());
  S.duration = t.back() - t.front();
  // The diagram's amplitude is wheelset 1's: over the last settling window, or the last third of a fixed step.
  const double from = c.step_max_s > c.step_duration_s ? t.back() - kCycleWindow : t[u.size() - u.size() / 3];
  S.amplitude = amplitude(u, static_cast<size_t>(std::lower_bound(t.begin(), t.end(), from) - t.begin()), u.size());
  return S;
}

std::vector<double> speeds_between(double from, double to, double step) {
  std::vector<double> v;
  for (double V = from; V >= to - 1e-9; V -= step) v.push_back(V);
  return v;
}

// 1. The speed ramp: hunting from a large disturbance at `from`, then slowly down to `to`; the
// ramp's critical speed is that of the last hunting sample before a quiet one.
void speed_ramp(const FreightWagon& w, const RunSettings& base, const CriticalSpeedSettings& c, CriticalSpeedResult& R,
                const std::function<void(const std::string&)>& say) {
  RunSettings r = at_speed(base, c.from_kmh, 0.0, c.disturbance, c.rate);
  r.speed = {kmh(c.from_kmh), kmh(c.to_kmh), c.settle_s, kmh(c.decel_kmh_s)};
  r.duration = c.settle_s + (c.from_kmh - c.to_kmh) / c.decel_kmh_s;
  say("speed ramp " + format_double(c.from_kmh) + " -> " + format_double(c.to_kmh) + " km/h over " + format_double(r.duration) + " s ...");
  const WagonTrace tr = w.run(r);
  const auto t = tr.series("t"), V = tr.series("V"), u = tr.series("ws_u_1");
  const auto win = static_cast<size_t>(2.0 * c.rate);
  for (size_t i = win; i < t.size(); i += static_cast<size_t>(c.rate / 2))
    R.ramp.push_back({t[i], V[i] * 3.6, 1e3 * amplitude(u, i - win, i + 1)});
  double last_hunting_V = -1;
  bool died = false;  // a quiet sample after the last hunting one
  for (const auto& p : R.ramp) {
    const bool hunting = p.amplitude_mm >= c.threshold * 1e3;
    if (p.t <= c.settle_s + 1e-9) R.ramp_hunting_at_start = hunting;
    else if (hunting) last_hunting_V = p.speed_kmh, died = false;
    else died = true;
  }
  if (R.ramp_hunting_at_start && last_hunting_V > 0 && died) R.ramp_critical_kmh = last_hunting_V;
  say("speed ramp done");
}

// A step of the branch from above as a point of the diagram: amplitude and frequency of the
// leading wheelset, the sliding RMS of its track shift force, over the step's last third.
BifurcationPoint from_above_point(const StepRun& run, double V_kmh, const CriticalSpeedSettings& c) {
  BifurcationPoint b{};
  const WagonTrace& tr = run.tr;
  b.speed_kmh = V_kmh;
  b.amplitude_from_above_mm = 1e3 * run.amplitude;
  auto last_third = [&tr](const char* column) {
    const auto v = tr.series(column);
    return std::vector<double>(v.begin() + static_cast<long>(v.size() - v.size() / 3), v.end());
  };
  b.frequency_hz = dominant_frequency(last_third("ws_u_1"), c.rate, 0.3, 10.0);
  b.sumY_rms_kN = 1e-3 * en14363::sliding_rms_max(last_third("sumY_1"), last_third("s"), 100.0);
  b.hunting_from_above = b.amplitude_from_above_mm >= c.threshold * 1e3;
  b.settled_from_above = run.cycle.settled, b.settling_from_above = run.cycle.text;
  b.duration_from_above_s = run.duration;
  return b;
}
}  // namespace

CriticalSpeedResult critical_speed(const FreightWagon& w, const RunSettings& base, const CriticalSpeedSettings& c,
                                   const std::function<void(const std::string&)>& progress) {
  if (!(c.from_kmh > c.to_kmh && c.to_kmh > 0 && c.step_kmh > 0 && c.decel_kmh_s > 0))
    throw Error("critical speed: need from > to > 0 km/h, a step > 0 and a deceleration > 0");
  auto say = [&](const std::string& m) {
    if (progress) progress(m);
  };
  CriticalSpeedResult R;
  speed_ramp(w, base, c, R, say);
  if (!c.run_steps) {
    R.verdict = R.ramp_critical_kmh ? "the ramp's hunting dies out at " + format_double(*R.ramp_critical_kmh) + " km/h"
                                    : (R.ramp_hunting_at_start ? "hunting persists down to " + format_double(c.to_kmh) + " km/h on the ramp"
                                                               : "no hunting at " + format_double(c.from_kmh) + " km/h on the ramp");
    return R;
  }
  // 2. Speed steps: the branch from above continues each step from the end of the one above;
  // the branch from a small disturbance starts afresh at every speed (independent: threaded).
  const auto speeds = speeds_between(c.from_kmh, c.to_kmh, c.step_kmh);
  R.steps.resize(speeds.size());
  std::vector<StepRun> small(speeds.size());
  std::vector<std::string> errors(speeds.size());
  auto small_runs = [&](size_t first, size_t stride) {
    for (size_t i = first; i < speeds.size(); i += stride) {
      try {
        small[i] = step_run(w, at_speed(base, speeds[i], c.step_duration_s, c.small_disturbance, c.rate), c);
        small[i].tr = {};  // only its numbers are kept
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  const auto n_threads = static_cast<size_t>(std::max(c.threads, 1));
  std::vector<std::thread> pool;
  for (size_t k = 1; k < n_threads; ++k) pool.emplace_back(small_runs, k, n_threads);
  WagonTrace prev;
  std::string above_error;
  for (size_t i = 0; i < speeds.size(); ++i) {
    RunSettings r = at_speed(base, speeds[i], c.step_duration_s, c.disturbance, c.rate);
    if (i > 0) r.continue_from = &prev;
    try {
      StepRun run = step_run(w, r, c);
      const BifurcationPoint& b = R.steps[i] = from_above_point(run, speeds[i], c);
      prev = std::move(run.tr);
      say("step " + format_double(speeds[i]) + " km/h: amplitude " + format_double(std::round(b.amplitude_from_above_mm * 100) / 100) +
          " mm after " + format_double(std::round(b.duration_from_above_s)) + " s (branch from above" +
          (b.settled_from_above ? ", settled)" : ", NOT settled)"));
    } catch (const std::exception& e) {
      above_error = "step " + format_double(speeds[i]) + " km/h: " + e.what();
      break;
    }
  }
  small_runs(0, n_threads);
  for (auto& t : pool) t.join();
  if (!above_error.empty()) throw NumericalError("critical speed: " + above_error);
  for (size_t i = 0; i < speeds.size(); ++i) {
    if (!errors[i].empty()) throw NumericalError("critical speed: " + format_double(speeds[i]) + " km/h from a small disturbance: " + errors[i]);
    R.steps[i].amplitude_from_small_mm = 1e3 * small[i].amplitude;
    R.steps[i].hunting_from_small = small[i].amplitude >= c.threshold;
    R.steps[i].settled_from_small = small[i].cycle.settled, R.steps[i].settling_from_small = small[i].cycle.text;
    R.steps[i].duration_from_small_s = small[i].duration;
  }
  bracket_steps(R, c);
  return R;
}

void bracket_steps(CriticalSpeedResult& R, const CriticalSpeedSettings& c) {
  R.bracket_kmh.reset();
  R.non_monotone.clear();
  for (size_t i = 1; i < R.steps.size(); ++i)
    if (R.steps[i - 1].hunting_from_above && !R.steps[i].hunting_from_above) {
      R.bracket_kmh = std::array<double, 2>{R.steps[i].speed_kmh, R.steps[i - 1].speed_kmh};
      break;
    }
  // Going down in speed the branch from above may grow (towards a flange-limited maximum), but
  // once it has shrunk it should keep shrinking to its end and, once dead, stay dead: a dip and a
  // rise again means two branches or unsettled steps, and the bracket alone misleads.
  // The growth is measured from the smallest amplitude since the branch first shrank, so that a
  // rise over several steps (each under the factor) is seen too.
  const BifurcationPoint* low = nullptr;  // the smallest step since the branch shrank; null until it has
  for (size_t i = 1; i < R.steps.size(); ++i) {
    const auto &hi = R.steps[i - 1], &lo = R.steps[i];
    const bool revives = lo.hunting_from_above && !hi.hunting_from_above;
    const bool grows = low && lo.amplitude_from_above_mm > kNonMonotoneGrowth * low->amplitude_from_above_mm &&
                       lo.amplitude_from_above_mm >= c.threshold * 1e3;  // a rise to a hunting amplitude
    const BifurcationPoint& from = revives ? hi : (low ? *low : hi);
    if (revives || grows)
      R.non_monotone.push_back(num::plain(from.amplitude_from_above_mm, 3) + " mm at " + num::plain(from.speed_kmh) + " km/h -> " +
                               num::plain(lo.amplitude_from_above_mm, 3) + " mm at " + num::with_unit(lo.speed_kmh, "km/h") +
                               (revives ? " (hunting again)" : ""));
    if (!low && kNonMonotoneGrowth * lo.amplitude_from_above_mm < hi.amplitude_from_above_mm) low = &lo;
    else if (low && (grows || lo.amplitude_from_above_mm < low->amplitude_from_above_mm)) low = &lo;  // flag each rise once
  }
  if (R.steps.empty() || !R.steps[0].hunting_from_above)
    R.verdict = "no hunting at " + format_double(c.from_kmh) + " km/h from a " + format_double(c.disturbance * 1e3) +
                " mm disturbance: the critical speed is above the range";
  else if (!R.bracket_kmh)
    R.verdict = "hunting persists down to " + format_double(c.to_kmh) + " km/h: the critical speed is below the range";
  else
    R.verdict = "the hunting branch dies out between " + format_double((*R.bracket_kmh)[0]) + " and " +
                format_double((*R.bracket_kmh)[1]) + " km/h";
  // A step that did not settle within step_max_s is named: its amplitude is still moving.
  std::vector<std::string> unsettled;
  for (const auto& b : R.steps)
    if (!b.settled_from_above) unsettled.push_back(num::with_unit(b.speed_kmh, "km/h"));
  if (!unsettled.empty()) {
    R.verdict += "; the branch from above did not settle within " + num::with_unit(c.step_max_s, "s") + " at ";
    for (size_t k = 0; k < unsettled.size(); ++k) R.verdict += (k ? ", " : "") + unsettled[k];
  }
  if (!R.non_monotone.empty()) {
    R.verdict += "; the diagram is not monotone (";
    for (size_t k = 0; k < R.non_monotone.size(); ++k) R.verdict += (k ? "; " : "") + R.non_monotone[k];
    R.verdict += "): read the diagram, not the bracket";
  }
}

}  // namespace uicfit::wagon
