#include "design/design.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel.hpp"
#include "common/strings.hpp"
#include "fit/element_fit.hpp"
#include "fit/problem.hpp"
#include "fit/uncertainty.hpp"
#include "friction/loop_quantities.hpp"

namespace uicfit::design {

namespace {

double number(std::string_view text, const std::string& what) {
  if (const auto v = parse_finite(text)) return *v;
  throw Error(what + ": '" + std::string(text) + "' is not a number");
}

// The nuisances `uicfit fit` gives a record (fit/problem.cpp's make_block): names, scales and
// which are held, at their expected values (decay: released from x0 at the end of the hold, no
// offset, no drift; forced: no force offset, the branches starting relaxed).
fit::Block planned_block(const Setup& s, const Candidate& c) {
  fit::Block b;
  b.name = c.label();
  b.kind = c.kind;
  b.mass = s.mass;
  const size_t n = static_cast<size_t>(std::floor(c.duration() * s.rate + 1e-9)) + 1;
  if (c.kind == TestKind::decay) {
    b.sigma = s.noise_x;
    for (size_t i = 0; i < n; ++i) b.t.push_back(static_cast<double>(i) / s.rate);
    b.x.assign(n, 0.0);  // the data do not enter the Jacobian
    b.nuis_start = {c.x0, 0.0, s.hold, 0.0};
  } else {
    b.sigma = s.noise_F;
    const double w = 2 * std::numbers::pi * c.frequency;
    for (size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / s.rate;
      b.forced_t.push_back(t);
      b.x.push_back(c.amplitude * std::sin(w * t));
      b.v.push_back(c.amplitude * w * std::cos(w * t));
    }
    b.F.assign(n, 0.0);
    b.nuis_start = {0.0, 0.0};
  }
  // The fit's own declaration (its default: offset and drift fitted; --no-drift holds the drift).
  fit::declare_nuisances(b, true, s.fit_drift, std::max(s.element.lumped(s.link).T0, 1.0));
  return b;
}

// The Jacobian of the planned record's residuals (noise sigmas) over (the link's parameters scaled
// by their values, the free nuisances scaled as the fit scales them): the fitter's own residual
// (fit/element_fit.hpp) and its automatic derivatives.
Eigen::MatrixXd planned_jacobian(const Setup& s, const fit::Block& b, std::vector<bool>& nuis_free) {
  fit::Problem P;
  P.blocks = {b};
  fit::ElementFit f;
  f.element = s.element;
  f.params = s.link;
  std::vector<double> nuis(b.nuis_start.size());
  for (size_t j = 0; j < nuis.size(); ++j) nuis[j] = b.nuis_start[j] / b.nuis_scale[j];
  f.nuis = {nuis};
  ceres::Problem pb;
  std::vector<double> theta;
  std::vector<std::vector<double>> q;
  fit::add_element_residuals(pb, P, f, theta, q);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = {theta.data(), q[0].data()};
  double cost = 0;
  ceres::CRSMatrix crs;
  if (!pb.Evaluate(eo, &cost, nullptr, nullptr, &crs))
    throw NumericalError("design: the model of '" + b.name + "' cannot be evaluated at the expected link (" + s.link_source + ")");
  nuis_free.clear();
  for (bool fixed : b.nuis_fixed) nuis_free.push_back(!fixed);
  return fit::dense(crs);
}

// Plan order for ties: fewer tests, then less rig time, then the lower worst ratio.
bool better(const Prediction& a, const Prediction& b) {
  if (a.meets != b.meets) return a.meets;
  if (a.meets) {
    if (a.tests.size() != b.tests.size()) return a.tests.size() < b.tests.size();
    if (std::abs(a.rig_time - b.rig_time) > 1e-9) return a.rig_time < b.rig_time;
  }
  const double wa = a.worst.value_or(std::numeric_limits<double>::infinity()), wb = b.worst.value_or(std::numeric_limits<double>::infinity());
  if (wa != wb) return wa < wb;
  return a.rig_time < b.rig_time;
}

nlohmann::json optional_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

// Field i of a candidate's text, a positive number times `factor` (to SI).
double positive_field(const std::vector<std::string>& parts, size_t i, const std::string& option, const std::string& text, const std::string& what,
                      double factor) {
  const double v = number(parts[i], option + " '" + text + "' " + what);
  if (!(v > 0)) throw Error(option + " '" + text + "': the " + what + " must be positive");
  return v * factor;
}
}  // namespace

// "decay", "forced", or "decay+forced" for a plan of both (uicfit fit --joint fits them together).
std::string plan_kind(const std::vector<Candidate>& c, const std::vector<size_t>& plan) {
  for (size_t i : plan)
    if (c[i].kind != c[plan[0]].kind) return "decay+forced";
  return to_string(c[plan[0]].kind);
}

Candidate Candidate::parse_decay(const std::string& text) {
  const auto parts = split(text, '@');
  if (parts.size() < 2 || parts.size() > 4)
    throw Error("--decay '" + text + "': expected PULL_OUT_MM@RECORD_S[@LOAD_KN[@MASS_KG]], for example 48@8 or 48@8@82.3@8391");
  Candidate c;
  c.kind = TestKind::decay;
  c.x0 = positive_field(parts, 0, "--decay", text, "pull-out [mm]", 1e-3);
  c.length = positive_field(parts, 1, "--decay", text, "record length [s]", 1.0);
  if (parts.size() > 2) c.load = positive_field(parts, 2, "--decay", text, "vertical load [kN]", 1e3);
  if (parts.size() > 3) c.mass = positive_field(parts, 3, "--decay", text, "moving mass [kg]", 1.0);
  return c;
}

Candidate Candidate::parse_forced(const std::string& text) {
  const auto parts = split(text, '@');
  if (parts.size() < 3 || parts.size() > 4)
    throw Error("--forced '" + text + "': expected AMPLITUDE_MM@FREQUENCY_HZ@CYCLES[@LOAD_KN], for example 25@0.5@6");
  Candidate c;
  c.kind = TestKind::forced;
  c.amplitude = positive_field(parts, 0, "--forced", text, "amplitude [mm]", 1e-3);
  c.frequency = positive_field(parts, 1, "--forced", text, "frequency [Hz]", 1.0);
  c.cycles = positive_field(parts, 2, "--forced", text, "number of cycles", 1.0);
  if (c.cycles < 1) throw Error("--forced '" + text + "': at least one cycle must be recorded");
  if (parts.size() > 3) c.load = positive_field(parts, 3, "--forced", text, "vertical load [kN]", 1e3);
  return c;
}

std::string Candidate::label() const {
  const std::string at = load > 0 ? " at " + num::shown(load, "N") + (mass > 0 ? ", " + num::with_unit(mass, "kg") : "") : "";
  if (kind == TestKind::decay) return "decay " + num::shown(x0, "m") + ", " + num::with_unit(length, "s") + at;
  return "forced " + num::shown(amplitude, "m") + " at " + num::with_unit(frequency, "Hz") + ", " + num::plain(cycles) + " cycles" + at;
}

std::string Candidate::spec() const {
  const std::string at = load > 0 ? "@" + num::plain(load * 1e-3) + (mass > 0 && kind == TestKind::decay ? "@" + num::plain(mass) : "") : "";
  if (kind == TestKind::decay) return num::plain(x0 * 1e3) + "@" + num::plain(length) + at;
  return num::plain(amplitude * 1e3) + "@" + num::plain(frequency) + "@" + num::plain(cycles) + at;
}

double Candidate::duration() const { return kind == TestKind::decay ? length : cycles / frequency; }

std::vector<std::string> Setup::parameter_names() const {
  std::vector<std::string> out;
  for (const auto& p : element.specs()) out.emplace_back(p.name);
  if (!law) return out;
  for (const char* a : {"k", "k1", "T0", "c"})
    if (free_exponents || std::string(a) == "k1" || std::string(a) == "c") out.push_back(std::string("alpha_") + a);
  return out;
}

Setup Setup::at(const Candidate& c) const {
  Setup s = *this;
  if (c.mass > 0) s.mass = c.mass;
  if (law && c.load > 0)
    for (size_t j = 0; j < s.link.size(); ++j) s.link[j] *= std::pow(c.load / link_load, exponents[j]);
  return s;
}

void Setup::check() const {
  element.check(link);
  if (law && element.kind != ElementKind::coulomb)
    throw Error("design: a load law's plan is coulomb's (as fit --load-law); the link is " + element.name());
  if (law && !(link_load > 0))
    throw Error("design: candidates at a vertical load need the load of the expected link (--link-load KN, or a fit or law that states it)");
  if (law && exponents.size() != link.size()) throw Error("design: the law needs one exponent per link parameter");
  if (!(rate > 0)) throw Error("--rate: the sampling rate must be positive (Hz)");
  if (!(hold >= 0)) throw Error("--hold: the hold before the release must not be negative (s)");
  for (double A : loop_amplitudes)
    if (!(A > 0)) throw Error("--loop-amplitudes: every amplitude must be positive (mm)");
}

std::vector<Target> parse_targets(const std::string& text, const Setup& s) {
  std::vector<Target> out;
  if (trim_view(text).empty()) return out;
  const auto names_list = s.parameter_names();
  for (const auto& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error("--target '" + item + "': expected NAME=PERCENT% or NAME=VALUE (SI), for example T0=1%");
    Target t;
    t.param = std::string(trim_view(std::string_view(item).substr(0, eq)));
    std::string v(trim_view(std::string_view(item).substr(eq + 1)));
    if (std::find(names_list.begin(), names_list.end(), t.param) == names_list.end()) {
      std::string names;
      for (const auto& p : names_list) names += (names.empty() ? "" : ", ") + p;
      throw Error("--target '" + item + "': the " + (s.law ? "load law of " : "element ") + s.element.name() + " has no parameter '" + t.param +
                  "' (it has " + names + ")");
    }
    t.relative = !v.empty() && v.back() == '%';
    if (t.relative) v.pop_back();
    t.value = number(v, "--target '" + item + "'") * (t.relative ? 0.01 : 1.0);
    if (!(t.value > 0)) throw Error("--target '" + item + "': the target standard error must be positive");
    out.push_back(t);
  }
  return out;
}

double slip_displacement(const Element& e, const std::vector<double>& p) {
  switch (e.kind) {
    case ElementKind::sliders: {
      double r = std::numeric_limits<double>::infinity();
      for (int b = 0; b < e.branches; ++b) r = std::min(r, p[2 + 2 * b] / p[1 + 2 * b]);
      return r;
    }
    default: return p[2] / p[1];  // coulomb, progressive: T0 / k1; two-level: the static T0s / k1
  }
}

TestInformation information(const Setup& base, const Candidate& c) {
  const Setup s = base.at(c);
  TestInformation I;
  I.test = c;
  I.link = s.link;
  I.load = base.law ? (c.load > 0 ? c.load : base.link_load) : 0;
  const fit::Block b = planned_block(s, c);
  I.samples = b.n();
  if (c.kind == TestKind::decay && !(c.length > s.hold + 2.0 / s.rate))
    throw Error("--decay " + c.spec() + ": the record (" + num::with_unit(c.length, "s") + ") must run past the hold (" + num::with_unit(s.hold, "s") +
                ")");
  std::vector<bool> nuis_free;
  const Eigen::MatrixXd J = planned_jacobian(s, b, nuis_free);
  const long np = static_cast<long>(s.link.size());
  // Columns: the free nuisances, then the link's parameters.
  std::vector<long> cols;
  for (size_t j = 0; j < nuis_free.size(); ++j)
    if (nuis_free[j]) cols.push_back(np + static_cast<long>(j));
  const long nq = static_cast<long>(cols.size());
  for (long j = 0; j < np; ++j) cols.push_back(j);
  Eigen::MatrixXd A(J.rows(), static_cast<long>(cols.size()));
  for (size_t j = 0; j < cols.size(); ++j) A.col(static_cast<long>(j)) = J.col(cols[j]);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(A.cols()).triangularView<Eigen::Upper>();
  I.factor = R.bottomRightCorner(np, np);
  const double scale = R.diagonal().cwiseAbs().maxCoeff();
  for (long j = 0; j < nq; ++j)
    if (std::abs(R(j, j)) < 1e-9 * scale)
      I.notes.push_back("the nuisance " + b.nuis_names[static_cast<size_t>(cols[static_cast<size_t>(j)] - np)] + " is not identified by this record");
  const double r = slip_displacement(s.element, s.link);
  const double reach = c.kind == TestKind::decay ? c.x0 : c.amplitude;
  I.slips = reach > r;
  if (!I.slips)
    I.notes.push_back(std::string(c.kind == TestKind::decay ? "pull-out " : "amplitude ") + num::shown(reach, "m") + " stays below T0 / k1 = " +
                      num::shown(r, "m") + ": the link never slips, the record gives the stuck stiffness and the damping only");
  return I;
}

std::vector<LoopQuantityRow> loop_gradients(const Setup& s) { return loop_quantity_rows(s.element, s.link, s.loop_amplitudes); }

Prediction predict(const Setup& s, const std::vector<TestInformation>& info, const std::vector<size_t>& plan, const std::vector<Target>& targets,
                   const std::vector<LoopQuantityRow>& loops) {
  const long np = static_cast<long>(s.link.size());
  Prediction out;
  out.tests = plan;
  out.names = s.parameter_names();
  for (const auto& p : s.element.specs()) out.units.emplace_back(p.unit);
  out.values = s.link;
  // A law's columns: log p_ref (as p_ref scaled by itself), then the free exponents; each record's
  // rows R_i M_i with d log p_i / d log p_ref = 1 and d log p_i / d alpha_j = ln(N_i / N_ref).
  std::vector<int> alpha;  // the link parameter of each exponent column
  if (s.law) {
    double lg = 0;
    for (size_t i : plan) lg += std::log(info[i].load);
    out.N_ref = std::exp(lg / static_cast<double>(plan.size()));
    for (long j = 0; j < np; ++j) out.values[static_cast<size_t>(j)] = s.link[static_cast<size_t>(j)] * std::pow(out.N_ref / s.link_load, s.exponents[static_cast<size_t>(j)]);
    for (int j = 0; j < np; ++j)
      if (s.free_exponents || j == 1 || j == 3) alpha.push_back(j), out.values.push_back(s.exponents[static_cast<size_t>(j)]), out.units.emplace_back("-");
  }
  const long nc = np + static_cast<long>(alpha.size());
  Eigen::MatrixXd stacked(np * static_cast<long>(plan.size()), nc);
  for (size_t i = 0; i < plan.size(); ++i) {
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(np, nc);
    M.leftCols(np).setIdentity();
    for (size_t a = 0; a < alpha.size(); ++a) M(alpha[a], np + static_cast<long>(a)) = std::log(info[plan[i]].load / out.N_ref);
    stacked.middleRows(np * static_cast<long>(i), np) = info[plan[i]].factor * M;
    out.rig_time += info[plan[i]].test.duration();
  }
  std::vector<double> scale(out.values.size());
  for (size_t i = 0; i < scale.size(); ++i) scale[i] = i < static_cast<size_t>(np) && std::abs(out.values[i]) > 0 ? std::abs(out.values[i]) : 1.0;
  const fit::Uncertainty U = fit::predicted_uncertainty(stacked, scale, std::vector<bool>(out.values.size(), false), out.values);
  for (long j = 0; j < nc; ++j)
    out.std_error.push_back(U.identifiable[static_cast<size_t>(j)] ? std::optional<double>(U.std_error[static_cast<size_t>(j)]) : std::nullopt);
  // The named combinations are coulomb's (k, k1, T0, c): the richer elements' slots differ.
  if (s.element.kind == ElementKind::coulomb) out.combinations = U.combinations;
  // The loop quantities at the expected link's load: for a law, p(N_link) = p_ref (N_link / N_ref)^alpha.
  for (const auto& row : loops) {
    QuantityError q{row.name, row.unit, row.amplitude, row.value, std::nullopt};
    Eigen::VectorXd g = row.gradient;
    if (s.law) {
      Eigen::VectorXd gl = Eigen::VectorXd::Zero(nc);
      for (long j = 0; j < np; ++j) gl[j] = g[j] * s.link[static_cast<size_t>(j)] / out.values[static_cast<size_t>(j)];
      for (size_t a = 0; a < alpha.size(); ++a)
        gl[np + static_cast<long>(a)] = g[alpha[a]] * s.link[static_cast<size_t>(alpha[a])] * std::log(s.link_load / out.N_ref);
      g = gl;
    }
    q.std_error = U.function_se(g);
    out.loops.push_back(q);
  }
  out.meets = !targets.empty();
  double worst = 0;
  bool all_identified = true;
  for (const auto& t : targets) {
    const size_t j = static_cast<size_t>(std::find(out.names.begin(), out.names.end(), t.param) - out.names.begin());
    if (!out.std_error[j]) {
      all_identified = false, out.meets = false, out.worst_param = t.param;
      continue;
    }
    const double ratio = *out.std_error[j] / t.standard_error(out.values[j]);
    if (ratio > 1) out.meets = false;
    if (all_identified && ratio > worst) worst = ratio, out.worst_param = t.param;
  }
  if (all_identified && !targets.empty()) out.worst = worst;
  return out;
}

namespace {
// The slip phases of a planned decay at the link's values: coulomb's from the exact solution's
// pieces, the other elements' on a 2 kHz grid (a phase between two samples of the record still
// counts); forced tests: none counted.
int slip_phases(const Setup& s, const Candidate& c) {
  if (c.kind != TestKind::decay) return 0;
  if (s.element.kind == ElementKind::coulomb) {
    const LinkParams<double> L{s.link[0], s.link[1], s.link[2], s.link[3]};
    const RigDecaySolution<double> sol(pulled_out_setup(s.mass, L, c.x0), std::max(c.length - s.hold, 1e-9));
    int n = 0;
    for (const auto& pc : sol.pieces()) n += pc.phase != Phase::stick;
    return n;
  }
  std::vector<double> t;
  for (double ti = s.hold; ti <= c.length; ti += 5e-4) t.push_back(ti);
  int phases = 0;
  Phase last = Phase::stick;
  decay_states(s.element, s.link, s.mass, c.x0, s.hold, t, [&](size_t, const ElementState& st) {
    if (st.phase != Phase::stick && st.phase != last) ++phases;
    last = st.phase;
  });
  return phases;
}
}  // namespace

void check_linearity(const Setup& s, const std::vector<Candidate>& candidates, Prediction& p) {
  double worst = 0;
  std::vector<int> phases;
  for (size_t i : p.tests) {
    const Setup at = s.at(candidates[i]);
    phases.push_back(slip_phases(at, candidates[i]));
    // A record that slips only just: its errors are not the linearisation's even where the
    // linearisation barely moves (tests/design/design_study_test.cpp: 10 mm + 2 mm pull-outs with
    // T0 / k1 = 1.3 mm spread 1.8 times the prediction, 10 mm + 4 mm within 8 %).
    const double r = slip_displacement(at.element, at.link);
    const double reach = candidates[i].kind == TestKind::decay ? candidates[i].x0 : candidates[i].amplitude;
    if (reach > r && reach < kMinSlipMargin * r) worst = std::numeric_limits<double>::infinity();
  }
  const size_t np = s.link.size();
  for (size_t j = 0; j < p.values.size(); ++j) {
    if (!p.std_error[j]) continue;
    for (double side : {-2.0, 2.0}) {
      // Two errors along parameter j: a link parameter moves with its reference value, an exponent by itself.
      Setup moved = s;
      if (j < np) moved.link[j] *= 1 + side * *p.std_error[j] / p.values[j];
      if (j >= np) {  // alpha_NAME: the exponent of link parameter NAME
        const auto k = static_cast<size_t>(std::find(p.names.begin(), p.names.begin() + static_cast<long>(np), p.names[j].substr(6)) - p.names.begin());
        moved.exponents[k] += side * *p.std_error[j];
      }
      std::vector<TestInformation> info;
      try {
        moved.element.check(moved.link);
        for (size_t i : p.tests) info.push_back(information(moved, candidates[i]));
      } catch (const std::exception&) {
        worst = std::numeric_limits<double>::infinity();  // two errors away the link is not a link
        continue;
      }
      std::vector<size_t> plan(p.tests.size());
      for (size_t i = 0; i < plan.size(); ++i) plan[i] = i;
      // A slip phase that appears or vanishes within the errors: the residuals have a kink there.
      for (size_t i = 0; i < p.tests.size(); ++i)
        if (slip_phases(moved.at(candidates[p.tests[i]]), candidates[p.tests[i]]) != phases[i]) worst = std::numeric_limits<double>::infinity();
      const Prediction q = predict(moved, info, plan, {}, {});
      for (size_t k = 0; k < p.values.size(); ++k) {
        if (!p.std_error[k]) continue;
        if (!q.std_error[k]) {
          worst = std::numeric_limits<double>::infinity();
          continue;
        }
        worst = std::max(worst, std::abs(*q.std_error[k] / *p.std_error[k] - 1));
      }
    }
  }
  p.nonlinearity = worst;
}

std::string Design::criterion() {
  return "the fewest tests (decays and forced tests alike: uicfit fit --joint fits records of both kinds together) whose predicted "
         "standard errors meet every target, then the least rig time; plans compared by their worst ratio of standard error to target (a minimax, "
         "A-type criterion weighted by the targets: each target must be met, so the worst one binds); every plan of one and two "
         "tests (a test may be repeated) evaluated, larger plans by a beam search that extends the best plans of each size by one test";
}

Design run_design(const Setup& asked, const std::vector<Candidate>& asked_candidates, const std::vector<Target>& targets, const SearchOptions& search) {
  Setup s = asked;
  s.law = s.law || std::any_of(asked_candidates.begin(), asked_candidates.end(), [](const Candidate& c) { return c.load > 0; });
  s.check();
  if (asked_candidates.empty()) throw Error("design: no candidate tests (give --decay X0@LENGTH or --forced A@F@CYCLES)");
  if (s.mass <= 0 && std::any_of(asked_candidates.begin(), asked_candidates.end(), [](const Candidate& c) { return c.kind == TestKind::decay && !(c.mass > 0); }))
    throw Error("design: decay candidates need the rig's moving mass (--mass KG, or @LOAD_KN@MASS_KG on each decay)");
  // A kind whose noise is not known cannot be planned: its candidates are set aside, said why.
  Design d;
  for (const auto& c : asked_candidates) {
    if (c.kind == TestKind::decay && !(s.noise_x > 0))
      d.skipped.push_back(c.spec() + ": a decay needs the displacement noise (--noise MM, or a decay fit's noise through --link FIT.json)");
    else if (c.kind == TestKind::forced && !(s.noise_F > 0))
      d.skipped.push_back(c.spec() + ": a forced test needs the force noise (--force-noise N, or a forced fit's noise through --link FIT.json)");
    else d.candidates.push_back(c);
  }
  if (d.candidates.empty()) throw Error("design: no candidate can be planned: " + d.skipped.front());
  d.setup = s;
  const std::vector<Candidate>& candidates = d.candidates;
  d.targets = targets;
  d.info.resize(candidates.size());
  parallel_for(candidates.size(), 0, [&](size_t i) { d.info[i] = information(s, candidates[i]); });
  const std::vector<LoopQuantityRow> loops = loop_gradients(s);
  auto eval = [&](const std::vector<size_t>& plan) {
    ++d.plans_evaluated;
    return predict(s, d.info, plan, targets, loops);
  };
  for (size_t i = 0; i < candidates.size(); ++i) d.each.push_back(eval({i}));
  parallel_for(candidates.size(), 0, [&](size_t i) { check_linearity(s, candidates, d.each[i]); });
  // Each kind's candidates together, then all of both kinds (a joint fit of decays and forced tests).
  std::vector<size_t> all(candidates.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<std::vector<size_t>> groups;
  for (TestKind kind : {TestKind::decay, TestKind::forced}) {
    std::vector<size_t> g;
    std::copy_if(all.begin(), all.end(), std::back_inserter(g), [&](size_t i) { return candidates[i].kind == kind; });
    if (g.size() > 1) groups.push_back(std::move(g));
  }
  if (plan_kind(candidates, all) == "decay+forced") groups.push_back(all);
  for (const auto& g : groups) {
    d.together.push_back(eval(g));
    check_linearity(s, candidates, d.together.back());
  }
  if (targets.empty()) return d;

  // Plans by size: every multiset of one and two candidates, then the beam.
  std::optional<Prediction> best;
  std::vector<Prediction> level;
  for (size_t i = 0; i < candidates.size(); ++i) level.push_back(d.each[i]);
  for (int size = 1; size <= search.max_tests; ++size) {
    if (size > 1) {
      std::vector<Prediction> from = level;
      std::sort(from.begin(), from.end(), better);
      if (size > 2 && from.size() > static_cast<size_t>(search.beam)) from.resize(static_cast<size_t>(search.beam));
      std::set<std::vector<size_t>> seen;
      level.clear();
      for (const auto& p : from)
        for (size_t i = p.tests.back(); i < candidates.size(); ++i) {
          std::vector<size_t> plan = p.tests;
          plan.push_back(i);
          std::sort(plan.begin(), plan.end());
          if (!seen.insert(plan).second) continue;
          level.push_back(eval(plan));
        }
    }
    // Meeting plans in order, the first whose linearisation holds; the others are kept out.
    std::sort(level.begin(), level.end(), better);
    for (auto& p : level) {
      if (p.meets) {
        check_linearity(s, candidates, p);
        if (!p.reliable()) {
          p.meets = false;
          ++d.unreliable;
          continue;
        }
      }
      if (!best || better(p, *best)) best = p;
      if (best->meets) break;
    }
    if (best && best->meets) break;
  }
  d.plan = best;
  d.targets_met = best && best->meets;
  if (!d.targets_met && best) {
    const bool identified = best->worst.has_value();
    std::ostringstream o;
    if (d.unreliable && identified && *best->worst <= 1) {
      o << "the plans that meet the targets on paper barely slip: their errors are not what a fit will get (linearity check)";
    } else if (!identified) {
      o << best->worst_param << " is not identified by any plan of up to " << search.max_tests << " of these tests";
      const double r = slip_displacement(s.element, s.link);
      if (std::none_of(d.info.begin(), d.info.end(), [](const TestInformation& I) { return I.slips; }))
        o << ": every candidate stays below T0 / k1 = " << num::shown(r, "m") << ", where the link never slips; add pull-outs or amplitudes above it";
    } else {
      o << best->worst_param << " reaches only " << num::plain(*best->worst, 3) << " times its target with " << best->tests.size()
        << " test(s): add longer records or larger tests of the kind that informs it, or allow more tests (--max-tests)";
    }
    d.limit = o.str();
  }
  return d;
}

namespace {

nlohmann::json prediction_json(const Design& d, const Prediction& p) {
  nlohmann::json j;
  j["tests"] = nlohmann::json::array();
  for (size_t i : p.tests) j["tests"].push_back(d.candidates[i].spec());
  j["kind"] = plan_kind(d.candidates, p.tests);
  j["rig_time_s"] = p.rig_time;
  j["std_error"] = nlohmann::json::object();
  j["relative_std_error"] = nlohmann::json::object();
  j["identifiable"] = nlohmann::json::object();
  j["values"] = nlohmann::json::object();
  for (size_t k = 0; k < p.names.size(); ++k) {
    const std::string& name = p.names[k];
    j["values"][name] = p.values[k];
    j["std_error"][name] = optional_number(p.std_error[k]);
    j["relative_std_error"][name] = p.std_error[k] && p.values[k] != 0 ? nlohmann::json(*p.std_error[k] / std::abs(p.values[k])) : nlohmann::json(nullptr);
    j["identifiable"][name] = p.std_error[k].has_value();
  }
  if (d.setup.law) j["N_ref_n"] = p.N_ref;
  j["identifiable_combinations"] = nlohmann::json::array();
  for (const auto& c : p.combinations)
    j["identifiable_combinations"].push_back({{"name", c.name}, {"unit", c.unit}, {"value", c.value}, {"std_error", c.std_error}});
  j["loop_quantities"] = nlohmann::json::array();
  for (const auto& q : p.loops)
    j["loop_quantities"].push_back(
        {{"name", q.name}, {"unit", q.unit}, {"amplitude_m", q.amplitude}, {"value", q.value}, {"std_error", optional_number(q.std_error)}});
  if (!d.targets.empty()) {
    j["meets_targets"] = p.meets;
    j["worst_ratio"] = optional_number(p.worst);
    j["worst_parameter"] = p.worst_param;
  }
  return j;
}

}  // namespace

nlohmann::json design_json(const Design& d) {
  const Setup& s = d.setup;
  nlohmann::json j;
  j["kind"] = "design";
  j["element"] = s.element.name();
  j["link"] = nlohmann::json::object();
  const auto specs = s.element.specs();
  for (size_t k = 0; k < specs.size(); ++k) j["link"][std::string(specs[k].name)] = {{"value", s.link[k]}, {"unit", std::string(specs[k].unit)}};
  j["link_source"] = s.link_source;
  if (s.law) j["law"] = {{"link_load_n", s.link_load}, {"exponents", s.exponents}, {"free_exponents", s.free_exponents}};
  j["slip_displacement_m"] = slip_displacement(s.element, s.link);
  j["rig"] = {{"mass_kg", s.mass}, {"noise_displacement_m", s.noise_x}, {"noise_force_n", s.noise_F}, {"rate_hz", s.rate}, {"hold_s", s.hold},
              {"fit_drift", s.fit_drift}};
  j["targets"] = nlohmann::json::array();
  for (const auto& t : d.targets) j["targets"].push_back({{"param", t.param}, {"value", t.value}, {"relative", t.relative}});
  j["criterion"] = Design::criterion();
  j["candidates"] = nlohmann::json::array();
  for (size_t i = 0; i < d.candidates.size(); ++i) {
    nlohmann::json c = prediction_json(d, d.each[i]);
    const Candidate& t = d.candidates[i];
    c["label"] = t.label();
    c["spec"] = t.spec();
    c["samples"] = d.info[i].samples;
    c["slips"] = d.info[i].slips;
    c["notes"] = d.info[i].notes;
    if (t.kind == TestKind::decay) c["pull_out_m"] = t.x0, c["record_length_s"] = t.length;
    else c["amplitude_m"] = t.amplitude, c["frequency_hz"] = t.frequency, c["cycles"] = t.cycles;
    j["candidates"].push_back(c);
  }
  j["together"] = nlohmann::json::array();
  for (const auto& p : d.together) j["together"].push_back(prediction_json(d, p));
  if (d.plan) {
    j["plan"] = prediction_json(d, *d.plan);
    j["targets_met"] = d.targets_met;
    if (!d.limit.empty()) j["limit"] = d.limit;
  }
  j["skipped"] = d.skipped;
  j["warnings"] = s.warnings;
  j["plans_evaluated"] = d.plans_evaluated;
  j["plans_refused_as_nonlinear"] = d.unreliable;
  return j;
}

std::string design_table(const Design& d) {
  const Setup& s = d.setup;
  const auto specs = s.element.specs();
  std::ostringstream o;
  o << "expected link (" << s.element.name() << ", " << s.link_source << "):";
  for (size_t k = 0; k < specs.size(); ++k) o << " " << specs[k].name << " = " << num::with_unit(s.link[k], specs[k].unit);
  o << "\n  slips beyond T0 / k1 = " << num::shown(slip_displacement(s.element, s.link), "m") << "; rig mass " << (s.mass > 0 ? num::with_unit(s.mass, "kg") : std::string("each test's own"))
    << ", noise " << (s.noise_x > 0 ? num::shown(s.noise_x, "m") : std::string("not given")) << " (decays), "
    << (s.noise_F > 0 ? num::with_unit(s.noise_F, "N") : std::string("not given")) << " (forced), " << num::with_unit(s.rate, "Hz")
    << ", hold " << num::with_unit(s.hold, "s") << "\n";
  if (s.law) {
    o << "  load law p(N) = p (N / " << num::shown(s.link_load, "N") << ")^alpha, expected exponents";
    for (size_t k = 0; k < specs.size(); ++k) o << " " << specs[k].name << " " << num::plain(s.exponents[k], 4);
    o << (s.free_exponents ? " (all four fitted)" : " (k1's and c's fitted, k's and T0's held at theirs)") << "\n";
  }
  for (const auto& w : s.warnings) o << "  warning: " << w << "\n";
  o << "predicted standard error (relative to the expected value):\n";
  auto row = [&](const std::string& label, const Prediction& p) {
    o << "  " << label;
    for (size_t k = 0; k < p.names.size(); ++k) {
      o << "  " << p.names[k] << " ";
      if (!p.std_error[k]) o << "not identified";
      else if (p.units[k] == "-") o << "± " << num::plain(*p.std_error[k], 2);  // an exponent: its error itself
      else o << num::plain(100 * *p.std_error[k] / std::abs(p.values[k]), 2) << " %";
    }
    if (s.law) o << "  (at N_ref = " << num::shown(p.N_ref, "N") << ")";
    o << "\n";
    if (!p.reliable())
      o << "      not reliable: two standard errors away the errors change by " << (std::isfinite(*p.nonlinearity) ? num::plain(100 * *p.nonlinearity, 2) + " %" : "more than the prediction holds")
        << " (the records barely slip: the fit is not linear over its errors)\n";
    if (std::any_of(p.std_error.begin(), p.std_error.end(), [](const auto& v) { return !v; }))
      for (const auto& c : p.combinations) o << "      identified: " << c.name << " = " << num::pm(c.value, c.std_error, c.unit) << "\n";
  };
  for (size_t i = 0; i < d.candidates.size(); ++i) {
    row(d.candidates[i].label(), d.each[i]);
    for (const auto& n : d.info[i].notes) o << "      " << n << "\n";
  }
  for (const auto& k : d.skipped) o << "  not planned: " << k << "\n";
  for (const auto& p : d.together) row("all " + plan_kind(d.candidates, p.tests) + " candidates together", p);
  if (d.plan) {
    std::string tests;
    for (size_t i : d.plan->tests) tests += (tests.empty() ? "" : " + ") + d.candidates[i].spec();
    o << (d.targets_met ? "recommended plan: " : "targets not met; the nearest plan: ") << tests << " (" << d.plan->tests.size() << " test(s), "
      << num::with_unit(d.plan->rig_time, "s") << " of records)\n";
    row("the plan", *d.plan);
    for (const auto& q : d.plan->loops)
      o << "      " << q.name << " at " << num::shown(q.amplitude, "m") << ": "
        << (q.std_error ? num::pm(q.value, *q.std_error, q.unit) : num::with_unit(q.value, q.unit) + " (not identified)") << "\n";
    if (!d.limit.empty()) o << "  limit: " << d.limit << "\n";
    if (d.unreliable) o << "  " << d.unreliable << " smaller or cheaper plan(s) met the targets on paper but not the linearity check (see --json)\n";
  }
  return o.str();
}

}  // namespace uicfit::design
