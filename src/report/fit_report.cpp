#include "report/fit_report.hpp"

#include "fit/fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/param_spec.hpp"
#include "fit/cycles.hpp"
#include "fit/model_selection.hpp"
#include "fit/result_json.hpp"
#include "io/measurement.hpp"
#include "io/text_file.hpp"
#include "uicfit/version.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string html_page(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + html_escape(title) +
         "</title>\n<style>body{font-family:Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;color:#222}"
         "table{border-collapse:collapse;margin:0.8em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
         "th{background:#eee}td.l,th.l{text-align:left}.warn{color:#a40}.bad{color:#b00;font-weight:bold}"
         ".ok{color:#070}img{max-width:100%;border:1px solid #ddd}code{background:#f4f4f4}"
         "figure{margin:1em 0}figcaption{font-size:90%;color:#555}pre{white-space:pre-wrap;overflow-wrap:anywhere}"
         "td:not(.l){white-space:nowrap}td.l{overflow-wrap:break-word}</style></head>\n<body>\n" +
         body + "\n<hr><p style=\"font-size:80%;color:#777\">uicfit " + kVersion + " (" + kGitCommit +
         ")</p></body></html>\n";
}

std::string html_number(double v, int prec) { return std::isfinite(v) ? num::plain(v, prec) : "&ndash;"; }

namespace {
// End (exclusive) of a decay's -m a samples worth drawing: the differentiator's last half
// window has one-sided weights, whose noise gain draws a spike at the record's end.
size_t differentiated_end(const fit::FitSeries& s) { return s.t.size() - std::min<size_t>(s.t.size(), static_cast<size_t>(s.sg_half)); }
}  // namespace

// The loop: the fitted element's force against the measured one, from the release on (the held
// part is no loop) and without the differentiator's last half window (its one-sided end
// weights are noisy); a decay's own force channel, when it has one, beside -m a.
FigureRef loop_figure(const fit::FitSeries& s, const fs::path& dir, const TestComparison* c) {
  Figure lp{s.test + "-loop", s.test + ": hysteresis loop, restoring force against displacement", {}, 960, 600};
  Panel p{"", "displacement (element coordinates) [mm]", "restoring force [kN]", "", {}, false, 1.0};
  const bool decay = s.kind == "decay";
  Series meas{decay ? "measured (-m a)" : "measured", {}, {}, {}, decay ? "lines lw 0.8" : "points pt 7 ps 0.3", 0};
  Series fitted{"fitted", {}, {}, {}, "lines lw 1.5", 1};
  Series channel{"measured (force channel)", {}, {}, {}, "lines lw 0.8", 4};
  const size_t from = decay ? std::min(s.release_index, s.t.size()) : 0;
  const size_t to = decay ? differentiated_end(s) : s.t.size();
  for (size_t i = from; i < to; ++i) {
    meas.x.push_back(s.x_elem[i] * 1e3), meas.y.push_back(s.F_meas[i] * 1e-3);
    if (!s.F_channel.empty()) channel.x.push_back(s.x_elem[i] * 1e3), channel.y.push_back(s.F_channel[i] * 1e-3);
  }
  for (size_t i = from; i < s.t.size(); ++i) fitted.x.push_back(s.x_elem_fit[i] * 1e3), fitted.y.push_back(s.F_fit[i] * 1e-3);
  std::string caption = "Hysteresis loop overlay. " + s.note + ".";
  if (c && !c->env_lo.empty()) {
    // Noise envelope first, the measured loop drawn last, on top.
    Series lo{"noise band 2.5-97.5 %", {}, {}, {}, "lines lw 1", 7}, hi{"", {}, {}, {}, "lines lw 1", 7};
    const size_t env_first = s.t.size() - c->env_x.size();  // the sample of the envelope's first point
    for (size_t i = 0; i < c->env_lo.size() && i < c->env_x.size(); ++i) {
      if (env_first + i < from) continue;
      if (env_first + i >= to) break;
      lo.x.push_back(c->env_x[i] * 1e3), lo.y.push_back(c->env_lo[i] * 1e-3);
      hi.x.push_back(c->env_x[i] * 1e3), hi.y.push_back(c->env_hi[i] * 1e-3);
    }
    p.series = {lo, hi, fitted, meas};
    caption += " The grey lines bound the force of " + std::to_string(std::min(c->realisations, 100)) +
               " noise realisations of the fitted test through the measured pipeline (2.5 and 97.5 % at each sample).";
  } else {
    p.series = {meas, fitted};
  }
  if (!channel.x.empty()) {
    p.series.push_back(channel);
    caption += " The record's own force channel is drawn beside -m a: it shows the release peak that the differentiator rounds.";
  }
  lp.panels = {p};
  return {caption, render(lp, dir)};
}

std::vector<FigureRef> test_figures(const fit::FitSeries& s, const fs::path& dir, const TestComparison* c) {
  std::vector<FigureRef> out;
  const std::string stem = s.test;
  if (s.kind == "decay") {
    Figure th{stem + "-time", s.test + ": displacement, measured and fitted", {}, 960, 640};
    Panel p{"", "time [s]", "displacement [mm]", "", {}, false, 2.0};
    Series meas{"measured", s.t, {}, {}, "points pt 7 ps 0.25", 0}, fitted{"fitted", s.t, {}, {}, "lines lw 1.5", 1};
    for (size_t i = 0; i < s.t.size(); ++i) meas.y.push_back(s.x_meas[i] * 1e3), fitted.y.push_back(s.x_fit[i] * 1e3);
    p.series = {meas, fitted};
    Panel r{"residual (measured - fitted)", "time [s]", "residual [µm]", "", {}, false, 1.0};
    Series rs{"residual", s.t, {}, {}, "lines lw 0.8", 2};
    for (double v : s.residual) rs.y.push_back(v * 1e6);
    r.series = {rs};
    th.panels = {p, r};
    out.push_back({"Time history, measured against fitted, with the residual below.", render(th, dir)});
  }
  out.push_back(loop_figure(s, dir, c));
  if (s.kind == "decay") {
    // Zoom on the final stick cycles: the last fifth of the record, off-centre oscillation.
    const size_t from = s.t.size() * 4 / 5;
    Figure z{stem + "-loop-zoom", s.test + ": final stick cycles (zoom)", {}, 960, 560};
    Panel p{"the oscillation need not be centred on the element origin (0)", "displacement (element coordinates) [mm]",
            "restoring force [kN]", "", {}, false, 1.0};
    Series meas{"measured", {}, {}, {}, "lines lw 0.8", 0}, fitted{"fitted", {}, {}, {}, "lines lw 1.5", 1};
    Series origin{"element origin", {0.0, 0.0}, {}, {}, "lines dt 2 lw 1", 6};
    double fmin = 1e300, fmax = -1e300;
    const size_t to = differentiated_end(s);
    for (size_t i = from; i < s.t.size(); ++i) {
      if (i < to) meas.x.push_back(s.x_elem[i] * 1e3), meas.y.push_back(s.F_meas[i] * 1e-3);
      fitted.x.push_back(s.x_elem_fit[i] * 1e3), fitted.y.push_back(s.F_fit[i] * 1e-3);
      fmin = std::min(fmin, s.F_fit[i] * 1e-3), fmax = std::max(fmax, s.F_fit[i] * 1e-3);
    }
    origin.y = {fmin, fmax};
    // The origin inside the frame, not on its edge where the axis hides it.
    double xlo = 0, xhi = 0;
    for (double x : fitted.x) xlo = std::min(xlo, x), xhi = std::max(xhi, x);
    const double pad = 0.05 * std::max(xhi - xlo, 1e-3);
    p.xrange = std::pair{xlo - pad, xhi + pad};
    p.series = {meas, fitted, origin};
    z.panels = {p};
    out.push_back({"Zoom of the final stick cycles: harmonic motion about a shifted centre (seed, ch. 8).", render(z, dir)});
    Figure t3{stem + "-trace3d", s.test + ": state trace of the fitted model", {}, 900, 700};
    Panel p3{"", "velocity [m/s]", "displacement [mm]", "slider force [kN]", {}, true, 1.0};
    Series tr{"fitted (v, x, f)", {}, {}, {}, "lines lw 1", 0};
    for (size_t i = 0; i < s.t.size(); ++i)
      tr.x.push_back(s.v_fit[i]), tr.y.push_back(s.x_elem_fit[i] * 1e3), tr.z.push_back(s.f_fit[i] * 1e-3);
    p3.series = {tr};
    t3.panels = {p3};
    out.push_back({"3-D trace of velocity, displacement and slider force (cf. the seed's figure 8.5): the force "
                   "plateaus at ±T0 while slipping.",
                   render(t3, dir)});
  }
  return out;
}

std::vector<Measurement> load_fit_measurements(const fit::FitResult& r, const fs::path& fit_dir,
                                               std::vector<std::string>& notes) {
  std::vector<Measurement> ms;
  for (const auto& src : r.sources) {
    fs::path p = src.csv;
    if (!fs::exists(p) && p.is_relative()) p = fit_dir.parent_path() / src.csv;
    if (!fs::exists(p))
      throw Error(Location{src.csv}, "measurement of fit '" + r.name + "' not found (looked in the working folder and beside " +
                                         fit_dir.string() + ")");
    const std::string sha = io::sha256_file(p);
    if (sha != src.csv_sha256)
      notes.push_back(p.string() + " has changed since the fit (SHA-256 " + sha + ", fit used " + src.csv_sha256 + ")");
    ms.push_back(read_measurement(p));
  }
  return ms;
}

namespace {

// "40 (test A), 12 (test B)": the Newey-West bandwidth per test.
std::string bandwidth_text(const fit::FitResult& r) {
  std::string s;
  for (size_t i = 0; i < r.hac_bandwidth.size(); ++i)
    s += (i ? ", " : "") + std::to_string(r.hac_bandwidth[i]) + (i < r.tests.size() && r.tests.size() > 1 ? " (" + r.tests[i] + ")" : "");
  return s;
}

// Values to their standard error's two digits, each with its unit; the combination T0 / k1 and
// T0 / k (lengths) in mm.
std::string param_table(const fit::FitResult& r) {
  std::ostringstream o;
  const bool profiled = std::any_of(r.params.begin(), r.params.end(), [](const fit::ParamEstimate& p) { return p.profiled; });
  const bool hac = r.interval == "newey-west";
  if (hac)
    o << "<p class=warn>The residuals are correlated (model mismatch): the errors and intervals below are Newey&ndash;West's (Bartlett "
         "kernel, bandwidth " << html_escape(bandwidth_text(r)) << " samples by Andrews' AR(1) rule), not the white-noise Wald ones, "
         "which would be overconfident; both are listed.</p>\n";
  o << "<table id=parameters><tr><th class=l>parameter</th><th>value &plusmn; std. error</th><th>95 % interval (" << (hac ? "Newey&ndash;West" : "Wald")
    << ")</th><th>std. error (Wald)</th><th>std. error (Newey&ndash;West)</th>"
    << (profiled ? "<th>95 % interval (profile)</th>" : "") << "<th class=l>status</th></tr>\n";
  for (const auto& p : r.params) {
    std::string status = p.fixed ? "fixed" : (p.identifiable ? "identified" : "<span class=bad>not identifiable</span>");
    if (p.at_bound) status += " <span class=warn>(at bound)</span>";
    const double se = p.std_error.value_or(NAN);
    std::string value = p.identifiable || p.fixed ? num::pm(p.value, se, p.unit) : "<span class=bad>n.i.</span>";
    if (!p.identifiable && p.lower_bound) value = "&ge; " + num::with_unit(*p.lower_bound, p.unit);
    auto interval = [&](const std::string& lo, const std::string& hi) { return lo + " &hellip; " + hi + " " + p.unit; };
    o << "<tr><td class=l><b>" << p.name << "</b></td><td>" << value << "</td><td>"
      << (p.ci95 ? interval(num::rounded_like((*p.ci95)[0], se), num::rounded_like((*p.ci95)[1], se)) : "&ndash;") << "</td>";
    auto err = [&](const std::optional<double>& e) { return e ? num::with_unit(*e, p.unit, 2) : std::string("&ndash;"); };
    o << "<td>" << err(p.wald_se) << "</td><td>" << err(p.hac_se) << "</td>";
    if (profiled) {
      auto side = [&](const std::optional<double>& v, const char* inf) { return v ? num::rounded_like(*v, se) : std::string(inf); };
      o << "<td>" << (p.profiled ? interval(side(p.profile_lo, "&minus;&infin;"), side(p.profile_hi, "+&infin;")) : "&ndash;") << "</td>";
    }
    o << "<td class=l>" << status << (p.note.empty() ? "" : "<br><small>" + html_escape(p.note) + "</small>") << "</td></tr>\n";
  }
  o << "</table>\n";
  if (!r.combinations.empty()) {
    o << "<p>Identifiable combinations:</p><table id=combinations><tr><th class=l>combination</th><th>value &plusmn; std. error</th></tr>\n";
    for (const auto& c : r.combinations) o << "<tr><td class=l>" << c.name << "</td><td>" << num::shown_pm(c.value, c.std_error, c.unit) << "</td></tr>\n";
    o << "</table>\n";
  }
  if (!r.loops.empty()) {
    // Loop quantities of the fitted element (friction/loop_quantities.hpp), 95 % = 1.96 SE.
    o << "<p>Loop quantities of the fitted " << html_escape(r.element)
      << " link (quasi-static steady cycles; the damper adds &pi; c &omega; A<sup>2</sup> per cycle at &omega;):</p>"
         "<table id=loops><tr><th class=l>quantity</th><th>amplitude [mm]</th><th>value &plusmn; std. error</th><th>95 % interval</th></tr>\n";
    for (const auto& q : r.loops) {
      o << "<tr><td class=l>" << q.name << "</td><td>" << (q.amplitude > 0 ? num::plain(q.amplitude * 1e3, 4) : std::string("&ndash;")) << "</td><td>";
      if (q.std_error)
        o << num::shown_pm(q.value, *q.std_error, q.unit) << "</td><td>" << num::shown(q.value - 1.96 * *q.std_error, q.unit) << " &hellip; "
          << num::shown(q.value + 1.96 * *q.std_error, q.unit);
      else
        o << num::shown(q.value, q.unit) << "</td><td>not identified by the records";
      o << "</td></tr>\n";
    }
    o << "</table>\n";
  }
  o << "<p>Correlation matrix (identified parameters):</p><table id=correlation><tr><th>[-]</th>";
  for (const auto& n : r.corr_names) o << "<th>" << n << "</th>";
  o << "</tr>\n";
  for (size_t i = 0; i < r.correlation.size(); ++i) {
    o << "<tr><th>" << r.corr_names[i] << "</th>";
    for (double v : r.correlation[i]) o << "<td>" << num::plain(v, 3) << "</td>";
    o << "</tr>\n";
  }
  o << "</table>\n";
  return o.str();
}

// "8: 5 reached the best cost, 3 abandoned as dominated" (within 1e-9 of the best cost).
std::string starts_summary(const fit::FitResult& r) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& s : r.start_outcomes) best = std::min(best, s.cost);
  int reached = 0, abandoned = 0;
  for (const auto& s : r.start_outcomes) {
    abandoned += s.abandoned;
    reached += std::abs(s.cost - best) <= 1e-9 * std::abs(best);
  }
  std::string out = std::to_string(r.starts);
  if (r.start_outcomes.empty()) return out;
  out += ": " + std::to_string(reached) + " reached the best cost";
  if (abandoned)
    out += ", " + std::to_string(abandoned) + " abandoned as dominated (above " + num::plain(fit::kDominatedFactor) +
           " x the physics start's optimum after " + std::to_string(fit::kDominatedAfter) + " iterations)";
  return out;
}

std::string diagnostics_html(const fit::FitResult& r) {
  std::ostringstream o;
  o << "<table id=diagnostics><tr><th class=l>quantity</th><th class=l>value</th></tr><tr><td class=l>converged</td><td class=l>"
    << (r.converged ? "<span class=ok>yes</span>" : "<span class=bad>NO</span>") << "</td></tr>"
    << (r.outcome.empty() ? "" : "<tr><td class=l>outcome</td><td class=l>" + html_escape(fit::outcome_label(r)) + "</td></tr>")
    << "<tr><td class=l>termination</td><td class=l>" << html_escape(r.termination) << "</td></tr>"
    << "<tr><td class=l>iterations (best start)</td><td class=l>" << r.iterations << "</td></tr>"
    << "<tr><td class=l>starts</td><td class=l>" << starts_summary(r) << "</td></tr>"
    << "<tr><td class=l>final gradient norm (max, scaled)</td><td class=l>" << num::plain(r.gradient_norm, 3) << " [-]</td></tr>"
    << "<tr><td class=l>active bounds</td><td class=l>" << (r.active_bounds.empty() ? "none" : "") ;
  for (const auto& b : r.active_bounds) o << b << " ";
  const double to_display = r.data_unit == "m" ? 1e6 : 1.0;
  const char* data_unit = r.data_unit == "m" ? "µm" : r.data_unit == "sigma" ? "noise sigmas" : "N";
  o << "</td></tr><tr><td class=l>residual RMS / noise</td><td class=l>" << num::ratio(r.residual_rms / r.noise_sigma) << " ("
    << num::with_unit(r.residual_rms * to_display, data_unit, 3) << " / " << num::with_unit(r.noise_sigma * to_display, data_unit, 3)
    << ")</td></tr>"
    << "<tr><td class=l>zero shift</td><td class=l>" << r.zero_shift << "</td></tr>"
    << "<tr><td class=l>loss</td><td class=l>" << r.loss << "</td></tr></table>\n";
  o << "<table id=residual-tests><tr><th class=l>test</th><th>RMS / noise [-]</th><th>runs z [-]</th><th>lag-1 autocorr. [-]</th>"
       "<th>low-freq. z (active window) [-]</th><th class=l>systematic misfit</th></tr>\n";
  for (const auto& d : r.diagnostics)
    o << "<tr><td class=l>" << d.test << "</td><td>" << num::ratio(d.residual_rms / d.noise_sigma) << "</td><td>" << num::plain(d.runs_z, 3)
      << "</td><td>" << num::plain(d.lag1_autocorr, 3) << "</td><td>" << num::plain(d.lowfreq_z, 3) << "</td><td class=l>"
      << (d.systematic_misfit ? "<span class=bad>yes</span>" : "no") << "</td></tr>\n";
  o << "</table>\n";
  if (!r.warnings.empty()) {
    o << "<ul>";
    for (const auto& w : r.warnings) o << "<li class=warn>" << html_escape(w) << "</li>";
    o << "</ul>\n";
  }
  return o.str();
}

}  // namespace

std::string metrics_html(const TestComparison& c) {
  std::ostringstream o;
  const bool bands = c.realisations > 0;
  if (bands) o << "<p class=" << (c.consistent ? "ok" : "bad") << "><b>" << html_escape(verdict_line(c)) << "</b></p>\n";
  o << "<table id=\"compare-" << html_escape(c.test) << "\" class=compare><tr><th class=l>metric</th><th class=l>unit</th><th>measured</th><th>"
    << (bands ? "fitted, with this record's noise (median)" : "fitted") << "</th>"
    << (bands ? "<th>noise band 2.5&ndash;97.5 %</th><th class=l>verdict</th>" : "") << "</tr>\n";
  for (const auto& r : c.rows) {
    const RowText t = row_text(r, bands);
    const char* cls = t.verdict == "within noise" ? "ok" : (t.verdict == "not judged" ? "warn" : "bad");
    o << "<tr><td class=l>" << html_escape(t.name) << "</td><td class=l>" << html_escape(t.unit) << "</td><td>" << t.measured << "</td><td>"
      << t.fitted << (t.noise_free.empty() ? "" : "<br><small>noise-free " + t.noise_free + "</small>") << "</td>";
    if (bands)
      o << "<td>" << t.band << "</td><td class=l><span class=" << cls << ">" << t.verdict << "</span>"
        << (t.note.empty() ? "" : "<br><small>" + html_escape(t.note) + "</small>") << "</td>";
    o << "</tr>\n";
  }
  o << "</table><p><small>" << html_escape(c.noise_note) << ". " << html_escape(c.force_note) << ". " << c.measured.cycles.size()
    << (c.decay ? " stick-cycle loops (maximum to maximum). The whole-decay energies are W = k (x_a^2 - x_b^2) / 2 between the turning "
                "points of the slipping half cycles (docs/loops.md). "
              : " loop cycles (maximum to maximum). ")
    << "A metric is judged when its band is narrower than its value; the test is "
       "consistent when no more judged metrics fall outside than noise alone would put there (binomial, 5 %) and none "
       "falls beyond twice its band. Per-cycle values are in summary.json.</small></p>\n";
  return o.str();
}

namespace {

// The profiles N ln(C / C_min) of the four parameters (and of T0 / k1 when a record never slipped,
// in mm) with the 95 % threshold and both intervals.
FigureRef profile_figure(const fit::FitResult& r, const fs::path& dir) {
  const int panels = static_cast<int>(std::count_if(r.params.begin(), r.params.end(), [](const fit::ParamEstimate& p) { return p.profiled; }) +
                                      r.profiled_combinations.size());
  Figure f{r.name + "-profiles", r.name + ": profile likelihood of each parameter", {}, 960, 100 + 200 * std::max(panels, 1)};
  auto panel = [&](const std::string& label, const std::vector<fit::ProfilePoint>& pts, std::optional<double> lo,
                   std::optional<double> hi, std::optional<std::array<double, 2>> wald, double factor) {
    Panel q{label, label, "N ln(C / C_min) [-]", "", {}, false, 1.0};
    Series prof{"profile", {}, {}, {}, "linespoints pt 7 ps 0.5", 0};
    for (const auto& pt : pts) prof.x.push_back(pt.value * factor), prof.y.push_back(pt.lr);
    if (prof.x.empty()) return;
    const double x0 = prof.x.front(), x1 = prof.x.back();
    Series thr{"95 % threshold", {x0, x1}, {fit::kProfileThreshold, fit::kProfileThreshold}, {}, "lines dt 2 lw 1", 3};
    q.series = {prof, thr};
    const double top = 2.5 * fit::kProfileThreshold;
    // Both kinds visible where they coincide: the Wald bars wide and to the top, the profile
    // bars narrow, drawn over them, to 80 % of the height.
    auto marks = [&](const std::string& title, std::optional<double> a, std::optional<double> b, int color, const char* style,
                     double height) {
      Series m{title, {}, {}, {}, style, color};
      for (const auto& v : {a, b})
        if (v) m.x.push_back(*v * factor), m.y.push_back(height);
      if (!m.x.empty()) q.series.push_back(m);
    };
    if (wald) marks("Wald interval", (*wald)[0], (*wald)[1], 2, "impulses lw 7", top);
    marks("profile interval", lo, hi, 1, "impulses lw 2", 0.8 * top);
    q.yrange = std::pair{0.0, top};
    q.key = "outside right top box";
    f.panels.push_back(q);
  };
  for (const auto& p : r.params)
    if (p.profiled) panel(p.name + " [" + p.unit + "]", p.profile, p.profile_lo, p.profile_hi, p.ci95, 1.0);
  for (const auto& c : r.profiled_combinations) panel(c.name + " [mm]", c.profile, c.lo, c.hi, std::nullopt, 1e3);
  return {"Profile likelihood: each parameter held, the others and the nuisances re-optimised; where the profile stays "
          "below the threshold the interval is open on that side (not identifiable there). Bars: profile and Wald 95 % intervals.",
          render(f, dir)};
}

}  // namespace

namespace {

// The candidates of the element choice (fit --element auto, --compare-elements): each one's
// parameters, cost, AIC, BIC and likelihood ratio against coulomb, the chosen one marked; and
// each decay's measured loop with every candidate's fitted loop over it.
std::string element_html(const fit::FitResult& r, const std::vector<Measurement>& ms, const fs::path& dir) {
  std::ostringstream o;
  o << "<p>The result above is the element <b>" << r.element << "</b>'s. The data chose <b>" << r.element_chosen
    << "</b>: the smallest BIC among the converged candidates";
  if (r.element_delta_bic) o << " (BIC " << num::plain(*r.element_delta_bic, 3) << " below coulomb's; above " << num::plain(fit::kStrongEvidence)
                             << " is very strong evidence)";
  o << ". Every candidate is fitted to the same residuals from the coulomb solution; the likelihood ratio is against coulomb, "
       "which each richer element nests.</p>\n<table id=elements><tr><th class=l>element</th><th class=l>parameters (SI)</th>"
       "<th>free parameters [-]</th><th>cost [-]</th><th>AIC [-]</th><th>BIC [-]</th><th>LR [-]</th><th>LR p-value [-]</th>"
       "<th class=l>converged</th></tr>\n";
  for (const auto& c : r.element_candidates) {
    std::string params;
    for (const auto& [n, v] : c.params) params += (params.empty() ? "" : ", ") + n + " = " + num::plain(v, 4);
    o << "<tr><td class=l>" << (c.element == r.element_chosen ? "<b>" + c.element + "</b> (chosen)" : c.element) << "</td><td class=l><small>"
      << html_escape(params) << "</small></td><td>" << c.free_parameters << "</td><td>" << html_number(c.cost, 6) << "</td><td>"
      << html_number(c.aic, 6) << "</td><td>" << html_number(c.bic, 6) << "</td><td>" << (c.lr ? html_number(*c.lr, 3) : "&ndash;")
      << "</td><td>" << (c.lr_p_value ? html_number(*c.lr_p_value, 2) : "&ndash;") << "</td><td class=l>"
      << (c.converged ? "yes" : "<span class=bad>no</span> <small>" + html_escape(c.termination) + "</small>") << "</td></tr>\n";
  }
  o << "</table>\n";
  for (size_t i = 0; i < ms.size(); ++i) {
    if (ms[i].kind != TestKind::decay) continue;
    Figure f{r.tests[i] + "-elements", r.tests[i] + ": the candidates' loops over the measured one", {}, 960, 600};
    Panel p{"", "displacement (element coordinates) [mm]", "restoring force [kN]", "", {}, false, 1.0};
    int color = 1;
    for (const auto& c : r.element_candidates) {
      if (c.nuisance.size() != r.nuisance.size()) continue;
      fit::FitResult alt = r;
      alt.element = c.element, alt.nuisance = c.nuisance;
      alt.params.clear();
      for (const auto& [n, v] : c.params) {
        fit::ParamEstimate e;
        e.name = n, e.value = v;
        alt.params.push_back(e);
      }
      const fit::FitSeries s = fit::evaluate_fit(alt, i, ms[i]);
      if (p.series.empty()) {
        Series meas{"measured (-m a)", {}, {}, {}, "lines lw 0.8", 0};
        for (size_t n = std::min(s.release_index, s.t.size()); n < differentiated_end(s); ++n)
          meas.x.push_back(s.x_elem[n] * 1e3), meas.y.push_back(s.F_meas[n] * 1e-3);
        p.series.push_back(meas);
      }
      Series fitted{c.element + (c.element == r.element_chosen ? " (chosen)" : ""), {}, {}, {}, c.element == r.element_chosen ? "lines lw 2" : "lines lw 1.2", color++};
      for (size_t n = std::min(s.release_index, s.t.size()); n < s.t.size(); ++n)
        fitted.x.push_back(s.x_elem_fit[n] * 1e3), fitted.y.push_back(s.F_fit[n] * 1e-3);
      p.series.push_back(fitted);
    }
    if (p.series.empty()) continue;
    f.panels = {p};
    o << figure_html({"Each candidate element's fitted loop (its own parameters and nuisances) over the measured -m a loop of " + r.tests[i] + ".",
                      render(f, dir / "figures")},
                     dir);
  }
  return o.str();
}

// The outcome in words (fit/cycles.hpp), and whether the values are a freight link's.
std::string outcome_html(const fit::FitResult& r) {
  if (r.outcome.empty()) return "";
  const char* cls = r.outcome == "converged" ? "ok" : r.outcome == "approximate" ? "warn" : "bad";
  std::string o = "<p id=outcome class=" + std::string(cls) + "><b>" + html_escape(fit::outcome_label(r)) + "</b>: " + html_escape(r.outcome_reason) + ".";
  if (!r.implausible.empty()) o += " Not a freight-wagon link's values: " + html_escape(r.implausible.front()) + ".";
  return o + "</p>\n";
}

// A forced record's own cycles beside the element's (fit/cycles.hpp): table and figure.
std::string cycles_html(const fit::FitResult& r, const fs::path& dir) {
  if (r.cycles.empty()) return "";
  std::ostringstream o;
  o << "<p>Each cycle of the record, from a displacement maximum to the next: the work of the measured force and of the fitted "
    << html_escape(r.element) << " element's along the same smoothed path, and the secant stiffness between the turning points. "
       "A cycle agrees within " << num::plain(100 * fit::kCycleToleranceLarge) << " % from " << num::shown(fit::kCycleToleranceAmplitude, "m")
    << " amplitude up and " << num::plain(100 * fit::kCycleToleranceSmall)
    << " % below, plus two standard errors of the measured value; cycles under 5 % of the largest work are not judged.</p>\n"
       "<table id=cycles><tr><th class=l>test</th><th>from&ndash;to [s]</th><th>amplitude [mm]</th><th>work measured [J]</th><th>work fitted [J]</th>"
       "<th>&Delta; [%]</th><th>secant measured [kN/m]</th><th>secant fitted [kN/m]</th><th>&Delta; [%]</th><th class=l>verdict</th></tr>\n";
  Series em{"measured", {}, {}, {}, "yerrorbars pt 7 ps 0.6", 0}, ef{"fitted", {}, {}, {}, "points pt 5 ps 0.8", 1};
  Series km = em, kf = ef;
  for (const auto& c : r.cycles) {
    auto pct = [](double f, double m) { return num::plain(100 * (f / m - 1), 3); };
    o << "<tr><td class=l>" << html_escape(c.test) << "</td><td>" << num::plain(c.t_start, 4) << "&ndash;" << num::plain(c.t_end, 4) << "</td><td>"
      << num::plain(c.amplitude * 1e3, 4) << "</td><td>" << num::plain(c.energy_measured, 4) << "</td><td>" << num::plain(c.energy_fitted, 4)
      << "</td><td>" << pct(c.energy_fitted, c.energy_measured) << "</td><td>" << num::plain(c.secant_measured * 1e-3, 4) << "</td><td>"
      << num::plain(c.secant_fitted * 1e-3, 4) << "</td><td>" << pct(c.secant_fitted, c.secant_measured) << "</td><td class=l>"
      << (!c.judged ? "not judged" : c.agrees ? "<span class=ok>agrees</span>" : "<span class=bad>outside its band</span>") << "</td></tr>\n";
    const double A = c.amplitude * 1e3;
    em.x.push_back(A), em.y.push_back(c.energy_measured), em.z.push_back(c.tolerance * std::abs(c.energy_measured) + 2 * c.energy_se);
    ef.x.push_back(A), ef.y.push_back(c.energy_fitted);
    km.x.push_back(A), km.y.push_back(c.secant_measured * 1e-3), km.z.push_back((c.tolerance * std::abs(c.secant_measured) + 2 * c.secant_se) * 1e-3);
    kf.x.push_back(A), kf.y.push_back(c.secant_fitted * 1e-3);
  }
  o << "</table>\n";
  Figure f{r.name + "-cycles", r.name + ": the record's cycles against the fitted element's", {}, 960, 640};
  f.panels = {Panel{"work per cycle", "cycle amplitude [mm]", "work per cycle [J]", "", {em, ef}, false, 1.0},
              Panel{"secant stiffness between the turning points", "cycle amplitude [mm]", "secant stiffness [kN/m]", "", {km, kf}, false, 1.0}};
  f.panels[0].key = f.panels[1].key = "top left box opaque";
  o << figure_html({"Work per cycle and secant stiffness of each of the record's cycles, measured (the bars: its band, the tolerance and two "
                    "standard errors) and of the fitted " + r.element + " element along the same path.",
                    render(f, dir / "figures")},
                   dir);
  return o.str();
}

}  // namespace

std::string figure_html(const FigureRef& f, const fs::path& page_dir) {
  if (!f.files.ok)
    return "<p class=bad>Figure not made: " + html_escape(f.files.error) + "</p>\n";
  const std::string svg = fs::relative(f.files.svg, page_dir).string(), png = fs::relative(f.files.png, page_dir).string();
  return "<figure><img src=\"" + svg + "\" alt=\"" + html_escape(f.caption) + "\"><figcaption>" + html_escape(f.caption) +
         " (<a href=\"" + png + "\">PNG</a>)</figcaption></figure>\n";
}


fs::path write_fit_report(const fit::FitResult& r, const fs::path& fit_json, const fs::path& reports_dir) {
  const fs::path dir = reports_dir / r.name;
  fs::create_directories(dir);
  std::vector<std::string> notes;
  const auto ms = load_fit_measurements(r, fit_json.parent_path(), notes);
  std::ostringstream body;
  body << "<p><a href=\"../index.html\">&larr; all fits</a></p>\n<h1>" << html_escape(r.name) << "</h1>\n<p>" << r.kind << " fit, "
       << r.direction << ", " << r.tests.size() << " test(s): ";
  for (const auto& t : r.tests) body << html_escape(t) << " ";
  body << "</p>\n" << outcome_html(r) << "<h2>Parameters</h2>\n" << param_table(r);
  if (std::any_of(r.params.begin(), r.params.end(), [](const fit::ParamEstimate& p) { return p.profiled; }))
    body << "<h2>Profile likelihood</h2>\n" << figure_html(profile_figure(r, dir), dir);
  if (!r.element_candidates.empty()) body << "<h2>Link element</h2>\n" << element_html(r, ms, dir);
  if (!r.cycles.empty()) body << "<h2>The record's own cycles</h2>\n" << cycles_html(r, dir);
  body << "<h2>Diagnostics</h2>\n" << diagnostics_html(r);
  nlohmann::json summary = {{"name", r.name}, {"tests", r.tests}, {"kind", r.kind}, {"direction", r.direction},
                            {"fit_json", fs::absolute(fit_json).string()}, {"page", "index.html"}};
  summary["fit"] = fit::to_json(r);
  nlohmann::json comparisons = nlohmann::json::array();
  for (size_t i = 0; i < ms.size(); ++i) {
    const fit::FitSeries s = fit::evaluate_fit(r, i, ms[i]);
    const TestComparison c = compare_test(s);
    comparisons.push_back(to_json(c));
    body << "<h2>" << html_escape(s.test) << "</h2>\n" << metrics_html(c);
    for (const auto& f : test_figures(s, dir / "figures", &c)) body << figure_html(f, dir);
  }
  summary["comparisons"] = comparisons;
  body << "<h2>Provenance</h2>\n<table id=provenance class=text><tr><th class=l>file</th><th class=l>SHA-256</th></tr>\n";
  for (const auto& s : r.sources)
    body << "<tr><td class=l>" << html_escape(s.csv) << "</td><td class=l><code>" << s.csv_sha256 << "</code></td></tr>"
         << "<tr><td class=l>" << html_escape(s.toml) << "</td><td class=l><code>" << s.toml_sha256 << "</code></td></tr>\n";
  body << "<tr><td class=l>" << html_escape(fit_json.string()) << "</td><td class=l><code>" << io::sha256_file(fit_json)
       << "</code></td></tr></table>\n";
  for (const auto& n : notes) body << "<p class=bad>" << html_escape(n) << "</p>\n";
  io::write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  io::write_file_atomic(dir / "index.html", html_page("uicfit: " + r.name, body.str()));
  return dir / "index.html";
}

void write_index(const fs::path& reports_dir, const std::vector<std::pair<std::string, std::string>>& extra) {
  std::vector<nlohmann::json> rows;
  std::vector<std::pair<std::string, std::string>> more = extra;
  if (fs::exists(reports_dir))
    for (const auto& e : fs::directory_iterator(reports_dir)) {
      const fs::path sj = e.path() / "summary.json";
      if (!e.is_directory() || !fs::exists(sj)) continue;
      try {
        auto j = nlohmann::json::parse(io::read_text_file(sj));
        if (j.contains("fit")) {
          j["dir"] = e.path().filename().string();
          rows.push_back(j);
        } else if (j.contains("page_title")) {
          more.push_back({j["page_title"].get<std::string>(), e.path().filename().string() + "/index.html"});
        }
      } catch (const std::exception&) {
        // A page being rewritten by another run is skipped, not fatal.
      }
    }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a["name"] < b["name"]; });
  std::ostringstream o;
  o << "<h1>uicfit: fitted UIC link parameters</h1>\n<p>" << rows.size()
    << " fit(s). Values in SI; &plusmn; one standard error; n.i.: not identifiable from that test.</p>\n"
    << "<table id=fits><tr><th class=l>fit</th><th class=l>kind</th><th class=l>direction</th><th>k [N/m]</th><th>k1 [N/m]</th>"
       "<th>T0 [N]</th><th>c [N s/m]</th><th>RMS / noise [-]</th><th class=l>status</th><th class=l>loops</th>"
       "<th class=l>warnings</th></tr>\n";
  for (const auto& j : rows) {
    const auto& f = j["fit"];
    o << "<tr><td class=l><a href=\"" << j["dir"].get<std::string>() << "/index.html\">" << html_escape(j["name"]) << "</a></td><td class=l>"
      << f["kind"].get<std::string>() << "</td><td class=l>" << f["direction"].get<std::string>() << "</td>";
    const std::string element = f.value("element", std::string("coulomb"));
    for (const char* n : {"k", "k1", "T0", "c"}) {
      // Another element's columns: its k and c, its first branch (sliders) or its kinetic limit (two-level); the rest on its page.
      const std::string key = element == "two-level" && std::string(n) == "T0" ? "T0k" : n;
      if (!f["parameters"].contains(key)) {
        o << "<td>&ndash;</td>";
        continue;
      }
      const auto& p = f["parameters"][key];
      std::string cell;
      if (p["fixed"].get<bool>()) cell = num::plain(p["value"].get<double>()) + " (fixed)";
      else if (!p["identifiable"].get<bool>())
        cell = p.contains("lower_bound") ? "&ge; " + num::plain(p["lower_bound"].get<double>()) + " (n.i.)" : "<span class=bad>n.i.</span>";
      else {
        // The value and its uncertainty on two lines: ten fits' columns stay inside 1280 px.
        const std::string v = num::pm(p["value"].get<double>(), p["std_error"].get<double>(), "");
        const size_t at = v.find(" \u00b1 ");
        cell = at == std::string::npos ? v : v.substr(0, at) + "<br>" + v.substr(at + 1);
      }
      o << "<td>" << cell << (key != n ? "<br><small>(" + key + ")</small>" : "") << "</td>";
    }
    const double ratio = f["residual_rms"].get<double>() / f["noise_sigma"].get<double>();
    o << "<td>" << num::ratio(ratio) << "</td><td class=l>" << (element == "coulomb" ? "" : "element <b>" + element + "</b><br>")
      << (f["converged"].get<bool>() ? "<span class=ok>converged</span>" : "<span class=bad>NOT converged</span>")
      << (f.value("model_mismatch", false) ? " <span class=bad>model mismatch</span>" : "") << "</td><td class=l>";
    for (const auto& cmp : j.value("comparisons", nlohmann::json::array()))
      if (cmp.contains("consistent"))
        o << (cmp["consistent"].get<bool>() ? "<span class=ok>within noise</span>" : "<span class=bad>outside noise</span>")
          << " <small>(" << cmp["outside"].get<int>() << "/" << cmp["judged"].get<int>() << " out)</small><br>";
    o << "</td><td class=l>";
    for (const auto& w : f["warnings"]) o << "<small class=warn>" << html_escape(w.get<std::string>()) << "</small><br>";
    o << "</td></tr>\n";
  }
  o << "</table>\n";
  std::sort(more.begin(), more.end());
  if (!more.empty()) {
    o << "<h2>More</h2><ul>";
    for (const auto& [title, link] : more) o << "<li><a href=\"" << link << "\">" << html_escape(title) << "</a></li>";
    o << "</ul>\n";
  }
  io::write_file_atomic(reports_dir / "index.html", html_page("uicfit reports", o.str()));
}

}  // namespace uicfit::report
