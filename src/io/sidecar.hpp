#pragma once
// A sidecar template for a recording that arrived without one: the CSV's header tells the
// columns and the delimiter, its first rows the time step (hence the likely time unit) and the
// displacement range (hence the likely length unit). The user states what no file can tell:
// the kind of test, the direction and the moving mass.
#include <filesystem>
#include <optional>
#include <string>

namespace uicfit::io {

struct SidecarRequest {
  std::string kind;       // decay | forced
  std::string direction;  // lateral | longitudinal
  double mass = 0;        // kg
  std::optional<double> vertical_load;  // N per axle box
  std::optional<std::string> time_unit, displacement_unit, force_unit;  // else guessed
};

// The commented TOML text; throws Error naming the CSV (line) when it has no usable header or
// rows, or the request names an unknown kind, direction or unit.
std::string sidecar_template(const std::filesystem::path& csv, const SidecarRequest& r);

// Writes NAME.toml beside NAME.csv (atomically); an existing sidecar is never overwritten (an
// Error). Returns the path written.
std::filesystem::path write_sidecar_template(const std::filesystem::path& csv, const SidecarRequest& r);

}  // namespace uicfit::io
