#pragma once
// Figures of running studies in the house style: the bifurcation diagram (wheelset amplitude
// against speed: the speed ramp and both branches of the speed steps) and time histories; and a
// critical-speed study's results as JSON (the CLI's file, the Python module's dict).
#include <nlohmann/json.hpp>
#include <string>

#include "report/gnuplot.hpp"
#include "wagon/consistency.hpp"
#include "wagon/running.hpp"

namespace uicfit::report {

// The series of one critical-speed study; `label` prefixes the titles, `color` the first colour.
std::vector<Series> bifurcation_series(const wagon::CriticalSpeedResult& r, const std::string& label, int color);
Panel bifurcation_panel();  // axes only: speed [km/h], amplitude [mm]

// steps[], bracket_kmh, ramp_critical_kmh (null where absent), ramp_hunting_at_start, verdict.
nlohmann::json critical_speed_json(const wagon::CriticalSpeedResult& r);

// A run's EN 14363 summary (the Python module's dict; the CLI's summary JSON holds the same values
// under its own keys): the verdict, the limited quantities and their limits, per wheel the forces,
// Y/Q, the wear number and the lifts, the carbody accelerations, the limit-cycle diagnostic.
nlohmann::json run_summary_json(const wagon::RunSummary& S);
// Its per-wheel part (forces, Y/Q, the wear number, unloading, lifts), which the CLI's summary
// shares.
nlohmann::json wheels_json(const wagon::RunSummary& S);

// A parameter set's check against its own laws (wagon/consistency.hpp): box_load_N, total_mass_kg,
// warnings and each finding (check, value, expected, verdict, detail); the CLI's and Python's.
nlohmann::json consistency_json(const wagon::ConsistencyReport& R);

// Lateral displacement of wheelset `w` (1 or 2) relative to the track [mm] against time [s].
Series lateral_series(const wagon::WagonTrace& tr, int w, const std::string& title, int color);

}  // namespace uicfit::report
