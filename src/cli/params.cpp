// uicfit params check (under calib.cpp's `params`): a parameter set held to its own laws (wagon/consistency.hpp); and the
// warning every command that reads a set prints when the set contradicts itself.
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/format.hpp"
#include "report/running_report.hpp"
#include "wagon/consistency.hpp"

namespace uicfit::cli {

void warn_if_inconsistent(const wagon::Parameters& P, const std::string& path) {
  const auto lines = wagon::warning_lines(wagon::check_consistency(P));
  for (const auto& l : lines) std::cerr << "uicfit: warning: " << path << ": " << l << "\n";
  if (!lines.empty()) std::cerr << "uicfit: warning: " << path << " contradicts itself in " << lines.size() << " place(s): see uicfit params check " << path << "\n";
}

namespace {

struct CheckOptions {
  std::vector<std::string> sets;
  bool json = false;
};

void print(const std::string& path, const wagon::ConsistencyReport& R) {
  std::cout << path << ": static box load " << num::shown(R.box_load_N, "N", 4) << ", total mass " << num::shown(R.total_mass_kg, "kg", 5)
            << " (body, freight and both wheelsets)\n";
  for (const auto& f : R.findings) {
    std::cout << "  " << (f.warning ? "WARNING " : "ok      ") << f.check << ": " << f.value << " (expected " << f.expected << ")";
    if (!f.detail.empty()) std::cout << "; " << f.detail;
    std::cout << "\n";
  }
  std::cout << "  " << (R.warnings() ? std::to_string(R.warnings()) + " warning(s): the set contradicts itself" : std::string("consistent"))
            << "\n";
}

int run_check(const CheckOptions& o) {
  nlohmann::json all = nlohmann::json::object();
  size_t warnings = 0;
  for (const auto& path : o.sets) {
    const auto R = wagon::check_consistency(wagon::Parameters::read(path));
    warnings += R.warnings();
    if (o.json)
      all[path] = report::consistency_json(R);
    else
      print(path, R);
  }
  if (o.json) std::cout << all.dump(2) << "\n";
  return warnings ? kExitFailed : kExitOk;
}

std::string tolerance_help() {
  std::string s;
  for (const auto& spec : wagon::kConsistencySpecs) s += "  " + std::string(spec.name) + ": " + spec.help() + "\n";
  return s;
}

}  // namespace

void add_params_check(CLI::App* pa, Action& run) {
  auto o = std::make_shared<CheckOptions>();
  auto* ck = pa->add_subcommand(
      "check",
      "Hold a wagon parameter set to its own laws at its static equilibrium: each link's k against\n"
      "N / pendulum_length and its slider limit T0 against mu N (N the static box load), the\n"
      "vertical and link damping ratios, the inertias (the sum of two principal moments at least the\n"
      "third, radii of gyration inside the body), the centre of mass, the axle load, payload and tare.\n"
      "Every command that reads a set prints these warnings too. Exit status 1 when a set has a\n"
      "warning. The tolerances and ranges:\n" +
          tolerance_help());
  ck->add_option("sets", o->sets, "wagon parameter sets (TOML)")->required()->check(CLI::ExistingFile);
  ck->add_flag("--json", o->json, "print the findings as JSON (per set: box_load_N, total_mass_kg, warnings, findings)");
  ck->callback([o, &run] { run = [o] { return run_check(*o); }; });
}

}  // namespace uicfit::cli
