// uicfit design: plan a rig test before it is run (design/design.hpp).
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "design/design.hpp"
#include "design/expected_link.hpp"
#include "io/text_file.hpp"
#include "report/design_report.hpp"

namespace uicfit::cli {

namespace {

struct DesignCli {
  design::Request r;
  std::string out;
  bool json = false, no_drift = false;
};

int run_design_cli(DesignCli c) {
  c.r.fit_drift = !c.no_drift;
  const design::Design d = design::run_request(c.r);
  const nlohmann::json js = design::design_json(d);
  if (c.json) std::cout << js.dump(2) << "\n";
  else std::cout << design::design_table(d);
  if (!c.out.empty()) {
    const auto page = report::write_design_report(d, c.out);
    io::write_file_atomic(std::filesystem::path(c.out) / "design.json", js.dump(2) + "\n");
    std::cerr << "uicfit: design page " << page.string() << "\n";
  }
  // Targets asked and not met: exit 1, so that a script booking the rig sees it.
  return d.targets.empty() || d.targets_met ? kExitOk : kExitFailed;
}

}  // namespace

void add_design(CLI::App& app, Action& run) {
  auto c = std::make_shared<DesignCli>();
  auto* sc = app.add_subcommand(
      "design",
      "Plan a rig test before it is run: for an expected link, rig mass, noise and sampling rate, the\n"
      "standard error every parameter would have when `uicfit fit` fits each candidate test, each\n"
      "kind's candidates together, and (with --target) the smallest plan that meets the targets. From\n"
      "the information matrix of the exact model's own derivatives (the fitter's residuals), with the\n"
      "fitter's nuisances (release displacement, zero offset, release time, drift; force offset and\n"
      "the branches' initial state for forced tests) profiled out; parameters that a plan does not\n"
      "identify are named with the combinations it does identify. Also the loop quantities: energy\n"
      "per cycle and secant stiffness at --loop-amplitudes. Exit status 1 when targets are not met.\n"
      "Example: uicfit design --link k=310000,k1=2.2e6,T0=3400,c=1100 --mass 4200 --noise 0.05\n"
      "  --rate 200 --decay 48@8 --decay 10@8 --forced 25@0.5@6 --target T0=1%,k1=5%");
  sc->add_option("--link", c->r.link,
                 "the expected link: NAME=VALUE,... in SI as a fit's JSON writes them (k=310000,k1=2.2e6,T0=3400,c=1100),\n"
                 "a fit's JSON (its element, values, rig mass and noise), or a wagon parameter set (TOML, see --direction)")
      ->required();
  sc->add_option("--element", c->r.element, "the element of values given with --link: " + element_names());
  sc->add_option("--direction", c->r.direction, "a parameter set's link: lateral or longitudinal");
  sc->add_option("--mass", c->r.mass, "rig moving mass [kg] (default: a fit's first record's)");
  sc->add_option("--noise", c->r.noise_mm, "displacement noise of a decay record, 1 sigma [mm] (default: a decay fit's)");
  sc->add_option("--force-noise", c->r.force_noise, "force noise of a forced record, 1 sigma [N] (default: a forced fit's)");
  sc->add_option("--rate", c->r.rate, "sampling rate [Hz]");
  sc->add_option("--hold", c->r.hold, "time the link is held pulled out before the release, inside the record [s]");
  sc->add_option("--decay", c->r.decays,
                 "candidate decay: PULL_OUT_MM@RECORD_S (the record's length, the hold included), for a load law's plan\n"
                 "@LOAD_KN[@MASS_KG] after it; repeatable");
  sc->add_option("--forced", c->r.forced, "candidate forced sine: AMPLITUDE_MM@FREQUENCY_HZ@CYCLES[@LOAD_KN]; repeatable");
  sc->add_option("--target", c->r.target, "target standard errors: NAME=PERCENT% or NAME=VALUE (SI), comma-separated, e.g. T0=1%,k1=5%");
  sc->add_option("--max-tests", c->r.max_tests, "the largest plan the search builds (a test may be repeated)");
  sc->add_option("--loop-amplitudes", c->r.loop_amplitudes_mm, "amplitudes of the loop quantities [mm]")->delimiter(',');
  sc->add_option("--link-load", c->r.link_load_kn,
                 "a load law's plan: the vertical load at which --link's values hold [kN] (default: the fit's records', the law's N_ref,\n"
                 "the set's static box load)");
  sc->add_option("--exponents", c->r.exponents, "a load law's plan: the expected exponents, e.g. k1=0.867,c=0.996 (default: the law's, else 1)");
  sc->add_flag("--free-exponents", c->r.free_exponents, "a load law's plan: k's and T0's exponents fitted too (fit --load-law --free-exponents)");
  sc->add_flag("--no-drift", c->no_drift, "the fit will hold the decays' drift at zero (fit --no-drift)");
  sc->add_flag("--json", c->json, "print the design as JSON (each candidate's and the plan's std_error per parameter)");
  sc->add_option("--out", c->out, "write a page with figures (and design.json) into this folder");
  sc->callback([c, &run] { run = [c] { return run_design_cli(*c); }; });
}

}  // namespace uicfit::cli
