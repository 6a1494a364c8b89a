#include "common/plausibility.hpp"

#include <cstdio>
#include <stdexcept>

namespace uicfit::plausible {

const ParamSpec& range(std::string_view name) {
  for (const auto& r : kRanges)
    if (r.name == name) return r;
  throw std::logic_error("no plausibility range named " + std::string(name));
}

bool applies_to_forced(std::string_view name) { return name != "rig.mass" && name != "damping_ratio" && name != "stick_frequency"; }
bool applies_to_decay(std::string_view name) { return name != "c"; }

std::string span_text(const ParamSpec& s) {
  char b[96];
  std::snprintf(b, sizeof b, "%g to %g %s", s.min, s.max, std::string(s.unit).c_str());
  return b;
}

std::string outside(std::string_view name, double v) {
  const ParamSpec& s = range(name);
  if (s.admits(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", v);
  return std::string(name) + " = " + b + " " + std::string(s.unit) + " is outside " + span_text(s) + " (" + std::string(s.doc) + ")";
}

}  // namespace uicfit::plausible
