#include "common/format.hpp"

#include <cmath>

#include <fmt/format.h>

namespace uicfit::num {

namespace {

// Groups the integer digits of a fixed-notation number when there are five or more.
std::string group(std::string s) {
  const size_t start = (!s.empty() && (s[0] == '-' || s[0] == '+')) ? 1 : 0;
  size_t end = s.find('.');
  if (end == std::string::npos) end = s.size();
  if (end - start < 5) return s;
  std::string out = s.substr(0, start);
  for (size_t i = start; i < end; ++i) {
    if (i > start && (end - i) % 3 == 0) out += kGroupSeparator;
    out += s[i];
  }
  return out + s.substr(end);
}

bool scientific(double a) { return a != 0 && (a >= 1e9 || a < 1e-4); }

std::string special(double v) { return std::isnan(v) ? "NaN" : (v > 0 ? "inf" : "-inf"); }

int exponent10(double a) { return static_cast<int>(std::floor(std::log10(a))); }

// A value alone carries no precision claim: trailing zeros of its decimals go, as with %g.
std::string strip_zeros(std::string s) {
  const size_t dot = s.find('.');
  if (dot == std::string::npos) return s;
  const size_t e = s.find('e');
  std::string exp = e == std::string::npos ? "" : s.substr(e);
  std::string mant = s.substr(0, e);
  while (mant.back() == '0') mant.pop_back();
  if (mant.back() == '.') mant.pop_back();
  return mant + exp;
}

// The place of an uncertainty's second significant digit (u > 0): 10^q.
int second_digit_place(double u) { return exponent10(u) - 1; }

// v rounded to 10^q, in fixed notation with the decimals that place needs, grouped.
std::string fixed_at(double v, int q) {
  const double step = std::pow(10.0, q);
  return group(fmt::format("{:.{}f}", std::round(v / step) * step, std::max(0, -q)));
}

}  // namespace

std::string plain(double v, int significant) {
  if (!std::isfinite(v)) return special(v);
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (scientific(a)) return strip_zeros(fmt::format("{:.{}e}", v, significant - 1));
  const int decimals = std::max(0, significant - 1 - exponent10(a));
  return group(strip_zeros(fmt::format("{:.{}f}", v, decimals)));
}

std::string with_unit(double v, std::string_view unit, int significant) {
  return unit.empty() || unit == "-" ? plain(v, significant) : plain(v, significant) + " " + std::string(unit);
}

std::string pm(double v, double u, std::string_view unit) {
  const std::string tail = unit.empty() || unit == "-" ? "" : " " + std::string(unit);
  if (!std::isfinite(v)) return special(v) + tail;
  if (!(u > 0) || !std::isfinite(u)) return with_unit(v, unit);
  const int q = second_digit_place(u);
  const double step = std::pow(10.0, q);
  const double ur = std::round(u / step) * step, vr = std::round(v / step) * step;
  const double a = std::max(std::abs(vr), ur);
  if (scientific(a)) {
    // One exponent for both: (2.4013 ± 0.0010)e+10.
    const int e = exponent10(a);
    const int decimals = std::max(0, e - q);
    const double s = std::pow(10.0, e);
    return fmt::format("({:.{}f} {} {:.{}f})e{:+03d}", vr / s, decimals, kPlusMinus, ur / s, decimals, e) + tail;
  }
  return fixed_at(v, q) + " " + std::string(kPlusMinus) + " " + fixed_at(u, q) + tail;
}

std::string ratio(double v) { return std::isfinite(v) ? fmt::format("{:.2f}", v) : special(v); }

std::string signed_percent(double f) { return std::isfinite(f) ? fmt::format("{:+.1f} %", 100 * f) : special(f); }

std::string rounded_like(double v, double u) {
  if (!std::isfinite(v)) return special(v);
  if (!(u > 0) || !std::isfinite(u)) return plain(v);
  const int q = second_digit_place(u);
  const double step = std::pow(10.0, q), vr = std::round(v / step) * step;
  return scientific(std::abs(vr)) ? plain(vr) : fixed_at(v, q);
}

DisplayUnit display_unit(std::string_view u) {
  if (u == "m") return {1e3, "mm"};
  if (u == "m/s") return {1e3, "mm/s"};
  if (u == "N") return {1e-3, "kN"};
  return {1.0, u};
}

std::string shown(double v, std::string_view u, int significant) {
  const DisplayUnit d = display_unit(u);
  return with_unit(v * d.factor, d.unit, significant);
}

std::string shown_pm(double v, double un, std::string_view u) {
  const DisplayUnit d = display_unit(u);
  return pm(v * d.factor, un * d.factor, d.unit);
}

std::string shown_value(double v, std::string_view u, int significant) { return plain(v * display_unit(u).factor, significant); }

}  // namespace uicfit::num
