#include "fit/result_read.hpp"
#include "friction/element.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/constants.hpp"
#include "common/error.hpp"
#include "io/text_file.hpp"

namespace uicfit::fit {

namespace {
using nlohmann::json;

const json& need(const json& j, const char* key, const std::string& file, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw Error(Location{file, std::nullopt, where + key}, std::string("missing key '") + key + "' in fit JSON");
  return j.at(key);
}
double num(const json& j, const std::string& file, const std::string& where) {
  if (j.is_null()) return std::nan("");
  if (!j.is_number()) throw Error(Location{file, std::nullopt, where}, "expected a number");
  return j.get<double>();
}

// "ci95": [lo or null, hi or null] and "points": [[value, lr], ...] of a profile.
void read_profile(const json& pr, std::optional<double>& lo, std::optional<double>& hi, std::vector<ProfilePoint>& pts) {
  if (pr.contains("ci95") && pr["ci95"].is_array() && pr["ci95"].size() == 2) {
    if (pr["ci95"][0].is_number()) lo = pr["ci95"][0].get<double>();
    if (pr["ci95"][1].is_number()) hi = pr["ci95"][1].get<double>();
  }
  if (pr.contains("points") && pr["points"].is_array())
    for (const auto& q : pr["points"])
      if (q.is_array() && q.size() == 2 && q[0].is_number() && q[1].is_number()) pts.push_back({q[0].get<double>(), q[1].get<double>()});
}

// The four link parameters, each with its interval, bound, note and profile.
void read_parameters(const json& j, const std::string& file, FitResult& r) {
  const json& P = need(j, "parameters", file, "");
  r.element = j.value("element", std::string("coulomb"));
  Element el;
  try {
    el = Element::parse(r.element);
  } catch (const Error& e) {
    throw Error(Location{file, std::nullopt, "element"}, e.what());
  }
  for (const ParamSpec& spec : el.specs()) {
    const std::string n(spec.name);
    const json& e = need(P, n.c_str(), file, "parameters.");
    ParamEstimate p;
    p.name = n;
    p.unit = need(e, "unit", file, std::string("parameters.") + n + ".").get<std::string>();
    p.value = num(need(e, "value", file, std::string("parameters.") + n + "."), file, std::string("parameters.") + n);
    p.fixed = e.value("fixed", false);
    p.identifiable = e.value("identifiable", true);
    p.at_bound = e.value("at_bound", false);
    if (e.contains("std_error") && !e["std_error"].is_null()) p.std_error = e["std_error"].get<double>();
    if (e.contains("wald_se")) p.wald_se = num(e["wald_se"], file, "wald_se");
    if (e.contains("hac_se")) p.hac_se = num(e["hac_se"], file, "hac_se");
    if (e.contains("ci95") && e["ci95"].is_array() && !e["ci95"][0].is_null())
      p.ci95 = std::array<double, 2>{e["ci95"][0].get<double>(), e["ci95"][1].get<double>()};
    if (e.contains("lower_bound")) p.lower_bound = e["lower_bound"].get<double>();
    p.note = e.value("note", "");
    if (e.contains("profile") && e["profile"].is_object()) {
      const json& pr = e["profile"];
      p.profiled = true;
      read_profile(pr, p.profile_lo, p.profile_hi, p.profile);
    }
    r.params.push_back(p);
  }
}

// Each test's nuisance values (SI) from an object keyed by test name.
std::vector<NuisanceEstimate> read_nuisance(const json& j, const std::vector<std::string>& tests, const std::string& file, const std::string& where) {
  std::vector<NuisanceEstimate> out;
  for (const auto& t : tests) {
    const json& n = need(j, t.c_str(), file, where);
    NuisanceEstimate ne;
    ne.test = t;
    for (auto it = n.begin(); it != n.end(); ++it) ne.values.push_back({it.key(), num(it.value(), file, where + t + "." + it.key())});
    out.push_back(ne);
  }
  return out;
}

// The element choice's candidates (fit --element, --compare-elements), when the fit made one.
void read_model_selection(const json& j, FitResult& r, const std::string& file) {
  if (!j.contains("model_selection") || !j["model_selection"].is_object()) return;
  const json& m = j["model_selection"];
  r.element_chosen = need(m, "chosen", file, "model_selection.").get<std::string>();
  if (m.contains("delta_bic") && m["delta_bic"].is_number()) r.element_delta_bic = m["delta_bic"].get<double>();
  auto opt = [](const json& c, const char* k) { return c.contains(k) && c[k].is_number() ? std::optional<double>(c[k].get<double>()) : std::nullopt; };
  for (const auto& c : need(m, "candidates", file, "model_selection.")) {
    FitResult::ElementCandidate e;
    e.element = need(c, "element", file, "model_selection.candidates.").get<std::string>();
    // In the element's order (the JSON object's keys come sorted).
    const std::string where = "model_selection.candidates." + e.element + ".parameters.";
    for (const ParamSpec& spec : Element::parse(e.element).specs()) {
      const std::string n(spec.name);
      e.params.push_back({n, num(need(need(c, "parameters", file, "model_selection.candidates."), n.c_str(), file, where), file, where + n)});
    }
    e.free_parameters = c.value("free_parameters", 0);
    e.cost = opt(c, "cost").value_or(std::numeric_limits<double>::infinity());
    e.aic = opt(c, "aic").value_or(std::numeric_limits<double>::infinity());
    e.bic = opt(c, "bic").value_or(std::numeric_limits<double>::infinity());
    e.lr = opt(c, "lr"), e.lr_p_value = opt(c, "lr_p_value");
    e.converged = c.value("converged", false);
    e.termination = c.value("termination", "");
    if (c.contains("nuisance")) e.nuisance = read_nuisance(c["nuisance"], r.tests, file, "model_selection.candidates.nuisance.");
    r.element_candidates.push_back(std::move(e));
  }
}

// Every start's outcome (a null cost: no usable solution).
void read_start_outcomes(const json& j, FitResult& r) {
  if (j.contains("start_outcomes") && j["start_outcomes"].is_array())
    for (const auto& so : j["start_outcomes"]) {
      StartOutcome out;
      if (so.contains("cost") && so["cost"].is_number()) out.cost = so["cost"].get<double>();
      else out.cost = std::numeric_limits<double>::infinity();  // null: no usable solution
      out.iterations = so.value("iterations", 0);
      out.converged = so.value("converged", false);
      out.abandoned = so.value("abandoned", false);
      out.termination = so.value("termination", "");
      if (so.contains("start") && so["start"].is_object()) {
        const char* names[4] = {"k", "k1", "T0", "c"};
        for (int i = 0; i < 4; ++i) out.start[static_cast<size_t>(i)] = so["start"].value(names[i], 0.0);
      }
      r.start_outcomes.push_back(std::move(out));
    }
}

// Per-test diagnostics; keys added later read with their defaults.
void read_diagnostics(const json& j, FitResult& r) {
  if (j.contains("diagnostics"))
    for (const auto& d : j["diagnostics"]) {
      TestDiagnostics td;
      td.test = d["test"];
      td.residual_rms = d["residual_rms"];
      td.noise_sigma = d["noise_sigma"];
      td.runs_z = d["runs_z"];
      td.lag1_autocorr = d["lag1_autocorr"];
      td.lowfreq_z = d.value("lowfreq_z", 0.0);
      td.systematic_misfit = d["systematic_misfit"];
      td.noise_source = d.value("noise_source", "");
      td.noise_white = d.value("noise_white", td.noise_sigma);
      td.quantum = d.value("quantum", 0.0);
      if (d.contains("noise_hold") && d["noise_hold"].is_number()) td.noise_hold = d["noise_hold"];
      if (d.contains("noise_final_oscillation") && d["noise_final_oscillation"].is_number())
        td.noise_final = d["noise_final_oscillation"];
      r.diagnostics.push_back(td);
    }
}

}  // namespace

FitResult read_fit(const std::filesystem::path& path) {
  const std::string file = path.string();
  json j;
  try {
    j = json::parse(io::read_text_file(path));
  } catch (const json::parse_error& e) {
    throw Error(Location{file}, std::string("invalid JSON: ") + e.what());
  }
  FitResult r;
  try {
    r.name = path.stem().string();
    r.tests = need(j, "tests", file, "").get<std::vector<std::string>>();
    r.kind = need(j, "kind", file, "").get<std::string>();
    r.direction = need(j, "direction", file, "").get<std::string>();
    r.masses = need(j, "masses", file, "").get<std::vector<double>>();
    r.loads = j.value("vertical_loads_n", std::vector<double>{});
    if (r.loads.size() != r.masses.size()) {  // a fit written before the loads were recorded
      r.loads.clear();
      for (double mass : r.masses) r.loads.push_back(mass * kGravity);
    }
    read_parameters(j, file, r);
    if (j.contains("profiled_combinations") && j["profiled_combinations"].is_array())
      for (const auto& c : j["profiled_combinations"]) {
        ProfiledCombination pc;
        pc.name = need(c, "name", file, "profiled_combinations.").get<std::string>();
        pc.unit = need(c, "unit", file, "profiled_combinations.").get<std::string>();
        pc.value = num(need(c, "value", file, "profiled_combinations."), file, "profiled_combinations.value");
        read_profile(c, pc.lo, pc.hi, pc.profile);
        r.profiled_combinations.push_back(std::move(pc));
      }
    if (j.contains("identifiable_combinations"))
      for (const auto& c : j["identifiable_combinations"])
        r.combinations.push_back({c["name"], c["unit"], c["value"], num(c["std_error"], file, "combination")});
    if (j.contains("loop_quantities"))  // fits written before issue #45's loop quantities have none
      for (const auto& q : j["loop_quantities"])
        r.loops.push_back({q.at("name"), q.at("unit"), num(q.at("amplitude_m"), file, "loop_quantities.amplitude_m"),
                           num(q.at("value"), file, "loop_quantities.value"),
                           q.at("std_error").is_null() ? std::nullopt : std::optional<double>(num(q.at("std_error"), file, "loop_quantities.std_error"))});
    r.nuisance = read_nuisance(need(j, "nuisance", file, ""), r.tests, file, "nuisance.");
    read_model_selection(j, r, file);
    const json& corr = need(j, "correlation", file, "");
    r.corr_names = corr["names"].get<std::vector<std::string>>();
    for (const auto& row : corr["matrix"]) {
      std::vector<double> rr;
      for (const auto& v : row) rr.push_back(num(v, file, "correlation"));
      r.correlation.push_back(rr);
    }
    r.residual_rms = num(need(j, "residual_rms", file, ""), file, "residual_rms");
    r.noise_sigma = num(need(j, "noise_sigma", file, ""), file, "noise_sigma");
    r.data_unit = j.value("data_unit", "m");
    r.converged = need(j, "converged", file, "").get<bool>();
    r.termination = need(j, "termination", file, "").get<std::string>();
    r.iterations = j.value("iterations", 0);
    r.starts = j.value("starts", 0);
    read_start_outcomes(j, r);
    r.seconds = j.value("seconds", 0.0);
    r.gradient_norm = j.value("gradient_norm", 0.0);
    r.active_bounds = j.value("active_bounds", std::vector<std::string>{});
    r.warnings = j.value("warnings", std::vector<std::string>{});
    r.model_mismatch = j.value("model_mismatch", false);
    // Fits written before issue #45's outcome and cycles have neither.
    if (j.contains("interval")) {  // fits written before issue #45's robust errors report Wald's
      r.interval = j["interval"].value("reported", "wald");
      r.hac_bandwidth = j["interval"].value("hac_bandwidth_samples", std::vector<size_t>{});
    }
    r.outcome = j.value("outcome", "");
    r.outcome_reason = j.value("outcome_reason", "");
    if (j.contains("cycles"))
      for (const auto& c : j["cycles"]) {
        CycleCheck k;
        k.test = c.at("test");
        k.t_start = num(c.at("t_start_s"), file, "cycles.t_start_s"), k.t_end = num(c.at("t_end_s"), file, "cycles.t_end_s");
        k.amplitude = num(c.at("amplitude_m"), file, "cycles.amplitude_m");
        k.energy_measured = num(c.at("energy_measured_j"), file, "cycles.energy_measured_j");
        k.energy_fitted = num(c.at("energy_fitted_j"), file, "cycles.energy_fitted_j");
        k.energy_se = num(c.at("energy_se_j"), file, "cycles.energy_se_j");
        k.secant_measured = num(c.at("secant_measured_n_per_m"), file, "cycles.secant_measured_n_per_m");
        k.secant_fitted = num(c.at("secant_fitted_n_per_m"), file, "cycles.secant_fitted_n_per_m");
        k.secant_se = num(c.at("secant_se_n_per_m"), file, "cycles.secant_se_n_per_m");
        k.tolerance = num(c.at("tolerance"), file, "cycles.tolerance");
        k.judged = c.at("judged").get<bool>(), k.agrees = c.at("agrees").get<bool>();
        r.cycles.push_back(k);
      }
    r.optimizer_converged = r.converged;
    if (j.contains("plausibility")) {
      const auto& p = j["plausibility"];
      r.implausible = p.value("problems", std::vector<std::string>{});
      r.optimizer_converged = p.value("optimizer_converged", r.converged);
      if (p.contains("force_checks"))
        for (const auto& c : p["force_checks"])
          r.force_checks.push_back({c.value("test", ""), c.value("ratio", 1.0), c.value("ratio_se", 0.0), c.value("offset_n", 0.0),
                                    c.value("agrees", true)});
    }
    r.zero_shift = j.value("zero_shift", "");
    r.loss = j.value("loss", "none");
    read_diagnostics(j, r);
    for (const auto& s : need(j, "sources", file, ""))
      r.sources.push_back({s["csv"], s["toml"], s["csv_sha256"], s["toml_sha256"]});
    if (r.sources.size() != r.tests.size())
      throw Error(Location{file, std::nullopt, "sources"}, "expected one source per test");
  } catch (const json::exception& e) {
    throw Error(Location{file}, std::string("malformed fit JSON: ") + e.what());
  }
  return r;
}

}  // namespace uicfit::fit
