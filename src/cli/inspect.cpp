// uicfit inspect: read and summarise rig recordings.
#include <algorithm>
#include <array>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/format.hpp"
#include "common/error.hpp"
#include "fit/plausibility.hpp"
#include "fit/tests_in_record.hpp"
#include "io/measurement.hpp"
#include "io/sidecar.hpp"
#include "io/units.hpp"

namespace uicfit::cli {

namespace {
struct InspectOptions {
  std::vector<std::string> paths;
  bool json = false;
};

// The reader's warnings and what makes the record implausible as a rig test (with the slip that
// most likely explains it).
std::vector<std::string> plausibility_warnings(const Measurement& m) {
  std::vector<std::string> w = m.warnings;
  const bool forced = m.kind == TestKind::forced;
  auto check = [&](const char* name, double v) {
    if (std::string s = fit::implausible(name, v, forced); !s.empty()) w.push_back(s);
  };
  check("sample_rate", m.sample_rate);
  check("duration", m.duration());
  if (m.mass > 0) check("rig.mass", m.mass);
  if (!m.x.empty()) {
    const auto [lo, hi] = std::minmax_element(m.x.begin(), m.x.end());
    check("displacement_span", *hi - *lo);
  }
  return w;
}

nlohmann::json summary(const Measurement& m) {
  auto [xlo, xhi] = std::minmax_element(m.x.begin(), m.x.end());
  nlohmann::json j = {{"name", m.name},
                      {"kind", to_string(m.kind)},
                      {"direction", to_string(m.direction)},
                      {"mass_kg", m.mass > 0 ? nlohmann::json(m.mass) : nlohmann::json()},
                      {"samples", m.t.size()},
                      {"rate_hz", m.sample_rate},
                      {"duration_s", m.duration()},
                      {"displacement_mm", {*xlo * 1e3, *xhi * 1e3}},
                      {"csv", m.csv_path.string()},
                      {"format", m.format_notes},
                      {"warnings", plausibility_warnings(m)}};
  if (m.vertical_load) j["vertical_load_n"] = *m.vertical_load;
  if (!m.force.empty()) {
    auto [flo, fhi] = std::minmax_element(m.force.begin(), m.force.end());
    j["force_kn"] = {*flo * 1e-3, *fhi * 1e-3};
  }
  return j;
}

void print_text(const nlohmann::json& j) {
  auto range = [](const nlohmann::json& r, const char* unit) {
    return num::plain(r[0].get<double>(), 4) + " .. " + num::with_unit(r[1].get<double>(), unit, 4);
  };
  std::cout << std::left << std::setw(24) << j["name"].get<std::string>() << " " << std::setw(6) << j["kind"].get<std::string>() << " "
            << std::setw(12) << j["direction"].get<std::string>() << std::right << std::setw(10) << num::with_unit(j["mass_kg"].get<double>(), "kg")
            << " " << std::setw(6) << j["samples"].get<size_t>() << " samples " << std::setw(8) << num::with_unit(j["rate_hz"].get<double>(), "Hz")
            << " " << std::setw(8) << num::with_unit(j["duration_s"].get<double>(), "s", 4) << "  x " << range(j["displacement_mm"], "mm");
  if (j.contains("force_kn")) std::cout << "  F " << range(j["force_kn"], "kN");
  std::cout << "\n";
  for (const auto& f : j["format"]) std::cout << "  read: " << f.get<std::string>() << "\n";
  for (const auto& w : j["warnings"]) std::cout << "  warning: " << w.get<std::string>() << "\n";
}
}  // namespace

void add_inspect(CLI::App& app, Action& run) {
  auto opt = std::make_shared<InspectOptions>();
  auto* sub = app.add_subcommand("inspect", "Read rig recordings (NAME.csv + NAME.toml) and print a summary:\n"
                                            "name, kind, direction, mass [kg], samples, rate [Hz], duration [s],\n"
                                            "displacement range [mm], force range [kN] (forced tests).");
  sub->add_option("paths", opt->paths, "recordings: the CSV or the TOML sidecar of each test")->required();
  sub->add_flag("--json", opt->json, "print JSON (SI-labelled keys) instead of text");
  sub->callback([opt, &run] {
    run = [opt] {
      int rc = kExitOk;
      nlohmann::json all = nlohmann::json::array();
      for (const auto& p : opt->paths) {
        try {
          const Measurement m = read_measurement(p);
          auto j = summary(m);
          if (const auto found = fit::find_tests(m); found.size() > 1)
            j["warnings"].push_back("the recording holds " + fit::describe_tests(m, found) + ": split it ('uicfit split " + p +
                                    "') or name [[windows]] in its sidecar; it is never fitted as one");
          if (opt->json) all.push_back(j);
          else print_text(j);
        } catch (const Error& e) {
          std::cerr << "uicfit: error: " << e.what() << "\n";
          if (opt->json) all.push_back({{"path", p}, {"error", e.what()}});
          rc = kExitFailed;
        }
      }
      if (opt->json) std::cout << all.dump(2) << "\n";
      return rc;
    };
  });
}

void add_sidecar(CLI::App& app, Action& run) {
  auto r = std::make_shared<io::SidecarRequest>();
  auto data = std::make_shared<std::string>();
  // Options left empty mean "from the file" (CLI11 fills plain strings).
  auto opt = std::make_shared<std::array<std::string, 6>>();
  auto vl = std::make_shared<double>(0.0);
  auto rate = std::make_shared<double>(0.0);
  auto more = std::make_shared<std::array<std::string, 5>>();  // decimal, thousands, sheet, key, encoding
  auto* sub = app.add_subcommand("sidecar",
      "Write a commented sidecar NAME.toml for a recording that has none: text in any dialect (delimiter\n"
      "',' ';' tab or blanks, decimal comma, thousands separators, preamble lines, a unit row, units in\n"
      "header cells, a footer, comment lines, gaps, time stamps or no time column, UTF-8, Latin-1 or\n"
      "Windows-1250, CRLF, no header), an .xlsx workbook, a JSON array of rows, HDF5 (.h5) or a MATLAB\n"
      "MAT-file (v5, v7.3). Channels by name (English, German, Polish, Czech, French, Italian, Swedish),\n"
      "by unit, or by column number. Every detection and\n"
      "guess is printed; a unit the file does not state is taken only when exactly one unit gives a\n"
      "plausible rig record, else the option that settles it is named. Never overwrites a sidecar.\n"
      "Then 'uicfit inspect NAME.csv'.");
  sub->add_option("data", *data, "the recording (text, .h5 or .mat)")->required()->check(CLI::ExistingFile);
  sub->add_option("--kind", r->kind, "decay | forced")->required();
  sub->add_option("--direction", r->direction, "lateral | longitudinal")->required();
  sub->add_option("--mass", r->mass, "moving mass of the rig [kg] (a decay's model needs it; optional for forced tests)");
  sub->add_option("--vertical-load", *vl, "vertical load per axle box [N] (optional)");
  sub->add_option("--time-unit", (*opt)[0], io::unit_list(io::Quantity::time) + " (default: from the file, else the one plausible SI multiple)");
  sub->add_option("--displacement-unit", (*opt)[1], io::unit_list(io::Quantity::length) + " (default: from the file, else the one plausible SI multiple)");
  sub->add_option("--force-unit", (*opt)[2], io::unit_list(io::Quantity::force) + " (default: from the file, else the one plausible SI multiple)");
  sub->add_option("--time-channel", (*opt)[3], "the time column (name or column number) / dataset / variable (default: by its name: t, time, zeit, czas, ...)");
  sub->add_option("--displacement-channel", (*opt)[4], "the displacement channel, name or column number (default: by its name: x, disp..., weg, posun, ...)");
  sub->add_option("--force-channel", (*opt)[5], "the force channel, name or column number (default: by its name: F, force, kraft, siła, ...; optional for decays)");
  sub->add_option("--rate", *rate, "sampling rate [Hz] of a file without a time channel (default: from its preamble)");
  sub->add_option("--decimal", (*more)[0], "the decimal mark, . | , (settles a file whose numbers read two ways)");
  sub->add_option("--thousands", (*more)[1], "the thousands separator: none | . | , | \"'\" | \" \"");
  sub->add_option("--sheet", (*more)[2], ".xlsx: the sheet (default: the first)");
  sub->add_option("--key", (*more)[3], "JSON: the member holding the array of rows (default: the top array, or the only array)");
  sub->add_option("--encoding", (*more)[4], "text: utf-8 | latin-1 | cp1250 (default: detected)");
  sub->callback([=, &run] {
    run = [=] {
      io::SidecarRequest q = *r;
      auto set = [&](std::optional<std::string>& o, const std::string& v) {
        if (!v.empty()) o = v;
      };
      set(q.time_unit, (*opt)[0]), set(q.displacement_unit, (*opt)[1]), set(q.force_unit, (*opt)[2]);
      set(q.time_channel, (*opt)[3]), set(q.displacement_channel, (*opt)[4]), set(q.force_channel, (*opt)[5]);
      if (*vl > 0) q.vertical_load = *vl;
      if (*rate > 0) q.rate = *rate;
      const auto& [dec, th, sheet, key, enc] = *more;
      if (!dec.empty()) {
        if (dec != "." && dec != ",") throw Error("sidecar: --decimal '" + dec + "': expected . or ,");
        q.decimal = dec[0];
      }
      if (!th.empty()) {
        if (th != "none" && th != "." && th != "," && th != "'" && th != " ") throw Error("sidecar: --thousands '" + th + "': expected none | . | , | ' | ' '");
        q.thousands = th == "none" ? '\0' : th[0];
      }
      set(q.sheet, sheet), set(q.key, key), set(q.encoding, enc);
      std::vector<std::string> notes;
      const auto path = io::write_sidecar_template(*data, q, &notes);
      for (const auto& n : notes) std::cerr << "  " << n << "\n";
      std::cout << path.string() << "\n";
      std::cerr << "wrote " << path.string() << ": check it, then 'uicfit inspect " << *data << "'\n";
      return kExitOk;
    };
  });
}

}  // namespace uicfit::cli
