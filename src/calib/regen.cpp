#include "calib/regen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <tuple>

#include "common/clock.hpp"
#include "common/constants.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/load_law.hpp"
#include "friction/element.hpp"
#include "fit/result_read.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "uicfit/version.hpp"
#include "wagon/consistency.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::calib {
namespace fs = std::filesystem;

namespace {
// Numbers in provenance strings and notes: the project's printed form (common/format.hpp).
std::string num(double v) { return num::plain(v, 6); }
}  // namespace

namespace {

// The set's static box load: a quarter of body and freight, times g.
double box_load(const io::ParamFile& f, const io::ParamSchema& schema) { return wagon::static_box_load(f, schema); }

void set_freight(RegenResult& R, const io::ParamSchema& schema, double mass, const std::string& why) {
  const double old = R.file.get_or_default(schema, "freight", "mass");
  R.file.set("freight", "mass", mass);
  R.file.sources["freight.mass"] = why;
  R.changes.push_back({"freight.mass", old, mass, "kg"});
}

// A load law's link at the set's static box load.
void apply_law(RegenResult& R, const io::ParamSchema& schema, const fit::LoadLawResult& L, const FitInput& in, const RegenOptions& opt,
               std::string& fits_meta) {
  const std::string where = in.path.string();
  if (in.slot && *in.slot != L.direction) throw Error(Location{where}, "load law is " + L.direction + " but was given for the " + *in.slot + " slot");
  if (!L.converged) throw Error(Location{where}, "the load law is not usable (" + L.termination + "): not used");
  const std::string slot = "suspension." + L.direction;
  const double N = box_load(R.file, schema);
  const auto [lo, hi] = fit::loads_covered(L);
  if (N < 0.9 * lo || N > 1.1 * hi)
    R.notes.push_back(where + ": extrapolated: the set's static box load " + num(N) + " N is " +
                      (N < lo ? num(100 * (1 - N / lo)) + " % below the lowest" : num(100 * (N / hi - 1)) + " % above the highest") +
                      " load the law was fitted to (" + num(lo) + " to " + num(hi) + " N)");
  const std::string sha = io::sha256_file(in.path);
  std::string records;
  for (const auto& r : L.records) records += " " + r.csv + " (" + num(r.load) + " N, sha256 " + r.csv_sha256.substr(0, 16) + ")";
  for (int j = 0; j < 4; ++j) {
    const auto& p = L.params[j];
    const fit::LawValue v = fit::law_value(L, j, N);
    const std::string key = slot + "." + p.name;
    const double old = R.file.get_or_default(schema, slot, p.name);
    R.file.set(slot, p.name, v.value);
    R.file.sources[key] = "load law " + where + " (sha256 " + sha.substr(0, 16) + ") at the static box load " + num(N) + " N: " + p.name +
                          " = " + num(v.value) + " " + p.unit + " +/- " + num(v.se) + " (1 sigma, the law's covariance); law " + num(p.ref) +
                          " " + p.unit + " (N / " + num(L.N_ref) + " N)^" + num(p.exponent) + (p.exponent_fixed ? " (exponent fixed)" : "") +
                          "; records:" + records;
    R.changes.push_back({key, old, v.value, p.unit});
  }
  if (opt.load_dependent) {
    if (!L.mu || !L.pendulum_length)
      throw Error(Location{where}, "--load-dependent: the law's exponents of k and T0 are free, but the running wagon's load-dependent link "
                                   "is k = N / l and T0 = mu N (exponent 1): fit the law without --free-exponents, or write the set at one load");
    R.file.choices[slot]["load_dependent"] = "yes";
    for (auto [name, value, se, unit] : {std::tuple{"mu", *L.mu, *L.mu_se, "-"}, std::tuple{"pendulum_length", *L.pendulum_length, *L.pendulum_length_se, "m"}}) {
      const double old = R.file.get_or_default(schema, slot, name);
      R.file.set(slot, name, value);
      R.file.sources[slot + "." + name] = std::string("load law ") + where + ": " + name + " = " + num(value) + " " + unit + " +/- " + num(se);
      R.changes.push_back({slot + "." + name, old, value, unit});
    }
    R.file.sources[slot + ".load_dependent"] = "load law " + where + ": k = N / pendulum_length and T0 = mu N from the dynamic box load";
    R.notes.push_back(slot + ": load_dependent = yes: k and T0 follow the dynamic box load; k1 and c stay at their values at the static load");
  }
  fits_meta += (fits_meta.empty() ? "" : "; ") + where + " sha256 " + sha + " (load law, likelihood-ratio p = " + num(L.p_value) + ")";
}

// The wagon's key of a fitted parameter: two-level's kinetic limit is the link's T0 (T0s its
// static breakout).
std::string wagon_key(const fit::FitResult& f, const fit::ParamEstimate& p) {
  return f.element == "two-level" && p.name == "T0k" ? std::string("T0") : p.name;
}

// The fit's link element in the slot: its name, and what it does not have cleared (a coulomb fit
// over a set with a second branch would otherwise keep it). The wagon carries every element of
// the family (wagon/parameters.hpp, kWagonElements); one it did not would be refused here.
void set_element(RegenResult& R, const io::ParamSchema& schema, const std::string& slot, const fit::FitResult& f, const std::string& where) {
  const Element e = Element::parse(f.element);
  const int branches = e.kind == ElementKind::sliders ? e.branches : 1;
  if (std::find(std::begin(wagon::kWagonElements), std::end(wagon::kWagonElements), f.element) == std::end(wagon::kWagonElements))
    throw Error(Location{where}, "the fit's link element is " + f.element + ", which the wagon's Suspension does not carry "
                                 "(wagon/parameters.hpp): not used (fit again with another element)");
  // What the fit's element does not have is cleared: further branches, a static peak, a progression.
  std::vector<std::pair<std::string, const char*>> absent;
  for (int b = branches + 1; b <= kMaxSliders; ++b) absent.push_back({"T0_" + std::to_string(b), "N"});
  if (e.kind != ElementKind::two_level) absent.push_back({"T0s", "N"});
  if (e.kind != ElementKind::progressive) absent.push_back({"x_p", "m"});
  if (e.kind != ElementKind::iwan) absent.push_back({"spread", "-"});
  if (e.kind != ElementKind::clearance) absent.push_back({"gap", "m"});
  for (const auto& [key, unit] : absent)
    if (const double old = R.file.get_or_default(schema, slot, key); old != 0) {
      R.file.set(slot, key, 0.0);
      R.file.sources[slot + "." + key] = "cleared: the fit " + where + " is " + f.element;
      R.changes.push_back({slot + "." + key, old, 0.0, unit});
    }
  if (e.kind == ElementKind::coulomb) {  // the default: a set of a coulomb fit reads as before
    if (auto c = R.file.choices.find(slot); c != R.file.choices.end()) c->second.erase("element");
    R.file.sources.erase(slot + ".element");
    return;
  }
  R.file.choices[slot]["element"] = f.element;
  R.file.sources[slot + ".element"] = "the element of the fit " + where;
}

// A unit or mass slip fits as well as the truth; it must never become a parameter set.
void check_plausible(RegenResult& R, const fit::FitResult& f, const std::string& where, const RegenOptions& opt) {
  if (f.implausible.empty()) return;
  std::string why;
  for (const auto& p : f.implausible) why += "\n  " + p;
  if (!opt.allow_implausible)
    throw Error(Location{where}, "the fit is implausible as a freight-wagon link (outside a link's ranges): not used" + why +
                                     "\n(a unit or mass slip: correct the recording's sidecar and fit again; a device that is not a "
                                     "freight-wagon link does not belong in a wagon's set; --allow-implausible takes it all the same)");
  if (!f.optimizer_converged) throw Error(Location{where}, "the fit did not converge: not used");
  R.notes.push_back(where + ": taken although implausible (--allow-implausible):" + why);
}

// The fit's outcome (fit/cycles.hpp): an element whose loop is outside its band on the record's
// own cycles is not the link's loop and is refused; an approximate one is taken, its mismatch
// written into the set's notes.
void check_outcome(RegenResult& R, const fit::FitResult& f, const std::string& where, const RegenOptions& opt) {
  if (f.outcome == "mismatch") {
    if (!opt.allow_mismatch)
      throw Error(Location{where}, "the fit's element does not reproduce the record's own loops: not used\n  " + f.outcome_reason +
                                       "\n(fit another element, --element auto; --allow-mismatch takes it all the same)");
    R.notes.push_back(where + ": taken although its loops are outside their bands (--allow-mismatch): " + f.outcome_reason);
  } else if (f.outcome == "approximate") {
    R.notes.push_back(where + ": approximate: " + f.outcome_reason);
  } else if (f.outcome.empty() && f.model_mismatch) {  // a fit written before the outcome
    R.notes.push_back(where + ": the fit carries a model-mismatch warning; its values are approximate");
  }
}

// A fit that stopped short, or left a parameter unidentified that the base cannot stand in for.
void check_converged_and_identified(const RegenResult& R, const io::ParamSchema& schema, const std::string& slot, const fit::FitResult& f,
                                    const std::string& where, const RegenOptions& opt) {
  if (!f.converged && !(opt.allow_implausible && !f.implausible.empty()))
    throw Error(Location{where}, "the fit did not converge (" + f.termination + "): not used");
  for (const auto& p : f.params) {
    if (p.identifiable || p.fixed) continue;
    if (!opt.allow_weak)
      throw Error(Location{where}, "parameter " + p.name + " is not identifiable from this fit: not used (--allow-weak "
                                   "keeps the base value for it and takes the others)");
    // A branch, a static peak or a progression the base does not have cannot keep its value.
    if (f.element != "coulomb" && R.file.get_or_default(schema, slot, wagon_key(f, p)) == 0)
      throw Error(Location{where}, "parameter " + p.name + " of element " + f.element + " is not identifiable from this fit and the base "
                                   "has none (0): not used, not even with --allow-weak (fit an element with fewer parameters)");
  }
}

// Each load the fit's records were tested at against the set's static box load: equal within the
// tolerance, or (--at-record-load) the freight that makes them equal.
void match_load_state(RegenResult& R, const io::ParamSchema& schema, const fs::path& base, const fit::FitResult& f, const std::string& where,
                      const RegenOptions& opt) {
  for (double N_rec : f.loads) {
    if (!(N_rec > 0)) {  // a forced test with neither mass nor vertical load
      R.notes.push_back(where + ": a record's vertical load is not given (no [rig] vertical_load or mass): the load state is not checked");
      continue;
    }
    const double N = box_load(R.file, schema);
    if (std::abs(N_rec - N) <= kLoadStateTolerance * N) continue;
    if (opt.at_record_load && !opt.freight_mass) {
      const double freight = 4 * N_rec / kGravity - R.file.get_or_default(schema, "carbody", "mass");
      if (freight < 0)
        throw Error(Location{where}, "--at-record-load: the record's load " + num(N_rec) + " N is below the empty body's box load (" +
                                         num(R.file.get_or_default(schema, "carbody", "mass") / 4 * kGravity) + " N)");
      set_freight(R, schema, freight, "regen --at-record-load: the freight that puts the static box load at the load of " + where + " (" +
                                          num(N_rec) + " N)");
      R.notes.push_back("freight set to " + num(freight) + " kg so that the static box load is the record's " + num(N_rec) + " N");
      continue;
    }
    throw Error(Location{where}, "load state mismatch: the fit's record was tested at a vertical load of " + num(N_rec) +
                                     " N, the set's static box load is " + num(N) + " N (a quarter of body and freight, times g, " +
                                     base.string() + "), more than " + num(100 * kLoadStateTolerance) +
                                     " % apart. Either fit a load law to records at several loads ('uicfit fit --load-law', then "
                                     "'regen --fit LAW.json'), or write the set at the record's load (--at-record-load)");
  }
}

// A fit at one load states the link's own laws there: mu = T0 / N and pendulum_length = N / k at
// the records' mean vertical load N, so that the set does not keep a law its fitted link
// contradicts (wagon/consistency.hpp checks it), and a load-dependent link starts from the fit.
void restate_law(RegenResult& R, const io::ParamSchema& schema, const std::string& slot, const fit::FitResult& f, const std::string& where) {
  if (f.loads.empty()) return;
  double N = 0;
  for (double n : f.loads) N += n / static_cast<double>(f.loads.size());
  // Only what the fit gave: a parameter kept at its base value (--allow-weak) restates nothing.
  const auto fitted = [&](const std::string& key) {
    for (const auto& p : f.params)
      if (wagon_key(f, p) == key) return p.identifiable || p.fixed;
    return false;
  };
  const double k = R.file.get_or_default(schema, slot, "k"), T0 = R.file.get_or_default(schema, slot, "T0");
  if (!(N > 0 && k > 0 && T0 > 0)) return;
  for (auto [name, value, unit, how, from] :
       {std::tuple{"mu", T0 / N, "-", "T0 / N", "T0"}, std::tuple{"pendulum_length", N / k, "m", "N / k", "k"}}) {
    if (!fitted(from)) continue;
    const double old = R.file.get_or_default(schema, slot, name);
    R.file.set(slot, name, value);
    R.file.sources[slot + "." + name] = std::string("derived from the fit ") + where + ": " + how + " at the records' vertical load " + num(N) +
                                         " N (the fitted link's own law at its load)";
    R.changes.push_back({slot + "." + name, old, value, unit});
  }
}

// The fit's loop quantities (issue #45) in one line for the slider limit's source: what the set's
// link dissipates and how stiff it is at each amplitude, with the fit's errors.
std::string loop_summary(const fit::FitResult& f) {
  std::string E, K, B;
  auto item = [](const fit::LoopResult& q) { return q.std_error ? num::pm(q.value, *q.std_error, q.unit) : num::with_unit(q.value, q.unit) + " (not identified)"; };
  for (const auto& q : f.loops) {
    const std::string at = num::shown(q.amplitude, "m");
    if (q.name == "energy per cycle") E += (E.empty() ? "" : ", ") + at + " " + item(q);
    else if (q.name == "secant stiffness") K += (K.empty() ? "" : ", ") + at + " " + item(q);
    else B = item(q);
  }
  if (E.empty()) return "";
  return "; its loop: energy per cycle " + E + "; secant stiffness " + K + "; breakout force " + B;
}

// The fit's values into the slot, each with its provenance: the fit file and the records, by hash.
void apply_fit(RegenResult& R, const io::ParamSchema& schema, const std::string& slot, const fit::FitResult& f, const fs::path& path,
               const std::string& where, std::string& fits_meta) {
  set_element(R, schema, slot, f, where);
  const std::string fit_sha = io::sha256_file(path);
  std::string tests;
  for (size_t i = 0; i < f.tests.size(); ++i) tests += " " + f.sources[i].csv + " (sha256 " + f.sources[i].csv_sha256.substr(0, 16) + ")";
  for (const auto& p : f.params) {
    const std::string name = wagon_key(f, p);
    const std::string key = slot + "." + name;
    if (!p.identifiable && !p.fixed) {
      R.notes.push_back(key + ": not identifiable in " + where + ", base value kept");
      continue;
    }
    const double old = R.file.get_or_default(schema, slot, name);
    R.file.set(slot, name, p.value);
    std::string src = "fitted: " + where + " (sha256 " + fit_sha.substr(0, 16) + "), " + p.name + " = " + num(p.value) + " " + p.unit;
    if (p.std_error) src += " +/- " + num(*p.std_error) + (f.interval == "newey-west" ? " (1 sigma, Newey-West: the residuals are correlated)" : " (1 sigma)");
    if (p.ci95) src += ", 95 % [" + num((*p.ci95)[0]) + ", " + num((*p.ci95)[1]) + "]";
    if (p.fixed) src += " (fixed in the fit)";
    R.file.sources[key] = src + "; tests:" + tests + (name == "T0" ? loop_summary(f) : "");
    R.changes.push_back({key, old, p.value, p.unit});
  }
  restate_law(R, schema, slot, f, where);
  fits_meta += (fits_meta.empty() ? "" : "; ") + where + " sha256 " + fit_sha + " (residual/noise " +
               num::ratio(f.residual_rms / f.noise_sigma) + ", " + std::to_string(f.iterations) + " iterations)";
}

// A link no fit gave, on a set whose freight changed: its values follow the set's static box load,
// k = N / l and T0 = mu N (the pendulum and Coulomb laws, linear in N), the further branches, the
// static peak, k1 and c in the same proportion (an assumption, said in the sources), so that the
// set does not carry one load's link at another load (issue 49).
void scale_with_load(RegenResult& R, const std::string& slot, double N_base, double N) {
  const double ratio = N / N_base;
  for (const auto& [key, old] : wagon::scale_link_with_load(R.file, slot, ratio)) {
    R.file.sources[slot + "." + key] = "scaled with the static box load " + num(N_base) + " N -> " + num(N) + " N (x " + num(ratio) +
                                       ") from the base's " + num(old) + ": k = N / pendulum_length and T0 = mu N, the others in proportion (assumed)";
    const ParamSpec* s = find_spec(wagon::kLinkLoadSpecs, key);
    R.changes.push_back({slot + "." + key, old, old * ratio, s ? std::string(s->unit) : std::string()});
  }
  R.notes.push_back(slot + ": no fit, and the freight changed: its link scaled with the static box load (x " + num(ratio) + ")");
}

// The set's provenance: its description updated in place (its "links not yet fitted" becomes what
// now holds), the base and the fits by hash, when and by which uicfit.
void write_meta(RegenResult& R, const io::ParamSchema& schema, const fs::path& base, const std::string& fits_meta) {
  std::string& desc = R.file.meta["description"];
  static constexpr std::string_view kUnfitted = "links not yet fitted", kFitted = "links regenerated from fits";
  if (const size_t at = desc.find(kUnfitted); at != std::string::npos) desc.replace(at, kUnfitted.size(), kFitted);
  else if (desc.find(kFitted) == std::string::npos) desc += desc.empty() ? std::string(kFitted) : "; " + std::string(kFitted);
  if (R.changes.size() && R.changes.front().key == "freight.mass")  // --freight-mass or --at-record-load
    R.file.meta["description"] += "; freight set to " + num(R.file.get_or_default(schema, "freight", "mass")) + " kg (" +
                                  R.file.sources["freight.mass"] + ")";
  R.file.meta["base"] = base.string() + " sha256 " + io::sha256_file(base);
  R.file.meta["fits"] = fits_meta;
  std::string notes;
  for (const auto& n : R.notes) notes += (notes.empty() ? "" : "; ") + n;
  if (!notes.empty()) R.file.meta["notes"] = notes;
  else R.file.meta.erase("notes");
  R.file.meta["created"] = utc_now();
  R.file.meta["uicfit_version"] = kVersion;
  R.file.meta["git_commit"] = kGitCommit;
}

}  // namespace

RegenResult regenerate(const fs::path& base, const std::vector<FitInput>& fits, const RegenOptions& opt) {
  const auto schema = wagon::wagon_schema();
  RegenResult R;
  R.file = io::read_param_file(base, schema);
  const double N_base = box_load(R.file, schema);
  if (opt.freight_mass) {
    if (!(*opt.freight_mass >= 0)) throw Error("--freight-mass must be >= 0 kg");
    set_freight(R, schema, *opt.freight_mass, "regen --freight-mass " + num(*opt.freight_mass) + " kg");
  }
  std::set<std::string> used;
  std::string fits_meta;
  for (const auto& in : fits) {
    if (fit::is_load_law_file(in.path)) {
      const fit::LoadLawResult L = fit::read_load_law(in.path);
      if (!used.insert("suspension." + L.direction).second)
        throw Error(Location{in.path.string()}, "a second fit for [suspension." + L.direction + "]");
      apply_law(R, schema, L, in, opt, fits_meta);
      continue;
    }
    const fit::FitResult f = fit::read_fit(in.path);
    const std::string where = in.label.value_or(in.path.string());
    // The slot: the direction's common section, or one axle box's ("lateral.2R").
    const std::string slot_dir = in.slot ? in.slot->substr(0, in.slot->find('.')) : f.direction;
    if (slot_dir != f.direction)
      throw Error(Location{where}, "fit is " + f.direction + " but was given for the " + *in.slot + " slot");
    const std::string slot = "suspension." + (in.slot ? *in.slot : f.direction);
    if (!schema.section(slot)) throw Error(Location{where}, "no section [" + slot + "] in the wagon's schema");
    if (!used.insert(slot).second)
      throw Error(Location{where}, "a second fit for [" + slot + "]: pass one fit per slot (a joint fit combines tests)");
    check_plausible(R, f, where, opt);
    match_load_state(R, schema, base, f, where, opt);
    check_converged_and_identified(R, schema, slot, f, where, opt);
    check_outcome(R, f, where, opt);
    apply_fit(R, schema, slot, f, in.path, where, fits_meta);
  }
  if (const double N = box_load(R.file, schema); std::abs(N / N_base - 1) > 1e-12)
    for (const auto& sec : schema.sections)
      if ((sec.path == "suspension.lateral" || sec.path == "suspension.longitudinal" || (!sec.falls_back_to.empty() && R.file.has(sec.path))) &&
          !used.count(sec.path))
        scale_with_load(R, sec.path, N_base, N);
  write_meta(R, schema, base, fits_meta);
  return R;
}

namespace {
// (new - old) / |old|, NaN where the old value is 0.
double relative_change(const Change& c) {
  return c.old_value != 0 ? (c.new_value - c.old_value) / std::abs(c.old_value) : NAN;
}
}  // namespace

std::string format_changes(const RegenResult& r) {
  std::string s;
  for (const auto& c : r.changes) {
    const double rel = relative_change(c);
    s += "  " + c.key + ": " + num::with_unit(c.old_value, c.unit, 6) + " -> " + num::with_unit(c.new_value, c.unit, 6) +
         (std::isfinite(rel) ? " (" + num::signed_percent(rel) + ")" : "") + "\n";
  }
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

std::string changes_html(const RegenResult& r) {
  std::string s = "<table id=changes><tr><th class=l>key</th><th class=l>unit</th><th>base</th><th>regenerated</th><th>change</th></tr>\n";
  for (const auto& c : r.changes) {
    const double rel = relative_change(c);
    s += "<tr><td class=l>" + report::html_escape(c.key) + "</td><td class=l>" + c.unit + "</td><td>" + num::plain(c.old_value, 6) + "</td><td>" +
         num::plain(c.new_value, 6) + "</td><td>" + (std::isfinite(rel) ? num::signed_percent(rel) : "&ndash;") +
         "</td></tr>\n";
  }
  s += "</table>\n";
  if (!r.notes.empty()) {
    s += "<ul>";
    for (const auto& n : r.notes) s += "<li class=warn>" + report::html_escape(n) + "</li>";
    s += "</ul>\n";
  }
  return s;
}

}  // namespace uicfit::calib
