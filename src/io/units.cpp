#include "io/units.hpp"

#include <array>

#include "common/strings.hpp"

namespace uicfit::io {

namespace {

constexpr std::string_view kSeconds[] = {"s", "sec", "second", "seconds", "sek", "sekunde", "sekunden"};
constexpr std::string_view kMillis[] = {"ms", "msec", "millisecond", "milliseconds"};
// "µ" as the micro sign U+00B5 and as the Greek mu U+03BC (both in UTF-8), or plain "u".
constexpr std::string_view kMicros[] = {"us", "\xce\xbcs", "usec", "microsecond", "microseconds"};
constexpr std::string_view kMinutes[] = {"min", "minute", "minutes", "minuten"};
constexpr std::string_view kMetres[] = {"m", "meter", "metre", "meters", "metres"};
constexpr std::string_view kMillimetres[] = {"mm", "millimeter", "millimetre"};
constexpr std::string_view kMicrometres[] = {"um", "\xce\xbcm", "micron", "micrometer", "micrometre"};
constexpr std::string_view kInches[] = {"in", "inch", "inches", "\""};
constexpr std::string_view kMils[] = {"mil", "mils", "thou"};
constexpr std::string_view kNewtons[] = {"n", "newton"};
constexpr std::string_view kKilonewtons[] = {"kn", "kilonewton"};
constexpr std::string_view kDecanewtons[] = {"dan", "decanewton"};
constexpr std::string_view kKiloponds[] = {"kp", "kgf", "kilopond", "kg-force"};
constexpr std::string_view kPoundsForce[] = {"lbf", "lb", "lbs", "pound-force"};
constexpr std::string_view kKips[] = {"kip", "kips", "klbf"};

// The non-SI factors are exact by definition: the international inch (1959) is 25.4 mm, the
// pound 0.45359237 kg and standard gravity 9.80665 m/s^2 (kp = kgf; lbf = 0.45359237 x 9.80665 N).
constexpr double kLbf = 0.45359237 * 9.80665;  // N
constexpr std::array<UnitDef, 4> kTime{{{"s", 1.0, kSeconds, true, "second"},
                                        {"ms", 1e-3, kMillis, true, "millisecond"},
                                        {"\xc2\xb5s", 1e-6, kMicros, true, "microsecond"},
                                        {"min", 60.0, kMinutes, false, "minute"}}};
constexpr std::array<UnitDef, 5> kLength{{{"m", 1.0, kMetres, true, "metre"},
                                          {"mm", 1e-3, kMillimetres, true, "millimetre"},
                                          {"\xc2\xb5m", 1e-6, kMicrometres, true, "micrometre"},
                                          {"in", 0.0254, kInches, false, "international inch"},
                                          {"mil", 2.54e-5, kMils, false, "thousandth of an inch"}}};
constexpr std::array<UnitDef, 6> kForce{{{"N", 1.0, kNewtons, true, "newton"},
                                         {"kN", 1e3, kKilonewtons, true, "kilonewton"},
                                         {"daN", 10.0, kDecanewtons, false, "decanewton"},
                                         {"kp", 9.80665, kKiloponds, false, "kilopond (kilogram-force)"},
                                         {"lbf", kLbf, kPoundsForce, false, "pound-force"},
                                         {"kip", 1e3 * kLbf, kKips, false, "kilopound-force"}}};

// Strips blanks and one pair of brackets: "[mm]", "(mm)", "{mm}", " mm ".
std::string_view strip(std::string_view t) {
  t = trim_view(t);
  if (t.size() >= 2 && ((t.front() == '[' && t.back() == ']') || (t.front() == '(' && t.back() == ')') ||
                        (t.front() == '{' && t.back() == '}')))
    t = trim_view(t.substr(1, t.size() - 2));
  return t;
}

}  // namespace

std::span<const UnitDef> units_of(Quantity q) {
  switch (q) {
    case Quantity::time: return kTime;
    case Quantity::length: return kLength;
    default: return kForce;
  }
}

const char* to_string(Quantity q) {
  return q == Quantity::time ? "time" : q == Quantity::length ? "displacement" : "force";
}
const char* si_unit(Quantity q) { return q == Quantity::time ? "s" : q == Quantity::length ? "m" : "N"; }

std::optional<UnitDef> find_unit(Quantity q, std::string_view text) {
  const std::string_view t = strip(text);
  if (t.empty()) return std::nullopt;
  for (const auto& u : units_of(q))
    if (t == u.name) return u;
  // Case is forgiven, except where it carries meaning: "M" or "MM" is not a length a DAQ writes
  // for metres (mega), so only the lower-case forms of the lengths are taken.
  const std::string l = lower_ascii(t);
  for (const auto& u : units_of(q)) {
    if (q == Quantity::length && l != std::string(t)) continue;
    if (l == lower_ascii(u.name)) return u;
    for (auto a : u.aliases)
      if (l == a) return u;
  }
  return std::nullopt;
}

std::optional<std::pair<Quantity, UnitDef>> any_unit(std::string_view text) {
  for (Quantity q : {Quantity::time, Quantity::length, Quantity::force})
    if (auto u = find_unit(q, text)) return std::pair{q, *u};
  return std::nullopt;
}

std::string unit_list(Quantity q) {
  std::string s;
  for (const auto& u : units_of(q)) s += (s.empty() ? "" : " | ") + std::string(u.name);
  return s;
}

}  // namespace uicfit::io
