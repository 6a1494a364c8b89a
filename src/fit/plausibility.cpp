#include "fit/plausibility.hpp"

#include <stdexcept>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/plausibility.hpp"
#include "fit/model_eval.hpp"

namespace uicfit::fit {

namespace {

std::string g(double v, const char* f = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// What a value below / above its range most likely is, per quantity: every parameter of the
// element scales with the mass, k and k1 with 1 / time^2, T0 with the displacement unit too.
std::string hint(const std::string& name, bool low, bool forced) {
  // A forced test's stiffnesses and slider limit come from the load cell over the stroke, not
  // from mass and time.
  if (forced && (name == "k" || name == "k1" || name == "stick_frequency"))
    return low ? "a force channel in kN declared N, or a displacement in mm declared m?"
               : "a force channel in N declared kN, or a displacement in m declared mm?";
  if (forced && name == "T0") return low ? "a force channel in kN declared N?" : "a force channel in N declared kN?";
  if (forced && name == "damping_ratio") return low ? "" : "a record in s declared ms, or a force channel in N declared kN?";
  if (name == "c") return low ? "" : "a force channel in N declared kN, or a record in s declared ms?";
  if (name == "rig.mass") return low ? "a mass in tonnes? [rig] mass is in kg" : "a mass in grams?";
  if (name == "sample_rate") return low ? "a record in ms declared s? did you mean ms?" : "a record in s declared ms?";
  if (name == "duration") return low ? "a record in s declared ms?" : "a record in ms declared s? did you mean ms?";
  if (name == "displacement_span") return low ? "a displacement in m declared mm?" : "a displacement in mm declared m?";
  if (name == "stick_frequency") return low ? "a record in ms declared s?" : "a record in s declared ms?";
  if (name == "k" || name == "k1") return low ? "a mass in tonnes, or a record in ms declared s?" : "a record in s declared ms, or a mass in grams?";
  if (name == "T0") return low ? "a mass in tonnes, a displacement in m declared mm, or a record in ms declared s?"
                               : "a displacement in mm declared m?";
  if (name == "damping_ratio") return low ? "" : "a record in s declared ms?";
  return "";
}

void check(std::vector<std::string>& out, const std::string& who, const std::string& name, double v, bool forced) {
  if (std::string s = implausible(name, v, forced); !s.empty()) out.push_back(who + s);
}

ForceCheck force_check(const FitResult& R, size_t i, const Measurement& m) {
  const FitSeries s = evaluate_fit(R, i, m);
  const size_t n = std::min(s.F_fit.size(), m.force.size());
  double mx = 0, my = 0;
  for (size_t k = 0; k < n; ++k) mx += s.F_fit[k], my += m.force[k];
  mx /= static_cast<double>(n), my /= static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (size_t k = 0; k < n; ++k) sxx += (s.F_fit[k] - mx) * (s.F_fit[k] - mx), sxy += (s.F_fit[k] - mx) * (m.force[k] - my);
  ForceCheck c;
  c.test = m.name;
  if (!(sxx > 0)) return c;  // a model force without variation says nothing
  c.ratio = sxy / sxx;
  c.offset = my - c.ratio * mx;
  double ss = 0;
  for (size_t k = 0; k < n; ++k) {
    const double e = m.force[k] - c.offset - c.ratio * s.F_fit[k];
    ss += e * e;
  }
  c.ratio_se = std::sqrt(ss / static_cast<double>(n > 2 ? n - 2 : 1) / sxx);
  c.agrees = std::abs(c.ratio - 1) <= std::max(0.1, 5 * c.ratio_se);
  return c;
}

}  // namespace

std::string implausible(const std::string& name, double v, bool forced) {
  const std::string s = plausible::outside(name, v);
  if (s.empty()) return s;
  const std::string h = hint(name, v < plausible::range(name).min, forced);
  return s + (h.empty() ? "" : ": " + h);
}

std::string likely_unit_slip(double a) {
  if (!(a > 0)) return "the force channel runs against the fitted link force (a sign or channel mix-up?)";
  const double e = std::log10(a) / 3.0;  // in powers of 1000
  const double r = std::round(e);
  if (std::abs(e - r) > 0.15 || r == 0) return "a mass or a force calibration off by that factor?";
  if (r == 1) return "a mass in tonnes instead of kg, a force channel in N declared kN, or a displacement in m declared mm?";
  if (r == -1) return "a displacement in mm declared m, or a force channel in kN declared N?";
  if (r == 2) return "a record in ms declared s (forces scale with 1 / time^2)?";
  if (r == -2) return "a record in s declared ms (forces scale with 1 / time^2)?";
  return "units off by a factor 1000^" + g(r, "%.0f") + "?";
}

void check_plausibility(FitResult& R, const std::vector<Measurement>& tests) {
  R.optimizer_converged = R.converged;
  std::vector<std::string> out;
  // The reported element's own parameters, by name (issue 45: an element result was judged by its
  // first four slots, which are not k, k1, T0, c for every element): the slider limit is the
  // kinetic one, the stick stiffness k plus every branch's series spring.
  auto param = [&](std::string_view n) -> const ParamEstimate* {
    for (const auto& p : R.params)
      if (p.name == n) return &p;
    return nullptr;
  };
  const ParamEstimate* pT0 = param("T0") ? param("T0") : param("T0k");
  const ParamEstimate *pk = param("k"), *pk1 = param("k1"), *pc = param("c");
  if (!pk || !pk1 || !pT0 || !pc) throw std::logic_error("check_plausibility: a result without k, k1, T0 and c");
  double k1_all = 0;
  for (const auto& p : R.params)
    if (p.name == "k1" || p.name.rfind("k1_", 0) == 0) k1_all += p.value;
  const double k = pk->value, k1 = k1_all, T0 = pT0->value, c = pc->value;
  const bool forced = !tests.empty() && tests[0].kind == TestKind::forced;
  // Each test by its own model's rows (common/plausibility.hpp): a forced test's has no mass.
  auto judged = [&](const Measurement& m, std::string_view name) {
    return m.kind == TestKind::forced ? plausible::applies_to_forced(name) : plausible::applies_to_decay(name);
  };
  for (const auto& m : tests) {
    const std::string who = tests.size() > 1 ? m.name + ": " : "";
    const bool f = m.kind == TestKind::forced;
    if (judged(m, "rig.mass")) check(out, who, "rig.mass", m.mass, f);
    check(out, who, "sample_rate", m.sample_rate, f);
    check(out, who, "duration", m.duration(), f);
    if (judged(m, "stick_frequency")) check(out, who, "stick_frequency", std::sqrt((k + k1) / m.mass) / (2 * std::numbers::pi), f);
    if (judged(m, "damping_ratio")) check(out, who, "damping_ratio", c / (2 * std::sqrt((k + k1) * m.mass)), f);
    if (judged(m, "c") && pc->identifiable) check(out, who, "c", c, f);
  }
  // Every unit or mass slip scales k and k1 by one factor (a force or displacement unit, the mass,
  // 1 / time^2), so one of them outside its range while the other is inside is no slip but a
  // device unlike a freight-wagon link (issue 45: the BRFD damper's k of 3 kN/m beside a link's
  // k1 was called "a force channel in kN declared N?").
  const bool k_out = pk->identifiable && !plausible::outside("k", k).empty();
  const bool k1_out = pk1->identifiable && !plausible::outside("k1", pk1->value).empty();
  const bool unlike_a_link = pk->identifiable && pk1->identifiable && k_out != k1_out;
  auto check_link = [&](const std::string& name, double v, bool identifiable) {
    if (!identifiable) return;
    if (!unlike_a_link || (name != "k" && name != "k1")) return check(out, "", name, v, forced);
    if (const std::string w = plausible::outside(name, v); !w.empty())
      out.push_back(w + ": " + (name == "k" ? "k1" : "k") + " is in its range, and a unit or mass slip would move both by one factor; "
                    "the device is not like a freight-wagon link (a regenerated wagon set would carry a link no wagon has)");
  };
  check_link("k", k, pk->identifiable);
  check_link("k1", pk1->value, pk1->identifiable);
  check_link("T0", T0, pT0->identifiable);
  for (size_t i = 0; i < tests.size(); ++i) {
    const Measurement& m = tests[i];
    if (m.kind != TestKind::decay || m.force.empty()) continue;
    ForceCheck fc = force_check(R, i, m);
    if (!fc.agrees)
      out.push_back(m.name + ": the force channel is " + g(fc.ratio) + " (+- " + g(fc.ratio_se, "%.2g") +
                    ") x the fitted link force, expected 1 within max(10 %, 5 standard errors): " + likely_unit_slip(fc.ratio));
    R.force_checks.push_back(fc);
  }
  R.implausible = out;
  if (out.empty()) return;
  R.converged = false;
  std::string t = "implausible as a freight-wagon link test: ";
  for (size_t j = 0; j < out.size(); ++j) t += (j ? "; " : "") + out[j];
  R.termination = t;
  R.warnings.insert(R.warnings.begin(), "not converged: " + t);
}

}  // namespace uicfit::fit
