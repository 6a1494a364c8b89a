#pragma once
// Measured against fitted, with what noise alone would do: every metric of a test goes through
// one pipeline (the differentiator, cycle splitting and decay features the measured record
// sees), applied to the measured record, to the fitted trajectory, and to the fitted
// trajectory plus many seeded noise realisations at the estimated noise level (white part and
// recorder step). The 2.5-97.5 % range of a metric over the realisations is its band; the
// measured value inside it is "within noise".
//
// Verdicts. A metric is uninformative when its band is wider than the metric's own scale (its
// fitted value, or the release amplitude for positions) or when fewer than 90 % of the
// realisations show it at all; those are reported but not judged. Over the M judged metrics a
// correct fit leaves each outside its band with probability about 5 %, so the comparison is
// consistent when at most k_M are outside, k_M the smallest count with
// P(Binomial(M, 0.05) > k_M) <= 0.05, and none is far outside (beyond twice the band's
// half-width on its side from the band's median).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fit/model_eval.hpp"
#include "report/loops.hpp"

namespace uicfit::report {

struct BandOptions {
  int realisations = 200;              // 0: no bands (metrics only)
  std::uint64_t seed = 20261214;       // realisation r draws from (seed, r) only
};

struct TestComparison {
  std::string test;
  bool decay = false;  // a free decay (whole-decay metrics), else a forced test
  std::vector<MetricRow> rows;
  LoopMetrics measured, fitted;
  std::string force_note, noise_note;
  int realisations = 0;
  int judged = 0, outside = 0, allowed = 0;
  bool any_far = false;
  bool consistent = true;  // meaningful when realisations > 0
  // Loop figure: the fitted loop's displacement with the 2.5 / 97.5 % force of the realisations
  // at each sample (released part of a decay), N.
  std::vector<double> env_x, env_lo, env_hi;
};

TestComparison compare_test(const fit::FitSeries& s, const BandOptions& opt = {});
nlohmann::json to_json(const TestComparison& c);
std::string format_table(const TestComparison& c);

// A row as printed (CLI table and pages alike): values in the display units (mm, kN), "fitted"
// the median of the fitted model with this record's noise when there are bands (noise_free the
// noise-free value where it differs from that median by more than a quarter of the band).
struct RowText {
  std::string name, unit, measured, fitted, noise_free, band, verdict, note;
};
RowText row_text(const MetricRow& r, bool bands);

// "within noise", "OUTSIDE", "FAR OUTSIDE" or "not judged"; and the comparison's one line.
std::string verdict_word(const MetricRow& r);
std::string verdict_line(const TestComparison& c);

// Smallest k with P(Binomial(M, p) > k) <= alpha.
int allowed_outside(int M, double p = 0.05, double alpha = 0.05);

}  // namespace uicfit::report
