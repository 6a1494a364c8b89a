#include "report/fleet_report.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <tuple>
#include <nlohmann/json.hpp>

#include "common/format.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {
namespace fs = std::filesystem;

namespace {

// s since 1970 of an ISO date, for gnuplot's time axis.
double seconds_of(const std::string& d) {
  const std::chrono::sys_days day{std::chrono::year{std::stoi(d.substr(0, 4))} / std::stoi(d.substr(5, 2)) / std::stoi(d.substr(8, 2))};
  return static_cast<double>(day.time_since_epoch().count()) * 86400.0;
}

}  // namespace

Figure trend_figure(const std::vector<registry::Row>& rows, const std::string& param, const std::string& name, const std::string& title) {
  Series ok{"fits (95 % interval)", {}, {}, {}, "yerrorbars pt 7 ps 0.8", 0};
  Series bad{"not converged or implausible", {}, {}, {}, "points pt 6 ps 1.2", 3};
  std::string unit;
  for (const auto& r : rows) {
    const registry::Param* p = r.param(param);
    if (!p) continue;
    unit = p->unit;
    auto& s = r.status == registry::Status::ok ? ok : bad;
    s.x.push_back(seconds_of(r.date)), s.y.push_back(p->value);
    if (&s == &ok) s.z.push_back(p->std_error ? 1.96 * *p->std_error : 0.0);
  }
  Figure f;
  f.name = name;
  f.title = title;
  Panel P;
  P.xlabel = "date of the rig test";
  P.ylabel = param + " [" + unit + "]";
  P.xdate = true;
  std::vector<double> xs = ok.x;
  xs.insert(xs.end(), bad.x.begin(), bad.x.end());
  if (!xs.empty()) {
    const auto [lo, hi] = std::minmax_element(xs.begin(), xs.end());
    const double pad = std::max(0.1 * (*hi - *lo), 30 * 86400.0);
    P.xrange = std::pair{*lo - pad, *hi + pad};
  }
  if (!ok.x.empty()) P.series.push_back(ok);
  if (!bad.x.empty()) P.series.push_back(bad);
  f.panels.push_back(P);
  return f;
}

fs::path write_fleet_report(const registry::Registry& R, const std::vector<registry::Limit>& limits, const std::string& db_name,
                            const fs::path& reports_dir) {
  const fs::path dir = reports_dir / "fleet";
  fs::create_directories(dir);
  const auto findings = R.check(limits);
  std::map<long, std::vector<std::string>> marks;  // fit id -> what is wrong with it
  for (const auto& f : findings) marks[f.row.id].push_back(f.what);
  // Every fit once, grouped by link (list orders them by wagon, position, direction and date).
  const auto all = R.list(registry::Filter{});
  std::map<std::tuple<std::string, std::string, std::string>, std::vector<registry::Row>> links;
  std::vector<std::string> wagons;
  for (const auto& r : all) {
    if (wagons.empty() || wagons.back() != r.wagon) wagons.push_back(r.wagon);
    links[{r.wagon, r.position, r.direction}].push_back(r);
  }
  std::string body = "<p><a href=\"../index.html\">&larr; index</a></p><h1>Fleet: links by wagon and axle box</h1>\n<p>From the registry <code>" +
                     html_escape(db_name) + "</code>: the current fit of each link (the latest that converged and is plausible), k and T0 " +
                     "with one standard error. <span class=bad>Marked</span>: outside its limits, or moved by more than two combined " +
                     "standard errors since its previous fit. Wheelset 1 leads; L is the left (+y).</p>\n";
  body += "<table id=fleet><tr><th class=l>wagon</th><th class=l>direction</th>";
  for (auto p : registry::kPositions) body += "<th>" + std::string(p) + ": k [N/m]</th><th>" + std::string(p) + ": T0 [N]</th>";
  body += "</tr>\n";
  std::string figures;
  size_t nlinks = 0, nmarked = 0;
  for (const auto& w : wagons) {
    for (const char* dir_name : {"lateral", "longitudinal"}) {
      body += "<tr><td class=l style=\"white-space:nowrap\">" + registry::format_wagon(w) + "</td><td class=l>" + dir_name + "</td>";
      for (const auto box : registry::kPositions) {
        const std::string pos(box);
        const auto link = links.find({w, pos, dir_name});
        const registry::Row* it = nullptr;  // the link's current fit
        if (link != links.end())
          for (const auto& r : link->second)
            if (r.current) it = &r;
        if (!it) {
          body += "<td>&ndash;</td><td>&ndash;</td>";
          continue;
        }
        ++nlinks;
        const bool marked = marks.count(it->id) > 0;
        nmarked += marked;
        std::string why;
        for (const auto& m : marks[it->id]) why += (why.empty() ? "" : "; ") + m;
        auto cell = [&](const char* n) {
          const registry::Param* p = it->param(n);
          if (!p) return std::string("<td>&ndash;</td>");
          const std::string t = html_number(p->value, 5) + (p->std_error ? " &plusmn; " + html_number(*p->std_error, 2) : "");
          return (marked ? "<td class=bad title=\"" + html_escape(why) + "\">&#9888; " : std::string("<td>")) + t + "</td>";
        };
        body += cell("k") + cell("T0");
        // The link's trend, from every fit it has.
        const auto& rows = link->second;
        const std::string label = registry::format_wagon(w) + " " + pos + " " + dir_name;
        Figure fig = trend_figure(rows, "T0", "trend-" + w + "-" + pos + "-" + dir_name, label);
        fig.width = 440, fig.height = 300;
        fig.panels.front().key = "off";
        const auto files = render(fig, dir);
        if (files.ok)
          figures += "<figure><img src=\"" + files.png.filename().string() + "\" alt=\"T0 of " + label + "\" width=440><figcaption>" + label +
                     ": T0 over " + std::to_string(rows.size()) + " fit" + (rows.size() == 1 ? "" : "s") + "</figcaption></figure>\n";
      }
      body += "</tr>\n";
    }
  }
  body += "</table>\n<p>" + std::to_string(nlinks) + " links with a current fit, " + std::to_string(nmarked) + " marked; " +
          std::to_string(all.size()) + " fits in the registry.</p>\n";
  if (!findings.empty()) {
    body += "<h2>Findings</h2><table id=findings class=text><tr><th class=l>fit</th><th class=l>wagon</th><th class=l>link</th><th class=l>date</th><th class=l>finding</th></tr>\n";
    for (const auto& f : findings)
      body += "<tr><td class=l>" + std::to_string(f.row.id) + "</td><td class=l>" + registry::format_wagon(f.row.wagon) + "</td><td class=l>" + f.row.position +
              " " + f.row.direction + "</td><td class=l>" + f.row.date + "</td><td class=l>" + html_escape(f.what) + "</td></tr>\n";
    body += "</table>\n";
  }
  body += "<h2>Trends of T0</h2>\n<style>.figs figure{display:inline-block;margin:0 12px 12px 0}</style><div class=figs>" + figures + "</div>\n";
  io::write_file_atomic(dir / "index.html", html_page("uicfit: fleet", body));
  io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Fleet: links by wagon and axle box (" + db_name + ")"}}.dump() + "\n");
  write_index(reports_dir);
  return dir / "index.html";
}

}  // namespace uicfit::report
