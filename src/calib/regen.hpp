#pragma once
// Regenerating a simulator parameter set from fits: the fitted link values go into the slot of
// their direction (suspension.lateral / suspension.longitudinal), each with its uncertainty and
// the fit it came from in [sources], and a provenance block in [meta]. The base file is only read.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fit/result.hpp"
#include "io/param_file.hpp"

namespace uicfit::calib {

struct FitInput {
  std::filesystem::path path;
  std::optional<std::string> slot;  // lateral | longitudinal, or one axle box's (lateral.2R), when named
  std::optional<std::string> label = std::nullopt;  // how the provenance names the fit (a registry row), else its path
};

struct Change {
  std::string key;
  double old_value, new_value;
  std::string unit;
};

struct RegenResult {
  io::ParamFile file;
  std::vector<Change> changes;
  std::vector<std::string> notes;
};

struct RegenOptions {
  bool allow_weak = false;         // non-identifiable parameters keep their base values
  bool allow_implausible = false;  // take a fit outside the plausibility ranges (noted)
  bool allow_mismatch = false;     // take a fit whose loops are outside their bands on the record's cycles (noted)
  std::optional<double> freight_mass;  // kg: the set at this freight (a load law gives its values there)
  bool load_dependent = false;     // a load law's mu and pendulum length for the running wagon
  bool at_record_load = false;     // a single-load fit: the set's freight adjusted to the record's load
};

// The load-state rule: a fit of records at one load is valid at that load. The records' vertical
// load (vertical_load, else rig mass x g) must be the set's static box load (a quarter of body and
// freight, times g) within kLoadStateTolerance; beyond it regen names both ways on: a load law of
// records at several loads, or --at-record-load.
inline constexpr double kLoadStateTolerance = 0.05;

// Throws Error (naming the fit and the reason) for a fit whose direction does not match its
// slot, whose load breaks the load-state rule, that did not converge, or with a parameter not
// identifiable (unless allow_weak: then that parameter keeps its base value, noted). An
// implausible fit (fit/plausibility.hpp: a unit or mass slip) is refused with its reasons unless
// allow_implausible. A load law (fit/load_law.hpp) gives the link at the set's static box load,
// with its propagated standard errors; beyond its tested loads by more than 10 % it warns.
RegenResult regenerate(const std::filesystem::path& base, const std::vector<FitInput>& fits, const RegenOptions& opt);
inline RegenResult regenerate(const std::filesystem::path& base, const std::vector<FitInput>& fits, bool allow_weak,
                              bool allow_implausible = false) {
  RegenOptions o;
  o.allow_weak = allow_weak, o.allow_implausible = allow_implausible;
  return regenerate(base, fits, o);
}

std::string format_changes(const RegenResult& r);
// The same as an HTML table (id "changes": key, unit, base, regenerated, change) and the notes.
std::string changes_html(const RegenResult& r);

}  // namespace uicfit::calib
