#pragma once
// Studies: many wagon runs of one base parameter set whose inputs vary, to carry a fit's
// uncertainty (or a design sweep) to the critical speed and the running limits.
//
// A study file names the base set, the inputs and the outputs. Sample i's inputs come from
// (seed, i) alone, so the results do not depend on how the samples are spread over threads or
// MPI ranks; each finished sample is one JSON file written atomically, which is what makes a
// killed study resumable. The engines (a thread pool here, MPI ranks in the CLI) only hand out
// sample indices.
#include <cstdint>
#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "wagon/running.hpp"

#include "common/mvn.hpp"
#include "io/param_file.hpp"
#include "wagon/freight_wagon.hpp"

namespace uicfit::study {

// One varying input. From a fit: the identified link parameters drawn jointly from the fit's
// covariance (a multivariate normal truncated to the parameters' declared bounds) into the
// fit's slot (suspension.<direction>). From a load law (fit/load_law.hpp): its references and
// free exponents drawn jointly from its covariance (in log p_ref and alpha), the link then taken
// at each sample's static box load (so that a freight.mass input sweeps the payload). Else one
// declared parameter, "section.key".
struct Input {
  enum Kind { fit, uniform, normal, grid, law } kind = uniform;
  std::string parameter;                 // section.key (not for fit)
  double a = 0, b = 0;                   // uniform: low, high; normal: mean, sd
  std::vector<double> values;            // grid: sample i takes values[i % n]
  // fit: names "section.key", estimates and the lower factor of the covariance.
  std::vector<std::string> names;
  std::vector<double> mean;
  std::vector<std::vector<double>> factor;
  std::vector<std::pair<double, double>> bounds;
  std::string source;                    // the fit JSON
  // law: names "<slot>.<p>_ref" [SI] and "<slot>.<p>_exponent" [-] of the drawn ones; the law's
  // fixed exponents and reference load; the draw is of (log p_ref, free exponents).
  std::string slot;
  std::array<double, 4> fixed_exponent{};  // NaN where drawn
  std::vector<int> law_index;              // per name: 0..3 a reference, 4..7 an exponent
  double N_ref = 0;
};

struct Outputs {
  std::string critical_speed = "ramp";   // ramp | steps | both | none
  // The critical-speed settings, by default those of 'wagon critical-speed' (one declaration,
  // wagon::CriticalSpeedSettings); every one is a key of [outputs] (study_key_names()).
  wagon::CriticalSpeedSettings critical;
  std::optional<double> nominal_kmh;     // the nominal-speed run, assessed by EN 14363
  double nominal_duration_s = 20;
  double nominal_settle_s = wagon::kSettleTime;  // s, the nominal run's start excluded from the assessment
  std::vector<double> limit_cycle_kmh;   // limit-cycle amplitude and frequency at these speeds
  double limit_cycle_duration_s = 20;
  double rate = 100;                     // Hz, the nominal and limit-cycle runs' samples
};

struct Study {
  std::string name;
  std::filesystem::path file, base;
  io::ParamFile base_file;
  int samples = 0;
  std::uint64_t seed = 1;
  double service_kmh = 0;                // hunting below this counts (120 empty, 100 loaded, or given)
  double rtol = 1e-6;                    // -, CVODE relative tolerance of every run (docs/running.md: 1e-5 keeps every verdict)
  // 1/s, the velocities' absolute tolerance per the positions' (RunSettings::velocity_atol_rate;
  // 0: one atol for both, as before issue #17)
  double velocity_atol_rate = wagon::RunSettings{}.velocity_atol_rate;
  std::vector<Input> inputs;
  Outputs outputs;
  std::vector<std::string> input_names() const;   // columns, in order
  std::vector<std::string> output_names() const;
};

// What an output or input column means, with its unit, for tables and axes.
std::string column_label(const std::string& name);

// Reads and checks a study file; errors name the file, line and key, as for parameter files.
Study read_study(const std::filesystem::path& path);

// Sample i's input values (SI), in input_names() order: a function of (seed, i) only.
std::vector<double> draw_inputs(const Study& s, int i);
// Sample x's parameter file: the base with the declared inputs set, the laws at the sample's load,
// and a link no input sets scaled with the static box load when the freight differs from the base's.
io::ParamFile sample_parameters(const Study& s, const std::vector<double>& x);

struct SampleResult {
  int index = 0;
  std::vector<double> inputs;
  std::map<std::string, double> outputs;  // missing: not computed (failed or not defined)
  bool ok = true;
  std::string message;
  double seconds = 0;
};

// Runs sample i (never throws for a failing sample: it is recorded with its message).
SampleResult run_sample(const Study& s, int i, const std::filesystem::path& cache);

std::filesystem::path sample_path(const std::filesystem::path& out, int i);
void write_sample(const std::filesystem::path& out, const SampleResult& r);  // atomic
std::optional<SampleResult> read_sample(const std::filesystem::path& out, int i);

// Builds the base set's contact table into the cache once, before workers start.
void prepare_cache(const Study& s, const std::filesystem::path& cache);

// The thread engine: samples not yet on disk (all of them without `resume`), `threads` at a
// time, each written when done; progress(done, failed, total) after each. Returns how many
// were computed (not skipped).
int run_threads(const Study& s, const std::filesystem::path& out, int threads, bool resume,
                const std::filesystem::path& cache, const std::function<void(int, int, int)>& progress);

// The claim loop every engine shares: next() hands out indices (-1: none left); finished
// samples on disk are skipped when resuming.
int run_claimed(const Study& s, const std::filesystem::path& out, bool resume, const std::filesystem::path& cache,
                const std::function<int()>& next, const std::function<void(const SampleResult&)>& done);

// Statistics of the finished study: results.csv, summary.json, the report page and figures.
struct OutputStats {
  int n = 0;
  double mean = 0, sd = 0, q05 = 0, q50 = 0, q95 = 0;
};
OutputStats output_stats(std::vector<double> v);
// Spearman rank correlation (average ranks for ties); NaN with fewer than 3 pairs or no spread.
double rank_correlation(const std::vector<double>& a, const std::vector<double>& b);

// The declared unit of an input "section.key" of the wagon schema ("" when it is not declared).
std::string input_unit(const std::string& dotted);

// Every setting of the outputs, with units in the names (summary.json's "settings").
nlohmann::json settings_json(const Outputs& o);
nlohmann::json summarise(const Study& s, const std::vector<SampleResult>& rs);
// The finished samples on disk, in index order (missing ones left out).
std::vector<SampleResult> read_samples(const Study& s, const std::filesystem::path& out);

}  // namespace uicfit::study
