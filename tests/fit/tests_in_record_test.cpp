// Issue 46: a continuous recording in which the rig was released three times. It is never fitted
// as one; the splitter finds the three releases, and each test, cut out, fits to its own truth.
#include "fit/tests_in_record.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "common/error.hpp"
#include "fit/fit.hpp"
#include "friction/rig.hpp"
#include "friction/rig_exact.hpp"
#include "io/measurement.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

struct Pull {
  LinkParams<double> link;
  double x0;  // m
};
constexpr double kMass = 3391.0, kRate = 200.0, kHold = 0.8, kDecay = 7.0, kRamp = 1.5, kNoise = 50e-6;

// Hold, release, decay, then a slow pull-out to the next hold: one clock, one file (s, mm).
std::filesystem::path write_three_pulls(const std::filesystem::path& dir, const std::vector<Pull>& pulls, std::vector<double>& releases) {
  std::mt19937_64 rng(46);
  std::normal_distribution<double> n(0.0, kNoise);
  std::string csv = "t,x\n";
  const double h = 1.0 / kRate;
  size_t i = 0;
  double last = pulls.front().x0;
  char buf[64];
  auto put = [&](double x) {
    std::snprintf(buf, sizeof buf, "%.6f,%.5f\n", static_cast<double>(i++) * h, (x + n(rng)) * 1e3);
    csv += buf;
  };
  for (size_t p = 0; p < pulls.size(); ++p) {
    if (p > 0)  // the pull-out: a smooth ramp from the rest to the next hold
      for (double s = 0; s < kRamp; s += h) put(last + (pulls[p].x0 - last) * 0.5 * (1 - std::cos(std::numbers::pi * s / kRamp)));
    for (double s = 0; s < kHold; s += h) put(pulls[p].x0);
    releases.push_back(static_cast<double>(i) * h);
    RigDecaySolution<double> sol(pulled_out_setup(kMass, pulls[p].link, pulls[p].x0), kDecay);
    for (double s = 0; s < kDecay; s += h) {
      double x, v, f;
      sol.eval(s, x, v, f);
      put(x);
      last = x;
    }
  }
  test::write(dir / "three.csv", csv);
  test::write(dir / "three.toml", "[test]\nname = \"three\"\nkind = \"decay\"\ndirection = \"lateral\"\n[rig]\nmass = 3391\n"
                                  "[channels]\ntime = \"t\"\ndisplacement = \"x\"\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\n");
  return dir / "three.csv";
}

TEST(TestsInRecord, ThreePullOutsAreThreeDecaysEachFittedToItsTruth) {
  const auto dir = test::scratch_dir("three-pulls");
  const std::vector<Pull> pulls = {{{2.0e5, 1.5e6, 2000, 800}, 0.045}, {{2.2e5, 1.6e6, 1500, 600}, 0.040}, {{1.8e5, 1.4e6, 2500, 900}, 0.050}};
  std::vector<double> releases;
  const auto csv = write_three_pulls(dir, pulls, releases);
  const Measurement m = read_measurement(csv);
  // Fitted as one, it is refused with the count and both ways out.
  try {
    fit::fit_tests({m}, {});
    ADD_FAILURE() << "a recording of three tests was fitted as one";
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("found 3 releases"), std::string::npos) << w;
    EXPECT_NE(w.find("uicfit split"), std::string::npos) << w;
    EXPECT_NE(w.find("[[windows]]"), std::string::npos) << w;
  }
  const auto found = fit::find_tests(m);
  ASSERT_EQ(found.size(), 3u) << fit::describe_tests(m, found);
  for (size_t p = 0; p < 3; ++p) {
    EXPECT_NEAR(found[p].release, releases[p], 0.11) << p;  // within a 0.1 s block of the true release
    EXPECT_LT(found[p].window.start, releases[p] - 0.3) << "the window keeps the hold";
    if (p + 1 < 3) EXPECT_LT(found[p].window.end, releases[p + 1] - kHold) << "the window stops before the next pull-out";
    const fit::FitResult r = fit::fit_tests({cut_window(m, found[p].window)}, {});
    ASSERT_TRUE(r.converged) << p << ": " << r.termination;
    const double truth[] = {pulls[p].link.k, pulls[p].link.k1, pulls[p].link.T0, pulls[p].link.c};
    for (size_t j = 0; j < 4; ++j) {
      ASSERT_TRUE(r.params[j].std_error) << r.params[j].name;
      EXPECT_LT(std::abs(r.params[j].value - truth[j]), 4.5 * *r.params[j].std_error)
          << "pull " << p << " " << r.params[j].name << " = " << r.params[j].value << " +- " << *r.params[j].std_error << ", truth " << truth[j];
    }
  }
  // The same windows named in the sidecar: read_tests gives the three tests.
  std::string toml = test::slurp(dir / "three.toml");
  for (const auto& f : found)
    toml += "[[windows]]\nname = \"" + f.window.name + "\"\nstart = " + std::to_string(f.window.start) + "\nend = " + std::to_string(f.window.end) + "\n";
  test::write(dir / "three.toml", toml);
  const auto tests = read_tests(csv);
  ASSERT_EQ(tests.size(), 3u);
  EXPECT_EQ(tests[1].name, found[1].window.name);
  EXPECT_EQ(fit::find_tests(tests[1]).size(), 1u);
  std::filesystem::remove_all(dir);
}

// A single decay and a single forced test are one test each (no false second release).
TEST(TestsInRecord, BundledRecordsAreOneTestEach) {
  for (const char* n : {"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-worn", "lat-empty-decay-small", "lat-loaded-decay-01",
                        "long-empty-decay-01", "lat-empty-forced-01", "lat-loaded-forced-01"}) {
    const Measurement m = read_measurement(test::source_dir() / "measurements" / (std::string(n) + ".csv"));
    EXPECT_EQ(fit::find_tests(m).size(), 1u) << n << ": " << fit::describe_tests(m, fit::find_tests(m));
  }
}

}  // namespace
}  // namespace uicfit

namespace uicfit {
namespace {

// split_fuzz's first find (tests/data/fuzz/split-median-of-nothing): a "hold" followed by motion
// of fewer than five samples took the median of an empty rest. The record as the harness builds it.
TEST(TestsInRecord, AHoldFollowedByAlmostNothingIsNoTest) {
  const std::string bytes = test::slurp(test::source_dir() / "tests/data/fuzz/split-median-of-nothing");
  ASSERT_GE(bytes.size(), 4u);
  Measurement m;
  m.name = "fuzz";
  m.kind = static_cast<uint8_t>(bytes[0]) % 2 ? TestKind::forced : TestKind::decay;
  m.sample_rate = 10.0 + static_cast<uint8_t>(bytes[1]);
  for (size_t i = 2; i + 2 <= bytes.size(); i += 2) {
    int16_t v;
    std::memcpy(&v, bytes.data() + i, 2);
    m.t.push_back(static_cast<double>(m.t.size()) / m.sample_rate);
    m.x.push_back(v * 1e-5);
  }
  for (const auto& f : fit::find_tests(m)) {
    EXPECT_GE(f.window.start, m.t.front());
    EXPECT_LE(f.window.end, m.t.back());
  }
}

}  // namespace
}  // namespace uicfit
