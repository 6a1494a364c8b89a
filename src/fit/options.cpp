// The fit's options as typed: --fix, --start, --bound, --loss (names, values, their errors).
#include <cmath>
#include <string>

#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "fit/fit.hpp"
#include "fit/problem.hpp"
#include "friction/element.hpp"
#include "friction/uic_link.hpp"

namespace uicfit::fit {

namespace {

// A parameter of coulomb or of a richer element (friction/element.hpp); which element's is
// checked when the fit knows its element (fit.cpp).
void check_name(const std::string& name, const std::string& option) {
  if (find_spec(element_family_specs(), name)) return;
  throw Error("--" + option + ": unknown parameter '" + name + "': expected k | k1 | T0 | c, or with --element one of " +
              spec_names(element_family_specs()));
}

double parse_number(const std::string& s, const std::string& option) {
  size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (...) {
    pos = 0;
  }
  if (pos != s.size() || s.empty() || !std::isfinite(v))
    throw Error("--" + option + ": '" + s + "' is not a number (SI units: N/m, N, N s/m)");
  return v;
}

std::pair<std::string, std::string> split_eq(const std::string& item, const std::string& option) {
  const auto eq = item.find('=');
  if (eq == std::string::npos) throw Error("--" + option + ": expected NAME=VALUE, got '" + item + "'");
  return {item.substr(0, eq), item.substr(eq + 1)};
}

}  // namespace

void parse_fix(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "fix");
  check_name(n, "fix");
  o.fix[n] = parse_number(v, "fix");
}
void parse_start(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "start");
  check_name(n, "start");
  o.start[n] = parse_number(v, "start");
  if (!(o.start[n] > 0) && n != "c") throw Error("--start " + n + ": must be > 0");
}
void parse_bound(const std::string& item, FitOptions& o) {
  auto [n, v] = split_eq(item, "bound");
  check_name(n, "bound");
  const auto colon = v.find(':');
  if (colon == std::string::npos) throw Error("--bound: expected NAME=LO:HI (either side may be empty), got '" + item + "'");
  Bound b;
  if (colon > 0) b.lo = parse_number(v.substr(0, colon), "bound");
  if (colon + 1 < v.size()) b.hi = parse_number(v.substr(colon + 1), "bound");
  if (b.lo && b.hi && !(*b.lo < *b.hi)) throw Error("--bound " + n + ": expected LO < HI");
  o.bounds[n] = b;
}
void validate_loss(const std::string& loss) {
  if (loss == "none") return;
  const auto colon = loss.find(':');
  const std::string kind = loss.substr(0, colon);
  if ((kind != "huber" && kind != "cauchy") || colon == std::string::npos)
    throw Error("--loss: expected none | huber:DELTA | cauchy:DELTA, got '" + loss + "'");
  if (!(parse_number(loss.substr(colon + 1), "loss") > 0)) throw Error("--loss: DELTA must be > 0 (noise sigmas)");
}

RobustLoss parse_loss(const std::string& loss) {
  validate_loss(loss);
  RobustLoss L;
  if (loss == "none") return L;
  L.kind = loss.rfind("huber", 0) == 0 ? RobustLoss::huber : RobustLoss::cauchy;
  L.delta = std::stod(loss.substr(loss.find(':') + 1));
  return L;
}

}  // namespace uicfit::fit
