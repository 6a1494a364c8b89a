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
  std::optional<std::string> slot;  // lateral | longitudinal, when the user named it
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

// Throws Error (naming the fit and the reason) for a fit whose direction does not match its
// slot, whose rig mass does not match the base set's load state (quarter of body + freight,
// within 5 %), that did not converge, or with a parameter not identifiable (unless allow_weak:
// then that parameter keeps its base value, noted).
// An implausible fit (fit/plausibility.hpp: a unit or mass slip) is refused with its reasons
// unless allow_implausible.
RegenResult regenerate(const std::filesystem::path& base, const std::vector<FitInput>& fits, bool allow_weak,
                       bool allow_implausible = false);

std::string format_changes(const RegenResult& r);

}  // namespace uicfit::calib
