#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>

namespace uicfit::wagon {
class Parameters;
}

namespace uicfit::cli {

// Exit codes: 0 ok, 1 some inputs failed, 2 usage error.
inline constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2;

// Each subcommand registers itself and stores its action in `run`; main() calls it after parsing.
using Action = std::function<int()>;
void add_inspect(CLI::App& app, Action& run);
void add_sidecar(CLI::App& app, Action& run);
void add_split(CLI::App& app, Action& run);
void add_study(CLI::App& app, Action& run);
void add_rig(CLI::App& app, Action& run);
void add_fit(CLI::App& app, Action& run);
void add_report(CLI::App& app, Action& run);
void add_wagon(CLI::App& app, Action& run);
void add_calib(CLI::App& app, Action& run);
void add_contact(CLI::App& app, Action& run);
void add_wagon_running(CLI::App* wagon, Action& run);  // wagon run | critical-speed | eigen
void add_params_check(CLI::App* params, Action& run);  // params check
void add_design(CLI::App& app, Action& run);
void add_registry(CLI::App& app, Action& run);

// Prints on stderr where the set read from `path` contradicts its own laws (uicfit params check).
void warn_if_inconsistent(const wagon::Parameters& P, const std::string& path);

}  // namespace uicfit::cli
