#include "wagon/curving.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.hpp"
#include "common/format.hpp"
#include "wagon/en14363.hpp"

namespace uicfit::wagon {

double cant_deficiency(double V, double R, double h) { return kRailSpacing * V * V / (WagonParams::g * std::abs(R)) - h; }

double speed_for_cant_deficiency(double R, double h, double I) {
  if (!(h + I > 0)) throw Error("curve: the cant and the cant deficiency must add up to more than 0 mm");
  return std::sqrt(WagonParams::g * std::abs(R) * (h + I) / kRailSpacing);
}

double cant_angle(double R, double h) { return (R > 0 ? 1.0 : -1.0) * h / kRailSpacing; }

RunSettings curve_run(const RunSettings& base, const CurveLayout& L, double V, double settle_s) {
  if (!(V > 0)) throw Error("curve: the speed must be > 0");
  RunSettings r = base;
  const double lead = L.lead >= 0 ? L.lead : V * settle_s + 10.0;
  const double start = r.s_start + lead;
  r.track.design = Alignment::curve(start, L.transition, L.length, L.radius, cant_angle(L.radius, L.cant));
  r.speed = SpeedProfile::constant(V);
  r.duration = (lead + 2 * L.transition + L.length + L.tail) / V;
  return r;
}

const std::vector<TestZone>& curving_zones() {
  constexpr double I = kAdmissibleCantDeficiency;
  static const std::vector<TestZone> zones = {
      {2, "large-radius curves", 600.0, std::numeric_limits<double>::infinity(), 0.9 * I,
       "at the admissible cant deficiency (freight wagons: up to 130 mm; here at least 0.9 of it, 117 mm)", "(Y/Q)_2m, (sum Y)_2m, Q_qst",
       false, true, true},
      {3, "small-radius curves", 400.0, 600.0, 0.75 * I, "at least 0.75 of the admissible cant deficiency (97.5 mm)",
       "(Y/Q)_2m, (sum Y)_2m, Y_qst, Q_qst", true, true, true},
      {4, "very small radius curves", 250.0, 400.0, 0.75 * I, "at least 0.75 of the admissible cant deficiency (97.5 mm)",
       "(Y/Q)_2m, Y_qst, Q_qst", true, true, false},
  };
  return zones;
}

const TestZone* zone_of_radius(double R) {
  const double r = std::abs(R);
  for (const auto& z : curving_zones())
    if (r >= z.R_min && r < z.R_max) return &z;
  return nullptr;
}

const TestZone* zone_of(double R, double I) {
  const TestZone* z = zone_of_radius(R);
  return z && I >= z->I_min - 1e-9 ? z : nullptr;
}

double Y_qst_limit_kN(double R) { return 30.0 + 10500.0 / std::abs(R); }

namespace {
constexpr const char* kWheels[] = {"1L", "1R", "2L", "2R"};

// The samples [i0, i1) of a series.
std::vector<double> part(const std::vector<double>& x, size_t i0, size_t i1) {
  return {x.begin() + static_cast<long>(i0), x.begin() + static_cast<long>(i1)};
}

// The quasi-static value: the median over the section of a series already low-passed over the
// whole run (no filter start-up inside the section).
double quasi_static(const std::vector<double>& filtered, size_t i0, size_t i1) { return en14363::percentile(part(filtered, i0, i1), 0.5); }

std::string kn(double v) { return num::plain(std::round(v * 100) / 100); }
}  // namespace

CurveSummary summarise_curve(const WagonTrace& tr, const FreightWagon& w, const CurveLayout& L, const Alignment& design,
                             double settle_s, double threshold) {
  CurveSummary C;
  C.run = summarise(tr, static_axle_load(w), threshold, settle_s);
  const auto t = tr.series("t"), s = tr.series("s"), V = tr.series("V");
  const double rate = static_cast<double>(t.size() - 1) / (t.back() - t.front());
  const double full_from = design.full_from(), full_to = design.full_to();
  const double x1 = w.wheelsets()[0].x, x2 = w.wheelsets()[1].x;  // m, x1 > 0 > x2
  C.section_from_m = full_from - x2, C.section_to_m = full_to - x1;
  const size_t i0 = static_cast<size_t>(std::lower_bound(s.begin(), s.end(), C.section_from_m) - s.begin());
  const size_t i1 = static_cast<size_t>(std::upper_bound(s.begin(), s.end(), C.section_to_m) - s.begin());
  if (i1 < i0 + 8)
    throw Error("curve summary: the run does not cover the full curve with both wheelsets (" + format_double(C.section_from_m) +
                " to " + format_double(C.section_to_m) + " m)");
  C.radius_m = L.radius, C.cant_mm = L.cant * 1e3, C.speed_kmh = V[i0] * 3.6;
  C.cant_deficiency_mm = 1e3 * cant_deficiency(V[i0], L.radius, L.cant);
  C.a_q = (L.radius > 0 ? 1.0 : -1.0) * WagonParams::g * C.cant_deficiency_mm * 1e-3 / kRailSpacing;
  const double M = w.body().inertia().mass + w.wheelsets()[0].mass + w.wheelsets()[1].mass;
  C.sumY_expected_kN = -1e-3 * M * C.a_q;
  const auto sec_s = part(s, i0, i1);
  auto filtered = [&](const std::string& column) { return en14363::standard_low_pass(tr.series(column), rate); };
  for (size_t k = 0; k < 4; ++k) {
    const auto Y = filtered(std::string("Y_") + kWheels[k]), Q = filtered(std::string("Q_") + kWheels[k]);
    C.Y_qst_kN[k] = 1e-3 * quasi_static(Y, i0, i1);
    C.Q_qst_kN[k] = 1e-3 * quasi_static(Q, i0, i1);
    C.YQ_2m[k] = en14363::yq_2m(part(Y, i0, i1), part(Q, i0, i1), sec_s);
    if (C.Y_qst_wheel.empty() || C.Y_qst_kN[k] > C.Y_qst_max_kN) C.Y_qst_max_kN = C.Y_qst_kN[k], C.Y_qst_wheel = kWheels[k];
    if (C.Q_qst_wheel.empty() || C.Q_qst_kN[k] > C.Q_qst_max_kN) C.Q_qst_max_kN = C.Q_qst_kN[k], C.Q_qst_wheel = kWheels[k];
  }
  for (size_t ws = 0; ws < 2; ++ws) {
    C.sumY_qst_kN[ws] = 1e-3 * quasi_static(filtered("sumY_" + std::to_string(ws + 1)), i0, i1);
    C.acc_y_qst[ws] = quasi_static(filtered("acc_y_" + std::to_string(ws + 1)), i0, i1);
  }
  C.sumY_qst_total_kN = C.sumY_qst_kN[0] + C.sumY_qst_kN[1];
  // The stability diagnostics on the steady full curve only (the transitions' quasi-static shifts
  // are no oscillation).
  diagnose_section(C.run, tr, t[i0], t[i1 - 1], threshold);
  C.zone = zone_of(L.radius, C.cant_deficiency_mm * 1e-3);
  if (const TestZone* z = zone_of_radius(L.radius); z && !C.zone)
    C.zone_note = "R = " + num::with_unit(std::abs(L.radius), "m", 4) + " lies in zone " + std::to_string(z->zone) + "'s radii, but its cant deficiency " +
                  num::with_unit(C.cant_deficiency_mm, "mm", 3) + " is below the zone's condition (" + z->cant_deficiency +
                  "): no test zone, the quasi-static values are reported, not assessed";
  else if (!z)
    C.zone_note = "R = " + num::with_unit(std::abs(L.radius), "m", 4) + " lies outside the standard's curving test zones: the quasi-static values are reported, not assessed";
  C.Y_qst_limit = Y_qst_limit_kN(L.radius);
  const bool y_assessed = C.zone && C.zone->Y_qst, q_assessed = C.zone && C.zone->Q_qst;
  const bool y_ok = !y_assessed || C.Y_qst_max_kN <= C.Y_qst_limit, q_ok = !q_assessed || C.Q_qst_max_kN <= C.Q_qst_limit;
  // The run's criteria, less (sum Y)_2m where the zone does not assess it (zone 4).
  const bool run_ok = C.zone && !C.zone->sumY_2m ? C.run.passed_without_sumY_2m : C.run.passed;
  C.passed = run_ok && y_ok && q_ok;
  auto used = [](double v, double limit) { return " (" + percent_of_limit(v, limit) + ")"; };
  auto quasi = [&](const char* name, double v, double limit, bool assessed, bool ok, const std::string& wheel) {
    return std::string(name) + " " + kn(v) + " kN at wheel " + wheel +
           (assessed ? std::string(ok ? " <= " : " > ") + kn(limit) + " kN" + used(v, limit) : std::string(" (not assessed here)"));
  };
  C.verdict = std::string("EN 14363 in the curve") + (C.zone ? ", zone " + std::to_string(C.zone->zone) : std::string()) + ": " +
              (C.passed ? "passed" : "failed") + " (" + quasi("Y_qst", C.Y_qst_max_kN, C.Y_qst_limit, y_assessed, y_ok, C.Y_qst_wheel) + ", " +
              quasi("Q_qst", C.Q_qst_max_kN, C.Q_qst_limit, q_assessed, q_ok, C.Q_qst_wheel) + "; the whole run: " +
              (run_ok ? "passed " : "failed ") + C.run.criteria + (C.zone && !C.zone->sumY_2m ? ", (sum Y)_2m not assessed in this zone" : "") + ")";
  if (!C.zone) C.verdict += "; " + C.zone_note;
  return C;
}

}  // namespace uicfit::wagon
