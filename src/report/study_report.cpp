#include "report/study_report.hpp"

#include "common/format.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/param_spec.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

namespace {
// An input's distribution with its numbers, in the parameter's declared unit (SI).
std::string input_law(const study::Input& i) {
  const std::string u = study::input_unit(i.parameter), unit = u.empty() ? u : " " + u;
  switch (i.kind) {
    case study::Input::uniform: return "uniform from " + num::plain(i.a) + " to " + num::plain(i.b) + unit;
    case study::Input::normal: return "normal, mean " + num::plain(i.a) + unit + ", sd " + num::plain(i.b) + unit + ", truncated to the declared bounds";
    case study::Input::grid: {
      std::string v;
      for (size_t k = 0; k < i.values.size(); ++k) v += (k ? ", " : "") + num::plain(i.values[k]);
      return "grid of " + std::to_string(i.values.size()) + " values (" + v + ")" + unit + ", sample i taking value i mod " +
             std::to_string(i.values.size());
    }
    default: return "";
  }
}

std::string settings_line(const nlohmann::json& c) {
  auto n = [&](const char* k) { return c[k].is_number() ? num::plain(c[k].get<double>()) : std::string("none"); };
  std::string line = "critical speed by " + c["critical_speed"].get<std::string>() + " from " + n("from_kmh") + " to " + n("to_kmh") +
                     " km/h (ramp " + n("decel_kmh_per_s") + " km/h/s after " + n("settle_s") + " s; steps of " + n("step_kmh") +
                     " km/h, " + n("step_duration_s") + " s each, continued to settling up to " + n("step_max_s") + " s), disturbance " + n("disturbance_mm") + " mm (small " +
                     n("small_disturbance_mm") + " mm), limit-cycle threshold " + n("threshold_mm") + " mm, " + n("rate_hz") +
                     " Hz samples";
  if (c["nominal_kmh"].is_number())
    line += "; nominal run " + n("nominal_kmh") + " km/h for " + n("nominal_duration_s") + " s, assessed after " + n("nominal_settle_s") + " s";
  return line;
}

std::string cell(double v) { return std::isfinite(v) ? format_double(v) : ""; }

std::string results_csv(const study::Study& s, const std::vector<study::SampleResult>& rs) {
  const auto in = s.input_names(), out = s.output_names();
  std::string csv = "index";
  for (const auto& n : in) csv += "," + n;
  for (const auto& n : out) csv += "," + n;
  csv += ",status,message\n";
  for (const auto& r : rs) {
    csv += std::to_string(r.index);
    for (size_t k = 0; k < in.size(); ++k) csv += "," + (k < r.inputs.size() ? cell(r.inputs[k]) : std::string());
    for (const auto& n : out) csv += "," + (r.outputs.count(n) ? cell(r.outputs.at(n)) : std::string());
    std::string msg = r.message;
    std::replace(msg.begin(), msg.end(), '"', '\'');
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    csv += std::string(",") + (r.ok ? "ok" : "failed") + ",\"" + msg + "\"\n";
  }
  return csv;
}

// Histogram (boxes, Freedman-Diaconis-like count of bins) and ECDF of one output.
Figure output_figure(const std::string& name, const std::vector<double>& v, const std::string& label) {
  Figure f{"study-" + name, label, {}, 960, 640};
  // Column names carry underscores, which gnuplot's enhanced text would take for subscripts.
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  const double lo = s.front(), hi = s.back();
  const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(s.size()))), 4, 30);
  const double w = hi > lo ? (hi - lo) / bins : 1.0;
  Series h{"samples per bin", {}, {}, {}, "boxes fill solid 0.4", 0};
  // Boxes one bin wide (gnuplot would otherwise stretch them to their neighbours).
  for (int b = 0; b < bins; ++b) {
    const double a = lo + b * w;
    h.x.push_back(a + 0.5 * w);
    h.y.push_back(static_cast<double>(std::count_if(s.begin(), s.end(), [&](double x) {
      return x >= a && (b == bins - 1 ? x <= a + w : x < a + w);
    })));
  }
  Panel p{"histogram", label, "samples", "", {h}, false, 1.0};
  double top = 0;
  for (double c : h.y) top = std::max(top, c);
  p.yrange = std::pair{0.0, 1.15 * top};
  p.xrange = std::pair{lo - w, hi + w};
  // A step function from 0 before the smallest sample to 1 after the largest, on the histogram's
  // range: without the end points the last step to 1 sat on the frame and could not be seen.
  Series e{"empirical CDF", {p.xrange->first}, {0.0}, {}, "steps lw 1.5", 1};
  for (size_t i = 0; i < s.size(); ++i) e.x.push_back(s[i]), e.y.push_back(static_cast<double>(i + 1) / static_cast<double>(s.size()));
  e.x.push_back(p.xrange->second), e.y.push_back(1.0);
  Panel q{"empirical distribution", label, "fraction of samples", "", {e}, false, 1.0};
  q.xrange = p.xrange;
  q.yrange = std::pair{0.0, 1.05};
  q.key = "bottom right box opaque";
  f.panels = {p, q};
  return f;
}

std::string fig_html(const FigureFiles& f, const std::string& caption) {
  if (!f.ok) return "<p class=bad>Figure not made: " + html_escape(f.error) + "</p>\n";
  return "<figure><img src=\"figures/" + f.svg.filename().string() + "\"><figcaption>" + html_escape(caption) +
         " (<a href=\"figures/" + f.png.filename().string() + "\">PNG</a>)</figcaption></figure>\n";
}

// "k of n samples (p, 95 % interval lo to hi)" of a summary's proportion.
std::string proportion(const nlohmann::json& p) {
  return std::to_string(p["k"].get<int>()) + " of " + std::to_string(p["n"].get<int>()) + " samples (" + num::plain(p["p"].get<double>(), 3) +
         ", 95 % interval " + num::plain(p["ci95"][0].get<double>(), 2) + " to " + num::plain(p["ci95"][1].get<double>(), 2) + ")";
}

// The page's head: the base set, samples finished and failed, and the two proportions.
void head_html(std::ostream& o, const study::Study& s, size_t finished, const nlohmann::json& summary) {
  o << "<p><a href=\"../index.html\">&larr; index</a></p><h1>Study: " << html_escape(s.name) << "</h1>\n<p>base set <code>"
    << html_escape(s.base.string()) << "</code>, " << finished << " of " << s.samples << " samples finished, "
    << summary["failed"].get<int>() << " failed, seed " << s.seed << ". Data: <a href=\"results.csv\">results.csv</a>, "
    << "<a href=\"summary.json\">summary.json</a>.</p>\n";
  if (summary.contains("en14363_failed") && summary["en14363_failed"].is_object())
    o << "<p><b>EN 14363 at the nominal speed (" << num::with_unit(s.outputs.nominal_kmh.value_or(0), "km/h")
      << "): failed in " << proportion(summary["en14363_failed"])
      << "</b>; the verdict of each sample's nominal run (sum Y RMS, (sum Y)_2m, (Y/Q)_2m after the settling time).</p>\n";
  if (summary.contains("hunting_below_service") && summary["hunting_below_service"].is_object())
    o << "<p>Diagnostic: a critical speed below the service speed (" << num::with_unit(s.service_kmh, "km/h") << ") in "
      << proportion(summary["hunting_below_service"]) << "; a limit cycle, not a verdict.</p>\n";
}

void inputs_html(std::ostream& o, const study::Study& s) {
  o << "<h2>Inputs</h2><ul>";
  for (const auto& i : s.inputs) {
    if (i.kind == study::Input::fit) {
      o << "<li>from the fit <code>" << html_escape(i.source) << "</code>: ";
      for (const auto& n : i.names) o << "<code>" << html_escape(n) << "</code> ";
      o << "jointly normal with the fit's covariance, truncated to the declared bounds</li>";
    } else if (i.kind == study::Input::law) {
      o << "<li>from the load law <code>" << html_escape(i.source) << "</code> into <code>" << html_escape(i.slot) << "</code>: ";
      for (const auto& n : i.names) o << "<code>" << html_escape(n) << "</code> ";
      o << "(the log references and the free exponents jointly normal with the law's covariance), the link taken at each "
           "sample's static box load</li>";
    } else {
      o << "<li><code>" << html_escape(i.parameter) << "</code>: " << html_escape(input_law(i)) << "</li>";
    }
  }
  o << "</ul>\n";
}

// An input-output pair by its Spearman rank correlation.
struct RankPair {
  double rho;
  size_t in, out;
};

// The outputs' table (statistics and each one's strongest input); returns every pair's correlation.
std::vector<RankPair> outputs_html(std::ostream& o, const std::vector<std::string>& in, const std::vector<std::string>& outs,
                                   const nlohmann::json& summary) {
  o << "<h2>Outputs</h2>\n<p>Settings (summary.json's <code>settings</code>): " << html_escape(settings_line(summary["settings"]))
    << ".</p>\n<table id=study-outputs><tr><th class=l>output</th><th>n</th><th>mean</th><th>sd</th><th>5 %</th><th>50 %</th><th>95 %</th>"
       "<th class=l>strongest rank correlation</th></tr>\n";
  std::vector<RankPair> pairs;
  auto value = [](const nlohmann::json& v) { return v.is_number() ? num::plain(v.get<double>()) : std::string("&ndash;"); };
  for (size_t k = 0; k < outs.size(); ++k) {
    const auto& e = summary["outputs"][outs[k]];
    double best = 0;
    std::string best_in = "&ndash;";
    for (size_t j = 0; j < in.size(); ++j) {
      const auto& r = e["rank_correlation"][in[j]];
      if (!r.is_number()) continue;
      pairs.push_back({r.get<double>(), j, k});
      if (std::abs(r.get<double>()) > std::abs(best)) best = r.get<double>(), best_in = html_escape(in[j]) + " (" + value(r) + ")";
    }
    o << "<tr><td class=l>" << html_escape(study::column_label(outs[k])) << "</td><td>" << e["n"].get<int>() << "</td><td>" << value(e["mean"]) << "</td><td>"
      << (e["sd"].is_number() && e["mean"].is_number() && std::abs(e["sd"].get<double>()) <= 1e-9 * std::abs(e["mean"].get<double>())
              ? std::string("0")  // rounding noise of a constant output
              : value(e["sd"]))
      << "</td><td>" << value(e["q05"]) << "</td><td>" << value(e["q50"]) << "</td><td>" << value(e["q95"])
      << "</td><td class=l>" << best_in << "</td></tr>\n";
  }
  o << "</table>\n";
  if (summary["failed"].get<int>() > 0) {
    o << "<h2>Failed samples</h2><ul>";
    for (const auto& f : summary["failures"]) o << "<li>" << f["index"].get<int>() << ": " << html_escape(f["message"].get<std::string>()) << "</li>";
    o << "</ul>\n";
  }
  return pairs;
}

// A histogram of every output that varies, then scatter plots of the four strongest pairs.
void figures_html(std::ostream& o, const std::vector<study::SampleResult>& rs, const std::vector<std::string>& in,
                  const std::vector<std::string>& outs, std::vector<RankPair> pairs, const fs::path& figs) {
  for (size_t k = 0; k < outs.size(); ++k) {
    std::vector<double> v;
    for (const auto& r : rs)
      if (r.ok && r.outputs.count(outs[k])) v.push_back(r.outputs.at(outs[k]));
    const auto S = study::output_stats(v);
    if (v.size() < 2 || outs[k] == "hunting_below_service" || !(S.sd > 1e-9 * std::max(std::abs(S.mean), 1e-300))) continue;
    o << fig_html(render(output_figure(outs[k], v, study::column_label(outs[k])), figs),
                  study::column_label(outs[k]) + ": histogram and empirical distribution");
  }
  std::sort(pairs.begin(), pairs.end(), [](const RankPair& a, const RankPair& b) { return std::abs(a.rho) > std::abs(b.rho); });
  for (size_t p = 0; p < std::min<size_t>(4, pairs.size()); ++p) {
    const auto& P = pairs[p];
    Series sc{"samples", {}, {}, {}, "points pt 7 ps 0.6", 0};
    for (const auto& r : rs)
      if (r.ok && r.outputs.count(outs[P.out])) sc.x.push_back(r.inputs[P.in]), sc.y.push_back(r.outputs.at(outs[P.out]));
    const std::string yl = study::column_label(outs[P.out]), xl = study::column_label(in[P.in]);
    Figure f{"study-scatter-" + std::to_string(p), yl + " against " + xl, {}, 900, 560};
    f.panels = {Panel{"Spearman rank correlation " + num::plain(P.rho, 3), xl, yl, "", {sc}, false, 1.0}};
    o << fig_html(render(f, figs), yl + " against " + xl + " (one of the strongest input-output pairs)");
  }
}

}  // namespace

StudyPage write_study_results(const study::Study& s, const fs::path& out) {
  const auto rs = study::read_samples(s, out);
  const auto summary = study::summarise(s, rs);
  io::write_file_atomic(out / "results.csv", results_csv(s, rs));
  const auto in = s.input_names(), outs = s.output_names();
  std::ostringstream o;
  head_html(o, s, rs.size(), summary);
  inputs_html(o, s);
  figures_html(o, rs, in, outs, outputs_html(o, in, outs, summary), out / "figures");
  nlohmann::json js = summary;
  js["page_title"] = "Study: " + s.name;
  io::write_file_atomic(out / "summary.json", js.dump(2) + "\n");
  io::write_file_atomic(out / "index.html", html_page("uicfit study: " + s.name, o.str()));
  return {out / "index.html", summary};
}

}  // namespace uicfit::report
