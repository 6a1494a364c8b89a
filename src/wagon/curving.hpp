#pragma once
// Curving: the wagon through a curve with transitions (tangent, clothoid with a linear cant ramp,
// full curve, the same out, tangent), its quasi-static values over the full curve and the
// curving test zones of EN 14363 for freight wagons.
//
// Cant deficiency and the unbalanced lateral acceleration in the full curve (2b0 = 1.5 m):
//   I = 2b0 V^2 / (g R) - h,   a_q = V^2 / R - g h / 2b0 = g I / 2b0
// so that the speed for a given cant deficiency is V = sqrt(g R (h + I) / 2b0). In the steady
// curve the rails carry the whole wagon's unbalanced force: sum over both wheelsets of
// (sum Y)_qst = -(M + 2 m_w) a_q (sum Y as the wheelsets' force on the track, +y to the left).
//
// Quasi-static values (EN 14363, as tabulated on the GENSYS course page): low-pass 20 Hz and the
// 50 % value (median) over the section; the section here is where both wheelsets run on the
// full curve.
#include <array>
#include <string>
#include <vector>

#include "wagon/running.hpp"

namespace uicfit::wagon {

inline constexpr double kRailSpacing = 1.5;  // m, 2 b0: cant and cant deficiency are heights over it

double cant_deficiency(double V, double R, double cant_height);      // m, for V (m/s), R (m), cant h (m)
double speed_for_cant_deficiency(double R, double cant_height, double I);  // m/s
// rad, the cant angle of cant height h (m) on a curve of radius R: it raises the outer rail, the
// right one on a left curve (R > 0, positive angle).
double cant_angle(double R, double cant_height);

struct CurveLayout {
  double radius = 0;       // m, positive curving left
  double cant = 0;         // m, cant height h (over 1.5 m), raising the outer rail
  double transition = 60;  // m, each transition (clothoid and cant ramp)
  double length = 150;     // m, the full curve
  double lead = -1;        // m, tangent before the entry transition; < 0: what the settling time needs
  double tail = 20;        // m, tangent after the exit transition
};

// The run through the layout at constant speed V (m/s): its alignment, start and duration. The
// tangent before the curve is at least what the body runs in settle_s plus 10 m, so that the
// start-up transient has died before the entry transition.
RunSettings curve_run(const RunSettings& base, const CurveLayout& L, double V, double settle_s = kSettleTime);

// One of EN 14363's curving test zones (freight wagons), decided by the radius and the cant
// deficiency together: a run in a zone's radii below its cant-deficiency condition is not a test
// of that zone. The source status is stated with it: the values are the project's reading of
// EN 14363 / UIC 518 and could not be checked against the standard's text here (docs/running.md).
inline constexpr double kAdmissibleCantDeficiency = 0.130;  // m, freight wagons (zone 2's "up to 130 mm")
struct TestZone {
  int zone;
  std::string name;
  double R_min, R_max;          // m, the zone's radii (R_max infinite for the open end)
  double I_min;                 // m, the least cant deficiency of the zone's test condition
  std::string cant_deficiency;  // the test condition, in words
  std::string assessed;         // what is assessed there
  bool Y_qst, Q_qst, sumY_2m;   // which quasi-static and track-shift limits the zone's verdict holds
};
const std::vector<TestZone>& curving_zones();
const TestZone* zone_of_radius(double R);       // nullptr below the smallest zone's radius
const TestZone* zone_of(double R, double I);    // the radius's zone when I (m) meets its condition, else nullptr

// The quasi-static limits in curves (kN): Y_qst <= 30 + 10500 / R_m (R_m the zone's mean radius
// in m, here the curve's radius), Q_qst <= 145 kN (static axle loads up to 225 kN).
double Y_qst_limit_kN(double R);
inline constexpr double kQqstLimit_kN = 145.0;

struct CurveSummary {
  RunSummary run;                 // the whole run's EN 14363 assessment after the settling time
  double radius_m = 0, cant_mm = 0, speed_kmh = 0, cant_deficiency_mm = 0, a_q = 0;  // a_q m/s^2
  double section_from_m = 0, section_to_m = 0;  // m, body positions with both wheelsets on the full curve
  // Per wheel (1L 1R 2L 2R, kN) and per wheelset (kN) over the full curve: the 50 % values.
  std::array<double, 4> Y_qst_kN{}, Q_qst_kN{}, YQ_2m{};
  std::array<double, 2> sumY_qst_kN{}, acc_y_qst{};  // acc_y_qst m/s^2, the floor above each wheelset
  double sumY_qst_total_kN = 0, sumY_expected_kN = 0;  // both wheelsets; -(M + 2 m_w) a_q
  double Y_qst_max_kN = 0, Q_qst_max_kN = 0, Y_qst_limit = 0, Q_qst_limit = kQqstLimit_kN;
  std::string Y_qst_wheel, Q_qst_wheel;
  const TestZone* zone = nullptr;  // the zone this run tests (radius and cant deficiency), or none
  std::string zone_note;           // why a run in a zone's radii tests none, "" otherwise
  bool passed = false;
  std::string verdict;
};

// The run through layout L (trace tr from curve_run, on the alignment `design` it made, whose
// full curve gives the section) assessed; the wagon w gives the mass (body and wheelsets) for the
// expected sum Y and the wheelsets' positions.
CurveSummary summarise_curve(const WagonTrace& tr, const FreightWagon& w, const CurveLayout& L, const Alignment& design,
                             double settle_s = kSettleTime, double threshold = 3e-4);

}  // namespace uicfit::wagon
