#pragma once
// Named parameter declarations in the spirit of Drake's named-vector specs: every parameter is
// declared once (name, unit, doc, default, bounds) and that one declaration drives TOML parsing,
// validation, CLI help text and reports.
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "common/error.hpp"

namespace uicfit {

struct ParamSpec {
  std::string_view name;
  std::string_view unit;  // SI unit, as written in files and help
  std::string_view doc;
  double default_value;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;  // true: value must be > min (e.g. a mass)

  bool admits(double v) const {
    if (!std::isfinite(v)) return false;
    if (min_exclusive ? !(v > min) : !(v >= min)) return false;
    return v <= max;
  }
  std::string range_text() const;
  std::string help() const;  // "doc [unit], default D, range R"
};

// A parameter that takes one of a few named values (e.g. the vertical spring model).
struct ChoiceSpec {
  std::string_view name;
  std::string_view doc;
  std::span<const std::string_view> allowed;
  std::string_view default_value;
  bool admits(std::string_view v) const {
    for (auto a : allowed)
      if (a == v) return true;
    return false;
  }
  std::string allowed_text() const;
};

const ParamSpec* find_spec(std::span<const ParamSpec> specs, std::string_view name);
// "k | k1 | T0 | c": the specs' names, for error messages.
std::string spec_names(std::span<const ParamSpec> specs);
const ChoiceSpec* find_choice(std::span<const ChoiceSpec> specs, std::string_view name);
// Throws Error naming `where` if the value is outside the declared range.
void validate(const ParamSpec& spec, double value, const Location& where);

// Shortest decimal text that reads back to the same double (std::to_chars round trip).
std::string format_double(double v);

}  // namespace uicfit
