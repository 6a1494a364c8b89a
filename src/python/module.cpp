// The Python module `uicfit` (pybind11): recordings, fits, the rig and the wagon from Python,
// with the CLI's options and the fit JSON's fields. Errors arrive as uicfit.Error (a RuntimeError)
// with the CLI's message; fits, simulations and runs release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "common/error.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "friction/rig.hpp"
#include "io/measurement.hpp"
#include "report/running_report.hpp"
#include "wagon/running.hpp"

namespace py = pybind11;
using namespace uicfit;

namespace {

py::array_t<double> array(const std::vector<double>& v) { return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data()); }

// A JSON value as Python objects, through Python's own json module: the same fields and the same
// numbers (shortest round-trip decimals) as the CLI's files.
py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

py::dict measurement_dict(const Measurement& m) {
  py::dict d;
  d["name"] = m.name, d["kind"] = to_string(m.kind), d["direction"] = to_string(m.direction), d["mass"] = m.mass;
  d["vertical_load"] = m.vertical_load ? py::cast(*m.vertical_load) : py::none();
  d["t"] = array(m.t), d["x"] = array(m.x), d["force"] = array(m.force), d["sample_rate"] = m.sample_rate;
  d["warnings"] = m.warnings;
  return d;
}

fit::FitOptions fit_options(const std::string& zero_shift, bool drift, const std::string& loss, const std::vector<std::string>& fix,
                            const std::vector<std::string>& bound, const std::vector<std::string>& start, int threads, int starts,
                            int max_iterations, const std::string& intervals) {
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
  return o;
}

py::dict trace_dict(const RigTrace& tr) {
  std::vector<double> phase;
  for (Phase p : tr.phase) phase.push_back(p == Phase::stick ? 0.0 : (p == Phase::slip_pos ? 1.0 : -1.0));
  py::dict d;
  d["t"] = array(tr.t), d["x"] = array(tr.x), d["v"] = array(tr.v), d["F"] = array(tr.F), d["f"] = array(tr.f), d["phase"] = array(phase);
  return d;
}

}  // namespace

PYBIND11_MODULE(_uicfit, m) {
  m.doc() = "uicfit: UIC double-link suspension identification and the Hbbills 311 wagon simulator (SI units)";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    }
  });

  m.def("read_measurement", [](const std::string& path) { return measurement_dict(read_measurement(path)); }, py::arg("path"),
        "A rig recording (CSV or its TOML sidecar): name, kind, direction, mass [kg], t [s], x [m], force [N] as numpy arrays.");

  m.def(
      "fit",
      [](const std::vector<std::string>& paths, bool joint, const std::string& name, const std::string& zero_shift, bool drift,
         const std::string& loss, const std::vector<std::string>& fix, const std::vector<std::string>& bound,
         const std::vector<std::string>& start, int threads, int starts, int max_iterations, const std::string& intervals) {
        const auto o = fit_options(zero_shift, drift, loss, fix, bound, start, threads, starts, max_iterations, intervals);
        std::vector<Measurement> ms;
        for (const auto& p : paths) ms.push_back(read_measurement(p));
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
      py::arg("intervals") = "wald",
      "Fit recordings with the CLI's options (fix=['c=0'], bound=['T0=1000:5000'], ...); a list of results with the fit "
      "JSON's fields, one per recording, or one result with joint=True.");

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
        return trace_dict(tr);
      },
      py::arg("mass"), py::arg("k"), py::arg("k1"), py::arg("T0"), py::arg("c"), py::arg("x0"), py::arg("duration"),
      py::arg("rate"), py::arg("solver") = "exact",
      "A rig decay (kg, N/m, N/m, N, N s/m, m, s, Hz): t, x, v, F, f, phase (0 stick, +/-1 slip) as numpy arrays.");

  m.def(
      "wagon_run",
      [](const std::string& params, double speed_kmh, double duration, double y0_mm) {
        const auto P = wagon::Parameters::read(params);
        wagon::WagonTrace tr;
        {
          py::gil_scoped_release nogil;
          const wagon::FreightWagon w(P);
          auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
          rs.speed = wagon::SpeedProfile::constant(speed_kmh / 3.6);
          rs.duration = duration;
          rs.y0 = {y0_mm * 1e-3, 0.0};
          tr = w.run(rs);
        }
        py::dict d;
        for (const auto& c : tr.columns) d[py::str(c)] = array(tr.series(c));
        return d;
      },
      py::arg("params"), py::arg("speed_kmh"), py::arg("duration") = 30.0, py::arg("y0_mm") = 0.0,
      "The wagon at constant speed on ideal tangent track: the trace's columns (as `uicfit wagon run` writes them, SI) as numpy arrays.");

  m.def(
      "critical_speed",
      [](const std::string& params, double from_kmh, double to_kmh, double step_kmh, double decel_kmh_s, double settle_s,
         double step_duration_s, double disturbance_mm, double small_disturbance_mm, double threshold_mm, int threads) {
        const auto P = wagon::Parameters::read(params);
        wagon::CriticalSpeedResult R;
        {
          py::gil_scoped_release nogil;
          const wagon::FreightWagon w(P);
          const auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), threads));
          wagon::CriticalSpeedSettings c;
          c.from_kmh = from_kmh, c.to_kmh = to_kmh, c.step_kmh = step_kmh, c.decel_kmh_s = decel_kmh_s, c.settle_s = settle_s;
          c.step_duration_s = step_duration_s, c.disturbance = disturbance_mm * 1e-3, c.small_disturbance = small_disturbance_mm * 1e-3;
          c.threshold = threshold_mm * 1e-3, c.threads = threads;
          R = wagon::critical_speed(w, rs, c);
        }
        std::vector<double> t, v, a;
        for (const auto& q : R.ramp) t.push_back(q.t), v.push_back(q.speed_kmh), a.push_back(q.amplitude_mm);
        py::dict ramp;
        ramp["t_s"] = array(t), ramp["speed_kmh"] = array(v), ramp["amplitude_mm"] = array(a);
        py::dict d = to_python(report::critical_speed_json(R));
        d["ramp"] = ramp;
        return d;
      },
      py::arg("params"), py::arg("from_kmh") = 160.0, py::arg("to_kmh") = 20.0, py::arg("step_kmh") = 10.0, py::arg("decel_kmh_s") = 1.0,
      py::arg("settle_s") = 10.0, py::arg("step_duration_s") = 15.0, py::arg("disturbance_mm") = 6.0, py::arg("small_disturbance_mm") = 0.5,
      py::arg("threshold_mm") = 0.3, py::arg("threads") = 2,
      "The critical speed on ideal tangent track as `uicfit wagon critical-speed` finds it (same defaults): the speed ramp "
      "(arrays), the speed steps (list), the bracket [km/h] and the verdict.");

  m.def(
      "contact_table",
      [](const std::string& params) {
        const auto P = wagon::Parameters::read(params);
        std::shared_ptr<const contact::ContactTable> T;
        {
          py::gil_scoped_release nogil;
          T = wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2);
        }
        const size_t n = T->rows().size();
        auto col = [&](size_t c) {
          std::vector<double> v(n);
          for (size_t i = 0; i < n; ++i) v[i] = T->rows()[i][c];
          return array(v);
        };
        std::vector<double> y(n);
        for (size_t i = 0; i < n; ++i) y[i] = -T->y_max() + T->step() * static_cast<double>(i);
        py::dict d;
        d["y"] = array(y), d["roll"] = col(0), d["z"] = col(1);
        static const char* fields[] = {"yc", "r", "delta", "a1", "b1", "C11", "C22", "C23", "C33", "share"};
        size_t c = 2;
        for (const char* wheel : {"right", "left"})
          for (int p = 1; p <= 2; ++p)
            for (const char* f : fields) d[py::str(std::string(wheel) + "_p" + std::to_string(p) + "_" + f)] = col(c++);
        return d;
      },
      py::arg("params"),
      "The parameter set's contact table (geometry frame, y to the right, SI): y, roll, z, and per wheel and point the position, "
      "radius, contact angle, Hertz semi-axes at 1 N, Kalker's coefficients and the load share.");
}
