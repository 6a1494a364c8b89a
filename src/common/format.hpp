#pragma once
// How uicfit prints a number for a person: one set of rules for every command, page and
// figure label (files for machines keep format_double's shortest round-trip decimals).
//
//   - a value alone: 5 significant digits, never fewer than its integer digits, trailing zeros
//     dropped (4100 kg), in fixed notation from 1e-4 to 1e9, scientific outside; integer parts of five or more digits are
//     grouped by three with a narrow no-break space (SI brochure 5.4.4): 207 946;
//   - a value with its uncertainty: the uncertainty to two significant digits, the value to the
//     same decimal place, the unit after each: "k = 240 130 ± 100 N/m";
//   - SI inside, shown in the units engineers read: lengths in mm and forces in kN (display_unit);
//     the link parameters keep their declared units (N, N/m, N s/m), as in the parameter files.
#include <string>
#include <string_view>

namespace uicfit::num {

inline constexpr std::string_view kGroupSeparator = "\u202f";  // narrow no-break space
inline constexpr std::string_view kPlusMinus = "\u00b1";

// A value alone, significant digits as above.
std::string plain(double v, int significant = 5);
// "value unit"; the unit as given (no conversion).
std::string with_unit(double v, std::string_view unit, int significant = 5);
// "value ± uncertainty unit"; a non-finite or non-positive uncertainty prints the value alone.
std::string pm(double v, double uncertainty, std::string_view unit);
// A dimensionless ratio near 1 (residual RMS / noise): two decimals, kept ("1.00", not "1").
std::string ratio(double v);
// A relative change as a signed percentage with one decimal: 0.04 -> "+4.0 %".
std::string signed_percent(double fraction);
// A value to the decimal place of an uncertainty's second significant digit (interval ends
// beside their estimate), no unit; plain() when the uncertainty is not positive.
std::string rounded_like(double v, double uncertainty);

// The unit a person reads for an SI unit, and the factor from SI to it.
struct DisplayUnit {
  double factor;
  std::string_view unit;
};
DisplayUnit display_unit(std::string_view si_unit);

// As with_unit and pm, from SI to the display unit.
std::string shown(double v_si, std::string_view si_unit, int significant = 5);
std::string shown_pm(double v_si, double uncertainty_si, std::string_view si_unit);
// The value only, in the display unit (table cells whose header carries the unit).
std::string shown_value(double v_si, std::string_view si_unit, int significant = 5);

}  // namespace uicfit::num
