#include "report/law_report.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

namespace {

std::string g(double v, int prec = 5) { return html_number(v, prec); }

// Both figures' frame: a tall figure, loads from 0.8 times the lowest to 1.2 times the highest.
Figure frame(const std::string& name, const std::string& title, const fit::LoadLawResult& L, double& a, double& b) {
  Figure f;
  f.name = name, f.title = title, f.height = 900;
  const auto [lo, hi] = fit::loads_covered(L);
  a = 0.8 * lo, b = 1.2 * hi;
  return f;
}

// One panel per parameter: the law and its 95 % band over the loads, the own fits as points with
// their 95 % intervals (vertical strokes), load in kN.
Figure law_figure(const fit::LoadLawResult& L) {
  double a, b;
  Figure f = frame("load-law", "Load law of " + L.name + ": p = p_{ref} (N / N_{ref})^{α}", L, a, b);
  static const char* kScale[] = {"kN/m", "kN/m", "kN", "N s/m"};
  static const double kFactor[] = {1e-3, 1e-3, 1e-3, 1.0};
  for (int j = 0; j < 4; ++j) {
    Panel p;
    p.title = L.params[j].name + (L.params[j].exponent_fixed ? " (exponent fixed at " + g(L.params[j].exponent) + ")"
                                                            : " (exponent " + g(L.params[j].exponent, 4) + ")");
    p.xlabel = "vertical load N [kN]";
    p.ylabel = L.params[j].name + " [" + kScale[j] + "]";
    p.key = "top left box opaque";
    Series law{"law", {}, {}, {}, "lines", 0}, up{"95 % band", {}, {}, {}, "lines dt 2", 0}, dn{"", {}, {}, {}, "lines dt 2", 0};
    for (int i = 0; i <= 60; ++i) {
      const double N = a * std::pow(b / a, i / 60.0);
      const auto v = fit::law_value(L, j, N);
      law.x.push_back(N * 1e-3), law.y.push_back(v.value * kFactor[j]);
      up.x.push_back(N * 1e-3), up.y.push_back((v.value + 1.96 * v.se) * kFactor[j]);
      dn.x.push_back(N * 1e-3), dn.y.push_back((v.value - 1.96 * v.se) * kFactor[j]);
    }
    p.series = {up, dn, law};
    Series pts{"own fits", {}, {}, {}, "points pt 7 ps 0.8", 1};
    for (const auto& r : L.records) {
      pts.x.push_back(r.load * 1e-3), pts.y.push_back(r.value[j] * kFactor[j]);
      Series bar{"", {r.load * 1e-3, r.load * 1e-3}, {(r.value[j] - 1.96 * r.se[j]) * kFactor[j], (r.value[j] + 1.96 * r.se[j]) * kFactor[j]}, {}, "lines", 1};
      p.series.push_back(bar);
    }
    p.series.push_back(pts);
    f.panels.push_back(p);
  }
  return f;
}

// The same against the law itself: each own fit and the band divided by the law's value at its
// load, so that deviations of a fraction of a per cent are seen (the band is that narrow).
Figure relative_figure(const fit::LoadLawResult& L) {
  double a, b;
  Figure f = frame("load-law-relative", "Own fits of " + L.name + " relative to the law (1: on the law)", L, a, b);
  for (int j = 0; j < 4; ++j) {
    Panel p;
    p.title = L.params[j].name;
    p.xlabel = "vertical load N [kN]";
    p.ylabel = L.params[j].name + " / law [-]";
    p.key = "bottom center box opaque";  // the points sit at the ends
    Series one{"law", {a * 1e-3, b * 1e-3}, {1.0, 1.0}, {}, "lines", 0}, up{"95 % band", {}, {}, {}, "lines dt 2", 0},
        dn{"", {}, {}, {}, "lines dt 2", 0};
    for (int i = 0; i <= 60; ++i) {
      const double N = a * std::pow(b / a, i / 60.0);
      const auto v = fit::law_value(L, j, N);
      up.x.push_back(N * 1e-3), up.y.push_back(1 + 1.96 * v.se / v.value);
      dn.x.push_back(N * 1e-3), dn.y.push_back(1 - 1.96 * v.se / v.value);
    }
    p.series = {up, dn, one};
    Series pts{"own fits, 95 % intervals", {}, {}, {}, "points pt 7 ps 0.8", 1};
    for (const auto& r : L.records) {
      const double law = fit::law_value(L, j, r.load).value;
      pts.x.push_back(r.load * 1e-3), pts.y.push_back(r.value[j] / law);
      p.series.push_back({"", {r.load * 1e-3, r.load * 1e-3}, {(r.value[j] - 1.96 * r.se[j]) / law, (r.value[j] + 1.96 * r.se[j]) / law}, {}, "lines", 1});
    }
    p.series.push_back(pts);
    f.panels.push_back(p);
  }
  return f;
}

}  // namespace

fs::path write_law_report(const fit::LoadLawResult& L, const fs::path& law_json, const fs::path& reports_dir) {
  const fs::path dir = reports_dir / L.name;
  const FigureFiles fig = render(law_figure(L), dir / "figures"), rel = render(relative_figure(L), dir / "figures");
  std::ostringstream o;
  o << "<h1>Load law: " << html_escape(L.name) << "</h1>\n<p>" << L.records.size() << " " << L.direction << " " << L.kind
    << " records of one link; every parameter p = p_ref (N / N_ref)<sup>&alpha;</sup>, N_ref = " << g(L.N_ref) << " N (the records' "
    << "geometric mean load). Status: <b class=\"" << (L.converged ? "ok\">fitted" : "bad\">" + html_escape(L.termination)) << "</b>. "
    << "From <code>" << html_escape(law_json.string()) << "</code>.</p>\n";
  o << "<table id=\"law\"><tr><th class=\"l\">parameter</th><th>p_ref at N_ref</th><th>standard error</th><th>exponent &alpha;</th>"
       "<th>standard error</th><th>95 % interval of &alpha;</th></tr>\n";
  for (const auto& p : L.params)
    o << "<tr><td class=\"l\">" << p.name << " [" << html_escape(p.unit) << "]</td><td>" << g(p.ref) << "</td><td>" << g(p.ref_se, 2)
      << "</td><td>" << g(p.exponent, 4) << (p.exponent_fixed ? " (fixed)" : "") << "</td><td>" << (p.exponent_fixed ? "&ndash;" : g(p.exponent_se, 2))
      << "</td><td>" << (p.exponent_ci95 ? g((*p.exponent_ci95)[0], 4) + " to " + g((*p.exponent_ci95)[1], 4) : std::string("&ndash;")) << "</td></tr>\n";
  o << "</table>\n<p>";
  if (L.mu) o << "&mu; = T0 / N = " << g(*L.mu) << " &plusmn; " << g(*L.mu_se, 2) << ". ";
  if (L.pendulum_length) o << "Pendulum length N / k = " << g(*L.pendulum_length * 1e3) << " &plusmn; " << g(*L.pendulum_length_se * 1e3, 2) << " mm. ";
  if (L.lr_df > 0)
    o << "Likelihood ratio against the records' own fits: " << g(L.lr, 4) << " on " << L.lr_df << " degrees of freedom, p = " << g(L.p_value, 3)
      << (L.rejected ? " <b class=\"bad\">: the records violate the law</b>" : " (the records are consistent with the law)") << ".";
  o << "</p>\n";
  for (const auto& w : L.warnings) o << "<p class=\"warn\">" << html_escape(w) << "</p>\n";
  if (fig.ok)
    o << "<figure><img src=\"figures/" << fig.svg.filename().string() << "\"><figcaption>Each parameter against the vertical load: the law "
      << "(line) with its 95 % band (dashed), the records' own fits (points) with their 95 % intervals.</figcaption></figure>\n";
  else
    o << "<p class=\"warn\">figure not made: " << html_escape(fig.error) << "</p>\n";
  if (rel.ok)
    o << "<figure><img src=\"figures/" << rel.svg.filename().string() << "\"><figcaption>The same relative to the law: each own fit and "
      << "its 95 % interval divided by the law's value at its load, the law's 95 % band likewise.</figcaption></figure>\n";
  o << "<h2>Records and their own fits</h2>\n<table id=\"records\"><tr><th class=\"l\">test</th><th>load [kN]</th><th class=\"l\">load from</th>"
       "<th>k [N/m]</th><th>k1 [N/m]</th><th>T0 [N]</th><th>c [N s/m]</th></tr>\n";
  for (const auto& r : L.records) {
    o << "<tr><td class=\"l\">" << html_escape(r.test) << "</td><td>" << g(r.load * 1e-3) << "</td><td class=\"l\">" << html_escape(r.load_from) << "</td>";
    for (int j = 0; j < 4; ++j) o << "<td>" << g(r.value[j]) << " &plusmn; " << g(r.se[j], 2) << "</td>";
    o << "</tr>\n";
  }
  o << "</table>\n";
  io::write_file_atomic(dir / "index.html", html_page("uicfit: load law " + L.name, o.str()));
  // The index lists the page by this title: say there whether the records follow the law.
  const std::string verdict = L.lr_df <= 0 ? " (no likelihood-ratio test)"
                              : std::string(L.rejected ? " (rejected by its records" : " (consistent with its records") +
                                    ", p = " + html_number(L.p_value, 2) + ")";
  nlohmann::json js = {{"page_title", "Load law " + L.name + verdict}, {"law", law_json.string()}, {"rejected", L.rejected}, {"p_value", L.p_value}};
  io::write_file_atomic(dir / "summary.json", js.dump(2) + "\n");
  return dir / "index.html";
}

}  // namespace uicfit::report
