#include "calib/verify_running.hpp"

#include "common/format.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "io/param_file.hpp"
#include "io/text_file.hpp"
#include "report/fit_report.hpp"
#include "report/running_report.hpp"

namespace uicfit::calib {

namespace fs = std::filesystem;

std::optional<fs::path> base_of(const fs::path& params) {
  const auto f = io::read_param_file(params, wagon::wagon_schema());
  const auto it = f.meta.find("base");
  if (it == f.meta.end()) return std::nullopt;
  const fs::path path = it->second.substr(0, it->second.find(" sha256 "));
  // regen writes the path as it was given, usually from the project's root: look from here, then
  // from the file's folder and the folder above it (fits/X.toml naming params/Y.toml).
  const fs::path dir = params.parent_path();
  for (const fs::path& p : {path, dir / path, dir.parent_path() / path}) {
    std::error_code ec;
    if (fs::exists(p, ec)) return p.lexically_normal();
  }
  return std::nullopt;
}

namespace {
constexpr double kTangentMax = 120.0;     // s, the tangent runs continue to settling at most this long
constexpr double kRandomDuration = 60.0;  // s, each random section
constexpr int kRandomSeeds[] = {1, 1001, 2001};

// A test zone's curve: its radius, cant and cant deficiency; zone 2's cant is the one that gives the
// admissible cant deficiency at v_adm (never below 0).
struct ZoneCurve {
  int zone;
  double radius, cant, deficiency;  // m, m, m
};
std::vector<ZoneCurve> zone_curves(double v_adm_kmh) {
  const double R2 = 600.0, h2 = std::max(0.0, wagon::cant_deficiency(v_adm_kmh / 3.6, R2, 0.0) - wagon::kAdmissibleCantDeficiency);
  return {{2, R2, h2, wagon::kAdmissibleCantDeficiency}, {3, 500.0, 0.100, 0.100}, {4, 300.0, 0.100, 0.100}};
}
constexpr double kTwistRadius = 250.0, kTwistCant = 0.150, kTwistRamp = 50.0, kTwistSpeed = 20.0;  // m, m, m, km/h

wagon::CurveLayout layout(double R, double cant, double transition = 60.0) {
  wagon::CurveLayout L;
  L.radius = R, L.cant = cant, L.transition = transition, L.length = 150;
  return L;
}

// What the runs of one set's check share: the wagon, its running settings, the options, the static
// axle load, and the contact table's steepest flange angle (found once: Nadal's limit and every
// derailment's verdict read it).
struct Bench {
  const wagon::FreightWagon& w;
  const wagon::RunSettings& rs;
  const RunningVerifyOptions& o;
  double axle, gamma;  // N, rad
  double nadal() const { return wagon::nadal_limit(gamma, w.params().mu_wr); }
};

// A run that derails is a failed case with its verdict, not an error.
bool derailed(RunCase& c, const Bench& b, const wagon::WagonTrace& tr) {
  if (!tr.derailment) return false;
  c.passed = false;
  c.verdict = wagon::derailment_verdict(tr, b.w.params().mu_wr, b.gamma).text;
  return true;
}

// A tangent or random run's case: derailed, or its EN 14363 summary.
void assess(RunCase& c, const Bench& b, const wagon::WagonTrace& tr) {
  if (derailed(c, b, tr)) return;
  c.run = wagon::summarise(tr, b.axle, b.o.critical.threshold);
  c.passed = c.run.passed, c.verdict = c.run.verdict;
}

RunCase tangent_case(const Bench& b, double v, wagon::WagonTrace* trace) {
  RunCase c{"tangent at " + num::with_unit(v, "km/h", 4), "tangent", v, {}, std::nullopt, false, ""};
  wagon::RunSettings r = wagon::at_speed(b.rs, v, b.o.nominal_duration_s, 0.006, 100.0);
  r.stop_at_derailment = true;
  wagon::WagonTrace tr = wagon::run_until_settled(b.w, r, std::max(kTangentMax, b.o.nominal_duration_s));
  assess(c, b, tr);
  if (trace && !tr.derailment) *trace = std::move(tr);
  return c;
}

RunCase random_case(const Bench& b, double v, int seed) {
  RunCase c{"random, seed " + std::to_string(seed), "random", v, {}, std::nullopt, false, ""};
  wagon::RunSettings r = wagon::at_speed(b.rs, v, kRandomDuration, 0.0, 100.0);
  r.track.set_random(static_cast<std::uint64_t>(seed), wagon::TrackQuality::low);  // the ORE B176 low level
  r.track.prepare(r.s_start + v / 3.6 * kRandomDuration + 100.0);
  r.stop_at_derailment = true;
  assess(c, b, b.w.run(r));
  return c;
}

RunCase curve_case(const Bench& b, const std::string& name, const wagon::CurveLayout& L, double V) {
  RunCase c{name, "curve", V * 3.6, {}, std::nullopt, false, ""};
  wagon::RunSettings r = wagon::curve_run(b.rs, L, V);
  r.stop_at_derailment = true;
  const wagon::WagonTrace tr = b.w.run(r);
  if (derailed(c, b, tr)) return c;
  c.curve = wagon::summarise_curve(tr, b.w, L, r.track.design, wagon::kSettleTime, b.o.critical.threshold);
  c.run = c.curve->run;
  c.passed = c.curve->passed, c.verdict = c.curve->verdict;
  return c;
}

// The twist: Y/Q against Nadal's limit on every wheel, and no lift.
RunCase twist_case(const Bench& b) {
  RunCase c = curve_case(b, "twist", layout(kTwistRadius, kTwistCant, kTwistRamp), kTwistSpeed / 3.6);
  c.kind = "twist";
  if (!c.curve) return c;  // derailed
  const auto& S = c.run;
  const double yq = *std::max_element(S.YQ_max.begin(), S.YQ_max.end()), nadal = b.nadal();
  const bool ok = yq <= nadal && S.wheel_lift_s == 0;
  c.passed = ok;
  c.verdict = std::string("twist (R = ") + num::with_unit(kTwistRadius, "m") + ", " + num::with_unit(kTwistCant * 1e3, "mm") + " cant over " +
              num::with_unit(kTwistRamp, "m") + ", " + num::with_unit(kTwistSpeed, "km/h") + "): " + (ok ? "passed" : "failed") + " (largest Y/Q " +
              num::plain(yq, 3) + (yq <= nadal ? " <= " : " > ") + num::plain(nadal, 3) + " Nadal's limit, " +
              wagon::percent_of_limit(yq, nadal) + "; wheel unloading dQ/Q0 " + num::plain(S.dQ_Q, 3) + ", no limit applied; " +
              (S.wheel_lift_s > 0 ? "wheel lift " + num::with_unit(S.wheel_lift_s, "s", 3) + " at " + S.wheel_lift_wheels : std::string("no wheel lift")) +
              ")";
  return c;
}

// Settled limit cycles at or below the admissible speed: the tangent run there, and the steps of
// the branch from above.
std::vector<std::string> limit_cycles(const RunningCheck& c) {
  std::vector<std::string> out;
  const std::string prefix = "limit cycle: ";
  for (const auto& k : c.cases) {
    if (k.kind != "tangent" || k.speed_kmh > c.nominal_kmh + 1e-9 || !k.run.hunting) continue;
    const std::string& d = k.run.diagnostic;
    out.push_back("the tangent run at " + num::with_unit(k.speed_kmh, "km/h", 4) + ": " + (d.rfind(prefix, 0) == 0 ? d.substr(prefix.size()) : d));
  }
  for (const auto& b : c.critical.steps)
    if (b.speed_kmh <= c.nominal_kmh + 1e-9 && b.hunting_from_above && b.settled_from_above)
      out.push_back("the branch from above hunts at " + num::with_unit(b.speed_kmh, "km/h", 4) + " (" + num::with_unit(b.amplitude_from_above_mm, "mm", 3) +
                    " at " + num::with_unit(b.frequency_hz, "Hz", 3) + ", settled)");
  return out;
}

RunningCheck check(const fs::path& params, const RunningVerifyOptions& o, const std::function<void(const std::string&)>& say) {
  const auto P = wagon::Parameters::read(params);
  const wagon::FreightWagon w(P);
  const double axle = wagon::static_axle_load(w);
  RunningCheck c;
  c.params = params;
  c.loaded = P.values().freight_mass > 0;
  c.nominal_kmh = c.loaded ? 100.0 : 120.0;
  c.test_kmh = kTestSpeedFactor * c.nominal_kmh;
  const wagon::RunSettings rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, o.cache_dir, o.threads));
  const Bench b{w, rs, o, axle, wagon::flange_contact_angle(*rs.table)};
  c.nadal_limit = b.nadal();
  auto tell = [&](const std::string& m) {
    if (say) say(params.string() + ": " + m);
  };
  for (double v : {c.nominal_kmh, c.test_kmh}) {
    tell("tangent track at " + num::with_unit(v, "km/h", 4) + " from a 6 mm disturbance, until settled (at most " + num::with_unit(kTangentMax, "s") + ") ...");
    c.cases.push_back(tangent_case(b, v, c.cases.empty() ? &c.nominal_trace : nullptr));
  }
  for (int seed : kRandomSeeds) {
    tell("random track (ORE B176 low level, seed " + std::to_string(seed) + ") for " + num::with_unit(kRandomDuration, "s") + " ...");
    c.cases.push_back(random_case(b, c.nominal_kmh, seed));
  }
  for (const auto& z : zone_curves(c.nominal_kmh)) {
    const double V = wagon::speed_for_cant_deficiency(z.radius, z.cant, z.deficiency);
    tell("curve, zone " + std::to_string(z.zone) + ": R = " + num::with_unit(z.radius, "m") + ", cant " + num::with_unit(z.cant * 1e3, "mm", 3) +
         " at " + num::with_unit(V * 3.6, "km/h", 4) + " ...");
    c.cases.push_back(curve_case(b, "curve, zone " + std::to_string(z.zone), layout(z.radius, z.cant), V));
  }
  tell("twist ...");
  c.cases.push_back(twist_case(b));
  tell("critical speed ...");
  c.critical = wagon::critical_speed(w, rs, o.critical, [&](const std::string& m) {
    if (say) say("  " + m);
  });
  c.limit_cycles = limit_cycles(c);
  return c;
}

std::string bracket(const RunningCheck& c) {
  if (!c.critical.bracket_kmh) return c.critical.verdict;
  return "the hunting branch ends between " + num::plain((*c.critical.bracket_kmh)[0]) + " and " +
         num::with_unit((*c.critical.bracket_kmh)[1], "km/h");
}

// The rows of the comparison for one case: (quantity, unit, value, limit, the study output that
// spreads the same quantity).
struct RowSpec {
  std::string quantity, unit;
  std::function<double(const RunCase&)> value, limit;  // limit 0: no limit applied
  std::string study_output;                            // "" when no study output matches
};

// nominal_tangent: the tangent run at v_adm, whose quantities a study's nominal run spreads.
std::vector<RowSpec> row_specs(const RunCase& k, double nadal, bool nominal_tangent) {
  auto none = [](const RunCase&) { return 0.0; };
  std::vector<RowSpec> r;
  auto nadal_row = [&] {
    r.push_back({"Y/Q, largest wheel (Nadal)", "-", [](const RunCase& c) { return *std::max_element(c.run.YQ_max.begin(), c.run.YQ_max.end()); },
                 [nadal](const RunCase&) { return nadal; }, ""});
  };
  if (k.kind == "tangent" || k.kind == "random") {
    r.push_back({"sum Y band-passed, 100 m RMS max", "kN", [](const RunCase& c) { return c.run.sumY_rms_max_kN; },
                 [](const RunCase& c) { return c.run.sumY_rms_limit_kN; }, nominal_tangent ? "nominal_sumY_rms_kN" : ""});
    r.push_back({"(sum Y)_2m", "kN", [](const RunCase& c) { return c.run.sumY_2m_kN; }, [](const RunCase& c) { return c.run.sumY_2m_limit_kN; },
                 nominal_tangent ? "nominal_sumY_2m_kN" : ""});
    r.push_back({"(Y/Q)_2m, largest wheel", "-", [](const RunCase& c) { return c.run.YQ_2m_max; }, [](const RunCase&) { return wagon::kYQLimit; },
                 nominal_tangent ? "nominal_YQ_2m" : ""});
    nadal_row();
    r.push_back({"wheel unloading dQ/Q0", "-", [](const RunCase& c) { return c.run.dQ_Q; }, none, ""});
    r.push_back({"carbody lateral acceleration, 0.4 to 10 Hz, max", "m/s^2",
                 [](const RunCase& c) { return std::max(c.run.acc_y_max[0], c.run.acc_y_max[1]); }, none, ""});
    r.push_back({"carbody vertical acceleration, 0.4 to 10 Hz, max", "m/s^2",
                 [](const RunCase& c) { return std::max(c.run.acc_z_max[0], c.run.acc_z_max[1]); }, none, ""});
  } else if (k.kind == "curve") {
    const wagon::TestZone* z = k.curve ? k.curve->zone : nullptr;
    r.push_back({"Y_qst, largest wheel", "kN", [](const RunCase& c) { return c.curve ? c.curve->Y_qst_max_kN : std::nan(""); },
                 [z](const RunCase& c) { return z && z->Y_qst && c.curve ? c.curve->Y_qst_limit : 0.0; }, ""});
    r.push_back({"Q_qst, largest wheel", "kN", [](const RunCase& c) { return c.curve ? c.curve->Q_qst_max_kN : std::nan(""); },
                 [z](const RunCase& c) { return z && z->Q_qst && c.curve ? c.curve->Q_qst_limit : 0.0; }, ""});
    r.push_back({"(Y/Q)_2m, largest wheel", "-", [](const RunCase& c) { return c.run.YQ_2m_max; }, [](const RunCase&) { return wagon::kYQLimit; }, ""});
    r.push_back({"(sum Y)_2m", "kN", [](const RunCase& c) { return c.run.sumY_2m_kN; },
                 [z](const RunCase& c) { return !z || z->sumY_2m ? c.run.sumY_2m_limit_kN : 0.0; }, ""});
    nadal_row();
  } else {  // twist
    nadal_row();
    r.push_back({"wheel unloading dQ/Q0", "-", [](const RunCase& c) { return c.run.dQ_Q; }, none, ""});
  }
  return r;
}

// The study's 5 and 95 % values of an output, from its summary.json.
std::optional<std::array<double, 2>> study_spread(const nlohmann::json& study, const std::string& output) {
  if (output.empty() || !study.contains("outputs") || !study["outputs"].contains(output)) return std::nullopt;
  const auto& e = study["outputs"][output];
  if (!e["q05"].is_number() || !e["q95"].is_number()) return std::nullopt;
  return std::array<double, 2>{e["q05"].get<double>(), e["q95"].get<double>()};
}

const RunCase* case_named(const RunningCheck& c, const std::string& name) {
  for (const auto& k : c.cases)
    if (k.name == name) return &k;
  return nullptr;
}

// The least difference worth judging where a quantity has no limit, per unit: below it a relative
// difference of two small values is noise (a tenth of a m/s^2, a hundredth of a ratio, half a kN,
// half a speed step).
double judged_floor(const std::string& unit) {
  if (unit == "m/s^2") return 0.1;
  if (unit == "-") return 0.01;
  if (unit == "kN") return 0.5;
  return 5.0;  // km/h
}

// |fitted - base| as a share of what it is judged against: the limit, or the larger value where no
// limit is applied.
double difference_share(const Compared& c) {
  return std::abs(c.fitted - *c.base) / (c.limit > 0 ? c.limit : std::max(std::abs(c.fitted), std::abs(*c.base)));
}

// Judged: beyond kBaseTolerance of the limit (of the larger value where there is no limit, and
// above the unit's floor), and outside the study's spread when there is one.
void judge(Compared& c) {
  if (!c.base || !std::isfinite(c.fitted) || !std::isfinite(*c.base)) return;
  const bool far = difference_share(c) > kBaseTolerance && (c.limit > 0 || std::abs(c.fitted - *c.base) > judged_floor(c.unit));
  c.beyond_tolerance = far && !(c.base_inside && *c.base_inside);
}

std::vector<Compared> compare(const RunningVerifyResult& R, const nlohmann::json& study) {
  std::vector<Compared> out;
  auto add = [&](const std::string& run, const RowSpec& spec, double fitted, double limit, std::optional<double> base) {
    Compared c{run, spec.quantity, spec.unit, fitted, limit, base, study_spread(study, spec.study_output), std::nullopt, false};
    if (c.spread && c.base && std::isfinite(*c.base)) c.base_inside = *c.base >= (*c.spread)[0] && *c.base <= (*c.spread)[1];
    judge(c);
    out.push_back(std::move(c));
  };
  // A derailed case (no summary) keeps its rows, its values unknown ('-') beside the base's.
  for (const auto& k : R.fitted.cases) {
    const RunCase* b = R.base ? case_named(*R.base, k.name) : nullptr;
    for (const auto& spec : row_specs(k, R.fitted.nadal_limit, &k == &R.fitted.cases.front())) {
      std::optional<double> base;
      if (b && b->run.duration_s > 0) base = spec.value(*b);
      add(k.name, spec, k.run.duration_s > 0 ? spec.value(k) : std::nan(""), spec.limit(k), base);
    }
  }
  const RowSpec ramp{"speed ramp: hunting dies out", "km/h", {}, {}, "ramp_critical_kmh"};
  const RowSpec steps{"speed steps: lower end of the bracket", "km/h", {}, {}, "steps_lower_kmh"};
  auto ramp_of = [](const RunningCheck& c) { return c.critical.ramp_critical_kmh ? *c.critical.ramp_critical_kmh : std::nan(""); };
  auto steps_of = [](const RunningCheck& c) { return c.critical.bracket_kmh ? (*c.critical.bracket_kmh)[0] : std::nan(""); };
  add("critical speed", ramp, ramp_of(R.fitted), 0, R.base ? std::optional<double>(ramp_of(*R.base)) : std::nullopt);
  add("critical speed", steps, steps_of(R.fitted), 0, R.base ? std::optional<double>(steps_of(*R.base)) : std::nullopt);
  return out;
}

std::string failed_runs(const RunningCheck& c) {
  std::string f;
  for (const auto& k : c.cases)
    if (!k.passed) f += (f.empty() ? "" : "; ") + k.name + ": " + k.verdict;
  return f;
}

}  // namespace

bool RunningCheck::runs_pass() const {
  return std::all_of(cases.begin(), cases.end(), [](const RunCase& c) { return c.passed; });
}

std::string procedure_text() {
  return "tangent track from a 6 mm disturbance at the admissible speed v_adm (100 km/h loaded, 120 km/h empty) and at 1.1 v_adm, each run "
         "until its motion settles (at most 120 s); the ORE B176 low-level random track at v_adm, three 60 s sections (seeds 1, 1001, "
         "2001); one curve per EN 14363 test zone at its cant-deficiency condition (zone 2: R = 600 m at the admissible 130 mm; zones 3 "
         "and 4: R = 500 m and 300 m, 100 mm cant, at 100 mm), 60 m transitions and 150 m of full curve; a twist (R = 250 m, 150 mm cant "
         "over 50 m ramps, 3 mm/m, at 20 km/h: Y/Q against Nadal's limit, no wheel lift); the critical-speed study. A settled limit "
         "cycle at or below v_adm refuses \"acceptable\" unless waived (--waive-limit-cycle REASON); a fitted - base difference "
         "beyond 10 % of its limit (of the larger value where there is none) and outside the study's spread, given one, is listed as a "
         "finding";
}

RunningVerifyResult verify_running(const fs::path& params, const RunningVerifyOptions& o,
                                   const std::function<void(const std::string&)>& progress) {
  RunningVerifyResult R;
  R.threshold_mm = o.critical.threshold * 1e3;
  R.waiver = o.waive_limit_cycle;
  nlohmann::json study;
  if (!o.study.empty()) {
    try {
      study = nlohmann::json::parse(io::read_text_file(o.study));
    } catch (const nlohmann::json::exception& e) {
      throw Error(Location{o.study.string()}, std::string("verify --running --study: not a study's summary.json (") + e.what() + ")");
    }
    if (!study.contains("outputs")) throw Error(Location{o.study.string()}, "verify --running --study: no 'outputs' (expected a study's summary.json)");
    R.study = o.study;
  }
  R.fitted = check(params, o, progress);
  fs::path base = o.base;
  if (base.empty())
    if (auto b = base_of(params)) base = *b;
  if (!base.empty()) R.base = check(base, o, progress);
  R.compared = compare(R, study);
  for (const auto& l : R.fitted.limit_cycles) R.findings.push_back("limit cycle at or below the admissible speed: " + l);
  std::vector<std::string> differences;
  for (const auto& c : R.compared)
    if (c.beyond_tolerance)
      differences.push_back(c.run + ", " + c.quantity + ": fitted " + num::plain(c.fitted, 4) + " against base " + num::plain(*c.base, 4) + " " + c.unit +
                            " (" + num::plain(100 * difference_share(c), 3) + (c.limit > 0 ? " % of the limit)" : " % of the larger; no limit applied)"));
  for (const auto& d : differences) R.findings.push_back("fitted - base beyond tolerance: " + d);
  const bool cycles = !R.fitted.limit_cycles.empty(), waived = cycles && !R.waiver.empty();
  R.passed = R.fitted.runs_pass() && (!cycles || waived);
  // How near the fitted set comes to a limit: the largest share over the rows with a limit.
  const Compared* nearest = nullptr;
  for (const auto& c : R.compared)
    if (c.limit > 0 && std::isfinite(c.fitted) && (!nearest || c.fitted / c.limit > nearest->fitted / nearest->limit)) nearest = &c;
  std::ostringstream v;
  v << (R.passed ? (waived ? "acceptable with a waived finding" : "acceptable") : "NOT acceptable") << ": "
    << (R.fitted.runs_pass() ? "every run of the procedure holds its EN 14363 limits" : "runs fail (" + failed_runs(R.fitted) + ")");
  if (nearest)
    v << (R.fitted.runs_pass() ? "; the nearest is " : "; the furthest over is ") << nearest->quantity << " in the " << nearest->run << " run at "
      << wagon::percent_of_limit(nearest->fitted, nearest->limit) << " of its limit";
  if (cycles)
    v << (waived ? "; waived by the engineer (" + R.waiver + "): " : "; refused: ") << R.fitted.limit_cycles.size()
      << " settled limit cycle(s) at or below the admissible speed " << num::with_unit(R.fitted.nominal_kmh, "km/h") << " (" << R.fitted.limit_cycles.front()
      << (R.fitted.limit_cycles.size() > 1 ? "; ..." : "") << ")";
  if (!differences.empty()) v << "; " << differences.size() << " fitted - base difference(s) beyond tolerance";
  v << ". Critical speed: " << bracket(R.fitted);
  if (R.base) v << " (base set: " << bracket(*R.base) << ")";
  v << ".";
  R.verdict = v.str();
  return R;
}

namespace {
nlohmann::json summary_of(const RunCase& k) {
  // The run's EN 14363 summary as the Python module gives it, under the case's name and verdict
  // (a curve's or a twist's verdict is the case's own).
  nlohmann::json j = report::run_summary_json(k.run);
  j.update({{"name", k.name}, {"kind", k.kind}, {"speed_kmh", k.speed_kmh}, {"passed", k.passed}, {"verdict", k.verdict}});
  if (k.curve)
    j["curve"] = {{"radius_m", k.curve->radius_m}, {"cant_mm", k.curve->cant_mm}, {"speed_kmh", k.curve->speed_kmh},
                  {"cant_deficiency_mm", k.curve->cant_deficiency_mm}, {"zone", k.curve->zone ? nlohmann::json(k.curve->zone->zone) : nlohmann::json()},
                  {"zone_note", k.curve->zone_note}, {"Y_qst_kN", k.curve->Y_qst_kN}, {"Q_qst_kN", k.curve->Q_qst_kN},
                  {"sumY_qst_kN", k.curve->sumY_qst_kN}};
  return j;
}

nlohmann::json to_json(const RunningCheck& c) {
  const auto& N = c.nominal();
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& k : c.cases) runs.push_back(summary_of(k));
  return {{"params", c.params.string()},
          {"nominal_kmh", c.nominal_kmh},
          {"test_kmh", c.test_kmh},
          {"nadal_limit", c.nadal_limit},
          {"acceptable_runs", c.runs_pass()},
          {"passed_at_nominal", c.cases.front().passed},
          {"sumY_rms_100m_max_kN", N.sumY_rms_max_kN},
          {"sumY_rms_limit_kN", N.sumY_rms_limit_kN},
          {"limit_cycle_at_nominal", N.hunting},
          {"diagnostic_nominal", N.diagnostic},
          {"amplitude_mm", N.amplitude_mm},
          {"frequency_hz", N.frequency_hz},
          {"limit_cycles_at_or_below_nominal", c.limit_cycles},
          {"runs", runs},
          {"bracket_kmh", c.critical.bracket_kmh ? nlohmann::json(*c.critical.bracket_kmh) : nlohmann::json()},
          {"ramp_critical_kmh", c.critical.ramp_critical_kmh ? nlohmann::json(*c.critical.ramp_critical_kmh) : nlohmann::json()},
          {"verdict_critical", c.critical.verdict}};
}

// How the base value stands against the study's spread, in words ("" when either is unknown).
std::string spread_note(const Compared& c) {
  if (!c.base_inside) return "";
  return std::string("the base value lies ") + (*c.base_inside ? "inside" : "outside") + " the fitted set's 5 to 95 % spread";
}

nlohmann::json to_json(const Compared& c) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"run", c.run},
          {"quantity", c.quantity},
          {"unit", c.unit},
          {"fitted", num(c.fitted)},
          {"base", c.base ? num(*c.base) : nlohmann::json()},
          {"difference", c.base ? num(c.fitted - *c.base) : nlohmann::json()},
          {"limit", c.limit > 0 ? nlohmann::json(c.limit) : nlohmann::json()},
          {"share_of_limit", c.limit > 0 ? num(c.fitted / c.limit) : nlohmann::json()},
          {"study_q05_q95", c.spread ? nlohmann::json(*c.spread) : nlohmann::json()},
          {"against_spread", spread_note(c)},
          {"beyond_tolerance", c.beyond_tolerance}};
}

// A number stays on one line; a path or a sentence (longer than a number) may wrap, so that the
// table keeps to the page's width.
std::string cell_html(const std::string& v) {
  return std::string(v.size() > 20 ? "<td class=l>" : "<td>") + report::html_escape(v) + "</td>";
}
std::string spread_cell(const Compared& c) {
  if (!c.spread) return "-";
  const std::string range = num::plain((*c.spread)[0], 4) + " to " + num::plain((*c.spread)[1], 4);
  if (!c.base_inside) return range;
  return range + (*c.base_inside ? " (base inside)" : " (base outside)");
}
std::string row(const char* what, const std::string& a, const std::string& b) {
  return "<tr><td>" + std::string(what) + "</td>" + cell_html(a) + cell_html(b) + "</tr>\n";
}
}  // namespace

fs::path write_running_report(const RunningVerifyResult& r, const fs::path& dir) {
  fs::create_directories(dir);
  const std::string stem = r.fitted.params.stem().string();
  const RunningCheck* b = r.base ? &*r.base : nullptr;
  auto cell = [&](const RunningCheck* c, auto f) { return c ? f(*c) : std::string("-"); };
  auto val = [](double v) { return std::isfinite(v) ? num::plain(v, 4) : std::string("-"); };
  std::ostringstream body;
  body << "<p><a href=\"../index.html\">&larr; index</a></p><h1>Verification at speed: " << report::html_escape(stem) << "</h1>\n"
       << "<p class=" << (r.passed ? "ok" : "bad") << ">" << report::html_escape(r.verdict) << "</p>\n"
       << "<h2>Test conditions</h2>\n<p>Both sets through the same procedure (the project's reading of EN 14363's freight-wagon "
          "simulation; its text could not be checked here): "
       << report::html_escape(procedure_text()) << ". The EN 14363 quantities are taken after the first "
       << num::with_unit(r.fitted.nominal().settle_s, "s") << " of each run; a limit cycle is named from a wheelset amplitude of "
       << num::with_unit(r.threshold_mm, "mm") << ".</p>\n";
  body << "<h2>Findings</h2>\n";
  if (r.findings.empty()) body << "<p>None.</p>\n";
  else {
    body << "<ul>\n";
    for (const auto& f : r.findings) body << "<li>" << report::html_escape(f) << "</li>\n";
    body << "</ul>\n";
  }
  if (!r.waiver.empty()) body << "<p class=bad>Waived by the engineer: " << report::html_escape(r.waiver) << "</p>\n";
  body << "<table id=sets><tr><th class=l></th><th>fitted</th><th>base</th></tr>\n"
       << row("parameter set", r.fitted.params.string(), cell(b, [](const RunningCheck& c) { return c.params.string(); }))
       << row("admissible / test speed [km/h]", val(r.fitted.nominal_kmh) + " / " + val(r.fitted.test_kmh),
              cell(b, [&](const RunningCheck& c) { return val(c.nominal_kmh) + " / " + val(c.test_kmh); }))
       << row("tangent run at v_adm to settling [s]", val(r.fitted.nominal().duration_s), cell(b, [&](const RunningCheck& c) { return val(c.nominal().duration_s); }))
       << row("wheelset amplitude at v_adm, last quarter [mm]", val(r.fitted.nominal().amplitude_mm[0]) + ", " + val(r.fitted.nominal().amplitude_mm[1]),
              cell(b, [&](const RunningCheck& c) { return val(c.nominal().amplitude_mm[0]) + ", " + val(c.nominal().amplitude_mm[1]); }))
       << row("limit cycles at or below v_adm", std::to_string(r.fitted.limit_cycles.size()),
              cell(b, [](const RunningCheck& c) { return std::to_string(c.limit_cycles.size()); }))
       << row("Nadal's limit of Y/Q", val(r.fitted.nadal_limit), cell(b, [&](const RunningCheck& c) { return val(c.nadal_limit); }))
       << row("hunting branch ends (speed steps)", bracket(r.fitted), cell(b, [](const RunningCheck& c) { return bracket(c); }))
       << "</table>\n<h2>Runs</h2>\n<table id=runs><tr><th class=l>run</th><th>speed [km/h]</th><th class=l>fitted</th><th class=l>base</th></tr>\n";
  for (const auto& k : r.fitted.cases) {
    const RunCase* kb = b ? case_named(*b, k.name) : nullptr;
    body << "<tr" << (k.passed ? "" : " class=bad") << "><td class=l>" << report::html_escape(k.name) << "</td><td>" << val(k.speed_kmh)
         << "</td><td class=l>" << report::html_escape(k.verdict) << "</td><td class=l>" << (kb ? report::html_escape(kb->verdict) : "-") << "</td></tr>\n";
  }
  body << "</table>\n<h2>Assessed quantities, fitted beside base</h2>\n<p>Every quantity with its limit, or '-' where no limit is applied "
          "(docs/running.md lists each with its source). A fitted - base difference beyond "
       << num::plain(100 * kBaseTolerance) << " % of the limit (of the larger value, above a floor, where no limit is applied)"
       << (r.study.empty() ? std::string(" is marked; no uncertainty study was given (<code>--study</code>).")
                           : " and outside the study's 5 to 95 % spread (" + report::html_escape(r.study.string()) +
                                 ") is marked; a base value inside the spread is a difference the fit's uncertainty explains.")
       << "</p>\n<table id=compared><tr><th class=l>run</th><th class=l>quantity [unit]</th><th>fitted</th><th>base</th><th>fitted - base</th>"
          "<th>limit</th><th>fitted / limit</th><th>study 5 to 95 %</th></tr>\n";
  for (const auto& c : r.compared) {
    const bool over = c.limit > 0 && c.fitted > c.limit;
    body << "<tr" << (over ? " class=bad" : "") << "><td class=l>" << report::html_escape(c.run) << "</td><td class=l>" << report::html_escape(c.quantity)
         << " [" << report::html_escape(c.unit) << "]</td><td>" << val(c.fitted) << "</td><td>" << (c.base ? val(*c.base) : "-") << "</td><td"
         << (c.beyond_tolerance ? " class=bad title=\"beyond tolerance\"" : "") << ">" << (c.base ? val(c.fitted - *c.base) : "-") << "</td><td>"
         << (c.limit > 0 ? val(c.limit) : "-") << "</td><td>" << (c.limit > 0 && std::isfinite(c.fitted) ? wagon::percent_of_limit(c.fitted, c.limit) : "-")
         << "</td><td" << (c.base_inside ? " title=\"" + report::html_escape(spread_note(c)) + "\"" : "") << ">" << spread_cell(c) << "</td></tr>\n";
  }
  body << "</table>\n";
  report::Panel bif = report::bifurcation_panel();
  bif.series = report::bifurcation_series(r.fitted.critical, "fitted", 0);
  if (b)
    for (auto& s : report::bifurcation_series(b->critical, "base", 3)) bif.series.push_back(std::move(s));
  report::Panel th{"", "time [s]", "wheelset 1 lateral [mm]", "", {}, false, 1.0};
  if (!r.fitted.nominal_trace.rows.empty()) th.series.push_back(report::lateral_series(r.fitted.nominal_trace, 1, "fitted", 0));
  if (b && !b->nominal_trace.rows.empty()) th.series.push_back(report::lateral_series(b->nominal_trace, 1, "base", 3));
  for (auto& [fig, caption] : {std::pair{report::Figure{stem + "-bifurcation", "Bifurcation diagrams", {bif}, 960, 600},
                                         "amplitude of the leading wheelset against speed"},
                               std::pair{report::Figure{stem + "-nominal", "Running at the admissible speed", {th}, 960, 420},
                                         "leading wheelset at the admissible speed after a 6 mm disturbance"}}) {
    const auto f = report::render(fig, dir);
    if (f.ok)
      body << "<figure><img src=\"" << f.svg.filename().string() << "\"><figcaption>" << caption << " (<a href=\""
           << f.png.filename().string() << "\">PNG</a>)</figcaption></figure>\n";
    else body << "<p class=bad>Figure not made: " << report::html_escape(f.error) << "</p>\n";
  }
  io::write_file_atomic(dir / "index.html", report::html_page("uicfit verification at speed: " + stem, body.str()));
  nlohmann::json j = {{"page_title", "Verification at speed: " + stem + (r.passed ? " (acceptable)" : " (NOT acceptable)")},
                      {"passed", r.passed}, {"verdict", r.verdict}, {"procedure", procedure_text()}, {"findings", r.findings},
                      {"waiver", r.waiver}, {"fitted", to_json(r.fitted)}, {"base", b ? to_json(*b) : nlohmann::json()}, {"study", r.study.string()}};
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& c : r.compared) rows.push_back(to_json(c));
  j["compared"] = rows;
  io::write_file_atomic(dir / "summary.json", j.dump(2) + "\n");
  return dir / "index.html";
}

}  // namespace uicfit::calib
