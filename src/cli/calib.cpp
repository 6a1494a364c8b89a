// uicfit regen / verify: the calibration loop.
#include <algorithm>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "calib/parameter_reference.hpp"
#include "calib/regen.hpp"
#include "calib/verify.hpp"
#include "calib/verify_running.hpp"
#include "contact/table.hpp"
#include "cli/common.hpp"
#include "registry/registry.hpp"
#include "common/error.hpp"
#include "io/param_file.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::cli {

namespace {
// A sentence broken into help lines of about 90 characters.
std::string wrap(const std::string& s) {
  std::string out, line;
  for (size_t i = 0; i < s.size();) {
    const size_t j = std::min(s.find(' ', i), s.size());
    const std::string word = s.substr(i, j - i);
    if (!line.empty() && line.size() + 1 + word.size() > 90) out += line + "\n", line.clear();
    line += (line.empty() ? "" : " ") + word;
    i = j + 1;
  }
  return out + line;
}

struct RegenOptions {
  std::string base, out, report_dir, registry, wagon;
  std::vector<std::string> fits;
  bool allow_weak = false, allow_implausible = false, allow_mismatch = false, load_dependent = false, at_record_load = false;
  double freight_mass = -1;  // kg; negative: the base set's
};
struct VerifyCli {
  std::string params, report_dir, base;
  std::vector<std::string> measurements;
  bool free_rotations = false, json = false, running = false;
  calib::RunningVerifyOptions run;
  double threshold_mm = 0.3;
};

int run_verify_running(VerifyCli o) {
  o.run.base = o.base;
  o.run.cache_dir = contact::contact_cache_dir();
  o.run.critical.threshold = o.threshold_mm * 1e-3;
  o.run.critical.threads = o.run.threads;
  const auto r = calib::verify_running(o.params, o.run, [](const std::string& m) { std::cerr << m << "\n"; });
  if (!o.report_dir.empty()) {
    const auto dir = std::filesystem::path(o.report_dir) / ("verify-running-" + std::filesystem::path(o.params).stem().string());
    calib::write_running_report(r, dir);
    report::write_index(o.report_dir);
    std::cerr << "wrote " << (dir / "index.html").string() << "\n";
  }
  std::cout << r.verdict << "\n";
  return r.passed ? kExitOk : kExitFailed;
}

// A scratch folder removed on every path out: the registry's stored fit JSONs are read from it.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char t[] = "/tmp/uicfit-regen-XXXXXX";
    if (!mkdtemp(t)) throw Error("regen: cannot make a scratch folder");
    path = t;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// The current fit of each of the wagon's eight links, into its own axle box's section; the
// links without one keep the base values and are listed. The provenance names the registry row
// and the fit's SHA-256 (the stored bytes, written out unchanged, hash as they did when added).
void append_registry_fits(const RegenOptions& o, const std::filesystem::path& tmp, std::vector<calib::FitInput>& in,
                          std::vector<std::string>& notes) {
  if (o.wagon.empty()) throw Error("--registry needs --wagon W (the 12-digit UIC number)");
  if (!o.fits.empty()) throw Error("--registry and --fit: give one of them (the registry's fits fill the wagon's positions)");
  const auto R = registry::Registry::open(o.registry);
  const auto rows = R.current(o.wagon);
  for (const char* dir : {"lateral", "longitudinal"})
    for (auto box : wagon::kBoxes) {
      const auto it = std::find_if(rows.begin(), rows.end(), [&](const registry::Row& r) { return r.direction == dir && r.position == box; });
      const std::string slot = std::string(dir) + "." + std::string(box);
      if (it == rows.end()) {
        notes.push_back("suspension." + slot + ": no current fit in the registry: the base values kept");
        continue;
      }
      const auto file = tmp / ("fit-" + std::to_string(it->id) + ".json");
      io::write_file_atomic(file, R.stored_text(it->id));
      in.push_back({file, slot, "registry " + o.registry + " fit " + std::to_string(it->id) + " (" + registry::format_wagon(it->wagon) + " " + it->position +
                                    " " + it->direction + ", " + it->date + (it->rig.empty() ? "" : ", " + it->rig) + ")"});
    }
  if (in.empty()) throw Error(Location{o.registry}, "wagon " + registry::format_wagon(registry::wagon_number(o.wagon)) + " has no current fit in the registry");
}

int run_regen(const RegenOptions& o) {
  std::vector<calib::FitInput> in;
  for (const auto& f : o.fits) {
    const auto eq = f.find('=');
    if (eq != std::string::npos) {
      const std::string slot = f.substr(0, eq);
      const std::string dir = slot.substr(0, slot.find('.'));
      const std::string box = slot.find('.') == std::string::npos ? "" : slot.substr(slot.find('.') + 1);
      const bool known_box = box.empty() || std::find(wagon::kBoxes.begin(), wagon::kBoxes.end(), box) != wagon::kBoxes.end();
      if ((dir != "lateral" && dir != "longitudinal") || !known_box)
        throw Error("--fit: slot '" + slot + "' is not lateral | longitudinal, or one axle box's: lateral.1L | lateral.1R | lateral.2L | "
                    "lateral.2R (and longitudinal.*)");
      in.push_back({f.substr(eq + 1), slot});
    } else {
      in.push_back({f, std::nullopt});
    }
  }
  std::vector<std::string> registry_notes;
  const TempDir tmp;
  if (!o.registry.empty()) append_registry_fits(o, tmp.path, in, registry_notes);
  if (in.empty()) throw Error("regen: no fit: give --fit, or --registry DB --wagon W");
  if (std::filesystem::exists(o.out) && std::filesystem::equivalent(o.out, o.base))
    throw Error("--out is the base file: the base is never modified, write elsewhere");
  calib::RegenOptions ro;
  ro.allow_weak = o.allow_weak, ro.allow_implausible = o.allow_implausible, ro.allow_mismatch = o.allow_mismatch;
  ro.load_dependent = o.load_dependent, ro.at_record_load = o.at_record_load;
  if (o.freight_mass >= 0) ro.freight_mass = o.freight_mass;
  auto r = calib::regenerate(o.base, in, ro);
  for (const auto& n : registry_notes) r.notes.push_back(n);
  if (!o.registry.empty()) r.file.meta["description"] = "wagon " + registry::format_wagon(registry::wagon_number(o.wagon)) + ": the current fits of " + o.registry;
  io::write_param_file(o.out, r.file, wagon::wagon_schema());
  std::cout << "regenerated " << o.out << " from " << o.base << ":\n" << calib::format_changes(r);
  warn_if_inconsistent(wagon::Parameters::from(r.file), o.out);
  if (!o.report_dir.empty()) {
    const std::string stem = std::filesystem::path(o.out).stem().string();
    const auto dir = std::filesystem::path(o.report_dir) / ("regen-" + stem);
    std::ostringstream b;
    b << "<p><a href=\"../index.html\">&larr; index</a></p><h1>Regenerated parameter set: " << report::html_escape(stem)
      << "</h1>\n<p>from <code>" << report::html_escape(o.base) << "</code> into <code>" << report::html_escape(o.out)
      << "</code></p>\n<h2>Changes</h2>" << calib::changes_html(r) << "\n<h2>Provenance</h2><ul>";
    for (const auto& [k, v] : r.file.meta) b << "<li><b>" << k << "</b>: " << report::html_escape(v) << "</li>";
    b << "</ul>\n<h2>The file</h2><pre>" << report::html_escape(io::read_text_file(o.out)) << "</pre>\n";
    io::write_file_atomic(dir / "index.html", report::html_page("uicfit: " + stem, b.str()));
    io::write_file_atomic(dir / "summary.json", nlohmann::json{{"page_title", "Regenerated parameter set: " + stem}}.dump() + "\n");
    report::write_index(o.report_dir);
  }
  return kExitOk;
}

int run_verify(const VerifyCli& o) {
  warn_if_inconsistent(wagon::Parameters::read(o.params), o.params);
  if (o.running) return run_verify_running(o);
  if (o.measurements.empty()) throw Error("verify: give --measurement FILE... or --running");
  int rc = kExitOk;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& mp : o.measurements) {
    try {
      const auto r = calib::verify_rig(o.params, mp, {o.free_rotations});
      if (!o.report_dir.empty()) {
        const auto dir = std::filesystem::path(o.report_dir) /
                         ("verify-" + std::filesystem::path(o.params).stem().string() + "-" + r.test);
        calib::write_verify_report(r, dir);
      }
      if (o.json)
        all.push_back({{"test", r.test}, {"residual_rms", r.residual_rms}, {"noise_sigma", r.noise_sigma},
                       {"consistent", r.consistent}, {"verdict", r.verdict}, {"loops", report::to_json(r.loops)}});
      else std::cout << r.verdict << "\n" << report::format_table(r.loops);
      if (!r.consistent) rc = kExitFailed;
    } catch (const Error& e) {
      std::cerr << "uicfit: error: " << e.what() << "\n";
      rc = kExitFailed;
    }
  }
  if (o.json) std::cout << all.dump(2) << "\n";
  if (!o.report_dir.empty()) report::write_index(o.report_dir);
  return rc;
}
}  // namespace

void add_calib(CLI::App& app, Action& run) {
  auto r = std::make_shared<RegenOptions>();
  auto* rg = app.add_subcommand(
      "regen",
      "Write a new simulator parameter set with the fitted link values (lateral fits into\n"
      "[suspension.lateral], longitudinal into [suspension.longitudinal]), each with its\n"
      "uncertainty and source, and a provenance block. The base file is never modified; the\n"
      "changes are printed (old -> new, relative change). Refuses a fit that does not match its\n"
      "slot (direction, load state), did not converge, or has a parameter not identifiable.");
  rg->add_option("--base", r->base, "base parameter set (TOML)")->required()->check(CLI::ExistingFile);
  rg->add_option("--fit", r->fits, "fit JSON, optionally SLOT=PATH with SLOT lateral | longitudinal, or one axle box's: lateral.1L ..\n"
                                   "longitudinal.2R (repeatable)");
  rg->add_option("--registry", r->registry, "a registry of fits (uicfit registry): the current fit of each of --wagon's links into its box's section");
  rg->add_option("--wagon", r->wagon, "with --registry: the wagon, its 12-digit UIC number");
  rg->add_option("--out", r->out, "regenerated parameter set (TOML)")->required();
  rg->add_option("--report", r->report_dir, "write a page with the changes and the file under this reports folder");
  rg->add_flag("--allow-weak", r->allow_weak, "take a fit with non-identifiable parameters; those keep their base values");
  rg->add_option("--freight-mass", r->freight_mass,
                 "freight [kg] of the new set (a load law gives the link at its static box load); default: the base set's");
  rg->add_flag("--load-dependent", r->load_dependent,
               "with a load law: load_dependent = yes with its mu and pendulum length, so that the running wagon's k and T0\n"
               "follow the dynamic box load");
  rg->add_flag("--at-record-load", r->at_record_load,
               "a fit of one load that is not the base set's: adjust the set's freight so that its static box load is the\n"
               "record's vertical load (said in the set's sources)");
  rg->add_flag("--allow-implausible", r->allow_implausible,
               "take a fit outside the plausibility ranges of a freight-wagon link (normally a unit or mass slip); said in the notes");
  rg->add_flag("--allow-mismatch", r->allow_mismatch,
               "take a fit whose element's work per cycle or secant stiffness is outside its band on the record's own cycles\n"
               "(normally refused: the element is not the record's loop); said in the set's notes");
  rg->callback([r, &run] { run = [r] { return run_regen(*r); }; });

  auto v = std::make_shared<VerifyCli>();
  auto* vf = app.add_subcommand(
      "verify",
      "Re-simulate measured rig tests on the whole wagon with a parameter set and compare: residual\n"
      "RMS against the noise level, loop metrics, and a verdict (consistent within 1.5 x noise).\n"
      "Exit status 1 when a test is inconsistent.\n" +
          wrap("With --running: the set at speed, beside its base set, through the procedure: " + calib::procedure_text() + ".") + "\n"
      "Exit status 1 unless the set is acceptable: every run within every EN 14363 limit it is\n"
      "assessed by (track shift force, (sum Y)_2m, (Y/Q)_2m, Nadal's Y/Q, wheel lift, Y_qst and\n"
      "Q_qst where the curve's zone assesses them) and no unwaived limit cycle at or below the\n"
      "admissible speed.");
  vf->add_option("--params", v->params, "parameter set (TOML)")->required()->check(CLI::ExistingFile);
  vf->add_option("--measurement", v->measurements, "rig recording(s) (CSV or TOML)");
  vf->add_flag("--running", v->running, "verify at speed: the procedure's runs and the critical speed, beside the base set");
  vf->add_option("--waive-limit-cycle", v->run.waive_limit_cycle,
                 "--running: accept the set despite a settled limit cycle at or below the admissible speed, for this reason (written\n"
                 "into the verdict and the report)");
  vf->add_option("--base", v->base, "base set for --running [default: the [meta] base of a regenerated set]")->check(CLI::ExistingFile);
  vf->add_option("--study", v->run.study,
                 "--running: summary.json of a study of the fitted set's uncertainty ('uicfit study'): each difference is set against "
                 "its 5 to 95 % spread")
      ->check(CLI::ExistingFile);
  vf->add_option("--from", v->run.critical.from_kmh, "--running: highest speed of the critical-speed study [km/h]");
  vf->add_option("--to", v->run.critical.to_kmh, "--running: lowest speed [km/h]");
  vf->add_option("--step", v->run.critical.step_kmh, "--running: speed step [km/h]");
  vf->add_option("--step-duration", v->run.critical.step_duration_s, "--running: least simulated time per speed step [s]");
  vf->add_option("--step-max", v->run.critical.step_max_s, "--running: most simulated time per speed step, run until it settles [s]");
  vf->add_option("--threshold", v->threshold_mm, "--running: wheelset amplitude counted as hunting [mm]");
  vf->add_option("--threads", v->run.threads, "--running: worker threads");
  vf->add_flag("--free-rotations", v->free_rotations, "let the body roll, pitch and yaw (the rig only translates it)");
  vf->add_option("--report", v->report_dir, "write a verification page per test under this reports folder");
  vf->add_flag("--json", v->json, "print JSON");
  vf->callback([v, &run] { run = [v] { return run_verify(*v); }; });

  auto* pr = app.add_subcommand(
      "params",
      "Print every key of the parameter files (wagon sets and rig setups) as Markdown: section,\n"
      "unit, default, admitted range and meaning, from the declarations the readers use. The guide's\n"
      "docs/parameters.md is this output. 'params check SET' holds a wagon set to its own laws.");
  add_params_check(pr, run);
  pr->callback([pr, &run] {
    if (!pr->get_subcommands().empty()) return;  // params check
    run = [] {
      std::cout << calib::parameter_reference_markdown();
      return kExitOk;
    };
  });
}

}  // namespace uicfit::cli
