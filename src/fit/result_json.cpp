#include "fit/result_json.hpp"

#include "common/format.hpp"

#include "fit/cycles.hpp"
#include "fit/fit.hpp"

#include <cmath>
#include <cstdio>

#include "common/clock.hpp"
#include "common/error.hpp"
#include "io/param_file.hpp"
#include "io/rig_params.hpp"
#include "io/text_file.hpp"
#include "uicfit/version.hpp"

namespace uicfit::fit {

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

namespace {
using nlohmann::json;

// Each link parameter: value, unit, standard error, interval, bound and note, its profile.
json parameters_json(const FitResult& r) {
  json params = json::object();
  for (const auto& p : r.params) {
    json e = {{"value", p.value}, {"unit", p.unit}, {"fixed", p.fixed}, {"identifiable", p.identifiable},
              {"at_bound", p.at_bound}};
    e["std_error"] = p.std_error ? num(*p.std_error) : json(nullptr);
    e["ci95"] = p.ci95 ? json{num((*p.ci95)[0]), num((*p.ci95)[1])} : json(nullptr);
    if (p.wald_se) e["wald_se"] = num(*p.wald_se);
    if (p.hac_se) e["hac_se"] = num(*p.hac_se);
    if (p.lower_bound) e["lower_bound"] = *p.lower_bound;
    if (!p.note.empty()) e["note"] = p.note;
    if (p.profiled) {
      json pts = json::array();
      for (const auto& q : p.profile) pts.push_back({q.value, q.lr});
      // null: unbounded on that side (the profile never crossed the threshold)
      e["profile"] = {{"ci95", {p.profile_lo ? json(*p.profile_lo) : json(nullptr), p.profile_hi ? json(*p.profile_hi) : json(nullptr)}},
                      {"threshold", kProfileThreshold},
                      {"statistic", "N ln(C / C_min), noise variance profiled out; chi-square(1) 95 % threshold"},
                      {"points", pts}};
    }
    params[p.name] = e;
  }
  return params;
}

// The identifiable combinations, and the profiled ones (null bounds: unbounded).
void combinations_json(const FitResult& r, json& j) {
  json comb = json::array();
  for (const auto& c : r.combinations)
    comb.push_back({{"name", c.name}, {"unit", c.unit}, {"value", c.value}, {"std_error", num(c.std_error)}});
  j["identifiable_combinations"] = comb;
  // The loop quantities (issue #45), null standard error where the fit does not identify them.
  json loops = json::array();
  for (const auto& q : r.loops)
    loops.push_back({{"name", q.name}, {"unit", q.unit}, {"amplitude_m", q.amplitude}, {"value", num(q.value)},
                     {"std_error", q.std_error ? num(*q.std_error) : json(nullptr)}});
  j["loop_quantities"] = loops;
  json pcs = json::array();
  for (const auto& c : r.profiled_combinations) {
    json pts = json::array();
    for (const auto& q : c.profile) pts.push_back({q.value, q.lr});
    pcs.push_back({{"name", c.name}, {"unit", c.unit}, {"value", c.value},
                   {"ci95", {c.lo ? json(*c.lo) : json(nullptr), c.hi ? json(*c.hi) : json(nullptr)}},  // null: unbounded
                   {"threshold", kProfileThreshold}, {"points", pts}});
  }
  if (!pcs.empty()) j["profiled_combinations"] = pcs;
}

// Per test: residual against noise, the residual tests, the active window, the noise's sources.
json diagnostics_json(const FitResult& r) {
  json diags = json::array();
  for (const auto& d : r.diagnostics) {
    diags.push_back({{"test", d.test}, {"residual_rms", d.residual_rms}, {"noise_sigma", d.noise_sigma},
                     {"runs_z", d.runs_z}, {"lag1_autocorr", d.lag1_autocorr}, {"lowfreq_z", d.lowfreq_z},
                     {"active_window", {d.window_lo, d.window_hi}}, {"block_samples", d.block},
                     {"systematic_misfit", d.systematic_misfit}});
    if (!d.noise_source.empty()) {
      auto& e = diags.back();
      e["noise_source"] = d.noise_source, e["noise_white"] = d.noise_white, e["quantum"] = d.quantum;
      e["noise_hold"] = num(d.noise_hold), e["noise_final_oscillation"] = num(d.noise_final);
    }
  }
  return diags;
}

json start_outcomes_json(const FitResult& r) {
  json so = json::array();
  for (const auto& s : r.start_outcomes)
    so.push_back({{"start", {{"k", s.start[0]}, {"k1", s.start[1]}, {"T0", s.start[2]}, {"c", s.start[3]}}},
                  {"cost", num(s.cost)}, {"iterations", s.iterations}, {"converged", s.converged},
                  {"abandoned", s.abandoned}, {"termination", s.termination}});
  return so;
}

// Each test's nuisance values by name (SI).
nlohmann::json nuisance_json(const std::vector<NuisanceEstimate>& ns) {
  using nlohmann::json;
  json nuis = json::object();
  for (const auto& n : ns) {
    json e = json::object();
    for (const auto& [k, v] : n.values) e[k] = v;
    nuis[n.test] = e;
  }
  return nuis;
}

}  // namespace

nlohmann::json to_json(const FitResult& r) {
  using nlohmann::json;
  json j;
  j["tests"] = r.tests;
  j["element"] = r.element;
  j["kind"] = r.kind;
  j["direction"] = r.direction;
  j["masses"] = r.masses;
  j["vertical_loads_n"] = r.loads;
  j["parameters"] = parameters_json(r);
  combinations_json(r, j);
  j["nuisance"] = nuisance_json(r.nuisance);
  json mat = json::array();
  for (const auto& row : r.correlation) {
    json jr = json::array();
    for (double v : row) jr.push_back(num(v));
    mat.push_back(jr);
  }
  j["correlation"] = {{"names", r.corr_names}, {"matrix", mat}};
  j["residual_rms"] = r.residual_rms;
  j["noise_sigma"] = r.noise_sigma;
  j["data_unit"] = r.data_unit;
  j["converged"] = r.converged;
  j["termination"] = r.termination;
  j["iterations"] = r.iterations;
  j["starts"] = r.starts;
  j["seconds"] = r.seconds;
  j["gradient_norm"] = r.gradient_norm;
  j["active_bounds"] = r.active_bounds;
  j["diagnostics"] = diagnostics_json(r);
  j["model_mismatch"] = r.model_mismatch;
  j["interval"] = {{"reported", r.interval},
                   {"rule", "newey-west where the residuals show model mismatch, else wald (white noise)"},
                   {"hac_bandwidth_samples", r.hac_bandwidth},
                   {"hac", "Newey-West sandwich, Bartlett kernel, Andrews AR(1) plug-in bandwidth per test"}};
  j["outcome"] = r.outcome;
  j["outcome_reason"] = r.outcome_reason;
  {
    json cyc = json::array();
    for (const auto& c : r.cycles)
      cyc.push_back({{"test", c.test}, {"t_start_s", c.t_start}, {"t_end_s", c.t_end}, {"amplitude_m", c.amplitude},
                     {"energy_measured_j", num(c.energy_measured)}, {"energy_fitted_j", num(c.energy_fitted)}, {"energy_se_j", num(c.energy_se)},
                     {"secant_measured_n_per_m", num(c.secant_measured)}, {"secant_fitted_n_per_m", num(c.secant_fitted)},
                     {"secant_se_n_per_m", num(c.secant_se)}, {"tolerance", c.tolerance}, {"judged", c.judged}, {"agrees", c.agrees}});
    j["cycles"] = cyc;
  }
  {
    json fc = json::array();
    for (const auto& c : r.force_checks)
      fc.push_back({{"test", c.test}, {"ratio", num(c.ratio)}, {"ratio_se", num(c.ratio_se)}, {"offset_n", num(c.offset)}, {"agrees", c.agrees}});
    j["plausibility"] = {{"plausible", r.implausible.empty()}, {"problems", r.implausible}, {"force_checks", fc},
                         {"optimizer_converged", r.optimizer_converged}};
  }
  j["start_outcomes"] = start_outcomes_json(r);
  j["warnings"] = r.warnings;
  if (!r.element_chosen.empty()) {
    nlohmann::json c = nlohmann::json::array();
    auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
    for (const auto& e : r.element_candidates) {
      nlohmann::json p = nlohmann::json::object();
      for (const auto& [n, v] : e.params) p[n] = v;
      c.push_back({{"element", e.element}, {"parameters", p}, {"free_parameters", e.free_parameters}, {"cost", e.cost},
                   {"aic", e.aic}, {"bic", e.bic}, {"lr", opt(e.lr)}, {"lr_p_value", opt(e.lr_p_value)},
                   {"converged", e.converged}, {"termination", e.termination}, {"nuisance", nuisance_json(e.nuisance)}});
    }
    j["model_selection"] = {{"chosen", r.element_chosen}, {"delta_bic", opt(r.element_delta_bic)}, {"candidates", c},
                            {"note", r.element == r.element_chosen ? "the result above is the chosen element's"
                                                              : "the result above is " + r.element + "'s (fit --element auto fits the chosen one)"}};
  }
  json src = json::array();
  for (const auto& s : r.sources)
    src.push_back({{"csv", s.csv}, {"csv_sha256", s.csv_sha256}, {"toml", s.toml}, {"toml_sha256", s.toml_sha256}});
  j["sources"] = src;
  j["zero_shift"] = r.zero_shift;
  j["loss"] = r.loss;
  j["uicfit_version"] = kVersion;
  j["git_commit"] = kGitCommit;
  return j;
}

void write_fit(const FitResult& r, const std::filesystem::path& dir) {
  // NAME.toml would replace a measurement's own sidecar: measurement folders are read-only.
  namespace fs = std::filesystem;
  for (const auto& s : r.sources) {
    std::error_code ec;
    const fs::path src_dir = fs::path(s.csv).parent_path().empty() ? fs::path(".") : fs::path(s.csv).parent_path();
    if (fs::exists(dir) && fs::equivalent(src_dir, dir, ec))
      throw Error(Location{dir.string()}, "refusing to write fit results into the folder of the measurements (" + s.csv +
                                              "): measurement folders are never modified; choose another --out");
  }
  io::write_file_atomic(dir / (r.name + ".json"), to_json(r).dump(2) + "\n");
  // An implausible fit (a unit or mass slip, fit/plausibility.hpp) gets no parameter file: the
  // JSON says why, and a parameter file of an earlier fit of the same name would now mislead.
  if (!r.implausible.empty()) {
    std::error_code ec;
    fs::remove(dir / (r.name + ".toml"), ec);
    return;
  }
  const auto sch = rig_schema();
  io::ParamFile f;
  std::string src;
  for (const auto& s : r.sources) src += (src.empty() ? "" : "; ") + s.csv + " sha256 " + s.csv_sha256;
  f.meta["description"] = "uicfit fit of " + r.direction + " link parameters to " + std::to_string(r.tests.size()) +
                          " " + r.kind + " test(s)" + (r.converged ? "" : " (NOT CONVERGED)");
  f.meta["source"] = src;
  f.meta["created"] = utc_now();
  f.meta["uicfit_version"] = kVersion;
  f.meta["git_commit"] = kGitCommit;
  for (const auto& p : r.params) f.set("link." + r.direction, p.name, p.value);
  if (r.element != "coulomb") f.choices["link." + r.direction]["element"] = r.element;
  io::write_param_file(dir / (r.name + ".toml"), f, sch);
}

// "name  k = 207 946 ± 77 N/m  k1 = ...  rms/noise 1.01  converged": each value to its standard
// error's two digits with its unit beside it (common/format.hpp).
std::string one_line_summary(const FitResult& r) {
  std::string line = r.name;
  for (const auto& p : r.params) {
    line += "  " + p.name + " = ";
    if (p.fixed) line += num::with_unit(p.value, p.unit) + " (fixed)";
    else if (!p.identifiable && p.lower_bound) line += ">= " + num::with_unit(*p.lower_bound, p.unit) + " (not identifiable)";
    else if (!p.identifiable) line += "not identifiable";
    else line += num::pm(p.value, p.std_error.value_or(NAN), p.unit) + (p.at_bound ? " (at its bound)" : "");
  }
  // The loop at the records' own amplitude (the last energy row), where the records identify it:
  // the dry friction's (quasi-static), which a forced record's measured cycles exceed by pi c omega A^2.
  for (auto it = r.loops.rbegin(); it != r.loops.rend(); ++it)
    if (it->name == "energy per cycle") {
      if (it->std_error) line += "  dry-friction loop " + num::pm(it->value, *it->std_error, "J") + " per cycle at " + num::shown(it->amplitude, "m");
      break;
    }
  if (r.interval == "newey-west") line += "  (errors: Newey-West, the residuals are correlated)";
  line += "  rms/noise " + (r.noise_sigma > 0 ? num::ratio(r.residual_rms / r.noise_sigma) : std::string("-")) + "  ";
  line += outcome_label(r);
  if (!r.warnings.empty()) line += "  (" + std::to_string(r.warnings.size()) + " warning(s))";
  return line;
}

}  // namespace uicfit::fit
