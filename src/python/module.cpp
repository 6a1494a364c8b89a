// The Python module `uicfit` (pybind11): recordings, fits, the rig and the wagon from Python,
// with the CLI's options and the fit JSON's fields. Errors arrive as uicfit.Error (a RuntimeError)
// with the CLI's message; fits, simulations and runs release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include <string>
#include <vector>

#include "common/error.hpp"
#include "contact/profile_files.hpp"
#include "design/expected_link.hpp"
#include "fit/fit.hpp"
#include "friction/element.hpp"
#include "fit/result_json.hpp"
#include "fit/solver_log.hpp"
#include "friction/rig.hpp"
#include "fit/tests_in_record.hpp"
#include "registry/registry.hpp"
#include "io/measurement.hpp"
#include "report/running_report.hpp"
#include "wagon/curving.hpp"
#include "wagon/running.hpp"

namespace py = pybind11;
using namespace uicfit;

namespace {

// A numpy array over a vector's own storage: the vector moves into a capsule that the array
// keeps alive, so the samples are not copied on the way out.
py::array_t<double> array(std::vector<double>&& v) {
  auto* owner = new std::vector<double>(std::move(v));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(owner->size())}, {static_cast<py::ssize_t>(sizeof(double))}, owner->data(),
                             free_when_done);
}

// Input arrays: a view when the array is already contiguous float64 (forcecast copies only when
// it is not).
using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
std::vector<double> to_vector(const InArray& a) {
  if (a.ndim() != 1) throw Error("expected a 1-D array");
  return std::vector<double>(a.data(), a.data() + a.size());
}

// A JSON value as Python objects, through Python's own json module: the same fields and the same
// numbers (shortest round-trip decimals) as the CLI's files.
py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

py::dict measurement_dict(Measurement m) {
  py::dict d;
  d["name"] = m.name, d["kind"] = to_string(m.kind), d["direction"] = to_string(m.direction), d["mass"] = m.mass > 0 ? py::object(py::float_(m.mass)) : py::none();
  d["vertical_load"] = m.vertical_load ? py::cast(*m.vertical_load) : py::none();
  d["t"] = array(std::move(m.t)), d["x"] = array(std::move(m.x)), d["force"] = array(std::move(m.force)), d["sample_rate"] = m.sample_rate;
  d["warnings"] = m.warnings;
  d["format"] = m.format_notes;
  return d;
}

fit::FitOptions fit_options(const std::string& zero_shift, bool drift, const std::string& loss, const std::vector<std::string>& fix,
                            const std::vector<std::string>& bound, const std::vector<std::string>& start, int threads, int starts,
                            int max_iterations, const std::string& intervals, const std::string& element) {
  fit::FitOptions o;
  o.zero_shift = fit::parse_zero_shift(zero_shift);
  o.fit_drift = drift;
  fit::validate_loss(loss);
  o.loss = loss;
  for (const auto& s : fix) fit::parse_fix(s, o);
  for (const auto& s : bound) fit::parse_bound(s, o);
  for (const auto& s : start) fit::parse_start(s, o);
  o.threads = threads, o.starts = starts, o.max_iterations = max_iterations;
  if (intervals != "wald" && intervals != "profile") throw Error("intervals: expected wald or profile, got '" + intervals + "'");
  o.profile = intervals == "profile";
  if (element != "auto") Element::parse(element);  // a misspelt element refused before any fit
  o.element = element;
  return o;
}

py::dict trace_dict(RigTrace tr) {
  std::vector<double> phase;
  for (Phase p : tr.phase) phase.push_back(p == Phase::stick ? 0.0 : (p == Phase::slip_pos ? 1.0 : -1.0));
  py::dict d;
  d["t"] = array(std::move(tr.t)), d["x"] = array(std::move(tr.x)), d["v"] = array(std::move(tr.v)), d["F"] = array(std::move(tr.F));
  d["f"] = array(std::move(tr.f)), d["phase"] = array(std::move(phase));
  return d;
}

// A record given as arrays, checked as the readers check a file (lengths, increasing time, mass).
Measurement measurement_from_arrays(const InArray& t, const InArray& x, double mass, const std::string& kind,
                                    const std::string& direction, const std::string& name, const std::optional<InArray>& force) {
  Measurement me;
  me.name = name, me.mass = mass;
  if (kind != "decay" && kind != "forced") throw Error("kind: expected decay or forced, got '" + kind + "'");
  if (direction != "lateral" && direction != "longitudinal")
    throw Error("direction: expected lateral or longitudinal, got '" + direction + "'");
  me.kind = kind == "decay" ? TestKind::decay : TestKind::forced;
  me.direction = direction == "lateral" ? Direction::lateral : Direction::longitudinal;
  me.t = to_vector(t), me.x = to_vector(x);
  if (force) me.force = to_vector(*force);
  if (me.t.size() != me.x.size() || (me.kind == TestKind::forced && me.force.size() != me.t.size()))
    throw Error("t, x (and force) must have the same length");
  if (me.t.size() < kMinSamples) throw Error("expected at least " + std::to_string(kMinSamples) + " samples");
  if (!(mass > 0) && !(me.kind == TestKind::forced && mass == 0))
    throw Error("mass must be > 0 kg (0: not given, allowed for a forced test, whose model has no mass)");
  std::vector<double> dt;
  for (size_t i = 1; i < me.t.size(); ++i) {
    if (!(me.t[i] > me.t[i - 1])) throw Error("t must increase (sample " + std::to_string(i) + ")");
    dt.push_back(me.t[i] - me.t[i - 1]);
  }
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  me.sample_rate = 1.0 / dt[dt.size() / 2];
  return me;
}

// uicfit.Error (a RuntimeError) is the base of every uicfit failure; uicfit.InputError (also a
// ValueError) is bad input with its place as attributes file, line, column (1-based numbers)
// and key (the key path, column header, dataset or option by name; None where unknown);
// uicfit.NumericalError a solver or optimiser failure.
void bind_errors(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::object input_error = [&] {
    py::object t = py::module_::import("builtins").attr("type")(
        "InputError", py::make_tuple(error, py::module_::import("builtins").attr("ValueError")), py::dict());
    t.attr("__module__") = "uicfit";
    m.attr("InputError") = t;
    return t;
  }();
  static py::exception<NumericalError> numerical_error(m, "NumericalError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const NumericalError& e) {
      numerical_error(e.what());
    } catch (const Error& e) {
      if (!e.where()) {
        error(e.what());
        return;
      }
      const Location& w = *e.where();
      py::object inst = input_error(e.what());
      inst.attr("file") = w.file;
      inst.attr("line") = w.line ? py::cast(*w.line) : py::none();
      inst.attr("column") = w.column ? py::cast(*w.column) : py::none();
      inst.attr("key") = w.name ? py::cast(*w.name) : py::none();
      PyErr_SetObject(input_error.ptr(), inst.ptr());
    }
  });
}

// Recordings and profiles as the readers see them; the numerical libraries' verbosity.
void bind_io(py::module_& m) {
  m.def("set_verbosity", &fit::set_verbosity, py::arg("level"),
        "What the numerical libraries may print on stderr: 0 nothing (default; their messages that matter come as "
        "uicfit's own, in results and exceptions), 1 their warnings and errors, 2 also their informational lines.");
  fit::prepare_solver_logging();  // before any fit: no "Logging before InitGoogleLogging()" line

  m.def("read_measurement", [](const std::string& path) { return measurement_dict(read_measurement(path)); }, py::arg("path"),
        "A rig recording (CSV or its TOML sidecar): name, kind, direction, mass [kg], t [s], x [m], force [N] as numpy arrays.");

  // The registry (issue 47): the same queries and rows as `uicfit registry ... --json`.
  py::class_<registry::Registry>(m, "Registry",
                                 "A registry of fits (an SQLite file made by 'uicfit registry init'): list, show, trend, current, "
                                 "check and add, each returning the rows the CLI's --json prints.")
      .def(py::init([](const std::string& path) { return registry::Registry::open(path); }), py::arg("path"))
      .def(
          "list",
          [](const registry::Registry& R, std::optional<std::string> wagon, std::optional<std::string> position, std::optional<std::string> direction,
             std::optional<std::string> date_from, std::optional<std::string> date_to, std::optional<std::string> status) {
            registry::Filter f{wagon, position, direction, date_from, date_to, status};
            nlohmann::json j = nlohmann::json::array();
            for (const auto& r : R.list(f)) j.push_back(registry::to_json(r));
            return to_python(j);
          },
          py::arg("wagon") = py::none(), py::arg("position") = py::none(), py::arg("direction") = py::none(), py::arg("date_from") = py::none(),
          py::arg("date_to") = py::none(), py::arg("status") = py::none(), "Fits by wagon, position, direction, date range (YYYY-MM-DD) and status.")
      .def("show", [](const registry::Registry& R, long id) { return to_python(registry::to_json(R.show(id))); }, py::arg("id"))
      .def("stored_json", [](const registry::Registry& R, long id) { return to_python(R.stored_json(id)); }, py::arg("id"),
           "The fit's JSON as it was added (checked against its SHA-256).")
      .def(
          "trend",
          [](const registry::Registry& R, const std::string& wagon, const std::string& position, const std::string& direction) {
            nlohmann::json j = nlohmann::json::array();
            for (const auto& r : R.trend(wagon, position, direction)) j.push_back(registry::to_json(r));
            return to_python(j);
          },
          py::arg("wagon"), py::arg("position"), py::arg("direction"))
      .def(
          "current",
          [](const registry::Registry& R, const std::string& wagon) {
            nlohmann::json j = nlohmann::json::array();
            for (const auto& r : R.current(wagon)) j.push_back(registry::to_json(r));
            return to_python(j);
          },
          py::arg("wagon"), "The current fit of each link of the wagon.")
      .def(
          "check",
          [](const registry::Registry& R, std::optional<std::string> limits) {
            nlohmann::json j = nlohmann::json::array();
            for (const auto& f : R.check(registry::read_limits(limits ? std::optional<std::filesystem::path>(*limits) : std::nullopt)))
              j.push_back({{"fit", registry::to_json(f.row)}, {"finding", f.what}});
            return to_python(j);
          },
          py::arg("limits") = py::none())
      .def(
          "add",
          [](registry::Registry& R, const std::string& fit, const std::string& wagon, const std::string& position, std::optional<std::string> date,
             std::optional<std::string> rig, std::optional<std::string> note, std::optional<std::string> direction) {
            return R.add({fit, wagon, position, direction, date, rig, note});
          },
          py::arg("fit"), py::arg("wagon"), py::arg("position"), py::arg("date") = py::none(), py::arg("rig") = py::none(),
          py::arg("note") = py::none(), py::arg("direction") = py::none(), "Adds a fit's JSON; returns the new row's id.");

  m.def(
      "find_tests",
      [](const std::string& path) {
        const Measurement m = read_measurement(path);
        py::list out;
        for (const auto& f : fit::find_tests(m)) {
          py::dict d;
          d["name"] = f.window.name, d["start"] = f.window.start, d["end"] = f.window.end;
          if (m.kind == TestKind::decay) d["release"] = f.release;
          out.append(d);
        }
        return out;
      },
      py::arg("path"),
      "The tests in one continuous recording, as `uicfit split --list` finds them: name, start [s], end [s] (and release [s] "
      "of a decay), on the recording's time axis.");

  m.def(
      "read_profile",
      [](const std::string& path, const std::string& role) {
        if (role != "wheel" && role != "rail") throw Error("role: expected wheel or rail, got '" + role + "'");
        std::vector<std::string> notes;
        const auto p = contact::read_profile_file(path, role == "wheel" ? contact::ProfileRole::wheel : contact::ProfileRole::rail, &notes);
        py::dict d;
        d["y_mm"] = array(std::vector<double>(p.ys())), d["z_mm"] = array(std::vector<double>(p.zs()));
        d["notes"] = notes;
        return d;
      },
      py::arg("path"), py::arg("role"),
      "A wheel or rail profile (MiniProf .whl/.ban, SIMPACK .prw/.prr or CSV, the format from the content) in uicfit's convention: "
      "y_mm, z_mm (wheel: flange at +y, z the radius increase, tape circle at 0; rail: uncanted, z down, gauge side at -y) and the "
      "notes of what was found and done.");
}

// Fits of files and of arrays, with the CLI's options.
void bind_fitting(py::module_& m) {
  m.def(
      "fit",
      [](const std::vector<std::string>& paths, bool joint, const std::string& name, const std::string& zero_shift, bool drift,
         const std::string& loss, const std::vector<std::string>& fix, const std::vector<std::string>& bound,
         const std::vector<std::string>& start, int threads, int starts, int max_iterations, const std::string& intervals,
         const std::string& element) {
        const auto o = fit_options(zero_shift, drift, loss, fix, bound, start, threads, starts, max_iterations, intervals, element);
        std::vector<Measurement> ms;
        for (const auto& p : paths)
          for (auto& m : read_tests(p)) ms.push_back(std::move(m));  // a sidecar's [[windows]]: one test each
        std::vector<nlohmann::json> out;
        {
          py::gil_scoped_release nogil;
          if (joint) {
            if (name.empty()) throw Error("joint=True needs name= for the result");
            auto oj = o;
            oj.name = name;
            out.push_back(fit::to_json(fit::fit_tests(ms, oj)));
          } else {
            for (const auto& m1 : ms) out.push_back(fit::to_json(fit::fit_tests({m1}, o)));
          }
        }
        py::list res;
        for (const auto& j : out) res.append(to_python(j));
        return joint ? py::object(res[0]) : py::object(res);
      },
      py::arg("paths"), py::arg("joint") = false, py::arg("name") = "", py::arg("zero_shift") = "fit", py::arg("drift") = true,
      py::arg("loss") = "none", py::arg("fix") = std::vector<std::string>{}, py::arg("bound") = std::vector<std::string>{},
      py::arg("start") = std::vector<std::string>{}, py::arg("threads") = 0, py::arg("starts") = 8, py::arg("max_iterations") = 200,
      py::arg("intervals") = "wald", py::arg("element") = "coulomb",
      "Fit recordings with the CLI's options (fix=['c=0'], bound=['T0=1000:5000'], element='auto', ...); a list of results "
      "with the fit JSON's fields, one per recording, or one result with joint=True.");

  m.def(
      "fit_arrays",
      [](const InArray& t, const InArray& x, double mass, const std::string& kind, const std::string& direction,
         const std::string& name, std::optional<InArray> force, const std::string& zero_shift, bool drift, const std::string& loss,
         const std::vector<std::string>& fix, const std::vector<std::string>& bound, const std::vector<std::string>& start,
         int threads, int starts, int max_iterations, const std::string& intervals, const std::string& element) {
        const Measurement me = measurement_from_arrays(t, x, mass, kind, direction, name, force);
        const auto o = fit_options(zero_shift, drift, loss, fix, bound, start, threads, starts, max_iterations, intervals, element);
        nlohmann::json out;
        {
          py::gil_scoped_release nogil;
          out = fit::to_json(fit::fit_tests({me}, o));
        }
        return to_python(out);
      },
      py::arg("t"), py::arg("x"), py::arg("mass"), py::arg("kind") = "decay", py::arg("direction") = "lateral",
      py::arg("name") = "arrays", py::arg("force") = py::none(), py::arg("zero_shift") = "fit", py::arg("drift") = true,
      py::arg("loss") = "none", py::arg("fix") = std::vector<std::string>{}, py::arg("bound") = std::vector<std::string>{},
      py::arg("start") = std::vector<std::string>{}, py::arg("threads") = 0, py::arg("starts") = 8, py::arg("max_iterations") = 200,
      py::arg("intervals") = "wald", py::arg("element") = "coulomb",
      "Fit a record given as arrays (t [s], x [m], force [N] for forced tests, mass [kg]) with the CLI's options: one "
      "result with the fit JSON's fields (sources empty: there is no file).");
}

// The rig decay, exact or by CVODE.
void bind_rig(py::module_& m) {
  m.def(
      "simulate_rig",
      [](double mass, double k, double k1, double T0, double c, double x0, double duration, double rate, const std::string& solver) {
        if (solver != "exact" && solver != "cvode") throw Error("solver: expected exact or cvode, got '" + solver + "'");
        RigTrace tr;
        {
          py::gil_scoped_release nogil;
          const auto su = pulled_out_setup(mass, LinkParams<double>{k, k1, T0, c}, x0);
          const auto times = uniform_times(duration, rate);
          if (solver == "exact") tr = simulate_decay_exact(su, times);
          else {
            solve::CvodeOptions co;
            co.rtol = 1e-10;
            co.atol = 1e-12 * std::max(std::abs(x0), 1e-3);
            tr = simulate_decay_cvode(su, times, co);
          }
        }
        return trace_dict(std::move(tr));
      },
      py::arg("mass"), py::arg("k"), py::arg("k1"), py::arg("T0"), py::arg("c"), py::arg("x0"), py::arg("duration"),
      py::arg("rate"), py::arg("solver") = "exact",
      "A rig decay (kg, N/m, N/m, N, N s/m, m, s, Hz): t, x, v, F, f, phase (0 stick, +/-1 slip) as numpy arrays.");

}

// The wagon at speed and its critical speed, with the CLI's defaults.
void bind_running(py::module_& m) {
  m.def(
      "wagon_run",
      [](const std::string& params, double speed_kmh, double duration, double y0_mm, double radius_m, double cant_mm,
         std::optional<double> transition_m, double curve_length_m, const std::string& irregularity, int seed, const std::string& quality,
         bool summary, double settle_s) -> py::object {
        if (irregularity != "none" && irregularity != "random") throw Error("wagon_run: irregularity '" + irregularity + "': expected none | random");
        if (quality != "low" && quality != "high") throw Error("wagon_run: quality '" + quality + "': expected low | high");
        if (transition_m && radius_m == 0) throw Error("wagon_run: transition_m needs radius_m (a curve with transitions)");
        const auto P = wagon::Parameters::read(params);
        wagon::WagonTrace tr;
        std::optional<wagon::RunSummary> S;
        std::optional<wagon::CurveSummary> C;
        {
          py::gil_scoped_release nogil;
          const wagon::FreightWagon w(P);
          auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
          rs.speed = wagon::SpeedProfile::constant(speed_kmh / 3.6);
          rs.duration = duration;
          rs.y0 = {y0_mm * 1e-3, 0.0};
          wagon::CurveLayout L;
          if (transition_m) {  // as 'uicfit wagon curve'
            L.radius = radius_m, L.cant = cant_mm * 1e-3, L.transition = *transition_m, L.length = curve_length_m;
            rs = wagon::curve_run(rs, L, speed_kmh / 3.6, settle_s);
          } else if (radius_m != 0) {  // as 'uicfit wagon run --track curve': the constant curve from the start
            rs.track.design = wagon::Alignment(1.0 / radius_m, wagon::cant_angle(radius_m, cant_mm * 1e-3));
          }
          if (irregularity == "random") rs.track.set_random(seed, quality == "high" ? wagon::TrackQuality::high : wagon::TrackQuality::low);
          // The lengths the CLI prepares (the random track's samples depend on it): 'wagon curve' from
          // the run's start, 'wagon run' from zero.
          rs.track.prepare((transition_m ? rs.s_start : 0.0) + speed_kmh / 3.6 * rs.duration + 100.0);
          tr = w.run(rs);
          if (summary) {
            if (transition_m) C = wagon::summarise_curve(tr, w, L, rs.track.design, settle_s);
            else S = wagon::summarise(tr, wagon::static_axle_load(w), 3e-4, settle_s);
          }
        }
        py::dict d;
        for (const auto& c : tr.columns) d[py::str(c)] = array(tr.series(c));  // series() builds a new vector: moved out
        if (!summary) return std::move(d);
        py::dict out;
        out["trace"] = d;
        out["summary"] = to_python(report::run_summary_json(C ? C->run : *S));
        if (C) {
          py::dict c;
          c["zone"] = C->zone ? py::object(py::int_(C->zone->zone)) : py::object(py::none());
          c["zone_note"] = C->zone_note, c["Y_qst_kN"] = C->Y_qst_kN, c["Q_qst_kN"] = C->Q_qst_kN, c["sumY_qst_kN"] = C->sumY_qst_kN;
          c["cant_deficiency_mm"] = C->cant_deficiency_mm, c["passed"] = C->passed, c["verdict"] = C->verdict;
          out["curve"] = c;
        }
        return std::move(out);
      },
      py::arg("params"), py::arg("speed_kmh"), py::arg("duration") = 30.0, py::arg("y0_mm") = 0.0, py::arg("radius_m") = 0.0,
      py::arg("cant_mm") = 0.0, py::arg("transition_m") = py::none(), py::arg("curve_length_m") = 150.0, py::arg("irregularity") = "none",
      py::arg("seed") = 1, py::arg("quality") = "low", py::arg("summary") = false, py::arg("settle_s") = wagon::kSettleTime,
      "The wagon at constant speed (km/h, s, mm; SI in the trace): on tangent track, a constant curve (radius_m, cant_mm, as `wagon run "
      "--track curve`) or a curve with transitions (transition_m, curve_length_m, as `wagon curve`: its own duration), with the ORE "
      "B176 random irregularities (irregularity='random', seed, quality). Returns the trace's columns as numpy arrays, or with "
      "summary=True {'trace', 'summary' (the EN 14363 assessment), 'curve' (the quasi-static values, for a curve with transitions)}.");

  const wagon::CriticalSpeedSettings cs;  // the defaults of 'wagon critical-speed', declared once
  m.def(
      "critical_speed",
      [](const std::string& params, double from_kmh, double to_kmh, double step_kmh, double decel_kmh_s, double settle_s,
         double step_duration_s, double step_max_s, double disturbance_mm, double small_disturbance_mm, double threshold_mm, int threads) {
        const auto P = wagon::Parameters::read(params);
        wagon::CriticalSpeedResult R;
        {
          py::gil_scoped_release nogil;
          const wagon::FreightWagon w(P);
          const auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), threads));
          wagon::CriticalSpeedSettings c;
          c.from_kmh = from_kmh, c.to_kmh = to_kmh, c.step_kmh = step_kmh, c.decel_kmh_s = decel_kmh_s, c.settle_s = settle_s;
          c.step_duration_s = step_duration_s, c.step_max_s = step_max_s, c.disturbance = disturbance_mm * 1e-3, c.small_disturbance = small_disturbance_mm * 1e-3;
          c.threshold = threshold_mm * 1e-3, c.threads = threads;
          R = wagon::critical_speed(w, rs, c);
        }
        std::vector<double> t, v, a;
        for (const auto& q : R.ramp) t.push_back(q.t), v.push_back(q.speed_kmh), a.push_back(q.amplitude_mm);
        py::dict ramp;
        ramp["t_s"] = array(std::move(t)), ramp["speed_kmh"] = array(std::move(v)), ramp["amplitude_mm"] = array(std::move(a));
        py::dict d = to_python(report::critical_speed_json(R));
        d["ramp"] = ramp;
        return d;
      },
      py::arg("params"), py::arg("from_kmh") = cs.from_kmh, py::arg("to_kmh") = cs.to_kmh, py::arg("step_kmh") = cs.step_kmh,
      py::arg("decel_kmh_s") = cs.decel_kmh_s, py::arg("settle_s") = cs.settle_s, py::arg("step_duration_s") = cs.step_duration_s,
      py::arg("step_max_s") = cs.step_max_s, py::arg("disturbance_mm") = cs.disturbance * 1e3, py::arg("small_disturbance_mm") = cs.small_disturbance * 1e3,
      py::arg("threshold_mm") = cs.threshold * 1e3, py::arg("threads") = 2,
      "The critical speed on ideal tangent track as `uicfit wagon critical-speed` finds it (same defaults): the speed ramp "
      "(arrays), the speed steps (list), the bracket [km/h] and the verdict.");

}

// A wagon parameter set held to its own laws, as `uicfit params check` holds it.
void bind_params(py::module_& m) {
  m.def(
      "check_parameters",
      [](const std::string& params) { return to_python(report::consistency_json(wagon::check_consistency(wagon::Parameters::read(params)))); },
      py::arg("params"),
      "The set against its own laws at its static box load (the links' pendulum and Coulomb laws, damping ratios, inertias, masses): "
      "box_load_N, total_mass_kg, warnings and the findings, as `uicfit params check --json`.");
}

// uicfit design: the same request and JSON as the CLI's --json.
void bind_design(py::module_& m) {
  m.def(
      "design",
      [](const std::string& link, const std::vector<std::string>& decays, const std::vector<std::string>& forced, const std::string& target,
         const std::string& element, const std::string& direction, double mass, double noise_mm, double force_noise, double rate, double hold,
         int max_tests, const std::vector<double>& loop_amplitudes_mm, bool drift) {
        design::Request r;
        r.link = link, r.decays = decays, r.forced = forced, r.target = target, r.element = element, r.direction = direction;
        r.mass = mass, r.noise_mm = noise_mm, r.force_noise = force_noise, r.rate = rate, r.hold = hold, r.max_tests = max_tests;
        r.loop_amplitudes_mm = loop_amplitudes_mm, r.fit_drift = drift;
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = design::design_json(design::run_request(r));
        }
        return to_python(j);
      },
      py::arg("link"), py::arg("decays") = std::vector<std::string>{}, py::arg("forced") = std::vector<std::string>{}, py::arg("target") = "",
      py::arg("element") = "coulomb", py::arg("direction") = "lateral", py::arg("mass") = 0.0, py::arg("noise_mm") = 0.0, py::arg("force_noise") = 0.0,
      py::arg("rate") = 200.0, py::arg("hold") = 0.5, py::arg("max_tests") = 4, py::arg("loop_amplitudes") = std::vector<double>{1, 2, 5, 10, 20},
      py::arg("drift") = true,
      "Plan a rig test (uicfit design): link as values 'k=...,k1=...' (SI), a fit's JSON or a parameter set; decays as 'X0_MM@RECORD_S', "
      "forced as 'A_MM@F_HZ@CYCLES'; target 'T0=1%,k1=5%'; mass kg, noise_mm mm (the CLI's units, as its candidate strings), force_noise N (0: from the fit), rate Hz, hold s. Returns the "
      "same dict as `uicfit design --json` (candidates, together, plan with std_error per parameter).");
}

// A parameter set's wheel-rail contact table.
void bind_contact(py::module_& m) {
  m.def(
      "contact_table",
      [](const std::string& params, const std::string& wheel_profile, const std::string& rail_profile) {
        const auto P = wagon::Parameters::read(params);
        std::shared_ptr<const contact::ContactTable> T;
        {
          py::gil_scoped_release nogil;
          T = wagon::contact_table_for(P.values(), {wheel_profile, rail_profile}, contact::contact_cache_dir(), 2);
        }
        const size_t n = T->rows().size();
        auto col = [&](size_t c) {
          std::vector<double> v(n);
          for (size_t i = 0; i < n; ++i) v[i] = T->rows()[i][c];
          return array(std::move(v));
        };
        std::vector<double> y(n);
        for (size_t i = 0; i < n; ++i) y[i] = -T->y_max() + T->step() * static_cast<double>(i);
        py::dict d;
        d["y"] = array(std::move(y)), d["roll"] = col(0), d["z"] = col(1);
        static const char* fields[] = {"yc", "r", "delta", "a1", "b1", "C11", "C22", "C23", "C33", "share"};
        size_t c = 2;
        for (const char* wheel : {"right", "left"})
          for (int p = 1; p <= 2; ++p)
            for (const char* f : fields) d[py::str(std::string(wheel) + "_p" + std::to_string(p) + "_" + f)] = col(c++);
        return d;
      },
      py::arg("params"), py::arg("wheel_profile") = "", py::arg("rail_profile") = "",
      "The parameter set's contact table (geometry frame, y to the right, SI): y, roll, z, and per wheel and point the position, "
      "radius, contact angle, Hertz semi-axes at 1 N, Kalker's coefficients and the load share. wheel_profile / rail_profile: "
      "a MiniProf, SIMPACK or CSV profile file instead of the built-in S1002 / UIC60.");
}

}  // namespace

PYBIND11_MODULE(_uicfit, m) {
  m.doc() = "uicfit: UIC double-link suspension identification and the Hbbills 311 wagon simulator (SI units)";
  bind_errors(m);
  bind_io(m);
  bind_fitting(m);
  bind_rig(m);
  bind_running(m);
  bind_contact(m);
  bind_params(m);
  bind_design(m);
}
