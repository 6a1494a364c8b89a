#include "common/param_spec.hpp"

#include <charconv>
#include <cstdio>

namespace uicfit {

std::string format_double(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, end);
  // Keep it a TOML/JSON float, not an integer.
  if (std::isfinite(v) && s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string ParamSpec::range_text() const {
  const bool lo = std::isfinite(min), hi = std::isfinite(max);
  if (!lo && !hi) return "any finite value";
  std::string s;
  if (lo) s += (min_exclusive ? "> " : ">= ") + format_double(min);
  if (lo && hi) s += " and ";
  if (hi) s += "<= " + format_double(max);
  return s;
}

std::string ParamSpec::help() const {
  return std::string(doc) + " [" + std::string(unit) + "], default " +
         format_double(default_value) + ", " + range_text();
}

const ParamSpec* find_spec(std::span<const ParamSpec> specs, std::string_view name) {
  for (const auto& s : specs)
    if (s.name == name) return &s;
  return nullptr;
}

std::string spec_names(std::span<const ParamSpec> specs) {
  std::string s;
  for (const auto& p : specs) s += (s.empty() ? "" : " | ") + std::string(p.name);
  return s;
}

std::string ChoiceSpec::allowed_text() const {
  std::string s;
  for (auto a : allowed) s += (s.empty() ? "" : " | ") + std::string(a);
  return s;
}

const ChoiceSpec* find_choice(std::span<const ChoiceSpec> specs, std::string_view name) {
  for (const auto& s : specs)
    if (s.name == name) return &s;
  return nullptr;
}

void validate(const ParamSpec& spec, double value, const Location& where) {
  if (!spec.admits(value))
    throw Error(where, "'" + std::string(spec.name) + "' = " + format_double(value) + " " +
                           std::string(spec.unit) + " is out of range: expected " +
                           spec.range_text());
}

}  // namespace uicfit
