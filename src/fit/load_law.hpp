#pragma once
// The link's load law: one joint fit of records of the same link at two or more vertical loads N,
// every element parameter a power law in the load,
//   p(N) = p_ref (N / N_ref)^alpha_p,   N_ref the geometric mean of the records' loads,
// alpha fixed to 1 for k and T0 by default (the pendulum, k = N / l, and Coulomb, T0 = mu N,
// laws), free for k1 and c; every record keeps its own nuisances (zero, release, drift, ...).
// Fitted in log p_ref and alpha; the likelihood-ratio test against each record's own fit,
//   LR = sum r^2 (law) - sum r^2 (own fits) ~ chi^2(4 n_records - free law parameters),
// residuals in noise sigmas, says whether the records follow the law (rejected at 5 %).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fit/fit.hpp"

namespace uicfit::fit {

struct LawParam {
  std::string name, unit;
  double ref = 0, ref_se = 0;        // SI at N_ref
  double exponent = 1, exponent_se = 0;
  bool exponent_fixed = false;
  std::optional<std::array<double, 2>> exponent_ci95;  // free exponents with three or more loads
};

struct LawRecord {  // one record and its own fit
  std::string test, csv, csv_sha256;
  double load = 0;          // N
  std::string load_from;    // "vertical_load" | "rig mass x g"
  std::array<double, 4> value{}, se{};  // its own fit's k, k1, T0, c (SI); se 0 when not identified
};

struct LoadLawResult {
  std::string name, direction, kind;  // kind of the records: decay | forced
  double N_ref = 0;                   // N
  std::array<LawParam, 4> params;     // k, k1, T0, c
  // Covariance of (log k_ref, log k1_ref, log T0_ref, log c_ref, alpha_k, alpha_k1, alpha_T0,
  // alpha_c); zero rows for fixed exponents.
  std::array<std::array<double, 8>, 8> cov{};
  std::vector<LawRecord> records;
  double lr = 0, p_value = 1;
  int lr_df = 0;
  bool rejected = false;  // the records violate the law at 5 %
  std::optional<double> mu, mu_se;                            // T0 / N, when alpha_T0 = 1
  std::optional<double> pendulum_length, pendulum_length_se;  // N / k [m], when alpha_k = 1
  bool converged = false;
  std::string termination;
  double residual_over_noise = 0;  // RMS of the law's residuals in noise sigmas
  int iterations = 0;
  double seconds = 0;
  std::vector<std::string> warnings;
};

struct LawOptions {
  FitOptions fit;               // for each record's own fit and the law's solver
  bool free_exponents = false;  // alpha of k and T0 free too
};

// The vertical load a record was tested at: its vertical_load, else its rig mass x g.
double record_load(const Measurement& m, std::string* from = nullptr);

LoadLawResult fit_load_law(const std::vector<Measurement>& tests, const LawOptions& opt);

// The lowest and highest load the law's records were tested at (N).
std::pair<double, double> loads_covered(const LoadLawResult& r);

// The law's value of parameter j at load N with its standard error (delta method in log p).
struct LawValue {
  double value, se;
};
LawValue law_value(const LoadLawResult& r, int j, double N);

// Files: fits/NAME.json with kind = "load-law"; read back for regen, reports and studies.
void write_load_law(const LoadLawResult& r, const std::filesystem::path& dir);
LoadLawResult read_load_law(const std::filesystem::path& file);
bool is_load_law_file(const std::filesystem::path& file);
std::string load_law_summary(const LoadLawResult& r);  // the terminal's lines

}  // namespace uicfit::fit
