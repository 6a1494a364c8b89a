// Answers unchanged by speed work (issue #17): the bundled fits and the critical-speed study of
// the four base sets against the results stored in tests/data/stored/results.json by the code
// before the speed-ups (its provenance says which commit and which commands). Fits: every
// identifiable value within a tenth of its stored standard error, the named combinations likewise,
// identifiability and convergence the same. Critical speed (default settings): the bracket, the
// ramp's speed and every step's hunting verdict on the branch from above identical; the limit
// cycle at 80 and 100 km/h within 1 % in amplitude (or 1 um where there is none) and frequency.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "fit/fit.hpp"
#include "base_sets.hpp"
#include "test_util.hpp"
#include "wagon/running.hpp"

namespace uicfit {
namespace {

const nlohmann::json& stored() {
  static const nlohmann::json j = nlohmann::json::parse(test::slurp(test::source_dir() / "tests/data/stored/results.json"));
  return j;
}

fit::FitResult fit_named(const std::string& name) {
  const auto meas = [](const std::string& n) { return read_measurement(test::source_dir() / "measurements" / (n + ".csv")); };
  if (name == "lat-empty-decay-joint") {
    fit::FitOptions o;
    o.name = name;
    return fit::fit_tests({meas("lat-empty-decay-01"), meas("lat-empty-decay-02"), meas("lat-empty-decay-03")}, o);
  }
  return fit::fit_tests({meas(name)}, {});
}

TEST(StoredResults, BundledFitsWithinATenthOfTheirStandardErrors) {
  int checked = 0;
  for (const auto& [name, want] : stored().at("fits").items()) {
    const auto r = fit_named(name);
    EXPECT_EQ(r.converged, want.at("converged").get<bool>()) << name;
    for (const auto& p : r.params) {
      const auto& w = want.at("parameters").at(p.name);
      ASSERT_EQ(p.identifiable, w.at("identifiable").get<bool>()) << name << " " << p.name;
      if (!p.identifiable) {
        EXPECT_EQ(p.lower_bound.has_value(), w.contains("lower_bound")) << name << " " << p.name;
        continue;
      }
      const double se = w.at("std_error").get<double>();
      EXPECT_NEAR(p.value, w.at("value").get<double>(), 0.1 * se) << name << " " << p.name << " (stored standard error " << se << ")";
      ++checked;
    }
    ASSERT_EQ(r.combinations.size(), want.at("combinations").size()) << name;
    for (const auto& c : r.combinations) {
      const auto& w = want.at("combinations").at(c.name);
      EXPECT_NEAR(c.value, w.at("value").get<double>(), 0.1 * w.at("std_error").get<double>()) << name << " " << c.name;
    }
  }
  EXPECT_GE(checked, 30);
}

void expect_within(double got, double want, double rel, double abs, const std::string& what) {
  EXPECT_NEAR(got, want, std::max(rel * std::abs(want), abs)) << what;
}

TEST(StoredResults, CriticalSpeedStudyOfTheFourSets) {
  for (const auto& [set, want] : stored().at("critical_speed").items()) {
    const auto R = test::critical_speed_of_set(set);
    // A set that does not hunt in the study's range has no bracket (stored as null).
    const auto& wb = want.at("bracket_kmh");
    ASSERT_EQ(R.bracket_kmh.has_value(), !wb.is_null()) << set;
    if (R.bracket_kmh) {
      EXPECT_EQ((*R.bracket_kmh)[0], wb[0].get<double>()) << set;
      EXPECT_EQ((*R.bracket_kmh)[1], wb[1].get<double>()) << set;
    }
    const auto& wr = want.at("ramp_critical_kmh");
    ASSERT_EQ(R.ramp_critical_kmh.has_value(), !wr.is_null()) << set;
    // The ramp reads its critical speed off samples 0.5 s (0.5 km/h) apart: one sample is its
    // resolution (issue #17 asks for identical brackets; the ramp may move by one sample).
    if (R.ramp_critical_kmh) EXPECT_NEAR(*R.ramp_critical_kmh, wr.get<double>(), 0.5 + 1e-9) << set;
    const auto& steps = want.at("steps");
    ASSERT_EQ(R.steps.size(), steps.size()) << set;
    for (size_t i = 0; i < steps.size(); ++i) {
      const auto& b = R.steps[i];
      const auto& s = steps[i];
      const std::string at = set + " at " + std::to_string(static_cast<int>(b.speed_kmh)) + " km/h";
      ASSERT_EQ(b.speed_kmh, s.at("speed_kmh").get<double>()) << set;
      EXPECT_EQ(b.hunting_from_above, s.at("hunting_from_above").get<bool>()) << at;
      if (b.speed_kmh != 80 && b.speed_kmh != 100) continue;
      expect_within(b.amplitude_from_above_mm, s.at("amplitude_from_above_mm").get<double>(), 0.01, 1e-3, at + " amplitude");
      if (b.hunting_from_above)
        expect_within(b.frequency_hz, s.at("frequency_hz").get<double>(), 0.01, 0.0, at + " frequency");
    }
  }
}

}  // namespace
}  // namespace uicfit
