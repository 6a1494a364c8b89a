#include "fit/load_law.hpp"

#include "common/format.hpp"

#include <ceres/ceres.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/constants.hpp"
#include "common/error.hpp"
#include "uicfit/version.hpp"
#include "fit/costs.hpp"
#include "fit/problem.hpp"
#include "io/text_file.hpp"

namespace uicfit::fit {
namespace fs = std::filesystem;
using json = nlohmann::json;

double record_load(const Measurement& m, std::string* from) {
  if (from) *from = m.vertical_load ? "vertical_load" : m.mass > 0 ? "rig mass x g" : "not given";
  return m.vertical_load ? *m.vertical_load : m.mass * kGravity;  // 0: neither given (a forced test)
}

namespace {

constexpr std::array<const char*, 4> kUnits{"N/m", "N/m", "N", "N s/m"};

// A record's residuals with its link parameters from the law:
//   p_j = exp(beta_j + beta_{4+j} dlogN),  dlogN = ln(N / N_ref),
// handed to the record's own residual (which takes p_j / scale_j).
template <class Inner>
struct LawResidual {
  Inner inner;
  double dlogN;
  const double* scale;  // 4, the problem's physical scales

  template <class T>
  bool operator()(const T* beta, const T* nuis, T* r) const {
    T phys[4];
    for (int j = 0; j < 4; ++j) phys[j] = exp(beta[j] + beta[4 + j] * dlogN) / scale[j];
    return inner(phys, nuis, r);
  }
};

ceres::CostFunction* law_cost(const Problem& P, const Block& B, double dlogN) {
  if (B.kind == TestKind::decay) {
    using F = LawResidual<DecayResidual>;
    return new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, 8, kDecayNuis>(
        new F{DecayResidual{B.t, B.x, B.mass, B.sigma, P.scale.data(), B.nuis_scale.data(), B.uniform_step, B.w}, dlogN, P.scale.data()},
        static_cast<int>(B.n()));
  }
  using F = LawResidual<ForcedResidual>;
  return new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, 8, kForcedNuis>(
      new F{ForcedResidual{B.x, B.v, B.F, B.sigma, P.scale.data(), B.nuis_scale.data(), B.w}, dlogN, P.scale.data()},
      static_cast<int>(B.n()));
}

// The scaled nuisances of a record's own fit, in its block's order.
std::vector<double> own_nuisances(const FitResult& R, const Block& B) {
  std::vector<double> n(B.nuis_names.size());
  for (size_t j = 0; j < n.size(); ++j) n[j] = R.nuisance.at(0).get(B.nuis_names[j]) / B.nuis_scale[j];
  return n;
}

// Sum of squared residuals (noise sigmas) of block B at its own fit: the law's block with the
// exponents zero and the references the own values.
double own_sum_of_squares(const Problem& P, const Block& B, const FitResult& R) {
  std::array<double, 8> beta{};
  for (int j = 0; j < 4; ++j) beta[j] = std::log(std::max(R.params[j].value, 1e-12));
  std::vector<double> nuis = own_nuisances(R, B);
  std::unique_ptr<ceres::CostFunction> cf(law_cost(P, B, 0.0));
  std::vector<double> r(B.n());
  const double* blocks[2] = {beta.data(), nuis.data()};
  if (!cf->Evaluate(blocks, r.data(), nullptr))
    throw NumericalError(Location{B.name}, "the record's own fit cannot be evaluated for the likelihood-ratio test");
  double ss = 0;
  for (double v : r) ss += v * v;
  return ss;
}

}  // namespace

namespace {

// Each record's own fit: the law's start and the alternative of its likelihood-ratio test.
std::vector<FitResult> own_fits(const std::vector<Measurement>& tests, const LawOptions& opt, LoadLawResult& L) {
  std::vector<FitResult> own;
  for (const auto& m : tests) {
    FitOptions o = opt.fit;
    o.profile = false;
    own.push_back(fit_tests({m}, o));
    const FitResult& R = own.back();
    if (!R.converged) throw Error(Location{m.csv_path.string()}, "the record's own fit did not converge (" + R.termination + "): no load law");
    LawRecord rec;
    rec.test = m.name;
    rec.csv = m.csv_path.string();
    rec.csv_sha256 = io::sha256_file(m.csv_path);
    rec.load = record_load(m, &rec.load_from);
    if (!(rec.load > 0))
      throw Error(Location{m.toml_path.string()}, "a load law needs each record's vertical load: give [rig] vertical_load (N) or mass (kg)");
    for (int j = 0; j < 4; ++j) rec.value[j] = R.params[j].value, rec.se[j] = R.params[j].std_error.value_or(0.0);
    L.records.push_back(rec);
  }
  return own;
}

size_t distinct_loads(const LoadLawResult& L) {
  size_t distinct = 1;
  std::vector<double> loads;
  for (const auto& r : L.records) loads.push_back(r.load);
  std::sort(loads.begin(), loads.end());
  for (size_t i = 1; i < loads.size(); ++i) distinct += loads[i] > 1.01 * loads[i - 1];
  return distinct;
}

// Start: per parameter, log p_i = a + alpha (ln N_i - ln N_ref) by least squares over the own
// fits (alpha = 1 where fixed). beta = (log p_ref of k, k1, T0, c; their exponents).
std::array<double, 8> law_start(const LoadLawResult& L, const Problem& P, const std::array<bool, 4>& fixed_alpha) {
  std::array<double, 8> beta{};
  for (int j = 0; j < 4; ++j) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(L.records.size());
    for (const auto& r : L.records) {
      const double x = std::log(r.load / L.N_ref), y = std::log(std::max(r.value[j], 1e-9 * P.scale[j]));
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double alpha = fixed_alpha[j] ? 1.0 : (n * sxy - sx * sy) / (n * sxx - sx * sx);
    beta[4 + j] = alpha;
    beta[j] = (sy - alpha * sx) / n;
  }
  return beta;
}

// Covariance of beta, the residuals in noise sigmas scaled by their reduced chi-square when
// above 1; the residual over the noise.
void law_covariance(LoadLawResult& L, const Problem& P, ceres::Problem& pb, std::array<double, 8>& beta, double ss_law,
                    size_t held) {
  size_t n_res = 0;
  for (const auto& B : P.blocks) n_res += B.n();
  int n_free = 8 - static_cast<int>(held);
  for (const auto& B : P.blocks)
    for (bool f : B.nuis_fixed) n_free += f ? 0 : 1;
  const double chi2_red = ss_law / static_cast<double>(n_res - static_cast<size_t>(n_free));
  L.residual_over_noise = std::sqrt(ss_law / static_cast<double>(n_res));
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> want{{beta.data(), beta.data()}};
  if (!cov.Compute(want, &pb)) throw NumericalError(Location{L.records[0].csv}, "the load law's covariance could not be computed");
  double C[64];
  cov.GetCovarianceBlock(beta.data(), beta.data(), C);
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) L.cov[a][b] = C[a * 8 + b] * std::max(chi2_red, 1.0);
}

// The law's parameters from beta and its covariance; mu and the pendulum length where the
// exponents of T0 and k are held at 1; exponent intervals from three distinct loads on.
void law_parameters(LoadLawResult& L, const std::array<double, 8>& beta, const std::array<bool, 4>& fixed_alpha, bool ci,
                    bool free_exponents) {
  for (int j = 0; j < 4; ++j) {
    LawParam& p = L.params[j];
    p.name = kLinkNames[j], p.unit = kUnits[j];
    p.ref = std::exp(beta[j]);
    p.ref_se = p.ref * std::sqrt(std::max(L.cov[j][j], 0.0));
    p.exponent = beta[4 + j];
    p.exponent_fixed = fixed_alpha[j];
    p.exponent_se = fixed_alpha[j] ? 0.0 : std::sqrt(std::max(L.cov[4 + j][4 + j], 0.0));
    if (ci && !fixed_alpha[j]) p.exponent_ci95 = std::array<double, 2>{p.exponent - 1.959964 * p.exponent_se, p.exponent + 1.959964 * p.exponent_se};
  }
  if (fixed_alpha[2]) L.mu = L.params[2].ref / L.N_ref, L.mu_se = L.params[2].ref_se / L.N_ref;
  if (fixed_alpha[0]) L.pendulum_length = L.N_ref / L.params[0].ref, L.pendulum_length_se = *L.pendulum_length * L.params[0].ref_se / L.params[0].ref;
  if (!ci && free_exponents)
    L.warnings.push_back("two distinct loads: no 95 % interval for the exponents (three or more loads test a power law; two only fit one)");
}

// The likelihood-ratio test against the records' own fits; a violated law is not converged.
void likelihood_ratio_test(LoadLawResult& L, const Problem& P, const std::vector<FitResult>& own, double ss_law, size_t held,
                           bool free_exponents) {
  double ss_own = 0;
  for (size_t b = 0; b < P.blocks.size(); ++b) ss_own += own_sum_of_squares(P, P.blocks[b], own[b]);
  L.lr = std::max(0.0, ss_law - ss_own);
  L.lr_df = 4 * static_cast<int>(own.size()) - (8 - static_cast<int>(held));
  if (L.lr_df > 0) {
    L.p_value = boost::math::cdf(boost::math::complement(boost::math::chi_squared(L.lr_df), L.lr));
    L.rejected = L.p_value < 0.05;
  } else {
    L.warnings.push_back("as many law parameters as the records' own: no likelihood-ratio test");
  }
  if (L.rejected) {
    char b[300];
    std::snprintf(b, sizeof b, "the records violate the load law: likelihood ratio %.4g on %d degrees of freedom against their own fits, "
                  "p = %.3g < 0.05%s", L.lr, L.lr_df, L.p_value, free_exponents ? "" : " (--free-exponents frees k's and T0's exponents)");
    L.termination = b;
    L.converged = false;
  }
}

}  // namespace

LoadLawResult fit_load_law(const std::vector<Measurement>& tests, const LawOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (tests.size() < 2) throw Error("--load-law needs records of one link at two or more vertical loads");
  if (opt.fit.loss != "none") throw Error("--load-law fits plain least squares: its likelihood-ratio test needs it (no --loss)");
  const Setup S = setup_problem(tests, opt.fit);
  const Problem& P = S.P;
  LoadLawResult L;
  L.direction = to_string(tests[0].direction);
  L.kind = to_string(tests[0].kind);
  const std::vector<FitResult> own = own_fits(tests, opt, L);
  double lg = 0;
  for (const auto& r : L.records) lg += std::log(r.load);
  if (const auto [lo, hi] = loads_covered(L); hi < 1.05 * lo) throw Error("--load-law: every record was tested at about the same load (" + std::to_string(lo) + " N): nothing to fit a law to");
  L.N_ref = std::exp(lg / static_cast<double>(tests.size()));

  const std::array<bool, 4> fixed_alpha{!opt.free_exponents, false, !opt.free_exponents, false};
  std::array<double, 8> beta = law_start(L, P, fixed_alpha);
  std::vector<std::vector<double>> nuis;
  for (size_t b = 0; b < P.blocks.size(); ++b) nuis.push_back(own_nuisances(own[b], P.blocks[b]));
  ceres::Problem pb;
  for (size_t b = 0; b < P.blocks.size(); ++b) {
    pb.AddResidualBlock(law_cost(P, P.blocks[b], std::log(L.records[b].load / L.N_ref)), nullptr, beta.data(), nuis[b].data());
    configure_nuisances(pb, P.blocks[b], nuis[b].data());
  }
  std::vector<int> held;
  for (int j = 0; j < 4; ++j)
    if (fixed_alpha[j]) held.push_back(4 + j);
  if (!held.empty()) pb.SetManifold(beta.data(), new ceres::SubsetManifold(8, held));
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(opt.fit), &pb, &sum);
  if (!sum.IsSolutionUsable()) throw NumericalError(Location{L.records[0].csv}, "the load law's solver failed: " + sum.message);
  L.iterations = static_cast<int>(sum.iterations.size()) - 1;
  L.converged = sum.termination_type == ceres::CONVERGENCE;
  L.termination = std::string(ceres::TerminationTypeToString(sum.termination_type)) + ": " + sum.message;

  const double ss_law = 2 * sum.final_cost;
  law_covariance(L, P, pb, beta, ss_law, held.size());
  law_parameters(L, beta, fixed_alpha, distinct_loads(L) >= 3, opt.free_exponents);
  likelihood_ratio_test(L, P, own, ss_law, held.size(), opt.free_exponents);
  L.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return L;
}

std::pair<double, double> loads_covered(const LoadLawResult& r) {
  double lo = INFINITY, hi = 0;
  for (const auto& x : r.records) lo = std::min(lo, x.load), hi = std::max(hi, x.load);
  return {lo, hi};
}

LawValue law_value(const LoadLawResult& r, int j, double N) {
  const double x = std::log(N / r.N_ref);
  const double v = r.params[j].ref * std::pow(N / r.N_ref, r.params[j].exponent);
  const double var = r.cov[j][j] + x * x * r.cov[4 + j][4 + j] + 2 * x * r.cov[j][4 + j];
  return {v, v * std::sqrt(std::max(var, 0.0))};
}

// ---------------------------------------------------------------- files

void write_load_law(const LoadLawResult& r, const fs::path& dir) {
  json j;
  j["kind"] = "load-law";
  j["name"] = r.name, j["direction"] = r.direction, j["record_kind"] = r.kind;
  j["N_ref_n"] = r.N_ref;
  j["law"] = "p(N) = p_ref (N / N_ref)^exponent";
  json ps = json::array();
  for (const auto& p : r.params) {
    json e = {{"name", p.name}, {"unit", p.unit}, {"ref", p.ref}, {"ref_se", p.ref_se}, {"exponent", p.exponent},
              {"exponent_se", p.exponent_se}, {"exponent_fixed", p.exponent_fixed}};
    e["exponent_ci95"] = p.exponent_ci95 ? json{(*p.exponent_ci95)[0], (*p.exponent_ci95)[1]} : json(nullptr);
    ps.push_back(e);
  }
  j["params"] = ps;
  j["covariance_names"] = {"log k_ref", "log k1_ref", "log T0_ref", "log c_ref", "exponent k", "exponent k1", "exponent T0", "exponent c"};
  j["covariance"] = r.cov;
  json recs = json::array();
  for (const auto& x : r.records)
    recs.push_back({{"test", x.test}, {"csv", x.csv}, {"csv_sha256", x.csv_sha256}, {"load_n", x.load}, {"load_from", x.load_from},
                    {"own_fit", {{"k", x.value[0]}, {"k1", x.value[1]}, {"T0", x.value[2]}, {"c", x.value[3]}}},
                    {"own_fit_se", {{"k", x.se[0]}, {"k1", x.se[1]}, {"T0", x.se[2]}, {"c", x.se[3]}}}});
  j["records"] = recs;
  const auto [lo, hi] = loads_covered(r);
  j["loads_covered_n"] = {lo, hi};
  j["likelihood_ratio"] = {{"statistic", r.lr}, {"df", r.lr_df}, {"p_value", r.p_value}, {"rejected", r.rejected}};
  j["derived"] = {{"mu", r.mu ? json(*r.mu) : json(nullptr)},
                  {"mu_se", r.mu_se ? json(*r.mu_se) : json(nullptr)},
                  {"pendulum_length_m", r.pendulum_length ? json(*r.pendulum_length) : json(nullptr)},
                  {"pendulum_length_se_m", r.pendulum_length_se ? json(*r.pendulum_length_se) : json(nullptr)}};
  j["converged"] = r.converged, j["termination"] = r.termination, j["iterations"] = r.iterations;
  j["residual_over_noise"] = r.residual_over_noise, j["seconds"] = r.seconds, j["warnings"] = r.warnings;
  j["uicfit_version"] = kVersion, j["git_commit"] = kGitCommit;
  io::write_file_atomic(dir / (r.name + ".json"), j.dump(2) + "\n");
}

bool is_load_law_file(const fs::path& file) {
  try {
    return json::parse(io::read_text_file(file)).value("kind", "") == "load-law";
  } catch (const json::exception&) {
    return false;
  }
}

LoadLawResult read_load_law(const fs::path& file) {
  json j;
  try {
    j = json::parse(io::read_text_file(file));
  } catch (const json::exception& e) {
    throw Error(Location{file.string()}, std::string("not a JSON file: ") + e.what());
  }
  if (j.value("kind", "") != "load-law") throw Error(Location{file.string()}, "not a load-law fit (kind = \"load-law\")");
  try {
    LoadLawResult r;
    r.name = j.at("name"), r.direction = j.at("direction"), r.kind = j.value("record_kind", "decay");
    r.N_ref = j.at("N_ref_n");
    for (int k = 0; k < 4; ++k) {
      const auto& p = j.at("params").at(static_cast<size_t>(k));
      LawParam& q = r.params[k];
      q.name = p.at("name"), q.unit = p.at("unit"), q.ref = p.at("ref"), q.ref_se = p.at("ref_se");
      q.exponent = p.at("exponent"), q.exponent_se = p.at("exponent_se"), q.exponent_fixed = p.at("exponent_fixed");
      if (!p.at("exponent_ci95").is_null()) q.exponent_ci95 = std::array<double, 2>{p["exponent_ci95"][0], p["exponent_ci95"][1]};
    }
    r.cov = j.at("covariance").get<std::array<std::array<double, 8>, 8>>();
    for (const auto& x : j.at("records")) {
      LawRecord rec;
      rec.test = x.at("test"), rec.csv = x.at("csv"), rec.csv_sha256 = x.value("csv_sha256", "");
      rec.load = x.at("load_n"), rec.load_from = x.value("load_from", "");
      for (int k = 0; k < 4; ++k) rec.value[k] = x.at("own_fit").at(kLinkNames[k]), rec.se[k] = x.at("own_fit_se").at(kLinkNames[k]);
      r.records.push_back(rec);
    }
    const auto& lr = j.at("likelihood_ratio");
    r.lr = lr.at("statistic"), r.lr_df = lr.at("df"), r.p_value = lr.at("p_value"), r.rejected = lr.at("rejected");
    const auto& d = j.at("derived");
    if (!d.at("mu").is_null()) r.mu = d["mu"].get<double>(), r.mu_se = d["mu_se"].get<double>();
    if (!d.at("pendulum_length_m").is_null())
      r.pendulum_length = d["pendulum_length_m"].get<double>(), r.pendulum_length_se = d["pendulum_length_se_m"].get<double>();
    r.converged = j.at("converged"), r.termination = j.value("termination", "");
    r.iterations = j.value("iterations", 0), r.residual_over_noise = j.value("residual_over_noise", 0.0);
    r.seconds = j.value("seconds", 0.0), r.warnings = j.value("warnings", std::vector<std::string>{});
    return r;
  } catch (const json::exception& e) {
    throw Error(Location{file.string()}, std::string("malformed load-law fit: ") + e.what());
  }
}

std::string load_law_summary(const LoadLawResult& r) {
  const auto [lo, hi] = r.records.empty() ? std::pair{0.0, 0.0} : loads_covered(r);
  std::string s = r.name + "  load law of " + std::to_string(r.records.size()) + " " + r.direction + " " + r.kind + " records, N_ref = " +
                  num::shown(r.N_ref, "N") + ", loads " + num::plain(lo * 1e-3) + " to " + num::shown(hi, "N") + "  " +
                  (r.converged ? "converged" : r.rejected ? "LAW REJECTED" : "NOT CONVERGED") + "\n";
  for (const auto& p : r.params) {
    s += "    " + p.name + " = " + num::pm(p.ref, p.ref_se, p.unit) + " x (N / N_ref)^";
    if (p.exponent_fixed) s += num::plain(p.exponent) + " (fixed)";
    else s += "(" + num::pm(p.exponent, p.exponent_se, "") + ")";
    if (!p.exponent_fixed && p.exponent_ci95)
      s += ", 95 % [" + num::rounded_like((*p.exponent_ci95)[0], p.exponent_se) + ", " + num::rounded_like((*p.exponent_ci95)[1], p.exponent_se) + "]";
    s += "\n";
  }
  if (r.mu) s += "    mu = T0 / N = " + num::pm(*r.mu, *r.mu_se, "") + "\n";
  if (r.pendulum_length) s += "    pendulum length = N / k = " + num::shown_pm(*r.pendulum_length, *r.pendulum_length_se, "m") + "\n";
  if (r.lr_df > 0)
    s += "    likelihood ratio against the records' own fits: " + num::plain(r.lr, 4) + " on " + std::to_string(r.lr_df) +
         " degrees of freedom, p = " + num::plain(r.p_value, 3) + (r.rejected ? ": the records violate the law" : "") + "\n";
  for (const auto& w : r.warnings) s += "    warning: " + w + "\n";
  if (!r.converged) s += "    " + r.termination + "\n";
  return s;
}

}  // namespace uicfit::fit
