#pragma once
// Two fits of one link compared parameter by parameter (issue 45: the BRFD damper's 0.5 Hz and
// 1 Hz records), with the errors each fit reports and with the white-noise ones:
//
//   z = (b - a) / sqrt(se_a^2 + se_b^2)
//
// |z| <= 2 under the reported errors (Newey-West where a fit's residuals are correlated) is the
// same link within what the records tell; beyond 2 under the white-noise errors alone, the
// difference is the element's model error, which the white errors leave out, not a change of
// the link.
#include <optional>
#include <string>
#include <vector>

#include "fit/result.hpp"

namespace uicfit::fit {

inline constexpr double kSameWithin = 2.0;  // -, combined standard errors

struct ParamDiff {
  std::string name, unit;
  double a = 0, b = 0;                        // SI
  std::optional<double> se_a, se_b;           // the reported errors
  std::optional<double> z_reported, z_wald;   // -
  std::string verdict;
};

// Throws Error when the fits are of different elements or directions.
std::vector<ParamDiff> diff_fits(const FitResult& a, const FitResult& b);

}  // namespace uicfit::fit
