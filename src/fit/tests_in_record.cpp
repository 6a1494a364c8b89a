#include "fit/tests_in_record.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/signal.hpp"

namespace uicfit::fit {

namespace {

struct Run {
  size_t a = 0, b = 0;  // samples [a, b)
  bool still = false;
};

// Blocks of about 0.1 s, still or moving, merged into runs.
std::vector<Run> runs_of(const Measurement& m, double sigma) {
  const size_t n = m.x.size();
  // 0.1 s, and never under 20 samples: a record whose clock is off by a unit (ms read as s) is
  // judged on the same samples as the true one, so that its slip is found by the plausibility
  // checks and not mistaken for several tests.
  const size_t w = std::max<size_t>(20, static_cast<size_t>(std::lround(0.1 * m.sample_rate)));
  std::vector<Run> runs;
  for (size_t a = 0; a < n; a += w) {
    const size_t b = std::min(n, a + w);
    const auto [lo, hi] = std::minmax_element(m.x.begin() + static_cast<long>(a), m.x.begin() + static_cast<long>(b));
    const bool still = *hi - *lo < 8.0 * sigma;
    if (!runs.empty() && runs.back().still == still) runs.back().b = b;
    else runs.push_back({a, b, still});
  }
  return runs;
}

// Turning points of x in [a, b) beyond a reversal of `step` (a zigzag with hysteresis).
std::vector<size_t> turning_points(const std::vector<double>& x, size_t a, size_t b, double step) {
  std::vector<size_t> tp;
  size_t ext = a;
  int dir = 0;  // 0 until x first moves by `step` from x[a]
  for (size_t i = a + 1; i < b; ++i) {
    if (dir == 0) {
      if (std::abs(x[i] - x[a]) > step) dir = x[i] > x[a] ? 1 : -1, ext = i;
    } else if (dir > 0 ? x[i] > x[ext] : x[i] < x[ext]) {
      ext = i;  // the swing goes on
    } else if (std::abs(x[i] - x[ext]) > step) {
      tp.push_back(ext);  // reversed by more than `step`: ext was a turning point
      dir = -dir, ext = i;
    }
  }
  return tp;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string name_at(const Measurement& m, double t) {
  return m.name + "@" + num::plain(t, 6) + "s";
}

std::vector<FoundTest> find_decays(const Measurement& m, double sigma) {
  const auto runs = runs_of(m, sigma);
  const double min_hold = 0.2;  // s, and 40 samples
  auto long_still = [&](const Run& q) { return q.still && q.b - q.a >= 40 && m.t[q.b - 1] - m.t[q.a] >= min_hold; };
  std::vector<FoundTest> found;
  std::vector<size_t> hold_run;
  for (size_t r = 0; r + 1 < runs.size(); ++r) {
    const Run& q = runs[r];
    if (!long_still(q)) continue;
    const Run& act = runs[r + 1];
    // The motion after the hold, up to the next still run of a hold's length.
    size_t end = act.b;
    for (size_t k = r + 2; k < runs.size(); ++k) {
      if (long_still(runs[k])) break;
      end = runs[k].b;
    }
    const auto tp = turning_points(m.x, act.a > 0 ? act.a - 1 : 0, end, 10.0 * sigma);
    const double level = median_of(std::vector<double>(m.x.begin() + static_cast<long>(q.a), m.x.begin() + static_cast<long>(q.b)));
    if (tp.size() < 3 || std::abs(m.x[tp[0]] - level) < 30.0 * sigma) continue;
    // Released from a pull-out, the link comes to rest away from the hold: a still stretch at a
    // turning point of a dying oscillation rests where the oscillation ends.
    if (end < act.a + 5) continue;  // no motion to come to rest from (split_fuzz's first find)
    const size_t tail = end - (end - act.a) / 5;
    const double rest = median_of(std::vector<double>(m.x.begin() + static_cast<long>(tail), m.x.begin() + static_cast<long>(end)));
    if (std::abs(rest - level) < 30.0 * sigma) continue;
    found.push_back({Window{"", m.t[q.a], m.t.back()}, m.t[q.b - 1], level});
    hold_run.push_back(r);
  }
  // Each test ends where the rig starts pulling out for the next (below).
  for (size_t i = 0; i + 1 < found.size(); ++i) {
    const size_t next_hold = runs[hold_run[i + 1]].a;
    const size_t from = runs[hold_run[i]].b;
    const auto tp = turning_points(m.x, from, next_hold, 10.0 * sigma);
    // The pull-out runs monotonically from the rest to the next hold: it starts at the rest's
    // extreme on the side away from that hold (searched from the turning point before the last,
    // since the last may be the ramp's own foot), less a few samples.
    const size_t lo = tp.size() >= 2 ? tp[tp.size() - 2] : from;
    const bool up = found[i + 1].hold_level > m.x[lo];
    size_t cut = lo;
    for (size_t k = lo; k < next_hold; ++k)
      if (up ? m.x[k] < m.x[cut] : m.x[k] > m.x[cut]) cut = k;
    cut = std::max(lo, cut >= 5 ? cut - 5 : 0);
    found[i].window.end = m.t[std::min(cut, next_hold - 1)];
  }
  for (auto& f : found) f.window.name = name_at(m, f.window.start);
  return found;
}

std::vector<FoundTest> find_blocks(const Measurement& m, double sigma) {
  const auto runs = runs_of(m, sigma);
  const double min_pause = 0.5;  // s
  std::vector<FoundTest> found;
  size_t a = std::string::npos, b = 0;
  for (const Run& r : runs) {
    const bool pause = r.still && m.t[r.b - 1] - m.t[r.a] >= min_pause;
    if (!pause) {
      if (a == std::string::npos) a = r.a;
      b = r.b;
    } else if (a != std::string::npos) {
      found.push_back({Window{"", m.t[a], m.t[b - 1]}, 0, 0}), a = std::string::npos;
    }
  }
  if (a != std::string::npos) found.push_back({Window{"", m.t[a], m.t[b - 1]}, 0, 0});
  // Blocks of a second or less between pauses are no test (a touch of the actuator).
  std::erase_if(found, [](const FoundTest& f) { return f.window.end - f.window.start < 1.0; });
  for (auto& f : found) f.window.name = name_at(m, f.window.start);
  return found;
}

}  // namespace

std::vector<FoundTest> find_tests(const Measurement& m) {
  if (m.x.size() < kMinSamples || !(m.sample_rate > 0)) return {};
  const double sigma = std::max(noise_sigma_second_differences(m.x), 1e-12);
  return m.kind == TestKind::decay ? find_decays(m, sigma) : find_blocks(m, sigma);
}

std::string describe_tests(const Measurement& m, const std::vector<FoundTest>& found) {
  std::string s = std::to_string(found.size()) + (m.kind == TestKind::decay ? " release" : " excitation block") + (found.size() == 1 ? "" : "s") + " at ";
  for (size_t i = 0; i < found.size(); ++i)
    s += (i == 0 ? "" : i + 1 == found.size() ? " and " : ", ") +
         num::plain(m.kind == TestKind::decay ? found[i].release : found[i].window.start, 6);
  return s + " s";
}

void refuse_several_tests(const Measurement& m) {
  const auto found = find_tests(m);
  if (found.size() <= 1) return;
  std::string windows;
  for (const auto& f : found) windows += "\n  " + num::plain(f.window.start, 6) + " to " + num::plain(f.window.end, 6) + " s";
  throw Error(Location{m.csv_path.string()}, "found " + describe_tests(m, found) + ": a recording of several tests is never fitted as one. "
                                             "Split it, 'uicfit split " + m.csv_path.string() + "', or name its tests in the sidecar as "
                                             "[[windows]] (start, end in s) and fit them one by one or with --joint:" + windows);
}

}  // namespace uicfit::fit
