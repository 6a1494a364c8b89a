// uicfit wagon run | critical-speed: the wagon running at speed.
#include <cstdio>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/format.hpp"
#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "io/hdf5_write.hpp"
#include "uicfit/version.hpp"
#include "io/text_file.hpp"
#include "io/track_file.hpp"
#include "report/fit_report.hpp"
#include "report/running_report.hpp"
#include "wagon/curving.hpp"
#include "wagon/eigen.hpp"
#include "wagon/en14363.hpp"
#include "wagon/running.hpp"

namespace uicfit::cli {

namespace {
struct RunOptions {
  std::string params, out, summary, track = "tangent", irregularity = "none", wheel_csv, rail_csv, cache, creep_law;
  std::string vertical = "none", cross_level = "none", quality = "low", track_file, hdf5;
  double speed = 100.0, duration = 60.0, radius = 0.0, cant_mm = 0.0, wavelength = 20.0;
  // mm; unset: 5 mm for a bump or a sine, the spectrum's own level for a random alignment
  std::optional<double> amplitude_mm;
  // curve (its layout's --transition, --curve-length and --lead are bound to `curve` directly)
  wagon::CurveLayout curve;
  double cant_deficiency_mm = -1.0;
  double y0_mm = 0.0, rate = 100.0, rtol = 1e-6, threshold_mm = 0.3;
  double settle_s = wagon::kSettleTime;  // s, excluded from the EN 14363 statistics
  double until_settled_s = 0;            // s, > 0: continue the run until its motion settles, at most this long
  double velocity_atol_rate = wagon::RunSettings{}.velocity_atol_rate;  // 1/s
  unsigned long seed = 1;
  bool no_cache = false;
  int threads = 2;
  // critical speed
  wagon::CriticalSpeedSettings cs;
  double disturbance_mm = 6.0, small_mm = 0.5;
  std::string out_dir;
  // eigen
  wagon::EigenSettings es;
  std::string links = "stuck";
};

struct Prepared {
  wagon::Parameters P;
  wagon::RunSettings rs;
  std::optional<io::TrackGeometry> track_file;  // --track-file's geometry, for the coverage check
  double flange_angle = 0;                      // rad, the table's steepest flange angle (Nadal's limit)
  double nadal() const { return wagon::nadal_limit(flange_angle, P.values().mu_wr); }
};

// A measured track file must cover the positions of both wheelsets over the whole run (rs as it
// will run: its start, speed and duration).
void check_covered(const Prepared& p, const RunOptions& o, const wagon::RunSettings& rs, double duration) {
  if (!p.track_file) return;
  const double half = 0.5 * p.P.values().wheelbase;
  io::check_track_covers(*p.track_file, o.track_file, rs.s_start - half, rs.s_start + rs.speed.s(duration) + half);
}

// The track's irregularities from the options: the lateral alignment of any kind, the vertical and
// cross-level random at the spectrum's level, or all three from a measured file.
std::optional<io::TrackGeometry> set_irregularities(const RunOptions& o, wagon::Track& T) {
  const auto quality = o.quality == "high" ? wagon::TrackQuality::high : wagon::TrackQuality::low;
  T.irregularity.kind = wagon::irregularity_named(o.irregularity);
  const bool random = T.irregularity.kind == wagon::IrregularityKind::random;
  T.irregularity.amplitude = o.amplitude_mm ? *o.amplitude_mm * 1e-3 : (random ? 0.0 : 5e-3);
  T.irregularity.wavelength = o.wavelength;
  for (auto [irr, name] : {std::pair{&T.vertical, o.vertical}, std::pair{&T.cross_level, o.cross_level}})
    irr->kind = name == "random" ? wagon::IrregularityKind::random : wagon::IrregularityKind::none;
  T.set_seed(o.seed);
  T.set_quality(quality);
  if (!o.track_file.empty()) {
    if (o.irregularity != "none" || o.vertical != "none" || o.cross_level != "none")
      throw Error("--track-file gives all the irregularities: leave out --irregularity, --vertical and --cross-level");
    const auto g = io::read_track_geometry(o.track_file);
    T.irregularity.set_samples(g.s, g.alignment);
    T.vertical.set_samples(g.s, g.vertical);
    T.cross_level.set_samples(g.s, g.cross_level);
    for (const auto& n : g.notes) std::cerr << "  " << o.track_file << ": " << n << "\n";
    if (!g.gauge.empty())
      std::cerr << "note: " << o.track_file << " gives the gauge too; the contact table is at the nominal gauge, so it is not simulated\n";
    return g;
  }
  return std::nullopt;
}

Prepared prepare(const RunOptions& o) {
  auto P = wagon::Parameters::read(o.params);
  if (!o.creep_law.empty()) P.values().creep_law = o.creep_law;
  warn_if_inconsistent(P, o.params);
  std::string note;
  const std::filesystem::path cache = o.no_cache ? std::filesystem::path{} : (o.cache.empty() ? contact::contact_cache_dir() : std::filesystem::path(o.cache));
  wagon::RunSettings rs = wagon::running_settings(
      P.values(), wagon::contact_table_for(P.values(), {o.wheel_csv, o.rail_csv}, cache, o.threads, &note), o.rtol);
  std::cerr << note << "\n";
  if (o.track == "curve") {
    if (o.radius == 0) throw Error("--track curve needs --radius M (positive: curving left, negative: right)");
    rs.track.design = wagon::Alignment(1.0 / o.radius, wagon::cant_angle(o.radius, o.cant_mm * 1e-3));
  }
  auto geometry = set_irregularities(o, rs.track);
  rs.speed = wagon::SpeedProfile::constant(o.speed / 3.6);
  rs.duration = o.duration;
  rs.rate = o.rate;
  rs.velocity_atol_rate = o.velocity_atol_rate;
  rs.y0 = {o.y0_mm * 1e-3, 0.0};
  const double gamma = wagon::flange_contact_angle(*rs.table);
  return {std::move(P), std::move(rs), std::move(geometry), gamma};
}

// A study's progress on stderr, indented under the command's own lines.
void progress_line(const std::string& m) { std::cerr << "  " << m << "\n"; }

std::filesystem::path out_folder(const RunOptions& o) {
  std::filesystem::create_directories(o.out_dir);
  return o.out_dir;
}

nlohmann::json track_json(const RunOptions& o) {
  return {{"kind", o.track}, {"radius_m", o.radius}, {"cant_mm", o.cant_mm}, {"irregularity", o.irregularity},
          {"amplitude_mm", o.amplitude_mm ? nlohmann::json(*o.amplitude_mm) : nlohmann::json("spectrum level")},
          {"wavelength_m", o.wavelength}, {"vertical", o.vertical}, {"cross_level", o.cross_level},
          {"spectrum", "ORE B176 " + o.quality + " level"}, {"track_file", o.track_file}, {"seed", o.seed}};
}

// Every assessed or reported quantity of a run with its limit and the limit's source, or "no limit
// applied" where none could be verified here (docs/running.md's table says the same).
nlohmann::json limits_json(const wagon::RunSummary& S, double nadal) {
  const std::string reading = "the project's reading of EN 14363, not checked against the standard's text";
  const std::string none = "no limit applied: EN 14363's freight-wagon value could not be verified here";
  return {{"sumY_rms_100m_max_kN", {{"limit", S.sumY_rms_limit_kN}, {"source", "half of (sum Y)_2m's limit, EN 14363 stability (Prud'homme), " + reading}}},
          {"sumY_2m_kN", {{"limit", S.sumY_2m_limit_kN}, {"source", "0.85 (10 + P0 / 3) kN, Prud'homme with alpha = 0.85 for freight wagons, " + reading}}},
          {"YQ_2m", {{"limit", wagon::kYQLimit}, {"source", "(Y/Q)_2m <= 0.8 on tangent and in curves of R >= 250 m, " + reading}}},
          {"YQ_max", {{"limit", nadal}, {"source", "Nadal's (tan g - mu) / (1 + mu tan g) at the contact table's flange angle and the set's mu (a physical bound of flange climbing, not a limit of the standard)"}}},
          {"wheel_lift", {{"limit", 0.0}, {"source", "any lift fails the run (the project's rule: a lifted wheel is a derailment risk)"}}},
          {"Y_p99.85_kN", {{"limit", nullptr}, {"source", none}}},
          {"Q_p99.85_kN", {{"limit", nullptr}, {"source", none}}},
          {"Q_p0.15_kN", {{"limit", nullptr}, {"source", none + "; dQ/Q0 is reported beside it"}}},
          {"dQ_Q", {{"limit", nullptr}, {"source", none}}},
          {"carbody_accelerations", {{"limit", nullptr}, {"source", none}}},
          {"Tgamma_N", {{"limit", nullptr}, {"source", "a wear index, no limit in EN 14363"}}}};
}

// The summary's EN 14363 part: the section, the per-wheel quantities (report::wheels_json), the
// track shift forces, the carbody accelerations, every quantity's limit, the verdict's pass.
nlohmann::json en14363_json(const wagon::RunSummary& S, double nadal) {
  nlohmann::json j = report::wheels_json(S);
  j.update({{"settle_s", S.settle_s},
            {"assessed_from_m", S.assessed_from_m},
            {"assessed_m", S.assessed_m},
            {"nadal_limit", nadal},
            {"limits", limits_json(S, nadal)},
            {"sumY_2m_kN", S.sumY_2m_kN},
            {"sumY_2m_limit_kN", S.sumY_2m_limit_kN},
            {"sumY_rms_100m_max_kN", S.sumY_rms_max_kN},
            {"sumY_rms_limit_kN", S.sumY_rms_limit_kN},
            {"sumY_band_hz", {S.band_lo_hz, S.band_hi_hz}},
            {"carbody", {{"where", "floor above wheelsets 1 and 2"},
                         {"band_hz", {wagon::en14363::kAccelerationBand[0], wagon::en14363::kAccelerationBand[1]}},
                         {"acc_y_max_m_s2", S.acc_y_max}, {"acc_y_rms_m_s2", S.acc_y_rms},
                         {"acc_z_max_m_s2", S.acc_z_max}, {"acc_z_rms_m_s2", S.acc_z_rms},
                         {"limits", "not applied: the freight-wagon limits could not be checked against the standard"}}},
            {"passed", S.passed}});
  return j;
}

nlohmann::json summary_json(const wagon::RunSummary& S, const RunOptions& o, const wagon::WagonParams& p, double nadal) {
  return {{"params", o.params},
          {"speed_kmh", S.speed_kmh},
          {"duration_s", S.duration_s},
          {"distance_m", S.distance_m},
          {"track", track_json(o)},
          {"creep_law", p.creep_law},
          {"mu", p.mu_wr},
          {"wheelset_u_max_mm", S.u_max_mm},
          {"wheelset_amplitude_last_quarter_mm", S.amplitude_mm},
          {"wheelset_amplitude_third_quarter_mm", S.amplitude_q3_mm},
          {"body_y_max_mm", S.body_y_max_mm},
          {"body_roll_max_mrad", S.body_roll_max_mrad},
          {"body_yaw_max_mrad", S.body_yaw_max_mrad},
          {"en14363", en14363_json(S, nadal)},
          {"verdict", S.verdict},
          {"dominant_frequency_hz", S.frequency_hz},
          {"limit_cycle", S.hunting},
          {"limit_cycle_threshold_mm", o.threshold_mm},
          {"settling", {{"settled", S.cycle.settled},
                        {"amplitude_mm", S.cycle.amplitude * 1e3},
                        {"frequency_hz", S.cycle.frequency_hz},
                        {"trend_mm_per_s", S.cycle.trend * 1e3},
                        {"beating", S.cycle.beating},
                        {"second_frequency_hz", S.cycle.beating ? nlohmann::json(S.cycle.second_frequency_hz) : nlohmann::json()},
                        {"window_s", wagon::kCycleWindow},
                        {"amplitude_tolerance", wagon::kAmplitudeTolerance},
                        {"frequency_tolerance_hz", wagon::kFrequencyTolerance},
                        {"until_settled_s", o.until_settled_s},
                        {"text", S.cycle.text}}},
          {"diagnostic", S.diagnostic},
          {"solver_steps", S.steps},
          {"link_events", S.events},
          {"integrator", {{"steps", S.cvode.steps}, {"rhs_evals", S.cvode.rhs_evals}, {"jacobian_evals", S.cvode.jac_evals},
                          {"jacobian_rhs_evals", S.cvode.jac_rhs_evals}, {"linear_solver_setups", S.cvode.lin_setups},
                          {"newton_iterations", S.cvode.nonlin_iters}, {"error_test_failures", S.cvode.error_test_fails},
                          {"root_evals", S.cvode.root_evals}, {"restarts", S.cvode.restarts},
                          {"root_events", S.events}, {"stick_slip_events", S.stick_slip_events}, {"stop_events", S.stop_events},
                          {"rtol", o.rtol}, {"velocity_atol_rate_per_s", o.velocity_atol_rate}}}};
}

std::filesystem::path beside(const std::string& out, const std::string& ext) {
  std::filesystem::path p(out);
  return p.replace_extension(ext);
}

// Beside the CSV: the wheelsets' lateral motion, Y/Q per wheel and the track shift forces.
void run_figure(const wagon::WagonTrace& tr, const std::string& out) {
  const auto t = tr.series("t");
  report::Panel lat{"", "time [s]", "wheelset lateral to the track [mm]", "", {}, false, 1.0};
  for (int w = 1; w <= 2; ++w) lat.series.push_back(report::lateral_series(tr, w, "wheelset " + std::to_string(w), w - 1));
  report::Panel yq{"", "time [s]", "Y/Q [-]", "", {}, false, 1.0};
  int c = 0;
  for (const char* wheel : {"1L", "1R", "2L", "2R"}) yq.series.push_back({std::string("wheel ") + wheel, t, tr.series(std::string("YQ_") + wheel), {}, "lines lw 1", c++});
  report::Panel H{"", "time [s]", "track shift force sum Y [kN]", "", {}, false, 1.0};
  for (int w = 1; w <= 2; ++w) {
    auto y = tr.series("sumY_" + std::to_string(w));
    for (double& v : y) v *= 1e-3;
    H.series.push_back({"wheelset " + std::to_string(w), t, y, {}, "lines lw 1", w - 1});
  }
  const std::filesystem::path p(out);
  const auto f = report::render({p.stem().string(), "wagon run: " + p.stem().string(), {lat, yq, H}, 960, 900},
                                p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path());
  if (!f.ok) std::cerr << "warning: the run figure could not be made: " << f.error << "\n";
}

// --hdf5 FILE: the trace as /trace/<column> datasets, each with its SI unit and meaning.
void write_trace_hdf5(const wagon::WagonTrace& tr, const RunOptions& o, const std::string& verdict) {
  if (o.hdf5.empty()) return;
  std::vector<io::Hdf5Column> cols;
  for (const auto& c : tr.columns) {
    const auto info = wagon::trace_column_info(c);
    cols.push_back({c, info.unit, info.description, tr.series(c)});
  }
  io::write_hdf5_table(o.hdf5, "trace", cols,
                       {{"params", o.params}, {"speed_kmh", format_double(o.speed)}, {"verdict", verdict}, {"uicfit_version", kVersion}});
  std::cerr << "wrote " << o.hdf5 << " (" << cols.size() << " datasets under /trace, each with its unit)\n";
}

// The derailed run's page: the verdict, the instant and the climbing wheel, the trace's figure.
void derailment_page(const wagon::DerailmentVerdict& D, const wagon::WagonTrace& tr, const RunOptions& o, const std::filesystem::path& csv,
                     const std::filesystem::path& page) {
  run_figure(tr, csv.string());
  const std::string name = std::filesystem::path(o.params).stem().string(), fig = csv.stem().string();
  auto row = [](const std::string& k, const std::string& v) { return "<tr><td class=l>" + k + "</td><td>" + v + "</td></tr>\n"; };
  std::string body = "<p><a href=\"../index.html\">&larr; index</a></p><h1>Derailment: " + report::html_escape(name) + "</h1>\n<p class=bad>" +
                     report::html_escape(D.text) + "</p>\n<table id=derailment>" + row("wheelset", std::to_string(tr.derailment->wheelset + 1)) +
                     row("climbing wheel", D.wheel) + row("time [s]", num::plain(D.t, 5)) + row("track position [m]", num::plain(D.s, 5)) +
                     row("speed [km/h]", num::plain(D.V_kmh, 4)) + row("Y/Q at the instant [-]", num::plain(D.YQ, 3)) +
                     row("Y/Q, largest over the last second [-]", num::plain(D.YQ_peak, 3) + " at " + num::with_unit(D.t_peak, "s", 4)) +
                     row("Nadal's limit [-]", num::plain(D.limit, 3)) + row("flange contact angle [deg]", num::plain(D.gamma * 180 / std::numbers::pi, 3)) +
                     "</table>\n<p>The run ends where a wheelset reaches the contact table's edge (flange climbing): the trace (<a href=\"" +
                     csv.filename().string() + "\">CSV</a>) and the summary stop at that instant.</p>\n<figure><img src=\"" + fig +
                     ".svg\"><figcaption>up to the derailment (<a href=\"" + fig + ".png\">PNG</a>)</figcaption></figure>\n";
  io::write_file_atomic(page, report::html_page("uicfit derailment: " + name, body));
}

// A run that derailed (RunSettings::stop_at_derailment): the trace up to the instant, a summary
// with the verdict and Nadal's quotient on the climbing wheelset, the page, the verdict printed;
// exit 1.
int write_derailed(const wagon::WagonTrace& tr, const RunOptions& o, const Prepared& prep, const std::filesystem::path& csv,
                   const std::filesystem::path& json, const std::filesystem::path& page) {
  const wagon::WagonParams& p = prep.P.values();
  const auto D = wagon::derailment_verdict(tr, p.mu_wr, prep.flange_angle);
  io::write_file_atomic(csv, tr.csv());
  const nlohmann::json js{{"params", o.params},
                          {"speed_kmh", o.speed},
                          {"track", track_json(o)},
                          {"passed", false},
                          {"verdict", D.text},
                          {"derailment",
                           {{"wheelset", tr.derailment->wheelset + 1},
                            {"wheel", D.wheel},
                            {"t_s", D.t},
                            {"s_m", D.s},
                            {"speed_kmh", D.V_kmh},
                            {"YQ", D.YQ},
                            {"YQ_peak_last_second", D.YQ_peak},
                            {"t_peak_s", D.t_peak},
                            {"contact_angle_rad", D.gamma},
                            {"nadal_limit", D.limit},
                            {"mu", p.mu_wr}}},
                          {"trace", csv.filename().string()}};
  io::write_file_atomic(json, js.dump(2) + "\n");
  write_trace_hdf5(tr, o, D.text);
  derailment_page(D, tr, o, csv, page);
  std::printf("%s\n", D.text.c_str());
  std::cerr << "wrote " << csv.string() << " (up to the derailment), " << json.string() << " and " << page.string() << "\n";
  return kExitFailed;
}

int run_run(const RunOptions& o) {
  Prepared prep = prepare(o);
  auto& P = prep.P;
  auto& rs = prep.rs;
  check_covered(prep, o, rs, std::max(o.duration, o.until_settled_s));
  rs.track.prepare(o.speed / 3.6 * std::max(o.duration, o.until_settled_s) + 100.0);
  const wagon::FreightWagon w(P);
  std::cerr << "uicfit wagon run: " << o.speed << " km/h for " << o.duration << " s on " << o.track
            << (o.track == "curve" ? " R = " + format_double(o.radius) + " m, cant " + format_double(o.cant_mm) + " mm" : std::string())
            << ", irregularity " << o.irregularity << " ...\n";
  rs.progress = [&](double t, double) {
    if (static_cast<long>(t) % 10 == 0) std::cerr << "  t = " << t << " s\n";
  };
  rs.stop_at_derailment = true;
  const auto tr = o.until_settled_s > 0 ? wagon::run_until_settled(w, rs, o.until_settled_s, 10.0, o.settle_s) : w.run(rs);
  if (tr.derailment)
    return write_derailed(tr, o, prep, o.out, o.summary.empty() ? beside(o.out, ".json") : std::filesystem::path(o.summary), beside(o.out, ".html"));
  auto S = wagon::summarise(tr, wagon::static_axle_load(w), o.threshold_mm * 1e-3, o.settle_s);
  if (o.irregularity != "none")
    S.diagnostic += " (on irregular track a sustained oscillation may be the forced response, not hunting: check on ideal track)";
  io::write_file_atomic(o.out, tr.csv());
  const auto js = o.summary.empty() ? beside(o.out, ".json") : std::filesystem::path(o.summary);
  const double nadal = prep.nadal();
  io::write_file_atomic(js, summary_json(S, o, P.values(), nadal).dump(2) + "\n");
  write_trace_hdf5(tr, o, S.verdict);
  // Values by the project's rules (common/format.hpp), the unit in each label.
  auto v = [](double x) { return num::plain(x, 4); };
  auto line = [](const char* label, const std::string& a, const std::string& b = "") {
    std::printf("  %-36s %10s %10s\n", label, a.c_str(), b.c_str());
  };
  std::printf("speed %s, %s, %s\n", num::with_unit(S.speed_kmh, "km/h").c_str(), num::with_unit(S.duration_s, "s").c_str(),
              num::with_unit(S.distance_m, "m").c_str());
  line("wheelset lateral max [mm]", v(S.u_max_mm[0]), v(S.u_max_mm[1]));
  line("amplitude, last quarter [mm]", v(S.amplitude_mm[0]), v(S.amplitude_mm[1]));
  line("body lateral to the chord max [mm]", v(S.body_y_max_mm));
  line("dominant frequency [Hz]", v(S.frequency_hz));
  std::printf("  EN 14363 over %s from %s (after the first %s):\n", num::with_unit(S.assessed_m, "m", 4).c_str(),
              num::with_unit(S.assessed_from_m, "m", 4).c_str(), num::with_unit(S.settle_s, "s").c_str());
  std::printf("  %-36s %10s %10s %10s %10s\n", "wheel", "1L", "1R", "2L", "2R");
  auto wheels = [&](const char* label, const std::array<double, 4>& a) {
    std::printf("  %-36s %10s %10s %10s %10s\n", label, v(a[0]).c_str(), v(a[1]).c_str(), v(a[2]).c_str(), v(a[3]).c_str());
  };
  wheels("Y, 99.85 % of |Y| [kN]", S.Y_p9985_kN);
  wheels("Q, 0.15 % [kN]", S.Q_p015_kN);
  wheels("Q, 99.85 % [kN]", S.Q_p9985_kN);
  wheels("(Y/Q)_2m, 99.85 % [-]", S.YQ_2m);
  wheels("Y/Q largest [-]", S.YQ_max);
  wheels("wear number T gamma, mean [N]", S.Tgamma_mean_N);
  line("Nadal's limit of Y/Q [-]", v(nadal));
  line("largest unloading dQ/Q0 [-]", v(S.dQ_Q));
  line("wheel lift [s]", S.wheel_lift_s > 0 ? v(S.wheel_lift_s) + " (" + S.wheel_lift_wheels + ")" : std::string("none"));
  for (const auto& l : S.lifts)
    std::printf("    wheel %s lifted at s = %s to %s for %s\n", l.wheel.c_str(), num::with_unit(l.s_from, "m", 5).c_str(),
                num::with_unit(l.s_to, "m", 5).c_str(), num::with_unit(l.duration, "s", 3).c_str());
  std::printf("  (Q, Y, dQ/Q0 and the carbody accelerations: no limit applied, see limits in the JSON)\n");
  std::printf("  %-36s %10s (limit %s)\n", "(sum Y)_2m [kN]", v(S.sumY_2m_kN).c_str(), num::with_unit(S.sumY_2m_limit_kN, "kN", 4).c_str());
  std::printf("  %-36s %10s (limit %s; band %s to %s)\n", "sum Y band-passed, 100 m RMS max [kN]", v(S.sumY_rms_max_kN).c_str(),
              num::with_unit(S.sumY_rms_limit_kN, "kN", 4).c_str(), num::plain(S.band_lo_hz, 3).c_str(),
              num::with_unit(S.band_hi_hz, "Hz", 3).c_str());
  std::printf("  %s\n  diagnostic: %s\n", S.verdict.c_str(), S.diagnostic.c_str());
  std::printf("  integrator: %ld steps, %ld right-hand sides (+%ld for %ld Jacobians), %ld LU setups, %ld restarts at\n"
              "  %ld roots (%ld stick/slip switches, %ld stop contacts)\n",
              S.cvode.steps, S.cvode.rhs_evals, S.cvode.jac_rhs_evals, S.cvode.jac_evals, S.cvode.lin_setups, S.cvode.restarts,
              S.events, S.stick_slip_events, S.stop_events);
  run_figure(tr, o.out);
  std::cerr << "wrote " << o.out << " (" << tr.rows.size() << " samples), " << js.string() << " and the figure "
            << beside(o.out, ".svg").string() << "\n";
  return kExitOk;
}

// Along the track: the design (curvature and cant), sum Y per wheelset beside the expected
// quasi-static total, Y and Q per wheel; the full curve's section marked in every panel.
report::FigureFiles curve_figure(const wagon::WagonTrace& tr, const wagon::CurveSummary& C, const wagon::Track& track,
                                 const std::filesystem::path& dir) {
  const auto s = tr.series("s");
  auto kilo = [](std::vector<double> v) {
    for (double& x : v) x *= 1e-3;
    return v;
  };
  auto marks = [&](report::Panel& p, double lo, double hi) {  // the section's ends as grey verticals
    for (double x : {C.section_from_m, C.section_to_m}) p.series.push_back({"", {x, x}, {lo, hi}, {}, "lines lw 1 dt 2", 7});
  };
  report::Panel design{"design at the car body's centre, each as a share of its full-curve value (the full curve's section between the dashed lines)",
                       "track position s [m]", "share of the full curve [-]", "", {}, false, 0.6};
  const double k_full = 1.0 / C.radius_m, c_full = wagon::cant_angle(C.radius_m, C.cant_mm * 1e-3);
  std::vector<double> k(s.size()), c(s.size());
  for (size_t i = 0; i < s.size(); ++i)
    k[i] = track.design.kappa(s[i]) / k_full, c[i] = c_full != 0 ? track.design.cant(s[i]) / c_full : 0.0;
  design.series = {{"curvature (1 = 1/R = " + num::with_unit(1e3 * std::abs(k_full), "/km", 3) + ")", s, k, {}, "lines lw 3", 0}};
  if (c_full != 0) design.series.push_back({"cant (1 = " + num::with_unit(C.cant_mm, "mm", 4) + ")", s, c, {}, "lines lw 1 dt 2", 1});
  design.yrange = std::pair{-0.1, 1.3};
  design.key = "top left box opaque";
  marks(design, -0.1, 1.3);
  report::Panel H{"track shift force", "track position s [m]", "sum Y [kN]", "", {}, false, 1.0};
  for (int w = 1; w <= 2; ++w) H.series.push_back({"wheelset " + std::to_string(w), s, kilo(tr.series("sumY_" + std::to_string(w))), {}, "lines lw 1", w - 1});
  H.series.push_back({"-(M + 2 m_w) a_q / 2, the quasi-static share of one wheelset", {C.section_from_m, C.section_to_m},
                      {0.5 * C.sumY_expected_kN, 0.5 * C.sumY_expected_kN}, {}, "lines lw 3 dt 3", 3});
  report::Panel Y{"lateral wheel forces", "track position s [m]", "Y [kN] (positive outward)", "", {}, false, 1.0};
  report::Panel Q{"vertical wheel forces", "track position s [m]", "Q [kN]", "", {}, false, 1.0};
  int col = 0;
  for (const char* wheel : {"1L", "1R", "2L", "2R"}) {
    Y.series.push_back({std::string("wheel ") + wheel, s, kilo(tr.series(std::string("Y_") + wheel)), {}, "lines lw 1", col});
    Q.series.push_back({std::string("wheel ") + wheel, s, kilo(tr.series(std::string("Q_") + wheel)), {}, "lines lw 1", col++});
  }
  Y.series.push_back({"Y_qst limit", {C.section_from_m, C.section_to_m}, {C.Y_qst_limit, C.Y_qst_limit}, {}, "lines lw 2 dt 2", 6});
  return report::render({"curve", "wagon curve: R = " + num::with_unit(C.radius_m, "m") + ", cant " + num::with_unit(C.cant_mm, "mm") + ", " +
                                      num::with_unit(C.speed_kmh, "km/h", 4),
                         {design, H, Y, Q}, 1000, 1100},
                        dir);
}

std::string curve_table(const wagon::CurveSummary& C) {
  auto v = [](double x) { return num::plain(x, 4); };
  std::string t = "<table id=qst><tr><th class=l>over the full curve (50 % values)</th><th>1L</th><th>1R</th><th>2L</th><th>2R</th><th>limit</th></tr>\n";
  auto row = [&](const std::string& name, const std::array<double, 4>& a, const std::string& lim) {
    t += "<tr><td class=l>" + name + "</td>";
    for (double x : a) t += "<td>" + v(x) + "</td>";
    t += "<td>" + lim + "</td></tr>\n";
  };
  row("Y_qst [kN]", C.Y_qst_kN, v(C.Y_qst_limit));
  row("Q_qst [kN]", C.Q_qst_kN, v(C.Q_qst_limit));
  row("(Y/Q)_2m, 99.85 % [-]", C.YQ_2m, v(wagon::kYQLimit));
  t += "</table>\n<table id=sumy><tr><th class=l></th><th>wheelset 1</th><th>wheelset 2</th><th>both</th><th>-(M + 2 m_w) a_q</th></tr>\n";
  t += "<tr><td class=l>(sum Y)_qst [kN]</td><td>" + v(C.sumY_qst_kN[0]) + "</td><td>" + v(C.sumY_qst_kN[1]) + "</td><td>" +
       v(C.sumY_qst_total_kN) + "</td><td>" + v(C.sumY_expected_kN) + "</td></tr>\n";
  t += "<tr><td class=l>carbody y*_qst [m/s<sup>2</sup>]</td><td>" + v(C.acc_y_qst[0]) + "</td><td>" + v(C.acc_y_qst[1]) +
       "</td><td></td><td>a_q = " + v(C.a_q) + "</td></tr>\n</table>\n";
  return t;
}

std::string zones_table(const wagon::CurveSummary& C) {
  std::string t = "<table id=zones><tr><th>zone</th><th class=l>curves</th><th>radius [m]</th><th class=l>cant deficiency</th><th class=l>assessed</th></tr>\n";
  for (const auto& z : wagon::curving_zones()) {
    const bool here = C.zone == &z;
    t += std::string("<tr") + (here ? " class=here" : "") + "><td>" + std::to_string(z.zone) + (here ? " (this curve)" : "") +
         "</td><td class=l>" + z.name + "</td><td>" + num::plain(z.R_min) + (std::isinf(z.R_max) ? " and more" : " to " + num::plain(z.R_max)) +
         "</td><td class=l>" + report::html_escape(z.cant_deficiency) + "</td><td class=l>" + report::html_escape(z.assessed) + "</td></tr>\n";
  }
  return t + "</table>\n";
}

void curve_page(const wagon::CurveSummary& C, const report::FigureFiles& f, const RunOptions& o, const std::filesystem::path& dir) {
  const std::string name = std::filesystem::path(o.params).stem().string();
  std::string body = "<p><a href=\"../index.html\">&larr; index</a></p><h1>Curving: " + report::html_escape(name) + "</h1>\n";
  body += "<p>R = " + num::with_unit(C.radius_m, "m") + ", cant " + num::with_unit(C.cant_mm, "mm") + ", transitions of " +
          num::with_unit(o.curve.transition, "m") + " (clothoid, linear cant ramp), full curve " + num::with_unit(o.curve.length, "m") +
          ", " + num::with_unit(C.speed_kmh, "km/h", 4) + ": cant deficiency " +
          num::with_unit(C.cant_deficiency_mm, "mm", 4) + ", a_q = " + num::with_unit(C.a_q, "m/s<sup>2</sup>", 3) +
          ".</p>\n<p class=" + (C.passed ? "good" : "bad") + ">" + report::html_escape(C.verdict) + "</p>\n";
  body += "<h2>Quasi-static values</h2>\n<p>Over the full curve with both wheelsets on it (" + num::plain(C.section_from_m, 5) + " to " +
          num::with_unit(C.section_to_m, "m", 5) + " of the car body's position): 20 Hz low-pass, the 50 % value.</p>\n" + curve_table(C);
  body += "<h2>The standard's curving test zones (freight wagons)</h2>\n" + zones_table(C) +
          "<p>The zones, their cant deficiencies and the limits Y_qst &le; 30 + 10500 / R kN and Q_qst &le; 145 kN are this project's "
          "reading of EN 14363 and UIC 518; they could not be checked against the standard's text here. The carbody accelerations "
          "are reported without a limit for the same reason.</p>\n";
  if (f.ok)
    body += "<figure><img src=\"" + f.svg.filename().string() + "\"><figcaption>along the track (<a href=\"" + f.png.filename().string() +
            "\">PNG</a>; data: <a href=\"curve.csv\">trace</a>, <a href=\"curve.json\">JSON</a>)</figcaption></figure>\n";
  else body += "<p class=bad>Figure not made: " + report::html_escape(f.error) + "</p>\n";
  io::write_file_atomic(dir / "index.html", report::html_page("uicfit curving: " + name, body));
  io::write_file_atomic(dir / "summary.json",
                        nlohmann::json{{"page_title", "Curving: " + name + ", R = " + num::plain(C.radius_m) + " m (" +
                                                          std::string(C.passed ? "passed" : "failed") + ")"}}.dump() + "\n");
}

int run_curve(RunOptions o) {
  Prepared prep = prepare(o);
  auto& P = prep.P;
  auto& rs = prep.rs;
  const wagon::FreightWagon w(P);
  o.curve.cant = o.cant_mm * 1e-3;
  double V = o.speed / 3.6;
  if (o.cant_deficiency_mm >= 0) V = wagon::speed_for_cant_deficiency(o.curve.radius, o.curve.cant, o.cant_deficiency_mm * 1e-3);
  else if (!(V > 0)) throw Error("wagon curve: give --speed KMH or --cant-deficiency MM");
  rs = wagon::curve_run(rs, o.curve, V, o.settle_s);
  check_covered(prep, o, rs, rs.duration);
  rs.track.prepare(rs.s_start + V * rs.duration + 100.0);
  std::cerr << "uicfit wagon curve: R = " << o.curve.radius << " m, cant " << o.cant_mm << " mm at " << num::plain(V * 3.6, 4)
            << " km/h, " << num::plain(rs.duration, 3) << " s ...\n";
  rs.progress = [&](double t, double) {
    if (static_cast<long>(t) % 5 == 0) std::cerr << "  t = " << t << " s\n";
  };
  rs.stop_at_derailment = true;
  const auto tr = w.run(rs);
  const std::filesystem::path dir = out_folder(o);
  if (tr.derailment) {
    const int rc = write_derailed(tr, o, prep, dir / "curve.csv", dir / "curve.json", dir / "index.html");
    io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Curving: " + std::filesystem::path(o.params).stem().string() +
                                                                                  " (failed: derailment)"}}.dump(2) + "\n");
    return rc;
  }
  const auto C = wagon::summarise_curve(tr, w, o.curve, rs.track.design, o.settle_s, o.threshold_mm * 1e-3);
  io::write_file_atomic(dir / "curve.csv", tr.csv());
  nlohmann::json js = summary_json(C.run, o, P.values(), prep.nadal());
  js["track"].update({{"kind", "curve with transitions"}, {"radius_m", C.radius_m}, {"cant_mm", C.cant_mm},
                      {"transition_m", o.curve.transition}, {"curve_length_m", o.curve.length}});
  js["curve"] = {{"speed_kmh", C.speed_kmh},
                 {"cant_deficiency_mm", C.cant_deficiency_mm},
                 {"a_q_m_s2", C.a_q},
                 {"section_m", {C.section_from_m, C.section_to_m}},
                 {"wheels", {"1L", "1R", "2L", "2R"}},
                 {"Y_qst_kN", C.Y_qst_kN},
                 {"Q_qst_kN", C.Q_qst_kN},
                 {"YQ_2m", C.YQ_2m},
                 {"sumY_qst_kN", C.sumY_qst_kN},
                 {"sumY_qst_total_kN", C.sumY_qst_total_kN},
                 {"sumY_expected_kN", C.sumY_expected_kN},
                 {"acc_y_qst_m_s2", C.acc_y_qst},
                 {"Y_qst_limit_kN", C.Y_qst_limit},
                 {"Q_qst_limit_kN", C.Q_qst_limit},
                 {"zone", C.zone ? nlohmann::json(C.zone->zone) : nlohmann::json()},
                 {"zone_note", C.zone_note},
                 {"limits_source", "the project's reading of EN 14363 / UIC 518, not checked against the standard's text"},
                 {"passed", C.passed},
                 {"verdict", C.verdict}};
  js["verdict"] = C.verdict;
  io::write_file_atomic(dir / "curve.json", js.dump(2) + "\n");
  write_trace_hdf5(tr, o, C.verdict);
  const auto f = curve_figure(tr, C, rs.track, dir);
  if (!f.ok) std::cerr << "warning: the curve figure could not be made: " << f.error << "\n";
  curve_page(C, f, o, dir);
  auto v = [](double x) { return num::plain(x, 4); };
  std::printf("curve R = %s, cant %s, %s: cant deficiency %s, a_q %s\n", num::with_unit(C.radius_m, "m").c_str(),
              num::with_unit(C.cant_mm, "mm").c_str(), num::with_unit(C.speed_kmh, "km/h", 4).c_str(),
              num::with_unit(C.cant_deficiency_mm, "mm", 4).c_str(), num::with_unit(C.a_q, "m/s^2", 3).c_str());
  std::printf("  over the full curve (50 %% values)     %10s %10s %10s %10s\n", "1L", "1R", "2L", "2R");
  std::printf("  %-36s %10s %10s %10s %10s\n", "Y_qst [kN]", v(C.Y_qst_kN[0]).c_str(), v(C.Y_qst_kN[1]).c_str(), v(C.Y_qst_kN[2]).c_str(), v(C.Y_qst_kN[3]).c_str());
  std::printf("  %-36s %10s %10s %10s %10s\n", "Q_qst [kN]", v(C.Q_qst_kN[0]).c_str(), v(C.Q_qst_kN[1]).c_str(), v(C.Q_qst_kN[2]).c_str(), v(C.Q_qst_kN[3]).c_str());
  std::printf("  %-36s %10s %10s (both %s, -(M + 2 m_w) a_q = %s)\n", "(sum Y)_qst [kN]", v(C.sumY_qst_kN[0]).c_str(), v(C.sumY_qst_kN[1]).c_str(),
              v(C.sumY_qst_total_kN).c_str(), num::with_unit(C.sumY_expected_kN, "kN", 4).c_str());
  std::printf("  zone: %s\n  %s\n", C.zone ? (std::to_string(C.zone->zone) + ", " + C.zone->name).c_str() : C.zone_note.c_str(), C.verdict.c_str());
  std::cerr << "wrote " << (dir / "curve.json").string() << ", curve.csv, the figure and index.html\n";
  return kExitOk;
}

// The figure and a page (index.html, summary.json with its title for the reports index).
void critical_speed_page(const wagon::CriticalSpeedResult& R, const std::string& table, const std::string& params,
                         const std::filesystem::path& dir) {
  report::Panel p = report::bifurcation_panel();
  p.series = report::bifurcation_series(R, "", 0);
  const auto f = report::render({"critical-speed", "Bifurcation diagram: amplitude against speed", {p}}, dir);
  if (!f.ok) std::cerr << "warning: the bifurcation figure could not be made: " << f.error << "\n";
  const std::string name = std::filesystem::path(params).stem().string();
  std::string body = "<p><a href=\"../index.html\">&larr; index</a></p><h1>Critical speed: " + report::html_escape(name) +
                     "</h1>\n<p>" + report::html_escape(R.verdict) + "</p>\n<pre>" + report::html_escape(table) + "</pre>\n";
  if (f.ok)
    body += "<figure><img src=\"" + f.svg.filename().string() + "\"><figcaption>bifurcation diagram (<a href=\"" +
            f.png.filename().string() + "\">PNG</a>; data: <a href=\"critical-speed-steps.csv\">steps</a>, <a href=\"critical-speed-ramp.csv\">ramp</a>, <a href=\"critical-speed.json\">JSON</a>)</figcaption></figure>\n";
  else body += "<p class=bad>Figure not made: " + report::html_escape(f.error) + "</p>\n";
  io::write_file_atomic(dir / "index.html", report::html_page("uicfit critical speed: " + name, body));
  io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Critical speed: " + name + " (" + R.verdict + ")"}}.dump() + "\n");
}

int run_critical(RunOptions o) {
  Prepared prep = prepare(o);
  auto& P = prep.P;
  auto& rs = prep.rs;
  const wagon::FreightWagon w(P);
  o.cs.disturbance = o.disturbance_mm * 1e-3;
  o.cs.small_disturbance = o.small_mm * 1e-3;
  o.cs.threshold = o.threshold_mm * 1e-3;
  o.cs.threads = o.threads;
  o.cs.rate = o.rate;
  const auto R = wagon::critical_speed(w, rs, o.cs, progress_line);
  const std::filesystem::path dir = out_folder(o);
  std::string steps = "speed_kmh,amplitude_from_above_mm,amplitude_from_small_mm,frequency_hz,sumY_rms_kN,hunting_from_above,"
                      "hunting_from_small,settled_from_above,settled_from_small,duration_from_above_s,duration_from_small_s\n";
  for (const auto& b : R.steps)
    steps += format_double(b.speed_kmh) + "," + format_double(b.amplitude_from_above_mm) + "," + format_double(b.amplitude_from_small_mm) +
             "," + format_double(b.frequency_hz) + "," + format_double(b.sumY_rms_kN) + "," + (b.hunting_from_above ? "1" : "0") + "," +
             (b.hunting_from_small ? "1" : "0") + "," + (b.settled_from_above ? "1" : "0") + "," + (b.settled_from_small ? "1" : "0") + "," +
             format_double(b.duration_from_above_s) + "," + format_double(b.duration_from_small_s) + "\n";
  std::string ramp = "t_s,speed_kmh,amplitude_mm\n";
  for (const auto& r : R.ramp) ramp += format_double(r.t) + "," + format_double(r.speed_kmh) + "," + format_double(r.amplitude_mm) + "\n";
  nlohmann::json js = report::critical_speed_json(R);
  js.update({{"params", o.params},
             {"from_kmh", o.cs.from_kmh},
             {"to_kmh", o.cs.to_kmh},
             {"step_kmh", o.cs.step_kmh},
             {"decel_kmh_per_s", o.cs.decel_kmh_s},
             {"step_duration_s", o.cs.step_duration_s},
             {"step_max_s", o.cs.step_max_s},
             {"disturbance_mm", o.disturbance_mm},
             {"threshold_mm", o.threshold_mm},
             {"creep_law", P.values().creep_law}});
  io::write_file_atomic(dir / "critical-speed-steps.csv", steps);
  io::write_file_atomic(dir / "critical-speed-ramp.csv", ramp);
  io::write_file_atomic(dir / "critical-speed.json", js.dump(2) + "\n");
  char line[200];
  std::string table = "speed [km/h]  amplitude from above [mm]  from small [mm]  f [Hz]  run from above / small [s]\n";
  auto run_s = [](double d, bool settled) { return num::plain(std::round(d)) + (settled ? "" : " (not settled)"); };
  for (const auto& b : R.steps) {
    std::snprintf(line, sizeof line, "%12s  %24s  %15s  %6s  %s / %s\n", num::plain(b.speed_kmh, 4).c_str(), num::plain(b.amplitude_from_above_mm, 4).c_str(),
                  num::plain(b.amplitude_from_small_mm, 4).c_str(), num::plain(b.frequency_hz, 3).c_str(),
                  run_s(b.duration_from_above_s, b.settled_from_above).c_str(), run_s(b.duration_from_small_s, b.settled_from_small).c_str());
    table += line;
  }
  table += R.ramp_critical_kmh ? "speed ramp: hunting dies out at " + num::with_unit(*R.ramp_critical_kmh, "km/h", 4) + "\n"
                               : std::string("speed ramp: ") + (R.ramp_hunting_at_start ? "hunting persists to the end of the ramp" : "no hunting at the start speed") + "\n";
  critical_speed_page(R, table, o.params, dir);
  std::printf("critical speed of %s\n", o.params.c_str());
  std::istringstream ts(table);
  for (std::string l; std::getline(ts, l);) std::printf("  %s\n", l.c_str());
  std::printf("  %s\n", R.verdict.c_str());
  std::cerr << "wrote " << (dir / "critical-speed.json").string() << ", critical-speed-steps.csv, critical-speed-ramp.csv and the figure\n";
  return kExitOk;
}

// Root locus (frequency against real part) and damping ratio against speed, one series per mode
// family; the heavily damped creep modes lie far left, so the locus shows sigma from -20 to 2 /s.
void eigen_page(const wagon::EigenResult& R, const std::string& params, const std::string& links, const std::filesystem::path& dir) {
  // One series per family (the first part of the name, without phase): a legend a reader can use.
  auto family = [](std::string n) {
    for (const char* cut : {" + ", " (", ","})
      if (const auto i = n.find(cut); i != std::string::npos) n = n.substr(0, i);
    return n;
  };
  std::map<std::string, std::pair<report::Series, report::Series>> by_name;
  for (const auto& P : R.points)
    for (const auto& m : P.modes) {
      if (m.neutral || m.frequency_hz > 15) continue;
      auto [it, fresh] = by_name.try_emplace(family(m.name));
      auto& [locus, zeta] = it->second;
      if (fresh) {
        const int c = static_cast<int>(by_name.size()) - 1;
        const std::string style = "points pt " + std::to_string(5 + 2 * (c / 7)) + " ps 0.7";
        locus = {it->first, {}, {}, {}, style, c};
        zeta = {it->first, {}, {}, {}, style, c};
      }
      locus.x.push_back(m.lambda.real()), locus.y.push_back(m.frequency_hz);
      zeta.x.push_back(P.speed_kmh), zeta.y.push_back(m.damping_ratio);
    }
  report::Panel locus{"root locus, " + format_double(R.points.front().speed_kmh) + " to " + format_double(R.points.back().speed_kmh) + " km/h",
                      "real part sigma [1/s]", "frequency [Hz]", "", {}, false, 1.0};
  locus.xrange = std::pair{-20.0, 2.0};
  locus.yrange = std::pair{0.0, 8.0};
  locus.key = "outside right top box";
  report::Panel damping{"damping ratio of the modes below 15 Hz (zeta = 1: aperiodic)", "speed [km/h]", "damping ratio zeta [-]", "", {}, false, 1.0};
  damping.yrange = std::pair{-0.1, 1.05};
  damping.key = "outside right top box";
  for (auto& [name, s] : by_name) locus.series.push_back(s.first), damping.series.push_back(s.second);
  const auto f = report::render({"eigen", "Linear stability, links " + links, {locus, damping}, 1000, 900}, dir);
  if (!f.ok) std::cerr << "warning: the root-locus figure could not be made: " << f.error << "\n";
  const std::string name = std::filesystem::path(params).stem().string();
  std::string body = "<p><a href=\"../index.html\">&larr; index</a></p><h1>Linear stability: " + report::html_escape(name) +
                     "</h1>\n<p>" + report::html_escape(R.verdict) + "</p>\n";
  body += "<p>Eigenvalues of the running equations linearised about the centred state on tangent track (automatic "
          "differentiation through the contact table, creep law, links and body; links " + report::html_escape(links) +
          "). A mode is named by the coordinates holding most of its kinetic energy.</p>\n";
  if (f.ok)
    body += "<figure><img src=\"" + f.svg.filename().string() + "\"><figcaption>root locus and damping ratios (<a href=\"" +
            f.png.filename().string() + "\">PNG</a>; data: <a href=\"eigen-modes.csv\">modes</a>, <a href=\"eigen.json\">JSON</a>)</figcaption></figure>\n";
  else body += "<p class=bad>Figure not made: " + report::html_escape(f.error) + "</p>\n";
  body += "<table id=eigen><tr><th>speed [km/h]</th><th class=l>least damped mode</th><th>f [Hz]</th><th>sigma [1/s]</th><th>zeta [-]</th></tr>\n";
  for (const auto& P : R.points) {
    const wagon::Mode* best = wagon::least_damped(P);
    if (!best) continue;
    body += "<tr><td>" + num::plain(P.speed_kmh, 4) + "</td><td class=l>" + report::html_escape(best->name) + "</td><td>" +
            num::plain(best->frequency_hz, 4) + "</td><td>" + num::plain(best->lambda.real(), 4) + "</td><td>" + num::plain(best->damping_ratio, 4) +
            "</td></tr>\n";
  }
  body += "</table>\n";
  io::write_file_atomic(dir / "index.html", report::html_page("uicfit linear stability: " + name, body));
  io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Linear stability: " + name + " (" + R.verdict + ")"}}.dump() + "\n");
}

int run_eigen(RunOptions o) {
  Prepared prep = prepare(o);
  auto& P = prep.P;
  auto& rs = prep.rs;
  const wagon::FreightWagon w(P);
  o.es.links = wagon::link_linearisation_named(o.links);
  const auto R = wagon::eigen_study(w, rs, o.es, progress_line);
  const std::filesystem::path dir = out_folder(o);
  std::string csv = "speed_kmh,mode,name,dominant,energy_share,sigma_per_s,omega_rad_s,frequency_hz,damping_ratio\n";
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& Pt : R.points) {
    nlohmann::json modes = nlohmann::json::array();
    for (size_t i = 0; i < Pt.modes.size(); ++i) {
      const auto& m = Pt.modes[i];
      csv += format_double(Pt.speed_kmh) + "," + std::to_string(i) + ",\"" + m.name + "\"," + m.dominant + "," + format_double(m.share) + "," +
             format_double(m.lambda.real()) + "," + format_double(m.lambda.imag()) + "," + format_double(m.frequency_hz) + "," +
             format_double(m.damping_ratio) + "\n";
      modes.push_back({{"name", m.name}, {"dominant", m.dominant}, {"energy_share", m.share}, {"sigma_per_s", m.lambda.real()},
                       {"omega_rad_s", m.lambda.imag()}, {"frequency_hz", m.frequency_hz}, {"damping_ratio", m.damping_ratio},
                       {"neutral", m.neutral}});
    }
    pts.push_back({{"speed_kmh", Pt.speed_kmh}, {"max_sigma_per_s", Pt.max_real}, {"modes", modes}});
  }
  nlohmann::json crit;
  if (R.critical_mode)
    crit = {{"name", R.critical_mode->name}, {"frequency_hz", R.critical_mode->frequency_hz}, {"dominant", R.critical_mode->dominant}};
  nlohmann::json js{{"params", o.params},
                    {"links", o.links},
                    {"creep_law", P.values().creep_law},
                    {"from_kmh", o.es.from_kmh},
                    {"to_kmh", o.es.to_kmh},
                    {"step_kmh", o.es.step_kmh},
                    {"critical_kmh", R.critical_kmh ? nlohmann::json(*R.critical_kmh) : nlohmann::json()},
                    {"critical_mode", crit},
                    {"verdict", R.verdict},
                    {"speeds", pts}};
  io::write_file_atomic(dir / "eigen-modes.csv", csv);
  io::write_file_atomic(dir / "eigen.json", js.dump(2) + "\n");
  eigen_page(R, o.params, o.links, dir);
  std::printf("linear stability of %s (links %s, creep law %s)\n", o.params.c_str(), o.links.c_str(), P.values().creep_law.c_str());
  std::printf("  %s\n", R.verdict.c_str());
  std::cerr << "wrote " << (dir / "eigen.json").string() << ", eigen-modes.csv, the root-locus figure and index.html\n";
  return kExitOk;
}

// --from, --to, --step in km/h (the critical speed goes down from --from, eigen up).
void speed_range(CLI::App* s, double& from, double& to, double& step, const std::string& from_is, const std::string& to_is) {
  s->add_option("--from", from, from_is + " speed [km/h]")->check(CLI::PositiveNumber);
  s->add_option("--to", to, to_is + " speed [km/h]")->check(CLI::PositiveNumber);
  s->add_option("--step", step, "speed step [km/h]")->check(CLI::PositiveNumber);
}

void shared_options(CLI::App* s, RunOptions& o) {
  s->add_option("--params", o.params, "wagon parameter set (TOML) with a [contact] section")->required()->check(CLI::ExistingFile);
  s->add_option("--wheel-profile,--wheel-csv", o.wheel_csv, "wheel profile (MiniProf .whl, SIMPACK .prw or CSV y_mm,z_mm) instead of the built-in S1002")->check(CLI::ExistingFile);
  s->add_option("--rail-profile,--rail-csv", o.rail_csv, "rail profile (MiniProf .ban, SIMPACK .prr or CSV y_mm,z_mm) instead of the built-in UIC60")->check(CLI::ExistingFile);
  s->add_option("--creep-law", o.creep_law, "override the parameter file's creep law: she | polach | linear")
      ->check(CLI::IsMember({"she", "polach", "linear"}));
  s->add_option("--cache", o.cache, "contact-table cache folder [default: $UICFIT_CACHE_DIR or ~/.cache/uicfit]");
  s->add_flag("--no-cache", o.no_cache, "build the contact table without reading or writing the cache");
  s->add_option("--rtol", o.rtol, "CVODE relative tolerance [-]");
  s->add_option("--velocity-atol-rate", o.velocity_atol_rate,
                "CVODE absolute tolerance of the velocities per that of the positions [1/s] (default 2 pi x 10 Hz; "
                "0: one absolute tolerance for both, as before issue #17)")
      ->check(CLI::NonNegativeNumber);
  s->add_option("--rate", o.rate, "output sample rate [Hz]");
  s->add_option("--threshold", o.threshold_mm, "lateral wheelset amplitude counted as hunting (a limit cycle) [mm]");
  s->add_option("--threads", o.threads, "worker threads (contact table, independent runs)");
}
// The track's irregularities (wagon run and wagon curve).
void irregularity_options(CLI::App* s, RunOptions& o) {
  s->add_option("--irregularity", o.irregularity, "lateral alignment: none | bump | sine | random")
      ->check(CLI::IsMember({"none", "bump", "sine", "random"}));
  s->add_option_function<double>(
       "--amplitude", [&o](const double& mm) { o.amplitude_mm = mm; },
       "alignment amplitude [mm]: bump or sine (default 5), random RMS (default: the spectrum's own level)")
      ->check(CLI::PositiveNumber);
  s->add_option("--wavelength", o.wavelength, "bump length or sine wavelength [m]");
  s->add_option("--vertical", o.vertical, "vertical irregularity (both rails): none | random (at the spectrum's level)")
      ->check(CLI::IsMember({"none", "random"}));
  s->add_option("--cross-level", o.cross_level, "cross-level irregularity (right rail over left): none | random (at the spectrum's level)")
      ->check(CLI::IsMember({"none", "random"}));
  s->add_option("--quality", o.quality,
                "level of the ORE B176 spectrum of the random irregularities: low (good track) | high (poor track)")
      ->check(CLI::IsMember({"low", "high"}));
  s->add_option("--track-file", o.track_file,
                "measured track geometry: CSV chainage_m,alignment_mm,vertical_mm,cross_level_mm[,gauge_mm] (the gauge is read, not simulated)")
      ->check(CLI::ExistingFile);
  s->add_option("--seed", o.seed, "seed of the random irregularities");
}

void hdf5_option(CLI::App* s, RunOptions& o) {
  s->add_option("--hdf5", o.hdf5, "also write the trace as HDF5: /trace/<column>, every dataset with its SI unit and meaning as attributes");
}

void settle_option(CLI::App* s, RunOptions& o) {
  s->add_option("--settle", o.settle_s, "start of the run excluded from the EN 14363 statistics [s] (the start-up transient)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

using Shared = std::shared_ptr<RunOptions>;

void add_run(CLI::App* wg, const Shared& o, Action& run) {
  auto* rn = wg->add_subcommand(
      "run",
      "The wagon running at constant speed on tangent or curved track, with an optional lateral\n"
      "alignment irregularity. Writes per sample: t [s], track position s [m], speed V [m/s], body\n"
      "motion [m, rad], wheelset lateral (absolute ws_y and relative to the track ws_u) [m] and yaw\n"
      "[rad], per wheel Q, Y [N] and Y/Q [-] (EN 14363: Y the force of the wheel on the rail,\n"
      "positive outward on each wheel), normal force N [N] and contact angle [rad], the track shift\n"
      "force sumY per wheelset [N] (the wheelset's force on the track, positive to the left), and per box the\n"
      "link forces [N] and phases (0 stick, 1 slip+, -1 slip-). A summary JSON beside it: the EN 14363\n"
      "quantities over the run after the settling time (per wheel Y, Q, (Y/Q)_2m; (sum Y)_2m; the\n"
      "band-passed sum Y's 100 m sliding RMS) with their limits and the one verdict, passed or failed;\n"
      "the wheelsets' amplitudes and dominant frequency, with the limit-cycle diagnostic.");
  shared_options(rn, *o);
  rn->add_option("--until-settled", o->until_settled_s,
                 "continue the run in 10 s steps until the leading wheelset's amplitude and frequency settle (5 % and "
                 "0.05 Hz over two successive 5 s windows), at most this long [s]; the summary says 'not settled' with the "
                 "trend otherwise")
      ->check(CLI::NonNegativeNumber);
  settle_option(rn, *o);
  rn->add_option("--speed", o->speed, "speed [km/h]")->required()->check(CLI::PositiveNumber);
  rn->add_option("--duration", o->duration, "simulated time [s]")->check(CLI::PositiveNumber);
  rn->add_option("--track", o->track, "tangent | curve")->check(CLI::IsMember({"tangent", "curve"}));
  rn->add_option("--radius", o->radius, "curve radius [m]; positive curving left, negative right");
  rn->add_option("--cant", o->cant_mm, "track cant (superelevation) [mm] over 1500 mm, raising the curve's outer rail (the right rail of a left curve, --radius > 0)");
  irregularity_options(rn, *o);
  rn->add_option("--y0", o->y0_mm, "initial lateral displacement of the leading wheelset [mm]");
  rn->add_option("--out", o->out, "output CSV")->required();
  hdf5_option(rn, *o);
  rn->add_option("--summary", o->summary, "summary JSON [default: the output's name with .json]");
  rn->callback([o, &run] { run = [o] { return run_run(*o); }; });
}

void add_curve(CLI::App* wg, const Shared& o, Action& run) {
  auto* cv = wg->add_subcommand(
      "curve",
      "The wagon through a curve with transitions at constant speed: tangent (long enough for the\n"
      "settling time), a clothoid of --transition m with a linear cant ramp, the full curve of\n"
      "--radius and --cant over --curve-length m, the same transition out, and 20 m of tangent. The\n"
      "speed is --speed, or the one that gives --cant-deficiency. Assessed after --settle s as 'wagon\n"
      "run' is, and over the full curve (both wheelsets on it) the quasi-static values of EN 14363\n"
      "(20 Hz low-pass, 50 % value): Y_qst and Q_qst per wheel against their limits, (sum Y)_qst per\n"
      "wheelset beside -(M + 2 m_w) a_q, and the carbody's quasi-static lateral acceleration; the\n"
      "curve's test zone. Writes curve.csv (the trace), curve.json, a figure along the track and\n"
      "index.html to --out.");
  shared_options(cv, *o);
  cv->add_option("--radius", o->curve.radius, "curve radius [m]; positive curving left, negative right")->required();
  cv->add_option("--cant", o->cant_mm, "cant (superelevation) of the full curve [mm] over 1500 mm, raising the outer rail")
      ->check(CLI::NonNegativeNumber);
  cv->add_option("--transition", o->curve.transition, "length of each transition (clothoid and linear cant ramp) [m]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cv->add_option("--curve-length", o->curve.length, "length of the full curve [m]")->capture_default_str()->check(CLI::PositiveNumber);
  cv->add_option("--lead", o->curve.lead, "tangent before the entry transition [m] (default: the settling time's run + 10 m)")
      ->check(CLI::NonNegativeNumber);
  auto* sp = cv->add_option("--speed", o->speed, "speed [km/h]")->check(CLI::PositiveNumber);
  cv->add_option("--cant-deficiency", o->cant_deficiency_mm, "the cant deficiency to run at [mm] (instead of --speed)")->excludes(sp);
  settle_option(cv, *o);
  irregularity_options(cv, *o);
  cv->add_option("--out", o->out_dir, "output folder")->required();
  hdf5_option(cv, *o);
  cv->callback([o, sp, &run] {
    if (!sp->count()) o->speed = -1;  // run_curve takes it from the cant deficiency, or says what is missing
    run = [o] { return run_curve(*o); };
  });
}

void add_critical_speed(CLI::App* wg, const Shared& o, Action& run) {
  auto* cs = wg->add_subcommand(
      "critical-speed",
      "The critical speed on ideal tangent track: (1) the speed-ramp method, hunting from a large\n"
      "disturbance at --from, then the speed falls slowly to --to; where the wheelsets' amplitude\n"
      "drops below --threshold the hunting has died out; (2) a speed-step bifurcation diagram: at\n"
      "each step from --from down to --to the run continues from the end of the step above\n"
      "(limit-cycle branch) and, separately, starts from a small disturbance (branch near the\n"
      "centre). Reports the two steps that bracket the end of the hunting branch. Writes\n"
      "critical-speed.json, critical-speed-steps.csv, critical-speed-ramp.csv and a figure to --out.");
  shared_options(cs, *o);
  speed_range(cs, o->cs.from_kmh, o->cs.to_kmh, o->cs.step_kmh, "highest", "lowest");
  cs->add_option("--decel", o->cs.decel_kmh_s, "speed ramp [km/h per s]")->check(CLI::PositiveNumber);
  cs->add_option("--settle", o->cs.settle_s, "time at the start speed before the ramp [s]");
  cs->add_option("--step-duration", o->cs.step_duration_s, "least simulated time per speed step [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cs->add_option("--step-max", o->cs.step_max_s,
                 "most simulated time per speed step [s]: each step continues in 5 s pieces until its amplitude and frequency "
                 "settle (5 % and 0.05 Hz over two 5 s windows); at most --step-duration: fixed steps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cs->add_option("--disturbance", o->disturbance_mm, "initial lateral displacement of the leading wheelset [mm]");
  cs->add_option("--small-disturbance", o->small_mm, "the small disturbance of the branch near the centre [mm]");
  cs->add_option("--out", o->out_dir, "output folder")->required();
  cs->callback([o, &run] { run = [o] { return run_critical(*o); }; });
}

void add_eigen(CLI::App* wg, const Shared& o, Action& run) {
  auto* eg = wg->add_subcommand(
      "eigen",
      "Linear stability on ideal tangent track: the running equations linearised about the centred\n"
      "state (automatic differentiation through contact table, creep law, links and body), the\n"
      "eigenvalues at each speed from --from to --to, each mode's frequency [Hz], damping ratio [-]\n"
      "and name (from the coordinates holding most of its kinetic energy), and the linear critical\n"
      "speed where the first mode's real part crosses zero (bisection to 0.01 km/h). --links stuck\n"
      "holds every slider (k + k1), slipping lets them slide (k alone). Writes eigen.json,\n"
      "eigen-modes.csv, a root-locus figure and index.html to --out.");
  shared_options(eg, *o);
  speed_range(eg, o->es.from_kmh, o->es.to_kmh, o->es.step_kmh, "lowest", "highest");
  eg->add_option("--links", o->links, "the links in the linearisation: stuck | slipping")->check(CLI::IsMember({"stuck", "slipping"}));
  eg->add_option("--out", o->out_dir, "output folder")->required();
  eg->callback([o, &run] { run = [o] { return run_eigen(*o); }; });
}
}  // namespace

// The four subcommands share one options object: only the chosen one's callback runs.
void add_wagon_running(CLI::App* wg, Action& run) {
  auto o = std::make_shared<RunOptions>();
  add_run(wg, o, run);
  add_curve(wg, o, run);
  add_critical_speed(wg, o, run);
  add_eigen(wg, o, run);
}

}  // namespace uicfit::cli
