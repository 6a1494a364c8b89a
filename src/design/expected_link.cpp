#include "design/expected_link.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/strings.hpp"
#include "fit/load_law.hpp"
#include "fit/problem.hpp"
#include "fit/result_read.hpp"
#include "wagon/consistency.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::design {

namespace fs = std::filesystem;

namespace {

// "name=value,name=value" as typed: each item's name and number, the item for messages. `expected`
// says what an item without '=' should have been, `number` what a bad value should be.
struct NamedValue {
  std::string name, item;
  double value;
};
std::vector<NamedValue> named_values(const std::string& text, const std::string& option, const std::string& expected, const std::string& number) {
  std::vector<NamedValue> out;
  for (const auto& piece : split(text, ',')) {
    const std::string item(trim_view(piece));
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error(option + " '" + item + "': expected " + expected);
    const std::string name(trim_view(std::string_view(item).substr(0, eq))), value(trim_view(std::string_view(item).substr(eq + 1)));
    const auto v = parse_finite(value);
    if (!v) throw Error(option + " '" + item + "': '" + value + "' is not a number" + number);
    out.push_back({name, item, *v});
  }
  return out;
}

}  // namespace

ExpectedLink link_from_values(const std::string& text, const Element& element) {
  std::map<std::string, double> given;
  for (const auto& nv : named_values(text, "--link", "NAME=VALUE in SI units (N/m, N, N s/m, m), a fit's JSON or a parameter set",
                                     " (SI units, as in a fit's JSON)"))
    given[nv.name] = nv.value;
  ExpectedLink L;
  L.element = element;
  std::string names;
  for (const auto& s : element.specs()) {
    names += (names.empty() ? "" : ", ") + std::string(s.name) + " [" + std::string(s.unit) + "]";
    const auto it = given.find(std::string(s.name));
    if (it == given.end()) throw Error("--link: the element " + element.name() + " needs " + std::string(s.name) + " [" + std::string(s.unit) + "] (" + std::string(s.doc) + ")");
    if (!s.admits(it->second))
      throw Error("--link: " + std::string(s.name) + " = " + std::to_string(it->second) + " " + std::string(s.unit) + " is outside " + s.range_text());
    L.values.push_back(it->second);
    given.erase(it);
  }
  if (!given.empty()) throw Error("--link: the element " + element.name() + " has no parameter '" + given.begin()->first + "' (it has " + names + ")");
  element.check(L.values);
  L.source = "values given";
  return L;
}

ExpectedLink link_from_fit(const fs::path& path) {
  if (fit::is_load_law_file(path)) {
    const fit::LoadLawResult law = fit::read_load_law(path);
    ExpectedLink L;
    L.element = Element::parse("coulomb");
    L.exponents.emplace();
    for (const auto& p : law.params) L.values.push_back(p.ref), L.exponents->push_back(p.exponent);
    L.load = law.N_ref;
    L.source = "load law " + path.string() + " at N_ref";
    return L;
  }
  const fit::FitResult R = fit::read_fit(path);
  ExpectedLink L;
  L.element = Element::parse(R.element);
  for (const auto& p : R.params) L.values.push_back(p.value);
  if (L.values.size() != L.element.size())
    throw Error(Location{path.string()}, "the fit holds " + std::to_string(L.values.size()) + " parameters, its element " + R.element + " has " +
                                             std::to_string(L.element.size()));
  L.element.check(L.values);
  L.source = "fit " + path.string();
  if (!R.masses.empty()) L.mass = R.masses.front();
  if (R.noise_sigma > 0) (R.kind == "forced" ? L.noise_F : L.noise_x) = R.noise_sigma, L.residual_over_noise = R.residual_rms / R.noise_sigma;
  if (!R.loads.empty()) {
    double lg = 0;
    for (double N : R.loads) lg += std::log(N);
    L.load = std::exp(lg / static_cast<double>(R.loads.size()));
  }
  return L;
}

ExpectedLink link_from_set(const fs::path& path, const std::string& direction) {
  if (direction != "lateral" && direction != "longitudinal")
    throw Error("--direction '" + direction + "': expected lateral or longitudinal (the parameter set's link to plan for)");
  const wagon::Parameters P = wagon::Parameters::read(path);
  const wagon::LinkSet& S = direction == "lateral" ? P.values().lateral : P.values().longitudinal;
  double k = S.main.k, load_ratio = 1;
  if (S.load_dependent) {
    const double N = wagon::static_box_load(P.file(), wagon::wagon_schema());
    k = N / S.pendulum_length;
    load_ratio = S.mu * N / S.main.T0;
  }
  ExpectedLink L;
  L.load = wagon::static_box_load(P.file(), wagon::wagon_schema());
  if (!S.extra_branches.empty()) {
    L.element = Element::parse("sliders:" + std::to_string(1 + S.extra_branches.size()));
    L.values = {k, S.main.k1, S.main.T0 * load_ratio};
    for (const auto& [k1, T0] : S.extra_branches) L.values.push_back(k1), L.values.push_back(T0 * load_ratio);
    L.values.push_back(S.main.c);
  } else if (S.breakaway != 1) {
    L.element = Element::parse("two-level");
    L.values = {k, S.main.k1, S.breakaway * S.main.T0 * load_ratio, S.main.T0 * load_ratio, S.main.c};
  } else if (std::isfinite(S.x_p)) {
    L.element = Element::parse("progressive");
    L.values = {k, S.main.k1, S.main.T0 * load_ratio, S.main.c, S.x_p};
  } else {
    L.values = {k, S.main.k1, S.main.T0 * load_ratio, S.main.c};
  }
  L.element.check(L.values);
  L.source = "parameter set " + path.string() + " [suspension." + direction + "]" + (S.load_dependent ? " at its static box load" : "");
  return L;
}

ExpectedLink read_expected_link(const std::string& text, const Element& element, const std::string& direction) {
  const fs::path p(text);
  if (p.extension() == ".json" || p.extension() == ".toml") {
    if (!fs::exists(p)) throw Error("--link " + text + ": no such file");
    return p.extension() == ".json" ? link_from_fit(p) : link_from_set(p, direction);
  }
  return link_from_values(text, element);
}

Design run_request(const Request& c) {
  const ExpectedLink L = read_expected_link(c.link, Element::parse(c.element), c.direction);
  Setup s;
  s.element = L.element;
  s.link = L.values;
  s.link_source = L.source;
  s.mass = c.mass > 0 ? c.mass : L.mass.value_or(0);
  s.noise_x = c.noise_mm > 0 ? c.noise_mm * 1e-3 : L.noise_x.value_or(0);
  s.noise_F = c.force_noise > 0 ? c.force_noise : L.noise_F.value_or(0);
  // A fit whose element misses its record by far (fit/problem.hpp's bar): its noise level understates what a fit of that
  // element will get, and the plan's errors with it.
  const bool noise_from_fit = (L.noise_x && !(c.noise_mm > 0)) || (L.noise_F && !(c.force_noise > 0));
  if (noise_from_fit && L.residual_over_noise > fit::kFarAboveNoise)
    s.warnings.push_back("the fit's residuals are " + num::plain(L.residual_over_noise, 3) + " times its noise level (its element does not describe "
                         "the record): errors planned at that noise level are far smaller than a fit of this element will get; give the noise "
                         "at the residual level (--noise or --force-noise) to plan with the model error");
  s.rate = c.rate;
  s.hold = c.hold;
  s.fit_drift = c.fit_drift;
  s.loop_amplitudes.clear();
  for (double a : c.loop_amplitudes_mm) s.loop_amplitudes.push_back(a * 1e-3);
  std::vector<Candidate> cands;
  for (const auto& d : c.decays) cands.push_back(Candidate::parse_decay(d));
  for (const auto& f : c.forced) cands.push_back(Candidate::parse_forced(f));
  if (c.max_tests < 1) throw Error("--max-tests: at least 1");
  s.law = std::any_of(cands.begin(), cands.end(), [](const Candidate& k) { return k.load > 0; });
  s.link_load = c.link_load_kn > 0 ? c.link_load_kn * 1e3 : L.load.value_or(0);
  s.free_exponents = c.free_exponents;
  if (L.exponents) s.exponents = *L.exponents;
  if (!c.exponents.empty()) {
    if (s.element.kind != ElementKind::coulomb) throw Error("--exponents: a load law's plan is coulomb's (as fit --load-law)");
    const auto specs = s.element.specs();
    for (const auto& nv : named_values(c.exponents, "--exponents", "NAME=EXPONENT with NAME one of k, k1, T0, c", "")) {
      const auto it = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& p) { return p.name == nv.name; });
      if (it == specs.end()) throw Error("--exponents '" + nv.item + "': expected NAME=EXPONENT with NAME one of k, k1, T0, c");
      s.exponents[static_cast<size_t>(it - specs.begin())] = nv.value;
    }
  }
  SearchOptions so;
  so.max_tests = c.max_tests;
  return run_design(s, cands, parse_targets(c.target, s), so);
}

}  // namespace uicfit::design
