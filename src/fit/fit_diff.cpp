#include "fit/fit_diff.hpp"

#include <cmath>

#include "common/error.hpp"

namespace uicfit::fit {

namespace {
std::optional<double> z_of(double a, double b, const std::optional<double>& sa, const std::optional<double>& sb) {
  if (!sa || !sb || !(*sa * *sa + *sb * *sb > 0)) return std::nullopt;
  return (b - a) / std::sqrt(*sa * *sa + *sb * *sb);
}
}  // namespace

std::vector<ParamDiff> diff_fits(const FitResult& a, const FitResult& b) {
  if (a.element != b.element)
    throw Error("the fits are of different elements (" + a.element + ", " + b.element + "): refit one with --element " + a.element);
  if (a.direction != b.direction) throw Error("the fits are of different directions (" + a.direction + ", " + b.direction + ")");
  std::vector<ParamDiff> out;
  for (const auto& p : a.params)
    for (const auto& q : b.params) {
      if (q.name != p.name) continue;
      ParamDiff d;
      d.name = p.name, d.unit = p.unit, d.a = p.value, d.b = q.value, d.se_a = p.std_error, d.se_b = q.std_error;
      d.z_reported = z_of(p.value, q.value, p.std_error, q.std_error);
      d.z_wald = z_of(p.value, q.value, p.wald_se ? p.wald_se : p.std_error, q.wald_se ? q.wald_se : q.std_error);
      if (!d.z_reported) d.verdict = "not compared (not identified in both)";
      else if (std::abs(*d.z_reported) <= kSameWithin)
        d.verdict = d.z_wald && std::abs(*d.z_wald) > kSameWithin
                        ? "the same within the reported errors; beyond the white-noise ones, which leave out the element's model error"
                        : "the same within the reported errors";
      else d.verdict = "differs beyond the reported errors";
      out.push_back(d);
    }
  return out;
}

}  // namespace uicfit::fit
