#pragma once
// Parameter files (TOML) for the simulator and for fit results. A schema lists the sections and
// the ParamSpec of every value; the same schema drives reading (unknown keys are errors, values
// validated against their bounds), writing (every value with its unit and doc as a comment) and
// help text. Write -> read is exact to the bit (shortest round-trip decimal).
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/param_spec.hpp"

namespace uicfit::io {

struct SectionSpec {
  std::string path;  // dotted TOML table path, e.g. "link.lateral"
  std::string doc;
  std::span<const ParamSpec> params;
  bool required = false;
  std::span<const ChoiceSpec> choices = {};
  // A section for one position of a common one ("suspension.lateral.2R" of "suspension.lateral"):
  // a key it does not set is the common section's.
  std::string falls_back_to = {};
};

struct ParamSchema {
  std::vector<SectionSpec> sections;
  std::vector<std::string> meta_keys;  // string-valued keys allowed in [meta]
  bool allow_sources = false;          // a [sources] table: "section.key" = "where the value comes from"
  const SectionSpec* section(const std::string& path) const;
};

struct ParamFile {
  std::map<std::string, std::string> meta;
  // section path -> (name -> value, SI)
  std::map<std::string, std::map<std::string, double>> values;
  std::map<std::string, std::map<std::string, std::string>> choices;  // section -> (name -> value)
  std::map<std::string, std::string> sources;  // "section.key" -> provenance of that value
  // The order of [sources] in the file read (toml++ tables iterate sorted): written back in
  // it, keys new to the file after them, so that a regenerated set diffs line for line.
  std::vector<std::string> source_order;

  bool has(const std::string& section) const { return values.count(section) > 0; }
  std::optional<double> get(const std::string& section, const std::string& name) const;
  // Value, or (a per-position section) the common section's, or the spec's default when absent.
  double get_or_default(const ParamSchema& schema, const std::string& section,
                        const std::string& name) const;
  void set(const std::string& section, const std::string& name, double v) { values[section][name] = v; }
  // Choice value, or the spec's default when absent.
  std::string choice_or_default(const ParamSchema& schema, const std::string& section, const std::string& name) const;
  bool operator==(const ParamFile&) const = default;
};

ParamFile read_param_file(const std::filesystem::path& path, const ParamSchema& schema);
std::string format_param_file(const ParamFile& file, const ParamSchema& schema);
// Validates, then writes atomically.
void write_param_file(const std::filesystem::path& path, const ParamFile& file,
                      const ParamSchema& schema);

}  // namespace uicfit::io

namespace uicfit::io {

// The schema as a Markdown reference: one table per section with every key's unit, default,
// admitted range and meaning (numbers as the files write them), the choices with their allowed
// values, and the [meta] keys. Generated from the declarations, so that a guide page built from
// it cannot drift from what the reader accepts.
std::string schema_markdown(const ParamSchema& schema);

}  // namespace uicfit::io
