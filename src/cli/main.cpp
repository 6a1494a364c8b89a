// uicfit: parameter identification for the UIC double-link suspension, and the wagon simulator
// the fitted parameters feed.
#include <algorithm>
#include <iostream>

#include "cli/common.hpp"
#include "common/allocator.hpp"
#include "common/error.hpp"
#include "fit/solver_log.hpp"
#include "uicfit/version.hpp"

int main(int argc, char** argv) {
  using namespace uicfit::cli;
  uicfit::tune_allocator();
  CLI::App app{
      "uicfit: fit UIC double-link suspension parameters (k, k1, T0, c) to rig tests of the\n"
      "Hbbills 311 two-axle freight wagon, regenerate the wagon simulator's parameter sets from\n"
      "the fits and verify them on the whole wagon. All values inside are SI (m, s, N, kg);\n"
      "files may use the units their sidecar declares."};
  app.set_version_flag("--version", std::string(uicfit::kVersion) + " (" + uicfit::kGitCommit + ")");
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // every option's help shows its default
  int verbose = 0;
  app.add_flag("-v,--verbose", verbose,
               "also show the numerical libraries' own log lines (Ceres via glog): once for warnings and errors,\n"
               "twice for their informational lines; without it uicfit prints only its own messages");
  app.fallthrough();  // --verbose is accepted after the subcommand too
  Action run;
  add_inspect(app, run);
  add_sidecar(app, run);
  add_split(app, run);
  add_study(app, run);
  add_rig(app, run);
  add_fit(app, run);
  add_report(app, run);
  add_wagon(app, run);
  add_calib(app, run);
  add_contact(app, run);
  add_design(app, run);
  add_registry(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  try {
    uicfit::fit::set_verbosity(std::min(verbose, 2));
    return run ? run() : kExitUsage;
  } catch (const uicfit::Error& e) {
    std::cerr << "uicfit: error: " << e.what() << "\n";
    return kExitFailed;
  } catch (const std::exception& e) {
    std::cerr << "uicfit: internal error: " << e.what() << "\n";
    return kExitFailed;
  }
}
