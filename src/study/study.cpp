#include "study/study.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <thread>

#include "common/binomial.hpp"
#include "common/constants.hpp"
#include "common/error.hpp"
#include "common/mvn.hpp"
#include "common/param_spec.hpp"
#include "contact/table.hpp"
#include "fit/load_law.hpp"
#include "fit/model_eval.hpp"
#include "fit/result_read.hpp"
#include "friction/element.hpp"
#include "io/text_file.hpp"
#include "io/toml_util.hpp"
#include "wagon/consistency.hpp"
#include "wagon/freight_wagon.hpp"
#include "wagon/parameters.hpp"
#include "wagon/running.hpp"

namespace uicfit::study {
namespace fs = std::filesystem;

namespace {

// "section.key" -> its declaration in the wagon schema, or nullptr.
const ParamSpec* declared(const io::ParamSchema& schema, const std::string& dotted, std::string& section, std::string& key) {
  const auto dot = dotted.rfind('.');
  if (dot == std::string::npos) return nullptr;
  section = dotted.substr(0, dot), key = dotted.substr(dot + 1);
  const io::SectionSpec* sec = schema.section(section);
  return sec ? find_spec(sec->params, key) : nullptr;
}

Input fit_input(const io::TomlDoc& doc, const toml::table& t, const std::string& where, const fs::path& dir) {
  Input in;
  in.kind = Input::fit;
  fs::path p = doc.string(t, where, "fit");
  if (p.is_relative()) p = (dir / p).lexically_normal();
  in.source = p.string();
  const fit::FitResult r = fit::read_fit(p);
  const std::string slot = "suspension." + doc.string_opt(t, where, "slot").value_or(r.direction);
  std::vector<int> idx;
  const Eigen::MatrixXd C = fit::identified_covariance(r, idx);
  const std::vector<ParamSpec> specs = Element::parse(r.element).specs();  // the fit's element's bounds
  if (idx.empty())
    throw Error(doc.where(t.get("fit"), where + ".fit"), "the fit " + p.string() + " has no identified parameter with a standard error");
  for (int j : idx) {
    in.names.push_back(slot + "." + r.params[j].name);
    in.mean.push_back(r.params[j].value);
    const ParamSpec& sp = specs[static_cast<size_t>(j)];
    in.bounds.push_back({sp.min_exclusive ? std::nextafter(sp.min, sp.max) : sp.min, sp.max});
  }
  in.factor = covariance_factor(C);
  return in;
}

Input law_input(const io::TomlDoc& doc, const toml::table& t, const std::string& where, const fs::path& dir) {
  Input in;
  in.kind = Input::law;
  fs::path p = doc.string(t, where, "load_law");
  if (p.is_relative()) p = (dir / p).lexically_normal();
  in.source = p.string();
  const fit::LoadLawResult L = fit::read_load_law(p);
  if (!L.converged) throw Error(doc.where(t.get("load_law"), where + ".load_law"), "the load law " + p.string() + " is not usable: " + L.termination);
  in.slot = "suspension." + L.direction;
  in.N_ref = L.N_ref;
  std::vector<int> free;
  for (int j = 0; j < 4; ++j) {
    free.push_back(j);
    in.names.push_back(in.slot + "." + L.params[j].name + "_ref");
    in.mean.push_back(std::log(L.params[j].ref));
    in.bounds.push_back({-INFINITY, INFINITY});
    in.fixed_exponent[j] = L.params[j].exponent_fixed ? L.params[j].exponent : NAN;
  }
  for (int j = 0; j < 4; ++j)
    if (!L.params[j].exponent_fixed) {
      free.push_back(4 + j);
      in.names.push_back(in.slot + "." + L.params[j].name + "_exponent");
      in.mean.push_back(L.params[j].exponent);
      in.bounds.push_back({-INFINITY, INFINITY});
    }
  in.law_index = free;
  Eigen::MatrixXd C(free.size(), free.size());
  for (size_t a = 0; a < free.size(); ++a)
    for (size_t b = 0; b < free.size(); ++b) C(static_cast<long>(a), static_cast<long>(b)) = L.cov[free[a]][free[b]];
  in.factor = covariance_factor(C);
  return in;
}

// The link of a drawn law at the sample's static box load: p_j = exp(log p_ref + alpha ln(N / N_ref)).
void apply_law(const Input& in, const double* x, io::ParamFile& file, const io::ParamSchema& schema) {
  std::array<double, 8> beta{};
  for (int j = 0; j < 4; ++j) beta[4 + j] = in.fixed_exponent[j];
  for (size_t a = 0; a < in.law_index.size(); ++a) beta[in.law_index[a]] = in.law_index[a] < 4 ? std::log(x[a]) : x[a];
  const double N = (file.get_or_default(schema, "carbody", "mass") + file.get_or_default(schema, "freight", "mass")) / 4 * kGravity;
  for (int j = 0; j < 4; ++j) file.set(in.slot, kLinkNames[j], std::exp(beta[j] + beta[4 + j] * std::log(N / in.N_ref)));
}

Input declared_input(const io::TomlDoc& doc, const toml::table& t, const std::string& where, const io::ParamSchema& schema) {
  Input in;
  in.parameter = doc.string(t, where, "parameter");
  std::string sec, key;
  if (!declared(schema, in.parameter, sec, key))
    throw Error(doc.where(t.get("parameter"), where + ".parameter"),
                "'" + in.parameter + "' is not a declared parameter: expected section.key of the parameter files, e.g. contact.mu");
  const std::string dist = doc.string(t, where, "distribution");
  if (dist == "uniform") {
    in.kind = Input::uniform, in.a = doc.number(t, where, "low"), in.b = doc.number(t, where, "high");
    if (!(in.b > in.a)) throw Error(doc.where(t.get("high"), where + ".high"), "expected high > low");
  } else if (dist == "normal") {
    in.kind = Input::normal, in.a = doc.number(t, where, "mean"), in.b = doc.number(t, where, "sd");
    if (!(in.b > 0)) throw Error(doc.where(t.get("sd"), where + ".sd"), "expected sd > 0");
  } else if (dist == "grid") {
    in.kind = Input::grid;
    const auto* arr = t.get_as<toml::array>("values");
    if (!arr || arr->empty()) throw Error(doc.where(t.get("values"), where + ".values"), "expected a non-empty array of numbers");
    for (const auto& v : *arr) {
      const auto d = v.value<double>();
      if (!d) throw Error(doc.where(&v, where + ".values"), "expected a number");
      in.values.push_back(*d);
    }
  } else {
    throw Error(doc.where(t.get("distribution"), where + ".distribution"), "unknown distribution '" + dist + "': expected uniform | normal | grid");
  }
  return in;
}

void read_outputs(const io::TomlDoc& doc, const toml::table& o, Outputs& out) {
  doc.only_keys(o, "outputs", {"critical_speed", "from", "to", "step", "decel", "settle", "step_duration", "step_max", "disturbance",
                               "small_disturbance", "threshold", "nominal_speed", "nominal_duration", "nominal_settle",
                               "limit_cycle_speeds", "limit_cycle_duration", "rate"});
  out.critical_speed = doc.string_opt(o, "outputs", "critical_speed").value_or(out.critical_speed);
  if (out.critical_speed != "ramp" && out.critical_speed != "steps" && out.critical_speed != "both" && out.critical_speed != "none")
    throw Error(doc.where(o.get("critical_speed"), "outputs.critical_speed"), "expected ramp | steps | both | none");
  auto num = [&](const char* k, double& v) { v = doc.number_opt(o, "outputs", k).value_or(v); };
  auto mm = [&](const char* k, double& v) { v = doc.number_opt(o, "outputs", k).value_or(v * 1e3) * 1e-3; };  // mm in the file
  wagon::CriticalSpeedSettings& c = out.critical;
  num("from", c.from_kmh), num("to", c.to_kmh), num("step", c.step_kmh), num("decel", c.decel_kmh_s);
  num("settle", c.settle_s), num("step_duration", c.step_duration_s), num("step_max", c.step_max_s);
  mm("disturbance", c.disturbance), mm("small_disturbance", c.small_disturbance), mm("threshold", c.threshold);
  num("rate", out.rate), c.rate = out.rate;
  num("nominal_duration", out.nominal_duration_s), num("nominal_settle", out.nominal_settle_s);
  num("limit_cycle_duration", out.limit_cycle_duration_s);
  out.nominal_kmh = doc.number_opt(o, "outputs", "nominal_speed");
  if (out.nominal_kmh && !(out.nominal_settle_s >= 0 && out.nominal_duration_s - out.nominal_settle_s >= wagon::kLeastAssessed))
    throw Error(doc.where(o.get("nominal_duration"), "outputs.nominal_duration"),
                "expected a nominal run at least " + format_double(wagon::kLeastAssessed) + " s longer than nominal_settle (" +
                    format_double(out.nominal_settle_s) + " s), the start excluded from its EN 14363 assessment");
  if (const auto* arr = o.get_as<toml::array>("limit_cycle_speeds"))
    for (const auto& v : *arr) {
      const auto d = v.value<double>();
      if (!d || !(*d > 0)) throw Error(doc.where(&v, "outputs.limit_cycle_speeds"), "expected speeds > 0 km/h");
      out.limit_cycle_kmh.push_back(*d);
    }
  if (out.critical_speed != "none" && !(c.from_kmh > c.to_kmh && c.to_kmh > 0))
    throw Error(doc.where(o.get("from"), "outputs.from"), "expected from > to > 0 km/h");
}

std::string speed_tag(double v) { return format_double(v); }

}  // namespace

std::string column_label(const std::string& n) {
  if (n == "ramp_critical_kmh") return "critical speed, speed ramp [km/h]";
  if (n == "steps_lower_kmh") return "critical speed, speed steps, lower bracket [km/h]";
  if (n == "steps_upper_kmh") return "critical speed, speed steps, upper bracket [km/h]";
  if (n == "hunting_below_service") return "hunting below the service speed [0/1]";
  if (n == "nominal_sumY_rms_kN") return "nominal run: sum Y, band-passed, max 100 m sliding RMS [kN]";
  if (n == "nominal_sumY_limit_kN") return "nominal run: EN 14363 sum Y RMS limit [kN]";
  if (n == "nominal_sumY_2m_kN") return "nominal run: (sum Y)_2m [kN]";
  if (n == "nominal_YQ_2m") return "nominal run: (Y/Q)_2m, largest wheel [-]";
  if (n == "nominal_passed") return "nominal run: EN 14363 passed [0/1]";
  if (n.rfind("lc_", 0) == 0) {
    const auto end = n.find('_', 3);
    const std::string v = n.substr(3, end - 3);
    return n.find("amplitude") != std::string::npos ? "limit cycle at " + v + " km/h: amplitude [mm]"
                                                   : "limit cycle at " + v + " km/h: frequency [Hz]";
  }
  if (n.size() > 4 && n.ends_with("_exponent")) return n + " [-]";
  if (n.size() > 4 && n.ends_with("_ref")) {
    std::string sec, key;
    if (const ParamSpec* p = declared(wagon::wagon_schema(), n.substr(0, n.size() - 4), sec, key))
      return n + " at the law's reference load [" + std::string(p->unit) + "]";
  }
  // An input "section.key": its declared unit.
  std::string sec, key;
  if (const ParamSpec* p = declared(wagon::wagon_schema(), n, sec, key)) return n + " [" + std::string(p->unit) + "]";
  return n;
}

std::vector<std::string> Study::input_names() const {
  std::vector<std::string> n;
  for (const auto& in : inputs) {
    if (in.kind == Input::fit || in.kind == Input::law) n.insert(n.end(), in.names.begin(), in.names.end());
    else n.push_back(in.parameter);
  }
  return n;
}

std::vector<std::string> Study::output_names() const {
  std::vector<std::string> n;
  const auto& o = outputs;
  if (o.critical_speed == "ramp" || o.critical_speed == "both") n.push_back("ramp_critical_kmh");
  if (o.critical_speed == "steps" || o.critical_speed == "both") n.push_back("steps_lower_kmh"), n.push_back("steps_upper_kmh");
  if (o.critical_speed != "none") n.push_back("hunting_below_service");
  if (o.nominal_kmh)
    for (const char* k : {"nominal_sumY_rms_kN", "nominal_sumY_limit_kN", "nominal_sumY_2m_kN", "nominal_YQ_2m", "nominal_passed"}) n.push_back(k);
  for (double v : o.limit_cycle_kmh)
    n.push_back("lc_" + speed_tag(v) + "_amplitude_mm"), n.push_back("lc_" + speed_tag(v) + "_frequency_hz");
  return n;
}

Study read_study(const fs::path& path) {
  const io::TomlDoc doc = io::TomlDoc::parse_file(path);
  for (const auto& [k, v] : doc.root())
    if (k != "study" && k != "input" && k != "outputs")
      throw Error(doc.where(&v, std::string(k.str())), "unknown table [" + std::string(k.str()) + "]: expected [study], [[input]], [outputs]");
  Study s;
  s.file = path;
  const auto& st = doc.table("study");
  doc.only_keys(st, "study", {"name", "base", "samples", "seed", "service_speed", "rtol", "velocity_atol_rate"});
  s.name = doc.string_opt(st, "study", "name").value_or(path.stem().string());
  s.base = doc.string(st, "study", "base");
  if (s.base.is_relative()) s.base = (path.parent_path() / s.base).lexically_normal();
  const io::ParamSchema schema = wagon::wagon_schema();
  s.base_file = io::read_param_file(s.base, schema);
  const double n = doc.number(st, "study", "samples");
  if (!(n >= 1 && n <= 1e7 && n == std::floor(n))) throw Error(doc.where(st.get("samples"), "study.samples"), "expected a whole number >= 1");
  s.samples = static_cast<int>(n);
  const double seed = doc.number_opt(st, "study", "seed").value_or(1.0);
  if (!(seed >= 0 && seed == std::floor(seed))) throw Error(doc.where(st.get("seed"), "study.seed"), "expected a whole number >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  const double freight = s.base_file.get_or_default(schema, "freight", "mass");
  s.service_kmh = doc.number_opt(st, "study", "service_speed").value_or(freight > 0 ? 100.0 : 120.0);
  s.rtol = doc.number_opt(st, "study", "rtol").value_or(1e-6);
  if (!(s.rtol >= 1e-9 && s.rtol <= 1e-3)) throw Error(doc.where(st.get("rtol"), "study.rtol"), "expected a relative tolerance in [1e-9, 1e-3]");
  s.velocity_atol_rate = doc.number_opt(st, "study", "velocity_atol_rate").value_or(s.velocity_atol_rate);
  if (!(s.velocity_atol_rate >= 0 && s.velocity_atol_rate <= 1e4))
    throw Error(doc.where(st.get("velocity_atol_rate"), "study.velocity_atol_rate"), "expected a rate in [0, 1e4] 1/s");
  if (const auto* arr = doc.root().get_as<toml::array>("input")) {
    int k = 0;
    for (const auto& node : *arr) {
      const std::string where = "input[" + std::to_string(k++) + "]";
      const auto* t = node.as_table();
      if (!t) throw Error(doc.where(&node, where), "expected a table [[input]]");
      if (t->contains("fit")) {
        doc.only_keys(*t, where, {"fit", "slot"});
        s.inputs.push_back(fit_input(doc, *t, where, path.parent_path()));
      } else if (t->contains("load_law")) {
        doc.only_keys(*t, where, {"load_law"});
        s.inputs.push_back(law_input(doc, *t, where, path.parent_path()));
      } else {
        doc.only_keys(*t, where, {"parameter", "distribution", "low", "high", "mean", "sd", "values"});
        s.inputs.push_back(declared_input(doc, *t, where, schema));
      }
    }
  }
  if (s.inputs.empty()) throw Error(Location{path.string(), std::nullopt, "input"}, "expected at least one [[input]]");
  if (const auto* o = doc.table_opt("outputs")) read_outputs(doc, *o, s.outputs);
  if (s.output_names().empty()) throw Error(Location{path.string(), std::nullopt, "outputs"}, "the study computes no output");
  return s;
}

std::vector<double> draw_inputs(const Study& s, int i) {
  std::mt19937_64 rng(s.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(i) + 1);
  std::vector<double> out;
  for (const auto& in : s.inputs) {
    switch (in.kind) {
      case Input::fit: {
        const auto v = draw_mvn(in.mean, in.factor, in.bounds, rng);
        out.insert(out.end(), v.begin(), v.end());
        break;
      }
      case Input::law: {  // drawn in log p_ref; the columns carry p_ref in SI
        auto v = draw_mvn(in.mean, in.factor, in.bounds, rng);
        for (size_t a = 0; a < v.size(); ++a)
          if (in.law_index[a] < 4) v[a] = std::exp(v[a]);
        out.insert(out.end(), v.begin(), v.end());
        break;
      }
      case Input::uniform: out.push_back(std::uniform_real_distribution<double>(in.a, in.b)(rng)); break;
      case Input::normal: out.push_back(std::normal_distribution<double>(in.a, in.b)(rng)); break;
      case Input::grid: out.push_back(in.values[static_cast<size_t>(i) % in.values.size()]); break;
    }
  }
  return out;
}

namespace {

}  // namespace

io::ParamFile sample_parameters(const Study& s, const std::vector<double>& x) {
  io::ParamFile file = s.base_file;
  const io::ParamSchema schema = wagon::wagon_schema();
  const auto names = s.input_names();
  // Declared inputs first (a freight.mass among them sets the load), then the laws at that load.
  std::vector<std::pair<const Input*, size_t>> laws;
  size_t col = 0;
  for (const auto& in : s.inputs) {
    const size_t n = in.kind == Input::fit || in.kind == Input::law ? in.names.size() : 1;
    if (in.kind == Input::law) {
      laws.push_back({&in, col});
      col += n;
      continue;
    }
    for (size_t j = col; j < col + n; ++j) {
      std::string sec, key;
      const ParamSpec* spec = declared(schema, names[j], sec, key);
      validate(*spec, x[j], Location{s.file.string(), std::nullopt, names[j]});
      file.set(sec, key, x[j]);
    }
    col += n;
  }
  for (const auto& [in, c] : laws) apply_law(*in, x.data() + c, file, schema);
  // A link no input sets, on a sample whose freight differs from the base's, follows the load as
  // regen scales it (issue 49: the payload study carried the empty wagon's longitudinal link to 20 t).
  if (const double N0 = wagon::static_box_load(s.base_file, schema), N = wagon::static_box_load(file, schema); std::abs(N / N0 - 1) > 1e-12)
    for (const std::string slot : {"suspension.lateral", "suspension.longitudinal"}) {
      auto in_slot = [&](const std::string& name) { return name.rfind(slot + ".", 0) == 0; };
      bool set = false;
      for (const auto& in : s.inputs) {
        if (in.kind == Input::law) set |= in.slot == slot;
        else if (in.kind == Input::fit) set |= std::any_of(in.names.begin(), in.names.end(), in_slot);
        else set |= in_slot(in.parameter);
      }
      if (!set) wagon::scale_link_with_load(file, slot, N / N0);
    }
  return file;
}

namespace {

void compute(const Study& s, const std::vector<double>& x, const fs::path& cache, SampleResult& R) {
  const io::ParamFile file = sample_parameters(s, x);
  const wagon::Parameters P = wagon::Parameters::from(file);
  const wagon::FreightWagon w(P);
  wagon::RunSettings base =
      wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, cache, 1, nullptr), s.rtol);
  base.velocity_atol_rate = s.velocity_atol_rate;
  const Outputs& o = s.outputs;
  if (o.critical_speed != "none") {
    wagon::CriticalSpeedSettings c = o.critical;
    c.threads = 1;  // the samples are the parallel work
    c.run_steps = o.critical_speed != "ramp";
    const auto C = wagon::critical_speed(w, base, c);
    // Where hunting stops; hunting over the whole range counts as its low end, none as above it.
    double vc = std::numeric_limits<double>::quiet_NaN();
    if (o.critical_speed == "ramp" || o.critical_speed == "both") {
      vc = C.ramp_critical_kmh ? *C.ramp_critical_kmh : (C.ramp_hunting_at_start ? c.to_kmh : c.from_kmh);
      R.outputs["ramp_critical_kmh"] = vc;
    }
    if (c.run_steps) {
      const bool above = C.steps.empty() || !C.steps[0].hunting_from_above;
      const double lo = C.bracket_kmh ? (*C.bracket_kmh)[0] : (above ? c.from_kmh : c.to_kmh);
      const double hi = C.bracket_kmh ? (*C.bracket_kmh)[1] : (above ? c.from_kmh : c.to_kmh);
      R.outputs["steps_lower_kmh"] = lo, R.outputs["steps_upper_kmh"] = hi;
      if (!std::isfinite(vc)) vc = hi;
    }
    R.outputs["hunting_below_service"] = vc < s.service_kmh ? 1.0 : 0.0;
  }
  const double axle = wagon::static_axle_load(w);
  if (o.nominal_kmh) {
    const auto S = wagon::summarise(w.run(wagon::at_speed(base, *o.nominal_kmh, o.nominal_duration_s, o.critical.disturbance, o.rate)),
                                    axle, o.critical.threshold, o.nominal_settle_s);
    R.outputs["nominal_sumY_rms_kN"] = S.sumY_rms_max_kN, R.outputs["nominal_sumY_limit_kN"] = S.sumY_rms_limit_kN;
    R.outputs["nominal_sumY_2m_kN"] = S.sumY_2m_kN, R.outputs["nominal_YQ_2m"] = S.YQ_2m_max;
    R.outputs["nominal_passed"] = S.passed ? 1.0 : 0.0;
  }
  for (double v : o.limit_cycle_kmh) {
    const auto S = wagon::summarise(w.run(wagon::at_speed(base, v, o.limit_cycle_duration_s, o.critical.disturbance, o.rate)), axle,
                                    o.critical.threshold);
    R.outputs["lc_" + speed_tag(v) + "_amplitude_mm"] = std::max(S.amplitude_mm[0], S.amplitude_mm[1]);
    R.outputs["lc_" + speed_tag(v) + "_frequency_hz"] = S.frequency_hz;
  }
}

}  // namespace

void prepare_cache(const Study& s, const fs::path& cache) {
  const wagon::Parameters P = wagon::Parameters::from(s.base_file);
  (void)wagon::contact_table_for(P.values(), {}, cache, 2, nullptr);
}

SampleResult run_sample(const Study& s, int i, const fs::path& cache) {
  const auto t0 = std::chrono::steady_clock::now();
  SampleResult R;
  R.index = i;
  try {
    R.inputs = draw_inputs(s, i);
    compute(s, R.inputs, cache, R);
  } catch (const std::exception& e) {
    R.ok = false;
    R.message = e.what();
    R.outputs.clear();
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

fs::path sample_path(const fs::path& out, int i) {
  char b[32];
  std::snprintf(b, sizeof b, "%07d.json", i);
  return out / "samples" / b;
}

void write_sample(const fs::path& out, const SampleResult& r) {
  nlohmann::json j = {{"index", r.index}, {"inputs", r.inputs}, {"ok", r.ok}, {"message", r.message}, {"seconds", r.seconds}};
  nlohmann::json o = nlohmann::json::object();
  for (const auto& [k, v] : r.outputs) o[k] = v;
  j["outputs"] = o;
  fs::create_directories(out / "samples");
  io::write_file_atomic(sample_path(out, r.index), j.dump() + "\n");
}

std::optional<SampleResult> read_sample(const fs::path& out, int i) {
  const fs::path p = sample_path(out, i);
  if (!fs::exists(p)) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(io::read_text_file(p));
    SampleResult r;
    r.index = j.at("index");
    r.inputs = j.at("inputs").get<std::vector<double>>();
    r.ok = j.at("ok");
    r.message = j.at("message");
    r.seconds = j.at("seconds");
    for (const auto& [k, v] : j.at("outputs").items()) r.outputs[k] = v.get<double>();
    return r;
  } catch (const std::exception& e) {
    throw Error(Location{p.string()}, std::string("damaged sample file (delete it to recompute): ") + e.what());
  }
}

std::vector<SampleResult> read_samples(const Study& s, const fs::path& out) {
  std::vector<SampleResult> rs;
  for (int i = 0; i < s.samples; ++i)
    if (auto r = read_sample(out, i)) rs.push_back(std::move(*r));
  return rs;
}

int run_claimed(const Study& s, const fs::path& out, bool resume, const fs::path& cache, const std::function<int()>& next,
                const std::function<void(const SampleResult&)>& done) {
  int computed = 0;
  for (int i; (i = next()) >= 0;) {
    if (resume)
      if (auto r = read_sample(out, i)) {
        done(*r);
        continue;
      }
    const SampleResult r = run_sample(s, i, cache);
    write_sample(out, r);
    ++computed;
    done(r);
  }
  return computed;
}

int run_threads(const Study& s, const fs::path& out, int threads, bool resume, const fs::path& cache,
                const std::function<void(int, int, int)>& progress) {
  std::atomic<int> next{0}, done{0}, failed{0}, computed{0};
  std::mutex m;
  auto worker = [&] {
    computed += run_claimed(
        s, out, resume, cache, [&] { const int i = next++; return i < s.samples ? i : -1; },
        [&](const SampleResult& r) {
          failed += r.ok ? 0 : 1;
          const int d = ++done;
          std::lock_guard lock(m);
          if (progress) progress(d, failed, s.samples);
        });
  };
  std::vector<std::jthread> pool;
  for (int t = 0; t < std::max(threads, 1); ++t) pool.emplace_back(worker);
  pool.clear();
  return computed;
}

OutputStats output_stats(std::vector<double> v) {
  OutputStats S;
  S.n = static_cast<int>(v.size());
  if (v.empty()) return S;
  std::sort(v.begin(), v.end());
  S.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - S.mean) * (x - S.mean);
  S.sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  // Quantiles by linear interpolation between order statistics (type 7).
  auto q = [&](double p) {
    const double pos = p * static_cast<double>(v.size() - 1);
    const size_t k = static_cast<size_t>(pos);
    return k + 1 < v.size() ? v[k] + (pos - static_cast<double>(k)) * (v[k + 1] - v[k]) : v[k];
  };
  S.q05 = q(0.05), S.q50 = q(0.5), S.q95 = q(0.95);
  return S;
}

namespace {
std::vector<double> ranks(const std::vector<double>& x) {
  std::vector<size_t> o(x.size());
  std::iota(o.begin(), o.end(), 0);
  std::sort(o.begin(), o.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
  std::vector<double> r(x.size());
  for (size_t i = 0; i < o.size();) {
    size_t j = i;
    while (j + 1 < o.size() && x[o[j + 1]] == x[o[i]]) ++j;
    for (size_t k = i; k <= j; ++k) r[o[k]] = 0.5 * static_cast<double>(i + j) + 1;
    i = j + 1;
  }
  return r;
}
}  // namespace

double rank_correlation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 3) return std::numeric_limits<double>::quiet_NaN();
  const auto ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(a.size()), m = (n + 1) / 2;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < ra.size(); ++i) sab += (ra[i] - m) * (rb[i] - m), saa += (ra[i] - m) * (ra[i] - m), sbb += (rb[i] - m) * (rb[i] - m);
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : std::numeric_limits<double>::quiet_NaN();
}

std::string input_unit(const std::string& dotted) {
  std::string sec, key;
  const ParamSpec* p = declared(wagon::wagon_schema(), dotted, sec, key);
  return p ? std::string(p->unit) : std::string();
}

nlohmann::json settings_json(const Outputs& o) {
  const wagon::CriticalSpeedSettings& c = o.critical;
  return {{"critical_speed", o.critical_speed},
          {"from_kmh", c.from_kmh},
          {"to_kmh", c.to_kmh},
          {"step_kmh", c.step_kmh},
          {"decel_kmh_per_s", c.decel_kmh_s},
          {"settle_s", c.settle_s},
          {"step_duration_s", c.step_duration_s},
          {"step_max_s", c.step_max_s},
          {"disturbance_mm", c.disturbance * 1e3},
          {"small_disturbance_mm", c.small_disturbance * 1e3},
          {"threshold_mm", c.threshold * 1e3},
          {"rate_hz", o.rate},
          {"nominal_kmh", o.nominal_kmh ? nlohmann::json(*o.nominal_kmh) : nlohmann::json()},
          {"nominal_duration_s", o.nominal_duration_s},
          {"nominal_settle_s", o.nominal_settle_s},
          {"limit_cycle_kmh", o.limit_cycle_kmh},
          {"limit_cycle_duration_s", o.limit_cycle_duration_s}};
}

nlohmann::json summarise(const Study& s, const std::vector<SampleResult>& rs) {
  using nlohmann::json;
  const auto in = s.input_names(), outn = s.output_names();
  json j = {{"study", s.name}, {"base", s.base.string()}, {"samples", s.samples}, {"seed", s.seed}, {"service_speed_kmh", s.service_kmh}, {"rtol", s.rtol},
           {"velocity_atol_rate_per_s", s.velocity_atol_rate}};
  int failed = 0;
  std::vector<json> failures;
  for (const auto& r : rs)
    if (!r.ok) ++failed, failures.push_back({{"index", r.index}, {"message", r.message}});
  j["finished"] = rs.size(), j["failed"] = failed, j["failures"] = failures;
  j["settings"] = settings_json(s.outputs);
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json outs = json::object();
  for (const auto& o : outn) {
    std::vector<double> v;
    for (const auto& r : rs)
      if (r.ok && r.outputs.count(o)) v.push_back(r.outputs.at(o));
    const OutputStats S = output_stats(v);
    json e = {{"n", S.n}, {"mean", num(S.mean)}, {"sd", num(S.sd)}, {"q05", num(S.q05)}, {"q50", num(S.q50)}, {"q95", num(S.q95)}};
    json rc = json::object();
    for (size_t k = 0; k < in.size(); ++k) {
      std::vector<double> a, b;
      for (const auto& r : rs)
        if (r.ok && r.outputs.count(o)) a.push_back(r.inputs[k]), b.push_back(r.outputs.at(o));
      rc[in[k]] = num(rank_correlation(a, b));
    }
    e["rank_correlation"] = rc;
    outs[o] = e;
  }
  j["outputs"] = outs;
  // Proportions over the finished samples, with their exact 95 % intervals: the EN 14363
  // assessment of the nominal run decides; hunting below the service speed is a diagnostic.
  auto proportion = [&](const std::string& o, bool count_zeros) -> json {
    int k = 0, n = 0;
    for (const auto& r : rs)
      if (r.ok && r.outputs.count(o)) ++n, k += (r.outputs.at(o) > 0.5) != count_zeros;
    if (n == 0) return json();
    const auto ci = clopper_pearson(k, n);
    return {{"k", k}, {"n", n}, {"p", static_cast<double>(k) / n}, {"ci95", {ci[0], ci[1]}}};
  };
  if (outs.contains("nominal_passed")) j["en14363_failed"] = proportion("nominal_passed", true);
  if (outs.contains("hunting_below_service")) {
    j["probability_hunting_below_service"] = outs["hunting_below_service"]["mean"];
    j["hunting_below_service"] = proportion("hunting_below_service", false);
  }
  return j;
}

}  // namespace uicfit::study
