#include "report/running_report.hpp"

namespace uicfit::report {

std::vector<Series> bifurcation_series(const wagon::CriticalSpeedResult& r, const std::string& label, int color) {
  const std::string p = label.empty() ? "" : label + ": ";
  Series ramp{p + "speed ramp", {}, {}, {}, "lines lw 1", color};
  Series above{p + "steps, continued from above", {}, {}, {}, "linespoints pt 7 ps 0.8", color + 1};
  Series small{p + "steps, from a small disturbance", {}, {}, {}, "points pt 6 ps 1.2", color + 2};
  for (const auto& q : r.ramp) ramp.x.push_back(q.speed_kmh), ramp.y.push_back(q.amplitude_mm);
  for (const auto& b : r.steps) {
    above.x.push_back(b.speed_kmh), above.y.push_back(b.amplitude_from_above_mm);
    small.x.push_back(b.speed_kmh), small.y.push_back(b.amplitude_from_small_mm);
  }
  return {ramp, above, small};
}

nlohmann::json critical_speed_json(const wagon::CriticalSpeedResult& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& b : r.steps)
    steps.push_back({{"speed_kmh", b.speed_kmh}, {"amplitude_from_above_mm", b.amplitude_from_above_mm},
                     {"amplitude_from_small_mm", b.amplitude_from_small_mm}, {"frequency_hz", b.frequency_hz},
                     {"sumY_rms_kN", b.sumY_rms_kN}, {"hunting_from_above", b.hunting_from_above},
                     {"hunting_from_small", b.hunting_from_small}, {"settled_from_above", b.settled_from_above},
                     {"settled_from_small", b.settled_from_small}, {"duration_from_above_s", b.duration_from_above_s},
                     {"duration_from_small_s", b.duration_from_small_s}, {"settling_from_above", b.settling_from_above},
                     {"settling_from_small", b.settling_from_small}});
  return {{"ramp_hunting_at_start", r.ramp_hunting_at_start},
          {"ramp_critical_kmh", r.ramp_critical_kmh ? nlohmann::json(*r.ramp_critical_kmh) : nlohmann::json()},
          {"bracket_kmh", r.bracket_kmh ? nlohmann::json(*r.bracket_kmh) : nlohmann::json()},
          {"non_monotone", r.non_monotone},
          {"verdict", r.verdict},
          {"steps", steps}};
}

Panel bifurcation_panel() { return {"", "speed [km/h]", "wheelset 1 lateral amplitude [mm]", "", {}, false, 1.0}; }

Series lateral_series(const wagon::WagonTrace& tr, int w, const std::string& title, int color) {
  Series s{title, tr.series("t"), tr.series("ws_u_" + std::to_string(w)), {}, "lines lw 1", color};
  for (double& v : s.y) v *= 1e3;
  return s;
}

nlohmann::json wheels_json(const wagon::RunSummary& S) {
  nlohmann::json lifts = nlohmann::json::array();
  for (const auto& l : S.lifts)
    lifts.push_back({{"wheel", l.wheel}, {"s_from_m", l.s_from}, {"s_to_m", l.s_to}, {"t_from_s", l.t_from}, {"duration_s", l.duration}});
  return {{"wheels", {"1L", "1R", "2L", "2R"}},
          {"Y_p99.85_kN", S.Y_p9985_kN},
          {"Q_p99.85_kN", S.Q_p9985_kN},
          {"Q_p0.15_kN", S.Q_p015_kN},
          {"YQ_2m", S.YQ_2m},
          {"YQ_2m_max", S.YQ_2m_max},
          {"YQ_2m_wheel", S.YQ_2m_wheel},
          {"YQ_2m_limit", wagon::kYQLimit},
          {"YQ_max", S.YQ_max},
          {"Tgamma_mean_N", S.Tgamma_mean_N},
          {"Tgamma_max_N", S.Tgamma_max_N},
          {"dQ_Q", S.dQ_Q},
          {"wheel_lift_s", S.wheel_lift_s},
          {"wheel_lift_wheels", S.wheel_lift_wheels},
          {"lifts", lifts}};
}

nlohmann::json run_summary_json(const wagon::RunSummary& S) {
  nlohmann::json j = wheels_json(S);
  j.update({{"passed", S.passed},
            {"verdict", S.verdict},
            {"speed_kmh", S.speed_kmh},
            {"duration_s", S.duration_s},
            {"settle_s", S.settle_s},
            {"sumY_2m_kN", S.sumY_2m_kN},
            {"sumY_2m_limit_kN", S.sumY_2m_limit_kN},
            {"sumY_rms_100m_max_kN", S.sumY_rms_max_kN},
            {"sumY_rms_limit_kN", S.sumY_rms_limit_kN},
            {"acc_y_max_m_s2", S.acc_y_max},
            {"acc_z_max_m_s2", S.acc_z_max},
            {"dominant_frequency_hz", S.frequency_hz},
            {"limit_cycle", S.hunting},
            {"diagnostic", S.diagnostic}});
  return j;
}

nlohmann::json consistency_json(const wagon::ConsistencyReport& R) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& f : R.findings)
    rows.push_back({{"check", f.check}, {"value", f.value}, {"expected", f.expected}, {"verdict", f.warning ? "warning" : "ok"}, {"detail", f.detail}});
  return {{"box_load_N", R.box_load_N}, {"total_mass_kg", R.total_mass_kg}, {"warnings", R.warnings()}, {"findings", rows}};
}

}  // namespace uicfit::report
