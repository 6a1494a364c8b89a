// uicfit inspect: read and summarise rig recordings.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "io/measurement.hpp"
#include "io/sidecar.hpp"

namespace uicfit::cli {

namespace {
struct InspectOptions {
  std::vector<std::string> paths;
  bool json = false;
};

nlohmann::json summary(const Measurement& m) {
  auto [xlo, xhi] = std::minmax_element(m.x.begin(), m.x.end());
  nlohmann::json j = {{"name", m.name},
                      {"kind", to_string(m.kind)},
                      {"direction", to_string(m.direction)},
                      {"mass_kg", m.mass},
                      {"samples", m.t.size()},
                      {"rate_hz", m.sample_rate},
                      {"duration_s", m.duration()},
                      {"displacement_mm", {*xlo * 1e3, *xhi * 1e3}},
                      {"csv", m.csv_path.string()},
                      {"warnings", m.warnings}};
  if (m.vertical_load) j["vertical_load_n"] = *m.vertical_load;
  if (!m.force.empty()) {
    auto [flo, fhi] = std::minmax_element(m.force.begin(), m.force.end());
    j["force_kn"] = {*flo * 1e-3, *fhi * 1e-3};
  }
  return j;
}

void print_text(const nlohmann::json& j) {
  std::cout << std::left << std::setw(24) << j["name"].get<std::string>() << " " << std::setw(6)
            << j["kind"].get<std::string>() << " " << std::setw(12) << j["direction"].get<std::string>()
            << std::right << std::fixed << std::setprecision(1) << std::setw(8) << j["mass_kg"].get<double>()
            << " kg " << std::setw(6) << j["samples"].get<size_t>() << " samples " << std::setw(7)
            << j["rate_hz"].get<double>() << " Hz " << std::setprecision(2) << std::setw(7)
            << j["duration_s"].get<double>() << " s  x " << std::setprecision(3)
            << j["displacement_mm"][0].get<double>() << " .. " << j["displacement_mm"][1].get<double>() << " mm";
  if (j.contains("force_kn"))
    std::cout << "  F " << j["force_kn"][0].get<double>() << " .. " << j["force_kn"][1].get<double>() << " kN";
  std::cout << "\n";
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
          auto j = summary(read_measurement(p));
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
  auto csv = std::make_shared<std::string>();
  auto tu = std::make_shared<std::string>(), du = std::make_shared<std::string>(), fu = std::make_shared<std::string>();
  auto vl = std::make_shared<double>(0.0);
  auto* sub = app.add_subcommand("sidecar", "Write a commented template sidecar NAME.toml for a recording NAME.csv that has none:\n"
                                            "columns and delimiter from the CSV header, time unit guessed from the sampling step,\n"
                                            "displacement unit from the values; never overwrites an existing sidecar. Check it, then\n"
                                            "'uicfit inspect NAME.csv'.");
  sub->add_option("csv", *csv, "the recording (CSV with a header row)")->required()->check(CLI::ExistingFile);
  sub->add_option("--kind", r->kind, "decay | forced")->required();
  sub->add_option("--direction", r->direction, "lateral | longitudinal")->required();
  sub->add_option("--mass", r->mass, "moving mass of the rig [kg]")->required();
  sub->add_option("--vertical-load", *vl, "vertical load per axle box [N] (optional)");
  sub->add_option("--time-unit", *tu, "s | ms (default: guessed from the step)");
  sub->add_option("--displacement-unit", *du, "m | mm (default: guessed from the values)");
  sub->add_option("--force-unit", *fu, "N | kN (forced tests; default kN)");
  sub->callback([=, &run] {
    run = [=] {
      io::SidecarRequest q = *r;
      if (!tu->empty()) q.time_unit = *tu;
      if (!du->empty()) q.displacement_unit = *du;
      if (!fu->empty()) q.force_unit = *fu;
      if (*vl > 0) q.vertical_load = *vl;
      const auto path = io::write_sidecar_template(*csv, q);
      std::cout << path.string() << "\n";
      std::cerr << "wrote " << path.string() << ": check the guessed units and channels, then 'uicfit inspect " << *csv << "'\n";
      return kExitOk;
    };
  });
}

}  // namespace uicfit::cli
