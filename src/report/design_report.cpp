#include "report/design_report.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/format.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

namespace {

// A parameter's predicted error: relative, or an exponent's (unit "-") as itself.
std::string pct(const std::optional<double>& se, double value, const std::string& unit) {
  if (!se) return "not identified";
  if (unit == "-") return "&plusmn; " + html_number(*se, 2);
  return html_number(100 * *se / std::abs(value), 3) + " %";
}

// The candidates of one kind, and a sweep of their size (pull-out or amplitude) at the first
// one's length (decays) or frequency and cycles (forced), from a fifth of T0 / k1 to 1.5 times the
// largest candidate.
Figure sweep_figure(const design::Design& d, TestKind kind) {
  const auto& s = d.setup;
  const auto specs = s.element.specs();
  std::vector<size_t> idx;
  for (size_t i = 0; i < d.candidates.size(); ++i)
    if (d.candidates[i].kind == kind) idx.push_back(i);
  Figure f;
  const bool decay = kind == TestKind::decay;
  f.name = decay ? "se-vs-pull-out" : "se-vs-amplitude";
  if (idx.empty()) return f;
  const design::Candidate base = d.candidates[idx[0]];
  auto size_of = [&](const design::Candidate& c) { return decay ? c.x0 : c.amplitude; };
  double top = 0;
  for (size_t i : idx) top = std::max(top, size_of(d.candidates[i]));
  const double r = design::slip_displacement(s.element, s.link);
  const double lo = std::min(0.2 * r, 0.5 * top), hi = 1.5 * std::max(top, r);
  Panel p;
  p.title = decay ? "decays of " + num::with_unit(base.length, "s") + " (the first candidate's length)"
                  : "forced sines at " + num::with_unit(base.frequency, "Hz") + ", " + num::plain(base.cycles) + " cycles (the first candidate's)";
  p.xlabel = decay ? "pull-out x_0 [mm]" : "sine amplitude [mm]";
  p.ylabel = "predicted standard error [% of the value]";
  p.logx = p.logy = true;
  p.key = "bottom left box opaque";  // the errors fall with the size: the lower left stays empty
  std::vector<Series> curves(specs.size()), points(specs.size());
  for (size_t k = 0; k < specs.size(); ++k) {
    curves[k] = {std::string(specs[k].name), {}, {}, {}, "lines", static_cast<int>(k)};
    points[k] = {"", {}, {}, {}, "points pt 7 ps 0.8", static_cast<int>(k)};
  }
  double ymin = 1e300, ymax = 0;
  for (int i = 0; i <= 48; ++i) {
    design::Candidate c = base;
    (decay ? c.x0 : c.amplitude) = lo * std::pow(hi / lo, i / 48.0);
    design::TestInformation I;
    try {
      I = design::information(s, c);
    } catch (const std::exception&) {
      continue;
    }
    const auto P = design::predict(s, {I}, {0}, {}, {});
    for (size_t k = 0; k < specs.size(); ++k)
      if (P.std_error[k]) {
        const double y = 100 * *P.std_error[k] / std::abs(P.values[k]);
        curves[k].x.push_back(size_of(c) * 1e3), curves[k].y.push_back(y);
        ymin = std::min(ymin, y), ymax = std::max(ymax, y);
      }
  }
  for (size_t i : idx)
    for (size_t k = 0; k < specs.size(); ++k)
      if (d.each[i].std_error[k])
        points[k].x.push_back(size_of(d.candidates[i]) * 1e3), points[k].y.push_back(100 * *d.each[i].std_error[k] / std::abs(d.each[i].values[k]));
  for (auto& c : curves) p.series.push_back(c);
  for (auto& c : points) p.series.push_back(c);
  // Errors beyond 10 000 % say only "not identified in practice": the axis stops there.
  ymax = std::min(ymax, 1e4);
  if (ymax > 0) {
    Series slip{"T0 / k1", {r * 1e3, r * 1e3}, {ymin / 3, ymax * 3}, {}, "lines dt 2", 7};
    p.series.push_back(slip);
    if (d.plan) {
      Series plan{"recommended plan's tests", {}, {}, {}, "points pt 6 ps 2.5", 6};
      for (size_t i : d.plan->tests)
        if (d.candidates[i].kind == kind) plan.x.push_back(size_of(d.candidates[i]) * 1e3), plan.y.push_back(ymax * 1.5);
      if (!plan.x.empty()) p.series.push_back(plan);
    }
    p.yrange = std::pair{ymin / 3, ymax * 3};
  }
  p.xrange = std::pair{lo * 1e3, hi * 1e3};
  f.title = decay ? "Predicted standard error against the pull-out" : "Predicted standard error against the sine amplitude";
  f.panels = {p};
  f.height = 520;
  return f;
}

void prediction_rows(std::ostringstream& o, const std::string& label, const design::Prediction& P, bool mark) {
  o << "<tr" << (mark ? " class=\"plan\"" : "") << "><td class=\"l\">" << html_escape(label) << (P.reliable() ? "" : " <small class=\"warn\">(not reliable: barely slips)</small>") << "</td><td>" << html_number(P.rig_time, 3) << "</td>";
  for (size_t k = 0; k < P.names.size(); ++k) o << "<td>" << pct(P.std_error[k], P.values[k], P.units[k]) << "</td>";
  std::string combos;
  if (std::any_of(P.std_error.begin(), P.std_error.end(), [](const auto& v) { return !v; }))
    for (const auto& c : P.combinations) combos += (combos.empty() ? "" : "; ") + c.name + " = " + num::pm(c.value, c.std_error, c.unit);
  o << "<td class=\"l\">" << html_escape(combos) << "</td></tr>\n";
}

}  // namespace

fs::path write_design_report(const design::Design& d, const fs::path& dir) {
  const auto& s = d.setup;
  const auto specs = s.element.specs();
  std::ostringstream o;
  o << "<h1>Test plan for a " << html_escape(s.element.name()) << " link</h1>\n<p>Expected link (" << html_escape(s.link_source) << "): ";
  for (size_t k = 0; k < specs.size(); ++k) o << (k ? ", " : "") << specs[k].name << " = " << html_escape(num::with_unit(s.link[k], specs[k].unit));
  o << "; it slips beyond T0 / k1 = " << html_escape(num::shown(design::slip_displacement(s.element, s.link), "m")) << ". Rig: moving mass "
    << (s.mass > 0 ? html_escape(num::with_unit(s.mass, "kg")) : std::string("each test's own")) << ", displacement noise " << (s.noise_x > 0 ? html_escape(num::shown(s.noise_x, "m")) : std::string("not given")) << ", force noise "
    << (s.noise_F > 0 ? html_escape(num::with_unit(s.noise_F, "N")) : std::string("not given")) << ", sampling at " << html_escape(num::with_unit(s.rate, "Hz")) << ", decays held "
    << html_escape(num::with_unit(s.hold, "s")) << " before the release.</p>\n";
  if (s.law) {
    o << "<p>A load law's plan: p(N) = p (N / " << html_escape(num::shown(s.link_load, "N")) << ")<sup>&alpha;</sup>, expected exponents";
    for (size_t k = 0; k < specs.size(); ++k) o << " " << specs[k].name << " " << html_number(s.exponents[k], 4);
    o << "; the parameters are the law's at N_ref (the plan's geometric mean load) and its free exponents"
      << (s.free_exponents ? " (all four)" : " (k1's and c's)") << ".</p>\n";
  }
  o << "<p>The standard errors are what <code>uicfit fit</code> will report on records of these tests (white noise at the stated level), "
       "from the information matrix of the exact model's derivatives with the fit's nuisances (release, zero offset, release time, drift; "
       "force offset and initial branch state) profiled out.</p>\n";
  if (!d.targets.empty()) {
    o << "<p>Targets:";
    for (const auto& t : d.targets)
      o << " " << html_escape(t.param) << " " << (t.relative ? html_number(100 * t.value, 3) + " %" : html_escape(num::plain(t.value)));
    o << ". Search: " << html_escape(design::Design::criterion()) << " (" << d.plans_evaluated << " plans evaluated).</p>\n";
    if (d.plan) {
      std::string tests;
      for (size_t i : d.plan->tests) tests += (tests.empty() ? "" : " + ") + d.candidates[i].label();
      o << "<p id=\"verdict\" class=\"" << (d.targets_met ? "ok" : "bad") << "\"><b>" << (d.targets_met ? "Recommended plan: " : "Targets not met; the nearest plan: ")
        << html_escape(tests) << "</b> (" << html_escape(num::with_unit(d.plan->rig_time, "s")) << " of records).";
      if (!d.limit.empty()) o << " " << html_escape(d.limit) << ".";
      o << "</p>\n";
    }
  }
  o << "<table id=\"candidates\"><tr><th class=\"l\">test</th><th>record [s]</th>";
  for (const auto& p : s.parameter_names()) o << "<th>" << html_escape(p) << "</th>";
  o << "<th class=\"l\">identified combinations</th></tr>\n";
  for (size_t i = 0; i < d.candidates.size(); ++i) prediction_rows(o, d.candidates[i].label(), d.each[i], false);
  for (const auto& P : d.together) prediction_rows(o, "all " + design::plan_kind(d.candidates, P.tests) + " candidates", P, false);
  if (d.plan) prediction_rows(o, d.targets_met ? "recommended plan" : "nearest plan", *d.plan, true);
  o << "</table>\n<p><small>Predicted standard error in % of the expected value.</small></p>\n";
  for (const auto& k : d.skipped) o << "<p class=\"warn\">not planned: " << html_escape(k) << "</p>\n";
  for (const auto& w : s.warnings) o << "<p class=\"warn\">" << html_escape(w) << "</p>\n";
  for (size_t i = 0; i < d.candidates.size(); ++i)
    for (const auto& n : d.info[i].notes) o << "<p class=\"warn\">" << html_escape(d.candidates[i].label()) << ": " << html_escape(n) << "</p>\n";
  if (d.plan) {
    o << "<h2>Loop quantities of the plan</h2>\n<table id=\"loops\"><tr><th class=\"l\">quantity</th><th>amplitude [mm]</th><th>expected</th><th>standard error</th></tr>\n";
    for (const auto& q : d.plan->loops)
      o << "<tr><td class=\"l\">" << q.name << " [" << q.unit << "]</td><td>" << html_number(q.amplitude * 1e3, 3) << "</td><td>" << html_number(q.value, 5)
        << "</td><td>" << (q.std_error ? html_number(*q.std_error, 2) : std::string("not identified")) << "</td></tr>\n";
    o << "</table>\n<p><small>Quasi-static steady cycles (friction/loop_quantities.hpp): the energy the dry friction dissipates per cycle and the "
         "secant stiffness between the turning points.</small></p>\n";
  }
  for (TestKind kind : {TestKind::decay, TestKind::forced}) {
    const Figure f = sweep_figure(d, kind);
    if (f.panels.empty()) continue;
    const FigureFiles ff = render(f, dir / "figures");
    if (ff.ok)
      o << "<figure><img src=\"figures/" << ff.svg.filename().string() << "\"><figcaption>" << html_escape(f.title)
        << ": each parameter's predicted standard error for one test (lines), the candidates (points), the recommended plan's tests (circles at the "
           "top) and the slip displacement T0 / k1 (dashed), below which the link never slips and k, k1 and T0 are not identified.</figcaption></figure>\n";
    else
      o << "<p class=\"warn\">figure not made: " << html_escape(ff.error) << "</p>\n";
  }
  io::write_file_atomic(dir / "index.html", html_page("uicfit: test plan", o.str()));
  nlohmann::json js = {{"page_title", std::string("Test plan for a ") + s.element.name() + " link" +
                                          (d.targets.empty() ? "" : d.targets_met ? " (targets met)" : " (targets not met)")}};
  io::write_file_atomic(dir / "summary.json", js.dump(2) + "\n");
  return dir / "index.html";
}

}  // namespace uicfit::report
