#pragma once
// Verification at speed as a procedure: a fitted parameter set and its base set through the same
// runs, as EN 14363's simulation of a freight wagon asks (the project's reading of the standard;
// its text could not be checked here, docs/running.md), each run assessed after the settling time:
//   tangent  ideal track from a 6 mm disturbance of the leading wheelset at the admissible speed
//            v_adm (100 km/h loaded, 120 km/h empty) and at the test speed 1.1 v_adm, each
//            continued until its motion settles (at most 120 s);
//   random   the ORE B176 low-level alignment, vertical and cross-level irregularities at v_adm,
//            three 60 s sections (seeds 1, 1001, 2001);
//   curves   one per test zone at its cant-deficiency condition (wagon/curving.hpp): zone 2,
//            R = 600 m at the admissible 130 mm (the cant that gives it at v_adm); zones 3 and 4,
//            R = 500 m and 300 m with 100 mm cant at 100 mm; 60 m transitions, 150 m of full curve;
//   twist    R = 250 m, 150 mm cant reached over 50 m ramps (3 mm/m) at 20 km/h: the largest Y/Q
//            against Nadal's limit, no wheel lift (the wheel unloading dQ/Q0 reported);
// and the critical-speed study. The set is acceptable when every run passes and no finding stands:
// a limit cycle at or below v_adm (on the tangent run at v_adm or on a settled step of the branch
// from above) is a finding that refuses "acceptable" unless the engineer waives it
// (waive_limit_cycle, its reason written into the verdict and the report). Each fitted - base
// difference is judged: beyond kBaseTolerance of the quantity's limit (of the larger value, above a
// per-unit floor, where it has none), and outside the study's
// 5 to 95 % spread when a study is given, it is listed as a difference beyond tolerance (a
// finding that does not by itself refuse the set: the base is a prior, not the truth).
#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wagon/curving.hpp"
#include "wagon/running.hpp"

namespace uicfit::calib {

inline constexpr double kTestSpeedFactor = 1.1;  // -, the stability test speed over v_adm
inline constexpr double kBaseTolerance = 0.10;   // -, a fitted - base difference beyond this share of the limit is judged

// One run of the procedure.
struct RunCase {
  std::string name;  // "tangent at 120 km/h", "random, seed 1001", "curve, zone 3", "twist"
  std::string kind;  // tangent | random | curve | twist
  double speed_kmh = 0;
  wagon::RunSummary run;
  std::optional<wagon::CurveSummary> curve;
  bool passed = false;
  std::string verdict;
};

struct RunningCheck {
  std::filesystem::path params;
  double nominal_kmh = 0, test_kmh = 0;  // v_adm and 1.1 v_adm
  bool loaded = false;
  double nadal_limit = 0;                // -, Y/Q at the table's flange angle and the set's mu
  std::vector<RunCase> cases;            // the procedure's runs, the tangent at v_adm first
  wagon::WagonTrace nominal_trace;       // the tangent run at v_adm (the page's figure)
  wagon::CriticalSpeedResult critical;
  std::vector<std::string> limit_cycles;  // each settled limit cycle at or below v_adm, in words
  const wagon::RunSummary& nominal() const { return cases.front().run; }
  bool runs_pass() const;
};

// One assessed quantity of the comparison table.
struct Compared {
  std::string run, quantity, unit;
  double fitted = 0, limit = 0;
  std::optional<double> base;
  std::optional<std::array<double, 2>> spread;  // the study's 5 and 95 % values of this quantity
  std::optional<bool> base_inside;               // the base value within that spread (both known)
  bool beyond_tolerance = false;  // |fitted - base| > kBaseTolerance x the limit (x the larger value, above a floor, where none), outside any spread
};

struct RunningVerifyResult {
  RunningCheck fitted;
  std::optional<RunningCheck> base;
  std::vector<Compared> compared;
  std::filesystem::path study;  // the uncertainty study's summary.json, if given
  std::vector<std::string> findings;  // limit cycles and differences beyond tolerance, in words
  std::string waiver;                 // the engineer's reason for waiving the limit-cycle finding ("" none)
  bool passed = false;
  std::string verdict;
  double threshold_mm = 0;  // hunting amplitude threshold used
};

struct RunningVerifyOptions {
  std::filesystem::path base;           // empty: from the fitted set's [meta] base, if any
  std::filesystem::path study;          // a study's summary.json of the fitted set's uncertainty (optional)
  std::filesystem::path cache_dir;      // contact-table cache
  wagon::CriticalSpeedSettings critical;
  double nominal_duration_s = 30.0;
  std::string waive_limit_cycle;        // non-empty: the limit-cycle finding waived for this reason
  int threads = 2;
};

// The procedure's runs in words (the page, the help and docs/running.md say the same).
std::string procedure_text();

// The base set named in a regenerated file's [meta] base ("path sha256 ..."), if it exists: as
// written, or relative to the file's folder or the folder above it.
std::optional<std::filesystem::path> base_of(const std::filesystem::path& params);

RunningVerifyResult verify_running(const std::filesystem::path& params, const RunningVerifyOptions& o,
                                   const std::function<void(const std::string&)>& progress = {});

// reports/<dir>/index.html and summary.json (linked from the reports index).
std::filesystem::path write_running_report(const RunningVerifyResult& r, const std::filesystem::path& dir);

}  // namespace uicfit::calib
