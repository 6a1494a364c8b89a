#pragma once
// A sidecar for a recording that arrived without one. The file tells its dialect (delimiter,
// decimal mark, preamble, unit row, encoding: io/dialect.hpp) or its binary format (HDF5, MAT),
// its channels (by name, English or German) and often their units (unit row, header cell, name
// suffix, HDF5 attribute). A unit the file does not state is taken only where exactly one
// candidate gives a plausible rig record (common/plausibility.hpp), and said so; where two stay
// plausible the sidecar is refused with the option that settles it. The user states what no
// file can tell: the kind of test, the direction and the moving mass.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace uicfit::io {

struct SidecarRequest {
  std::string kind;       // decay | forced
  std::string direction;  // lateral | longitudinal
  double mass = 0;        // kg
  std::optional<double> vertical_load;  // N per axle box
  std::optional<std::string> time_unit, displacement_unit, force_unit;           // else from the file or guessed
  std::optional<std::string> time_channel, displacement_channel, force_channel;  // else by name; "2" a column number
  std::optional<double> rate;             // Hz, a record without a time channel (else from its preamble)
  std::optional<char> decimal, thousands;  // settle a number format the file leaves open (thousands 0: none)
  std::optional<std::string> sheet;       // .xlsx: the sheet (default the first)
  std::optional<std::string> key;         // JSON: the member holding the rows
  std::optional<std::string> encoding;    // text: utf-8 | latin-1 | cp1250 (else detected)
};

struct SidecarDraft {
  std::string toml;                // the commented sidecar text
  std::vector<std::string> notes;  // every detection and guess, for the terminal
};

// Throws Error naming the file (line) when it has no usable header, rows or channels, a unit
// cannot be settled, or the request names an unknown kind, direction or unit.
SidecarDraft draft_sidecar(const std::filesystem::path& data, const SidecarRequest& r);
inline std::string sidecar_template(const std::filesystem::path& data, const SidecarRequest& r) {
  return draft_sidecar(data, r).toml;
}

// Writes NAME.toml beside the data file NAME.* (atomically); an existing sidecar is never
// overwritten (an Error). Returns the path written; `notes` receives the draft's notes.
std::filesystem::path write_sidecar_template(const std::filesystem::path& data, const SidecarRequest& r,
                                             std::vector<std::string>* notes = nullptr);

}  // namespace uicfit::io
