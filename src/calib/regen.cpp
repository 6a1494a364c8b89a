#include "calib/regen.hpp"

#include <cmath>
#include <cstdio>
#include <set>

#include "common/clock.hpp"
#include "common/error.hpp"
#include "fit/result_read.hpp"
#include "io/text_file.hpp"
#include "uicfit/version.hpp"
#include "wagon/parameters.hpp"

namespace uicfit::calib {
namespace fs = std::filesystem;

namespace {
std::string num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

RegenResult regenerate(const fs::path& base, const std::vector<FitInput>& fits, bool allow_weak, bool allow_implausible) {
  const auto schema = wagon::wagon_schema();
  RegenResult R;
  R.file = io::read_param_file(base, schema);
  const auto P = wagon::Parameters::from(R.file);
  const auto& v = P.values();
  const double quarter = (v.body_mass + v.freight_mass) / 4;
  std::set<std::string> used;
  std::string fits_meta;
  for (const auto& in : fits) {
    const fit::FitResult f = fit::read_fit(in.path);
    const std::string where = in.path.string();
    if (in.slot && *in.slot != f.direction)
      throw Error(Location{where}, "fit is " + f.direction + " but was given for the " + *in.slot + " slot");
    const std::string slot = "suspension." + f.direction;
    if (!used.insert(slot).second)
      throw Error(Location{where}, "a second fit for [" + slot + "]: pass one fit per direction (a joint fit combines tests)");
    // A unit or mass slip fits as well as the truth; it must never become a parameter set.
    if (!f.implausible.empty()) {
      std::string why;
      for (const auto& p : f.implausible) why += "\n  " + p;
      if (!allow_implausible)
        throw Error(Location{where}, "the fit is implausible as a freight-wagon link test (a unit or mass slip?): not used" + why +
                                         "\n(correct the recording's sidecar and fit again; --allow-implausible takes it all the same)");
      if (!f.optimizer_converged) throw Error(Location{where}, "the fit did not converge: not used");
      R.notes.push_back(where + ": taken although implausible (--allow-implausible):" + why);
    }
    for (double m : f.masses)
      if (std::abs(m - quarter) > 0.05 * quarter)
        throw Error(Location{where}, "load state mismatch: the fit's rig mass " + num(m) + " kg is not a quarter of the base set's "
                                     "body and freight (" + num(quarter) + " kg, " + base.string() + ")");
    if (!f.converged && !(allow_implausible && !f.implausible.empty()))
      throw Error(Location{where}, "the fit did not converge (" + f.termination + "): not used");
    for (const auto& p : f.params)
      if (!p.identifiable && !p.fixed && !allow_weak)
        throw Error(Location{where}, "parameter " + p.name + " is not identifiable from this fit: not used (--allow-weak "
                                     "keeps the base value for it and takes the others)");
    if (f.model_mismatch) R.notes.push_back(where + ": the fit carries a model-mismatch warning; its values are approximate");
    const std::string fit_sha = io::sha256_file(in.path);
    for (const auto& p : f.params) {
      const std::string key = slot + "." + p.name;
      if (!p.identifiable && !p.fixed) {
        R.notes.push_back(key + ": not identifiable in " + where + ", base value kept");
        continue;
      }
      const double old = R.file.get_or_default(schema, slot, p.name);
      R.file.set(slot, p.name, p.value);
      std::string src = "fitted: " + where + " (sha256 " + fit_sha.substr(0, 16) + "), " + p.name + " = " + num(p.value) + " " + p.unit;
      if (p.std_error) src += " +/- " + num(*p.std_error) + " (1 sigma)";
      if (p.ci95) src += ", 95 % [" + num((*p.ci95)[0]) + ", " + num((*p.ci95)[1]) + "]";
      if (p.fixed) src += " (fixed in the fit)";
      src += "; tests:";
      for (size_t i = 0; i < f.tests.size(); ++i) src += " " + f.sources[i].csv + " (sha256 " + f.sources[i].csv_sha256.substr(0, 16) + ")";
      R.file.sources[key] = src;
      R.changes.push_back({key, old, p.value, p.unit});
    }
    fits_meta += (fits_meta.empty() ? "" : "; ") + where + " sha256 " + fit_sha + " (residual/noise " +
                 num(f.residual_rms / f.noise_sigma) + ", " + std::to_string(f.iterations) + " iterations)";
  }
  R.file.meta["description"] = R.file.meta.count("description") ? R.file.meta["description"] + "; links regenerated from fits" : "links regenerated from fits";
  R.file.meta["base"] = base.string() + " sha256 " + io::sha256_file(base);
  R.file.meta["fits"] = fits_meta;
  R.file.meta["created"] = utc_now();
  R.file.meta["uicfit_version"] = kVersion;
  R.file.meta["git_commit"] = kGitCommit;
  return R;
}

std::string format_changes(const RegenResult& r) {
  std::string s;
  char b[256];
  for (const auto& c : r.changes) {
    const double rel = c.old_value != 0 ? (c.new_value - c.old_value) / std::abs(c.old_value) : NAN;
    std::snprintf(b, sizeof b, "  %-32s %12.6g -> %12.6g %-6s (%+.1f %%)\n", c.key.c_str(), c.old_value, c.new_value,
                  c.unit.c_str(), 100 * rel);
    s += b;
  }
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace uicfit::calib
