// uicfit registry: a wagon's links and their fits over the years (registry/registry.hpp).
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "io/text_file.hpp"
#include "registry/registry.hpp"
#include "report/fleet_report.hpp"

namespace uicfit::cli {
namespace fs = std::filesystem;
using registry::Registry;

namespace {

struct RegistryCli {
  std::string db, fit, csv, wagon, position, direction, date, rig, note, from, to, status, param = "T0", limits, out, format = "csv";
  long id = 0;
  bool json = false;
};

std::optional<std::string> opt(const std::string& s) { return s.empty() ? std::nullopt : std::optional(s); }

std::string param_cell(const registry::Row& r, const char* n) {
  const registry::Param* p = r.param(n);
  if (!p) return "-";
  return num::plain(p->value, 5) + (p->std_error ? " ± " + num::plain(*p->std_error, 2) : std::string());
}

void print_rows(const std::vector<registry::Row>& rows) {
  std::cout << std::left << std::setw(6) << "id" << std::setw(19) << "wagon" << std::setw(5) << "pos" << std::setw(13) << "direction"
            << std::setw(11) << "date" << std::setw(14) << "status" << std::setw(24) << "k [N/m]" << std::setw(22) << "T0 [N]"
            << "rig\n";
  for (const auto& r : rows)
    std::cout << std::left << std::setw(6) << r.id << std::setw(19) << registry::format_wagon(r.wagon) << std::setw(5) << r.position
              << std::setw(13) << r.direction << std::setw(11) << r.date << std::setw(14)
              << (std::string(registry::to_string(r.status)) + (r.current ? " *" : "")) << std::setw(24) << param_cell(r, "k")
              << std::setw(22) << param_cell(r, "T0") << r.rig << "\n";
  std::cout << "(* the current fit of its link: the latest that converged and is plausible)\n";
}

registry::Filter filter_of(const RegistryCli& c) {
  registry::Filter f;
  f.wagon = opt(c.wagon), f.position = opt(c.position), f.direction = opt(c.direction), f.from = opt(c.from), f.to = opt(c.to);
  f.status = opt(c.status);
  return f;
}

int run_trend(const RegistryCli& c) {
  const auto R = Registry::open(c.db);
  const auto rows = R.trend(c.wagon, c.position, c.direction);
  std::cout << "# " << c.param << " of the " << c.direction << " link of wagon " << registry::format_wagon(registry::wagon_number(c.wagon)) << " at "
            << registry::position(c.position) << "\n";
  for (const auto& r : rows) {
    const registry::Param* p = r.param(c.param);
    if (!p) throw Error("fit " + std::to_string(r.id) + " has no parameter '" + c.param + "' (its element is " + r.element + ")");
    std::cout << r.date << "  " << std::setw(14) << num::with_unit(p->value, p->unit, 5)
              << (p->std_error ? "  ± " + num::with_unit(1.96 * *p->std_error, p->unit, 2) + " (95 %)" : std::string("  (no interval)")) << "  "
              << registry::to_string(r.status) << (r.current ? "  current" : "") << "  id " << r.id << "\n";
  }
  if (!c.out.empty()) {
    const std::string w = registry::wagon_number(c.wagon), pos = registry::position(c.position);
    const auto files = report::render(report::trend_figure(rows, c.param, "trend-" + w + "-" + pos + "-" + c.direction + "-" + c.param,
                                                           c.param + " of wagon " + registry::format_wagon(w) + ", " + pos + " " + c.direction),
                                      c.out);
    if (!files.ok) throw Error("trend figure: " + files.error);
    std::cerr << "uicfit: figure " << files.png.string() << "\n";
  }
  return kExitOk;
}

int run_check(const RegistryCli& c) {
  const auto R = Registry::open(c.db);
  const auto findings = R.check(registry::read_limits(c.limits.empty() ? std::nullopt : std::optional<fs::path>(c.limits)));
  if (c.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& f : findings) j.push_back({{"fit", registry::to_json(f.row)}, {"finding", f.what}});
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& f : findings)
      std::cout << registry::format_wagon(f.row.wagon) << " " << f.row.position << " " << f.row.direction << " (fit " << f.row.id << ", "
                << f.row.date << "): " << f.what << "\n";
    std::cerr << "uicfit: " << findings.size() << " finding" << (findings.size() == 1 ? "" : "s")
              << (c.limits.empty() ? " (limits: the plausibility ranges; --limits FILE states the fleet's own)" : "") << "\n";
  }
  return findings.empty() ? kExitOk : kExitFailed;
}

int run_export(const RegistryCli& c) {
  const auto R = Registry::open(c.db);
  const auto rows = R.list(filter_of(c));
  std::string s;
  if (c.format == "csv") {
    s = registry::csv_header() + "\n";
    for (const auto& r : rows) s += registry::to_csv(r) + "\n";
  } else if (c.format == "json") {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& r : rows) j.push_back(registry::to_json(r));
    s = j.dump(2) + "\n";
  } else {
    throw Error("--format '" + c.format + "': expected csv | json");
  }
  if (c.out.empty()) std::cout << s;
  else io::write_file_atomic(c.out, s), std::cerr << "uicfit: wrote " << rows.size() << " fits to " << c.out << "\n";
  return kExitOk;
}

}  // namespace

void add_registry(CLI::App& app, Action& run) {
  auto c = std::make_shared<RegistryCli>();
  auto* reg = app.add_subcommand("registry",
                                 "A registry of fits in an SQLite database: which wagon (12-digit UIC number, its check digit\n"
                                 "verified), which axle box (1L 1R 2L 2R), date and rig each fit belongs to; the fit's JSON and\n"
                                 "its SHA-256 are stored, so moving or deleting the file loses nothing. See docs/registry.md.");
  reg->require_subcommand(1);
  auto db = [&](CLI::App* s) { s->add_option("db", c->db, "the registry (an SQLite file)")->required(); };
  auto link = [&](CLI::App* s, bool required) {
    auto* w = s->add_option("--wagon", c->wagon, "UIC wagon number, 12 digits (\"31 80 2744 123-3\")");
    auto* p = s->add_option("--position", c->position, "axle box: 1L | 1R | 2L | 2R");
    if (required) w->required(), p->required();
  };
  auto* init = reg->add_subcommand("init", "Create an empty registry (never overwrites a file).");
  db(init);
  init->callback([c, &run] {
    run = [c] {
      const auto R = Registry::open(c->db, true);
      std::cout << c->db << ": a uicfit registry, schema version " << R.schema_version() << "\n";
      return kExitOk;
    };
  });
  auto* add = reg->add_subcommand("add", "Add a fit (its JSON from 'uicfit fit --out'); direction and load from the fit. A fit that did not\n"
                                         "converge or is implausible is stored and marked, never used as current.");
  db(add);
  add->add_option("fit", c->fit, "the fit's JSON")->required();
  link(add, true);
  add->add_option("--direction", c->direction, "lateral | longitudinal (checked against the fit's)");
  add->add_option("--date", c->date, "date of the rig test, YYYY-MM-DD (default: today)");
  add->add_option("--rig", c->rig, "the rig's name");
  add->add_option("--note", c->note, "a note (overhaul, inspection)");
  add->callback([c, &run] {
    run = [c] {
      auto R = Registry::open(c->db);
      registry::AddRequest r{c->fit, c->wagon, c->position, opt(c->direction), opt(c->date), opt(c->rig), opt(c->note)};
      const long id = R.add(r);
      const auto row = R.show(id);
      std::cout << "fit " << id << ": " << registry::format_wagon(row.wagon) << " " << row.position << " " << row.direction << " " << row.date
                << " " << registry::to_string(row.status) << (row.current ? " (current)" : "") << "\n";
      if (c->date.empty()) std::cerr << "uicfit: no --date: the test is dated today, " << row.date << "\n";
      return kExitOk;
    };
  });
  auto* batch = reg->add_subcommand("add-batch", "Add the fits a CSV lists (file,wagon,position[,date,rig,note,direction]; files relative to\n"
                                                 "the CSV) in one transaction: every row or, on any error, none.");
  db(batch);
  batch->add_option("csv", c->csv, "the CSV")->required();
  batch->callback([c, &run] {
    run = [c] {
      auto R = Registry::open(c->db);
      if (const char* e = std::getenv("UICFIT_TEST_KILL_AFTER_ROWS")) R.kill_after_rows = std::atol(e);
      const auto ids = R.add_batch(c->csv);
      std::cout << "added " << ids.size() << " fits (ids " << (ids.empty() ? 0 : ids.front()) << " to " << (ids.empty() ? 0 : ids.back()) << ")\n";
      return kExitOk;
    };
  });
  auto* list = reg->add_subcommand("list", "List fits, by wagon, position, direction, date range and status.");
  db(list);
  link(list, false);
  list->add_option("--direction", c->direction, "lateral | longitudinal");
  list->add_option("--from", c->from, "first date, YYYY-MM-DD");
  list->add_option("--to", c->to, "last date, YYYY-MM-DD");
  list->add_option("--status", c->status, "ok | not-converged | implausible");
  list->add_flag("--json", c->json, "print JSON");
  list->callback([c, &run] {
    run = [c] {
      const auto rows = Registry::open(c->db).list(filter_of(*c));
      if (c->json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& r : rows) j.push_back(registry::to_json(r));
        std::cout << j.dump(2) << "\n";
      } else {
        print_rows(rows);
      }
      return kExitOk;
    };
  });
  auto* show = reg->add_subcommand("show", "One fit: its row, parameters, and the stored JSON (--json).");
  db(show);
  show->add_option("id", c->id, "the fit's id")->required();
  show->add_flag("--json", c->json, "print the stored fit JSON (checked against its SHA-256)");
  show->callback([c, &run] {
    run = [c] {
      const auto R = Registry::open(c->db);
      if (c->json) {
        std::cout << R.stored_json(c->id).dump(2) << "\n";
        return kExitOk;
      }
      const auto r = R.show(c->id);
      std::cout << registry::to_json(r).dump(2) << "\n";
      return kExitOk;
    };
  });
  auto* trend = reg->add_subcommand("trend", "A link's parameter over its fits: a table with 95 % intervals, and a figure (--out DIR).");
  db(trend);
  link(trend, true);
  trend->add_option("--direction", c->direction, "lateral | longitudinal")->required();
  trend->add_option("--param", c->param, "k | k1 | T0 | c (or the element's)");
  trend->add_option("--out", c->out, "folder for the figure (SVG and PNG)");
  trend->callback([c, &run] { run = [c] { return run_trend(*c); }; });
  auto* check = reg->add_subcommand("check", "Links outside limits, or moved by more than two combined standard errors since their previous fit.\n"
                                             "Exit 1 when there is a finding.");
  db(check);
  check->add_option("--limits", c->limits, "TOML: [lateral] T0 = [1500.0, 2500.0] (SI; default: the plausibility ranges)");
  check->add_flag("--json", c->json, "print JSON");
  check->callback([c, &run] { run = [c] { return run_check(*c); }; });
  auto* page = reg->add_subcommand("page", "The fleet page: wagons by axle box with each link's current k and T0, out-of-limit and moved links\n"
                                           "marked, and each link's T0 trend; REPORTS/fleet/index.html, linked from REPORTS/index.html.");
  db(page);
  page->add_option("--out", c->out, "the reports folder")->required();
  page->add_option("--limits", c->limits, "TOML limits, as for check");
  page->callback([c, &run] {
    run = [c] {
      const auto R = Registry::open(c->db);
      const auto p = report::write_fleet_report(R, registry::read_limits(c->limits.empty() ? std::nullopt : std::optional<fs::path>(c->limits)),
                                                fs::path(c->db).filename().string(), c->out);
      std::cout << p.string() << "\n";
      return kExitOk;
    };
  });
  auto* exp = reg->add_subcommand("export", "Every fit (or those the filter keeps) as CSV or JSON.");
  db(exp);
  link(exp, false);
  exp->add_option("--format", c->format, "csv | json");
  exp->add_option("--out", c->out, "the file (default: standard output)");
  exp->callback([c, &run] { run = [c] { return run_export(*c); }; });
}

}  // namespace uicfit::cli
