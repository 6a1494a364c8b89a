// uicfit rig simulate: the single-position rig on the UIC link element.
#include <iostream>
#include <map>
#include <optional>

#include "cli/common.hpp"
#include "friction/rig.hpp"
#include "io/csv_write.hpp"
#include "io/rig_params.hpp"
#include "report/demo.hpp"

namespace uicfit::cli {

namespace {
struct RigOptions {
  std::map<std::string, double> given;  // values from the command line, by spec name
  std::string params, out, solver = "exact";
  std::optional<double> amplitude, frequency, f0;
  double rtol = 1e-10;
};

// One option per declared parameter; the help text comes from the declaration.
void add_spec_options(CLI::App* sub, std::span<const ParamSpec> specs, RigOptions& o) {
  for (const auto& s : specs) {
    const std::string name(s.name);
    sub->add_option_function<double>(
           "--" + name, [&o, name](double v) { o.given[name] = v; }, s.help())
        ->type_name(std::string(s.unit));
  }
}

double pick(const RigOptions& o, const io::ParamFile& f, const io::ParamSchema& sch,
            const std::string& section, const ParamSpec& spec) {
  const std::string name(spec.name);
  // Named as the user wrote it: the option on the command line, the key in the parameter file.
  const bool given = o.given.count(name) > 0;
  const double v = given ? o.given.at(name) : f.get_or_default(sch, section, name);
  validate(spec, v, given ? Location{"command line", std::nullopt, "--" + name, std::nullopt, Named::option}
                          : Location{o.params, std::nullopt, section + "." + name});
  return v;
}

int run_simulate(const RigOptions& o) {
  const auto sch = rig_schema();
  io::ParamFile f;
  if (!o.params.empty()) f = io::read_param_file(o.params, sch);
  const std::string link_sec = f.has("link") || !f.has("link.lateral") ? "link" : "link.lateral";
  LinkParams<double> L{pick(o, f, sch, link_sec, kLinkSpecs[0]), pick(o, f, sch, link_sec, kLinkSpecs[1]),
                       pick(o, f, sch, link_sec, kLinkSpecs[2]), pick(o, f, sch, link_sec, kLinkSpecs[3])};
  const double m = pick(o, f, sch, "rig", kRigSpecs[0]);
  const double x0 = pick(o, f, sch, "rig", kRigSpecs[1]);
  const double duration = pick(o, f, sch, "rig", kRigSpecs[2]);
  const double rate = pick(o, f, sch, "rig", kRigSpecs[3]);
  RigTrace tr;
  if (o.amplitude || o.frequency) {
    if (!o.amplitude || !o.frequency)
      throw Error("forced experiment needs both --forced-amplitude and --forced-frequency");
    tr = simulate_forced_sine(L, *o.amplitude, *o.frequency, duration, rate);
  } else {
    auto su = pulled_out_setup(m, L, x0);
    if (o.f0) {
      if (std::abs(*o.f0) > L.T0) throw Error("--f0 must satisfy |f0| <= T0");
      su.f0 = *o.f0;
    }
    const auto times = uniform_times(duration, rate);
    if (o.solver == "exact") tr = simulate_decay_exact(su, times);
    else {
      solve::CvodeOptions co;
      co.rtol = o.rtol;
      co.atol = o.rtol * 1e-2 * std::max(std::abs(x0), 1e-3);
      tr = simulate_decay_cvode(su, times, co);
    }
  }
  io::write_rig_trace(o.out, tr);
  std::cerr << "uicfit rig simulate: wrote " << tr.t.size() << " samples to " << o.out << "\n";
  return kExitOk;
}
}  // namespace

void add_rig(CLI::App& app, Action& run) {
  auto* rig = app.add_subcommand("rig", "Single-position rig on the UIC link element");
  rig->require_subcommand(1);
  auto o = std::make_shared<RigOptions>();
  auto* sim = rig->add_subcommand(
      "simulate",
      "Simulate a decay test (released at rest from x0, slider pulled out quasi-statically)\n"
      "or, with --forced-amplitude/--forced-frequency, a forced sine test. Writes CSV columns\n"
      "t [s], x [m], v [m/s], F [N] (total restoring force), f [N] (slider branch), phase\n"
      "(stick|slip+|slip-). Command-line values override --params, which overrides defaults.");
  add_spec_options(sim, kRigSpecs, *o);
  add_spec_options(sim, kLinkSpecs, *o);
  sim->add_option("--params", o->params, "parameter file (TOML, sections [rig] and [link])")->check(CLI::ExistingFile);
  sim->add_option("--out", o->out, "output CSV file")->required();
  sim->add_option("--solver", o->solver, "exact (event-driven closed form) or cvode")
      ->check(CLI::IsMember({"exact", "cvode"}));
  sim->add_option("--rtol", o->rtol, "CVODE relative tolerance [-]");
  sim->add_option("--f0", o->f0, "branch force at release [N] instead of the pull-out state");
  sim->add_option("--forced-amplitude", o->amplitude, "forced sine amplitude [m]");
  sim->add_option("--forced-frequency", o->frequency, "forced sine frequency [Hz]");
  sim->callback([o, &run] { run = [o] { return run_simulate(*o); }; });

  auto fo = std::make_shared<RigOptions>();
  auto* figs = rig->add_subcommand(
      "figures",
      "The seed's chapter 8 demonstration for a decay: time history, full loop, zoom on the final\n"
      "off-centre oscillation, 3-D trace (x, v, slider force); SVG, PNG and a page in --out.");
  add_spec_options(figs, kRigSpecs, *fo);
  add_spec_options(figs, kLinkSpecs, *fo);
  figs->add_option("--params", fo->params, "parameter file (TOML, sections [rig] and [link])")->check(CLI::ExistingFile);
  figs->add_option("--out", fo->out, "output folder")->required();
  figs->callback([fo, &run] {
    run = [fo] {
      const auto sch = rig_schema();
      io::ParamFile f;
      if (!fo->params.empty()) f = io::read_param_file(fo->params, sch);
      LinkParams<double> L{pick(*fo, f, sch, "link", kLinkSpecs[0]), pick(*fo, f, sch, "link", kLinkSpecs[1]),
                           pick(*fo, f, sch, "link", kLinkSpecs[2]), pick(*fo, f, sch, "link", kLinkSpecs[3])};
      const auto su = pulled_out_setup(pick(*fo, f, sch, "rig", kRigSpecs[0]), L, pick(*fo, f, sch, "rig", kRigSpecs[1]));
      const auto page = report::write_dry_friction_demo(su, pick(*fo, f, sch, "rig", kRigSpecs[2]),
                                                        pick(*fo, f, sch, "rig", kRigSpecs[3]), fo->out);
      std::cout << page.string() << "\n";
      return kExitOk;
    };
  });
}

}  // namespace uicfit::cli
