#include <gtest/gtest.h>

#include <random>

#include "fit/fit.hpp"
#include "fit/synth.hpp"
#include "io/measurement.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

fs::path write_series(const fs::path& dir, const std::string& name, const std::vector<double>& x_mm, double rate) {
  std::string csv = "t,x\n";
  char b[64];
  for (size_t i = 0; i < x_mm.size(); ++i) std::snprintf(b, sizeof b, "%.6f,%.5f\n", i / rate, x_mm[i]), csv += b;
  test::write(dir / (name + ".csv"), csv);
  test::write(dir / (name + ".toml"), "[test]\nname = \"" + name + "\"\nkind = \"decay\"\ndirection = \"lateral\"\n[rig]\n"
                                      "mass = 3391.0\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\n[units]\ntime = \"s\"\n"
                                      "displacement = \"mm\"\n");
  return dir / (name + ".csv");
}

// Pathological recordings end with a clear verdict: an error naming the file, never a hang, a
// crash or a confident number.
TEST(Robustness, NoDecayIsAClearError) {
  const auto dir = test::scratch_dir("robust");
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 0.05);
  std::vector<double> noise(2000), flat(2000, 12.5), held(400);
  for (auto& v : noise) v = n(rng);
  for (auto& v : held) v = 40.0 + n(rng);
  for (const auto& [name, x] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"pure-noise", noise}, {"flat-line", flat}, {"ends-before-release", held}}) {
    try {
      fit::fit_tests({read_measurement(write_series(dir, name, x, 200.0))}, {});
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("no decay to fit"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

// A million samples (10 s at 100 kHz): the fit finishes and recovers the link.
TEST(Robustness, MillionSampleRecording) {
  const auto dir = test::scratch_dir("million");
  test::SynthCase c{"million", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05, 50e-6, 2e-3, 0.0, 0.5, 100000.0, 10.0};
  const Measurement m = read_measurement(test::write_decay(dir, c, 3));
  ASSERT_EQ(m.t.size(), 1000001u);
  fit::FitOptions o;
  o.starts = 2;
  const auto r = fit::fit_tests({m}, o);
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(r.params[0].value / c.link.k, 1.0, 0.01);
  EXPECT_NEAR(r.params[2].value / c.link.T0, 1.0, 0.01);
  std::printf("1e6-sample fit: %.1f s, %d iterations\n", r.seconds, r.iterations);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
