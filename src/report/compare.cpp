#include "report/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/decay_features.hpp"
#include "fit/signal.hpp"

namespace uicfit::report {

int allowed_outside(int M, double p, double alpha) {
  // P(X > k) = 1 - sum_{j <= k} C(M, j) p^j (1 - p)^(M - j)
  double cdf = 0, term = std::pow(1 - p, M);
  for (int k = 0; k <= M; ++k) {
    cdf += term;
    if (1 - cdf <= alpha) return k;
    term *= static_cast<double>(M - k) / static_cast<double>(k + 1) * p / (1 - p);
  }
  return M;
}

namespace {

using Values = std::vector<std::optional<double>>;

struct MetricDef {
  std::string name, unit;
};

std::optional<double> opt_if(bool ok, double v) { return ok ? std::optional<double>(v) : std::nullopt; }

const std::vector<MetricDef>& loop_defs() {
  static const std::vector<MetricDef> d = {{"dissipated energy (all cycles)", "J"}, {"peak force", "N"},
                                           {"stick stiffness", "N/m"},             {"slip stiffness", "N/m"},
                                           {"breakout force", "N"},                {"equivalent viscous damping", "N s/m"}};
  return d;
}

void append_loop(const LoopMetrics& L, Values& v) {
  const bool any = !L.cycles.empty();
  v.push_back(opt_if(any, L.energy));
  v.push_back(opt_if(any, L.peak_force));
  v.push_back(L.stick_stiffness), v.push_back(L.slip_stiffness), v.push_back(L.breakout_force), v.push_back(L.c_eq);
}

// The index of the sample nearest a time (t sorted).
size_t sample_at(std::span<const double> t, double when) {
  const auto it = std::lower_bound(t.begin(), t.end(), when);
  if (it == t.end()) return t.size() - 1;
  const size_t i = static_cast<size_t>(it - t.begin());
  return i > 0 && when - t[i - 1] < t[i] - when ? i - 1 : i;
}

// A metric that a record may not show: its value where it is defined.
template <class F>
std::optional<double> when(bool defined, F value) {
  return defined ? std::optional<double>(value()) : std::nullopt;
}

// The first cycle's peak force: max |F| from the release to the end of the second half cycle.
std::optional<double> first_cycle_peak(const fit::FitSeries& s, const fit::DecayFeatures& f, std::span<const double> F) {
  return when(f.half.size() >= 2, [&] {
    double peak = 0;
    for (size_t i = s.release_index, e = sample_at(s.t, f.half[1].t1); i <= e && i < F.size(); ++i) peak = std::max(peak, std::abs(F[i]));
    return peak;
  });
}

// Stored energy of the element at rest (v = 0): E = k x^2 / 2 + f^2 / (2 k1), f = F - k x the
// branch force (J); x in element coordinates, F the restoring force there.
double stored_energy(const LinkParams<double>& L, double x, double F) {
  const double f = F - L.k * x;
  return 0.5 * L.k * x * x + 0.5 * f * f / L.k1;
}

// The measured pipeline of a free decay: a displacement record in sensor coordinates goes to
// element coordinates (fitted offset and drift), to F = -m a through the fit's differentiator
// (held and released parts apart), to the whole-decay metrics, the loop metrics of the stick
// cycles and the displacement features.
//
// Whole-decay metrics (docs/loops.md):
//   energy dissipated in slipping half cycle j:  W_j = k (x_{j-1}^2 - x_j^2) / 2, x_j the
//     turning points in element coordinates. A slipping half cycle ends when the slider stops
//     (v = 0, f = +-T0), and the pulled-out release has f = +-T0 too, so the stored energy
//     k x^2 / 2 + T0^2 / (2 k1) at both ends differs by the k x^2 / 2 terms only: W_j is exact
//     for the element (slider and damper together) with k the fitted slip stiffness;
//   energy dissipated from the release to the end of slipping: the sum of the W_j;
//   first cycle's peak force: max |F| from the release to the end of the second half cycle;
//   stick stiffness (final oscillation): m (omega^2 + delta^2) of the final stick oscillation
//     x = centre + e^{-delta t} (a cos omega t + b sin omega t), which is k + k1;
//   slip stiffness and breakout force (first swing): the line F = k_s x + b over 40-90 % of the
//     travel from the release to the first turning point (the slider slipping), k_s and
//     |b| = T0 + c |v| there.
struct DecayPipeline {
  const fit::FitSeries& s;
  size_t first = 0;   // first released sample
  double hyst = 0;    // m, cycle detection
  size_t n_amp = 0;   // half-cycle amplitudes judged
  size_t n_energy = 0;  // slipping half cycles whose energy is judged
  double t_ref = 0;   // s, where the final oscillation's centre and amplitude are read

  std::vector<MetricDef> defs() const {
    std::vector<MetricDef> d = {{"energy dissipated, release to the end of slipping", "J"}};
    for (size_t i = 0; i < n_energy; ++i) d.push_back({"energy dissipated, slipping half cycle " + std::to_string(i + 1), "J"});
    for (const MetricDef& m : std::vector<MetricDef>{{"first cycle's peak force", "N"},
                                                     {"stick stiffness (final oscillation)", "N/m"},
                                                     {"slip stiffness (first swing)", "N/m"},
                                                     {"breakout force (first swing, T0 + c |v|)", "N"},
                                                     {"dissipated energy, stick cycles (loop areas)", "J"},
                                                     {"equivalent viscous damping, stick cycles", "N s/m"}})
      d.push_back(m);
    for (size_t i = 0; i < n_amp; ++i) d.push_back({"half-cycle " + std::to_string(i + 1) + " amplitude", "m"});
    for (const MetricDef& m : std::vector<MetricDef>{{"drop over the first slipping half cycle", "m"},
                                                     {"slip frequency", "Hz"},
                                                     {"stick frequency", "Hz"},
                                                     {"time of last slip (after release)", "s"},
                                                     {"amplitude of last slip", "m"},
                                                     {"final oscillation centre", "m"},
                                                     {"final oscillation amplitude", "m"}})
      d.push_back(m);
    return d;
  }

  // Sensor to element coordinates: the fitted offset and drift removed.
  std::vector<double> element(std::span<const double> x) const {
    std::vector<double> xe(x.size());
    for (size_t i = 0; i < x.size(); ++i) xe[i] = x[i] - s.offset - s.drift * (s.t[i] - s.release_time);
    return xe;
  }

  // Displacement features of a record in element coordinates; none when the final
  // oscillation's fit fails.
  std::optional<fit::DecayFeatures> features(std::span<const double> xe, const fit::DecayFeatures* guess) const {
    try {
      return fit::decay_features(s.t, xe, s.release_time, s.noise_sigma, guess);
    } catch (const Error&) {
      return std::nullopt;
    }
  }

  std::vector<double> restoring_force(std::span<const double> x) const {
    const auto a = fit::savitzky_golay_split(x, s.release_index, s.sg_half, s.sg_order, 2, s.step);
    std::vector<double> F(a.size());
    for (size_t i = 0; i < a.size(); ++i) F[i] = -s.mass * a[i];
    return F;
  }

  // The whole-decay rows (defs' first block) of one record.
  void whole_decay(const fit::DecayFeatures& f, std::span<const double> xe, std::span<const double> F, Values& v) const {
    const double k = s.link.k;
    const size_t ns = f.slipping;
    v.push_back(when(ns >= 1, [&] { return 0.5 * k * (sq(f.half[0].x0) - sq(f.half[ns - 1].x1)); }));
    for (size_t j = 0; j < n_energy; ++j) v.push_back(when(j < ns, [&] { return 0.5 * k * (sq(f.half[j].x0) - sq(f.half[j].x1)); }));
    v.push_back(first_cycle_peak(s, f, F));
    v.push_back(when(f.has_final && f.final.oscillates, [&] { return s.mass * (sq(f.final.omega) + sq(f.final.decay)); }));
    std::optional<Line> swing;
    if (ns >= 1) swing = line_in(xe, F, s.release_index, sample_at(s.t, f.half[0].t1), 0.40, 0.90);
    v.push_back(swing ? std::optional<double>(swing->slope) : std::nullopt);
    v.push_back(swing ? std::optional<double>(std::abs(swing->intercept)) : std::nullopt);
  }

  // The metrics of one record (sensor coordinates); its -m a, loop metrics and displacement
  // features go to the outputs given.
  Values run(std::span<const double> x, const fit::DecayFeatures* guess, std::vector<double>* F_out, LoopMetrics* L_out,
             fit::DecayFeatures* features_out = nullptr) const {
    const std::vector<double> xe = element(x);
    std::vector<double> F = restoring_force(x);
    const std::span<const double> t(s.t);
    const LoopMetrics L = loop_metrics(t.subspan(first), std::span<const double>(xe).subspan(first),
                                       std::span<const double>(F).subspan(first), hyst);
    // The final oscillation may fail to fit: its metrics are then missing.
    const fit::DecayFeatures f = features(xe, guess).value_or(fit::DecayFeatures{});
    Values v;
    whole_decay(f, xe, F, v);
    v.push_back(opt_if(!L.cycles.empty(), L.energy));
    v.push_back(L.c_eq);
    for (size_t i = 0; i < n_amp; ++i) v.push_back(when(i < f.half.size(), [&] { return f.half[i].amplitude(); }));
    const size_t ns = f.slipping;
    double slip_time = 0;
    for (size_t i = 0; i < ns; ++i) slip_time += f.half[i].duration();
    // The Coulomb drop between the first two half cycles: defined whatever the count of
    // slipping half cycles, which noise can move by one at the end of slipping.
    v.push_back(when(ns >= 2, [&] { return f.half[0].amplitude() - f.half[1].amplitude(); }));
    v.push_back(when(ns >= 1, [&] { return static_cast<double>(ns) / (2 * slip_time); }));
    v.push_back(when(f.has_final && f.final.oscillates, [&] { return f.final.omega / (2 * std::numbers::pi); }));
    v.push_back(when(ns >= 1, [&] { return f.half[ns - 1].t1 - s.release_time; }));
    v.push_back(when(ns >= 1, [&] { return f.half[ns - 1].amplitude(); }));
    // Centre and amplitude at one time for all records (where the fitted trajectory's final
    // oscillation starts), not where each record's own fit starts.
    const double dt = f.has_final ? t_ref - f.final.t_start : 0.0;
    v.push_back(when(f.has_final, [&] { return f.final.centre + f.final.slope * dt; }));
    v.push_back(when(f.has_final && f.final.oscillates, [&] { return f.final.amplitude() * std::exp(-f.final.decay * dt); }));
    if (F_out) *F_out = std::move(F);
    if (L_out) *L_out = L;
    if (features_out) *features_out = f;
    return v;
  }

  static double sq(double a) { return a * a; }
};

// With a force channel: the energy dissipated from the release to the end of slipping from the
// recorded force at the turning points (E = k x^2 / 2 + (F - k x)^2 / (2 k1), fitted k and k1),
// against the same from the fitted element's own force; and the first cycle's peak of the channel
// against the fitted element's. Compared, not judged: the noise bands are the displacement's.
void force_channel_rows(const fit::FitSeries& s, const fit::DecayFeatures& fm, const fit::DecayFeatures& ff, std::vector<MetricRow>& rows) {
  if (s.F_channel.empty()) return;
  auto energy = [&](const fit::DecayFeatures& f, std::span<const double> xe, std::span<const double> F) {
    return when(f.slipping >= 1, [&] {
      const size_t a = sample_at(s.t, f.half[0].t0 + 0.5 * s.step), b = sample_at(s.t, f.half[f.slipping - 1].t1);
      return stored_energy(s.link, xe[a], F[a]) - stored_energy(s.link, xe[b], F[b]);
    });
  };
  auto row = [&](const char* name, const char* unit, std::optional<double> measured, std::optional<double> fitted) {
    MetricRow r;
    r.name = name, r.unit = unit, r.measured = measured, r.fitted = fitted;
    r.note = "from the record's force channel; compared, not judged (the noise bands are the displacement's)";
    rows.push_back(std::move(r));
  };
  row("energy dissipated, release to the end of slipping (force channel)", "J", energy(fm, s.x_elem, s.F_channel),
      energy(ff, s.x_elem_fit, s.F_fit));
  row("first cycle's peak force (force channel)", "N", first_cycle_peak(s, fm, s.F_channel), first_cycle_peak(s, ff, s.F_fit));
}

double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double w = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - w) + v[i + 1] * w : v[i];
}

std::mt19937_64 realisation_rng(std::uint64_t seed, int r) {
  return std::mt19937_64(seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(r + 1));
}

// White Gaussian noise at the estimated level, then the recorder's grid.
std::vector<double> noisy(const std::vector<double>& clean, double white, double quantum, double origin,
                          std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, white);
  std::vector<double> y(clean.size());
  for (size_t i = 0; i < y.size(); ++i) {
    y[i] = clean[i] + n(rng);
    if (quantum > 0) y[i] = origin + quantum * std::round((y[i] - origin) / quantum);
  }
  return y;
}

// Band, verdict and note of every row from the realisations' values.
void judge(std::vector<MetricRow>& rows, const std::vector<Values>& real, TestComparison& c) {
  const size_t R = real.size();
  for (size_t j = 0; j < rows.size(); ++j) {
    MetricRow& row = rows[j];
    std::vector<double> v;
    for (const auto& rv : real)
      if (rv[j]) v.push_back(*rv[j]);
    if (v.size() < 0.9 * static_cast<double>(R)) {
      row.note = "shows in only " + std::to_string(v.size()) + " of " + std::to_string(R) + " noise realisations: not judged";
      continue;
    }
    row.lo = quantile(v, 0.025), row.median = quantile(v, 0.5), row.hi = quantile(v, 0.975);
    if (row.scale <= 0) row.scale = std::abs(row.fitted ? *row.fitted : *row.median);
    if (*row.hi - *row.lo > row.scale) {
      row.note = "band wider than the value itself: noise alone decides this metric, not judged";
      continue;
    }
    row.informative = true;
    ++c.judged;
    if (!row.measured) {
      row.within = false;
      row.note = "not found in the measured record";
    } else {
      row.within = *row.measured >= *row.lo && *row.measured <= *row.hi;
      const double m = *row.measured, md = *row.median;
      row.far = m < md - 2 * (md - *row.lo) || m > md + 2 * (*row.hi - md);
    }
    if (!*row.within) ++c.outside;
    c.any_far = c.any_far || row.far;
  }
  c.allowed = allowed_outside(c.judged);
  c.consistent = c.outside <= c.allowed && !c.any_far;
}

void envelope(const std::vector<std::vector<double>>& F, size_t first, TestComparison& c) {
  if (F.empty()) return;
  const size_t N = F.front().size();
  std::vector<double> col(F.size());
  for (size_t i = first; i < N; ++i) {
    for (size_t r = 0; r < F.size(); ++r) col[r] = F[r][i];
    c.env_lo.push_back(quantile(col, 0.025)), c.env_hi.push_back(quantile(col, 0.975));
  }
}

std::string noise_note(const fit::FitSeries& s, const BandOptions& o, const std::string& unit) {
  char b[300];
  const double k = unit == "m" ? 1e6 : 1.0;
  const char* u = unit == "m" ? "um" : "N";
  std::snprintf(b, sizeof b, "%d noise realisations (seed %llu): white noise %.4g %s%s", o.realisations,
                static_cast<unsigned long long>(o.seed), s.noise_white * k, u, s.quantum > 0 ? ", then the recorder step " : "");
  std::string n = b;
  if (s.quantum > 0) {
    std::snprintf(b, sizeof b, "%.4g %s", s.quantum * k, u);
    n += b;
  }
  return n + (s.draw_trajectory ? " on fitted trajectories with the link parameters drawn from the fit's covariance"
                                 : " on the fitted trajectory") +
         ", through the measured pipeline";
}

}  // namespace

TestComparison compare_test(const fit::FitSeries& s, const BandOptions& opt) {
  TestComparison c;
  c.test = s.test;
  c.force_note = s.note;
  c.realisations = opt.realisations;
  std::vector<MetricDef> defs;
  Values measured, fitted;
  std::vector<Values> real;
  std::vector<std::vector<double>> Fr;
  const int keep_F = std::min(opt.realisations, 100);
  size_t env_first = 0;
  fit::DecayFeatures fm_features, ff_features;  // decay: of the measured record and the fitted trajectory
  c.decay = s.kind == "decay";
  if (c.decay) {
    DecayPipeline P{s};
    // Only the released part: the held segment is no loop.
    while (P.first < s.t.size() && s.v_fit[P.first] == 0 && P.first + 1 < s.t.size()) ++P.first;
    P.first = P.first > 0 ? P.first - 1 : 0;
    P.hyst = std::max(10 * s.noise_sigma, 1e-6);  // well above the noise, well below the motion
    // The fitted trajectory's features fix what is judged (how many half-cycle amplitudes) and
    // where the final oscillation is read; they also start every other record's search.
    const fit::DecayFeatures ff = P.features(P.element(s.x_fit), nullptr).value_or(fit::DecayFeatures{});
    P.t_ref = ff.has_final ? ff.final.t_start : s.release_time;
    while (P.n_amp < std::min<size_t>(ff.half.size(), 8) && ff.half[P.n_amp].amplitude() >= 20 * s.noise_sigma) ++P.n_amp;
    P.n_energy = std::min<size_t>(ff.slipping, 4);
    fitted = P.run(s.x_fit, nullptr, nullptr, &c.fitted);
    measured = P.run(s.x_meas, &ff, nullptr, &c.measured, &fm_features);
    defs = P.defs();
    for (int r = 0; r < opt.realisations; ++r) {
      std::vector<double> F;
      auto rng = realisation_rng(opt.seed, r);
      const std::vector<double> clean = s.draw_trajectory ? s.draw_trajectory(rng) : s.x_fit;
      real.push_back(P.run(noisy(clean, s.noise_white, s.quantum, s.x_meas.front(), rng), &ff, r < keep_F ? &F : nullptr, nullptr));
      if (r < keep_F) Fr.push_back(std::move(F));
    }
    c.rows.resize(defs.size());
    // Positions are judged against the release amplitude, not against their own value (a
    // centre may sit at zero).
    const double release_amp = ff.half.empty() ? 0.0 : ff.half.front().amplitude();
    for (size_t j = 0; j < defs.size(); ++j)
      if (defs[j].name == "final oscillation centre") c.rows[j].scale = release_amp;
    env_first = P.first;
    c.env_x.assign(s.x_elem_fit.begin() + static_cast<long>(P.first), s.x_elem_fit.end());
    c.force_note += "; the fitted loop's metrics use -m a of the fitted trajectory through the same differentiator";
    ff_features = ff;
  } else {
    defs = loop_defs();
    c.measured = loop_metrics(s.t, s.x_elem, s.F_meas, 1e-4);
    c.fitted = loop_metrics(s.t, s.x_elem_fit, s.F_fit, 1e-4);
    append_loop(c.measured, measured), append_loop(c.fitted, fitted);
    for (int r = 0; r < opt.realisations; ++r) {
      auto rng = realisation_rng(opt.seed, r);
      auto F = noisy(s.F_fit, s.noise_white, s.quantum, s.F_meas.front(), rng);
      Values v;
      append_loop(loop_metrics(s.t, s.x_elem, F, 1e-4), v);
      real.push_back(v);
      if (r < keep_F) Fr.push_back(std::move(F));
    }
    c.rows.resize(defs.size());
    c.env_x = s.x_elem;
  }
  for (size_t j = 0; j < defs.size(); ++j) {
    c.rows[j].name = defs[j].name, c.rows[j].unit = defs[j].unit;
    c.rows[j].measured = measured[j], c.rows[j].fitted = fitted[j];
  }
  if (opt.realisations > 0) {
    c.noise_note = noise_note(s, opt, s.kind == "decay" ? "m" : "N");
    judge(c.rows, real, c);
    envelope(Fr, env_first, c);
  }
  if (c.decay) force_channel_rows(s, fm_features, ff_features, c.rows);
  return c;
}

nlohmann::json to_json(const TestComparison& c) {
  using nlohmann::json;
  auto o = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json rows = json::array();
  for (const auto& r : c.rows) {
    json e = {{"name", r.name}, {"unit", r.unit}, {"measured", o(r.measured)}, {"fitted", o(r.fitted)}};
    e["relative_difference"] = o(r.relative_difference());
    e["band95"] = r.lo ? json{*r.lo, *r.hi} : json(nullptr);
    e["band_median"] = o(r.median);
    e["judged"] = r.informative;
    e["within_noise"] = r.within ? json(*r.within) : json(nullptr);
    e["far_outside"] = r.far;
    if (!r.note.empty()) e["note"] = r.note;
    rows.push_back(e);
  }
  json cyc = json::array();
  for (size_t i = 0; i < c.measured.cycles.size(); ++i) {
    const auto& m = c.measured.cycles[i];
    json e = {{"t_start", m.t_start}, {"t_end", m.t_end}, {"amplitude_m", m.amplitude},
              {"energy_measured_J", m.energy}, {"peak_force_measured_N", m.peak_force}};
    if (i < c.fitted.cycles.size()) e["energy_fitted_J"] = c.fitted.cycles[i].energy, e["peak_force_fitted_N"] = c.fitted.cycles[i].peak_force;
    cyc.push_back(e);
  }
  json j = {{"test", c.test}, {"metrics", rows}, {"cycles", cyc}, {"force_note", c.force_note}};
  if (c.realisations > 0) {
    j["consistent"] = c.consistent;
    j["realisations"] = c.realisations;
    j["judged"] = c.judged, j["outside"] = c.outside, j["allowed_outside"] = c.allowed, j["far_outside"] = c.any_far;
    j["noise"] = c.noise_note;
  }
  return j;
}

std::string verdict_word(const MetricRow& r) {
  if (!r.lo || !r.informative) return "not judged";
  if (r.far) return "FAR OUTSIDE";
  return *r.within ? "within noise" : "OUTSIDE";
}

std::string verdict_line(const TestComparison& c) {
  std::ostringstream o;
  o << (c.consistent ? "consistent with the fit" : "NOT consistent with the fit") << ": " << c.outside << " of " << c.judged
    << " judged metrics outside their noise bands (noise alone leaves up to " << c.allowed << " outside)"
    << (c.any_far ? ", at least one far outside" : "");
  return o.str();
}

RowText row_text(const MetricRow& r, bool bands) {
  const num::DisplayUnit u = num::display_unit(r.unit);
  auto v = [&](const std::optional<double>& x) { return x ? num::shown_value(*x, r.unit) : std::string("-"); };
  RowText o;
  o.name = r.name, o.unit = std::string(u.unit), o.measured = v(r.measured), o.verdict = bands ? verdict_word(r) : "", o.note = r.note;
  if (!bands || !r.median) {
    o.fitted = v(r.fitted);
    if (bands && r.fitted) o.fitted += " (noise-free)";
  } else {
    o.fitted = v(r.median);
    // The noise-free value where it sits apart from the noisy median (more than a quarter of
    // the band): the differentiator's noise bias, or a threshold that noise crosses.
    if (r.fitted && std::abs(*r.fitted - *r.median) > 0.25 * (*r.hi - *r.lo)) o.noise_free = v(r.fitted);
  }
  o.band = r.lo ? v(r.lo) + " ... " + v(r.hi) : "-";
  return o;
}

std::string format_table(const TestComparison& c) {
  std::ostringstream o;
  const bool bands = c.realisations > 0;
  o << c.test << ": measured against fitted (" << c.measured.cycles.size() << " stick-cycle loops)"
    << (bands ? "; fitted = the median of the fitted model with this record's noise" : "") << "\n";
  auto line = [&](const std::string& a, const std::string& b, const std::string& m, const std::string& f, const std::string& band,
                  const std::string& v) {
    o << fmt::format("  {:<50} {:<6} {:>12} {:>30} {:>26}  {}\n", a, b, m, f, band, v);
  };
  line("metric", "unit", "measured", bands ? "fitted (with noise)" : "fitted", bands ? "noise band 2.5-97.5 %" : "", bands ? "verdict" : "");
  for (const auto& r : c.rows) {
    const RowText t = row_text(r, bands);
    line(t.name, t.unit, t.measured, t.fitted + (t.noise_free.empty() ? "" : " [noise-free " + t.noise_free + "]"), t.band, t.verdict);
  }
  if (bands) o << "  verdict: " << verdict_line(c) << "\n  (" << c.noise_note << ")\n";
  o << "  (" << c.force_note << ")\n";
  return o.str();
}

}  // namespace uicfit::report
