// Unit and mass slips (issue 28): each one fits "as well as the truth", since the element scales
// with it; each must come out implausible, naming the slip, and none may reach a parameter set.
#include "fit/plausibility.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib/regen.hpp"
#include "common/error.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "fit/synth.hpp"
#include "io/lab_files.hpp"
#include "io/measurement.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::decimal;

// The lab record as a plain CSV in the given units, with a sidecar that declares `said`.
struct Units {
  const char *t, *x, *F;
  int t_frac, x_frac, F_frac;  // digits of the ticks in the written unit
};
constexpr Units kMsMmN{"ms", "mm", "N", 1, 5, 1};
constexpr Units kSMmN{"s", "mm", "N", 4, 5, 1};
constexpr Units kMsMN{"ms", "m", "N", 1, 8, 1};
constexpr Units kMsMmKN{"ms", "mm", "kN", 1, 5, 4};

fs::path write_record(const fs::path& dir, const std::string& name, const Units& written, const Units& said, double mass) {
  const auto r = test::make_lab_record();
  std::string csv = "t,x,F\n";
  for (size_t i = 0; i < r.t.size(); ++i)
    csv += decimal(r.t[i], written.t_frac) + "," + decimal(r.x[i], written.x_frac) + "," + decimal(r.F[i], written.F_frac) + "\n";
  test::write(dir / (name + ".csv"), csv);
  test::write(dir / (name + ".toml"), "[test]\nname = \"" + name + "\"\nkind = \"decay\"\ndirection = \"lateral\"\n[rig]\nmass = " +
                                          std::to_string(mass) + "\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\nforce = \"F\"\n" +
                                          "[units]\ntime = \"" + said.t + "\"\ndisplacement = \"" + said.x + "\"\nforce = \"" + said.F +
                                          "\"\n");
  return dir / (name + ".csv");
}

std::string joined(const fit::FitResult& r) {
  std::string s;
  for (const auto& p : r.implausible) s += p + "\n";
  return s;
}

// The fit of `csv` is implausible with `cause` among its reasons, and regen refuses it.
void expect_caught(const fs::path& csv, const std::string& cause) {
  const fit::FitResult r = fit::fit_tests({read_measurement(csv)}, {});
  EXPECT_FALSE(r.converged);
  ASSERT_FALSE(r.implausible.empty()) << "not caught: " << csv;
  EXPECT_NE(joined(r).find(cause), std::string::npos) << joined(r);
  EXPECT_NE(r.termination.find("implausible"), std::string::npos) << r.termination;
  const fs::path out = csv.parent_path() / ("fit-" + csv.stem().string());
  fit::write_fit(r, out);
  EXPECT_FALSE(fs::exists(out / (r.name + ".toml"))) << "an implausible fit wrote a parameter file";
  try {
    calib::regenerate(test::source_dir() / "params/hbbills311-empty.toml", {{out / (r.name + ".json"), std::nullopt}}, false);
    ADD_FAILURE() << "regen took an implausible fit of " << csv;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("implausible"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(cause), std::string::npos) << e.what();
  }
}

TEST(Plausibility, TheTrueUnitsAreAcceptedAndReachRegen) {
  const auto dir = test::scratch_dir("plaus-ok");
  const auto csv = write_record(dir, "ok", kMsMmN, kMsMmN, 3391.0);
  const fit::FitResult r = fit::fit_tests({read_measurement(csv)}, {});
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_TRUE(r.implausible.empty()) << joined(r);
  ASSERT_EQ(r.force_checks.size(), 1u);
  EXPECT_NEAR(r.force_checks[0].ratio, 1.0, 5 * r.force_checks[0].ratio_se + 0.01);
  fit::write_fit(r, dir / "fit");
  EXPECT_NO_THROW(calib::regenerate(test::source_dir() / "params/hbbills311-empty.toml", {{dir / "fit/ok.json", std::nullopt}}, false));
  fs::remove_all(dir);
}

TEST(Plausibility, EveryUnitAndMassSlipIsCaughtWithItsCause) {
  const auto dir = test::scratch_dir("plaus-slips");
  // The record is written in one unit, the sidecar says another.
  expect_caught(write_record(dir, "s-for-ms", kMsMmN, kSMmN, 3391.0), "a record in ms declared s?");
  expect_caught(write_record(dir, "ms-for-s", kSMmN, kMsMmN, 3391.0), "a record in s declared ms?");
  expect_caught(write_record(dir, "mm-for-m", kMsMN, kMsMmN, 3391.0), "a displacement in m declared mm");
  expect_caught(write_record(dir, "m-for-mm", kMsMmN, kMsMN, 3391.0), "a displacement in mm declared m?");
  expect_caught(write_record(dir, "mass-in-t", kMsMmN, kMsMmN, 3.391), "a mass in tonnes");
  // Only the force channel sees these: the decay's fit is the same.
  expect_caught(write_record(dir, "kN-for-N", kMsMmN, kMsMmKN, 3391.0), "a force channel in N declared kN");
  expect_caught(write_record(dir, "N-for-kN", kMsMmKN, kMsMmN, 3391.0), "a force channel in kN declared N?");
  fs::remove_all(dir);
}

TEST(Plausibility, AForcedTestsForceUnitSlipIsCaught) {
  const auto dir = test::scratch_dir("plaus-forced");
  test::SynthCase c{"forced-N", 3391.0, {2.08e5, 1.55e6, 2050.0, 850.0}, 0.0, 60.0};
  c.duration = 40.0;
  c.rate = 100.0;
  const fs::path csv = test::write_forced(dir, c, 0.02, 0.25, 3);  // force in kN, as the sidecar says
  const fit::FitResult ok = fit::fit_tests({read_measurement(csv)}, {});
  ASSERT_TRUE(ok.converged) << ok.termination;
  std::string toml = test::slurp(dir / "forced-N.toml");
  toml.replace(toml.find("force = \"kN\""), 12, "force = \"N\"");
  test::write(dir / "forced-N.toml", toml);
  expect_caught(csv, "a force channel in kN declared N");
  fs::remove_all(dir);
}

// A forced test's model has no mass (issue 45): a damper-like link (c = 30 kN s/m) tested with a
// declared 300 kg, whose "damping ratio" c / (2 sqrt((k + k1) m)) would be 0.66, is plausible
// (it was implausible, "not converged", before), and the same record with any declared mass fits
// to the same values with the same verdict. c itself is held as a force per velocity.
TEST(Plausibility, AForcedTestIsJudgedByItsOwnModel) {
  const auto dir = test::scratch_dir("plaus-forced-mass");
  test::SynthCase c{"forced-damper", 300.0, {2.0e5, 1.5e6, 2000.0, 30000.0}, 0.0, 60.0};
  c.duration = 40.0;
  c.rate = 100.0;
  const fs::path csv = test::write_forced(dir, c, 0.02, 0.25, 3);
  const fit::FitResult light = fit::fit_tests({read_measurement(csv)}, {});
  EXPECT_TRUE(light.converged) << light.termination;
  EXPECT_TRUE(light.implausible.empty()) << light.implausible.front();
  EXPECT_GT(light.params[3].value / (2 * std::sqrt((light.params[0].value + light.params[1].value) * 300.0)), 0.5);  // what it would have judged
  std::string toml = test::slurp(dir / "forced-damper.toml");
  toml.replace(toml.find("mass = 300"), 10, "mass = 30000");
  test::write(dir / "forced-damper.toml", toml);
  const fit::FitResult heavy = fit::fit_tests({read_measurement(csv)}, {});
  EXPECT_EQ(heavy.converged, light.converged);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(heavy.params[i].value, light.params[i].value) << heavy.params[i].name;
  // Nor does it need one: without a mass, and without a [rig] table at all, the same fit (before
  // issue 45 the reader refused both: "rig.mass: missing").
  const size_t at = toml.find("mass = 30000");
  toml.erase(at, toml.find('\n', at) - at);
  test::write(dir / "forced-damper.toml", toml);
  const Measurement massless = read_measurement(csv);
  EXPECT_EQ(massless.mass, 0.0);
  const fit::FitResult none = fit::fit_tests({massless}, {});
  EXPECT_EQ(none.converged, light.converged);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(none.params[i].value, light.params[i].value) << none.params[i].name;
  toml.replace(toml.find("[rig]"), 5, "");
  test::write(dir / "forced-damper.toml", toml);
  EXPECT_EQ(read_measurement(csv).mass, 0.0);
  // A decay's model needs its mass: refused, naming the key.
  toml.replace(toml.find("kind = \"forced\""), 15, "kind = \"decay\"");
  test::write(dir / "forced-damper.toml", toml);
  try {
    (void)read_measurement(csv);
    ADD_FAILURE() << "a decay without a mass was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rig.mass"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a decay test needs its moving mass"), std::string::npos) << e.what();
  }
  // c as a force per velocity: a force channel in N declared kN makes it 1000 times too large.
  EXPECT_NE(fit::implausible("c", 3e7, true).find("a force channel in N declared kN"), std::string::npos) << fit::implausible("c", 3e7, true);
  EXPECT_EQ(fit::implausible("c", 3e4, true), "");
  fs::remove_all(dir);
}

// An element's result is judged by its own parameters, by name (issue 45): a sliders:2 fit's slots
// are k, k1, T0, k1_2, T0_2, c, so reading the fourth as c made k1_2 a "damping" (here a ratio of
// 3.9 instead of 0.005: "not converged"), and the stick stiffness is k plus both series springs.
TEST(Plausibility, AnElementIsJudgedByItsOwnParameters) {
  fit::FitResult R;
  for (auto [n, v] : {std::pair{"k", 2.0e5}, std::pair{"k1", 1.0e6}, std::pair{"T0", 1500.0}, std::pair{"k1_2", 5.0e5}, std::pair{"T0_2", 800.0},
                      std::pair{"c", 900.0}}) {
    fit::ParamEstimate p;
    p.name = n, p.value = v;
    R.params.push_back(p);
  }
  R.converged = true;
  Measurement m;
  m.kind = TestKind::decay, m.mass = 3391.0, m.sample_rate = 200.0;
  for (int i = 0; i <= 4000; ++i) m.t.push_back(i / 200.0);
  fit::check_plausibility(R, {m});
  EXPECT_TRUE(R.implausible.empty()) << R.implausible.front();
  EXPECT_TRUE(R.converged);
  // c itself out of range is caught, under its own name's ratio: 2e6 / (2 sqrt(1.7e6 x 3391)) = 13.
  R.params[5].value = 2e6;
  fit::check_plausibility(R, {m});
  ASSERT_FALSE(R.implausible.empty());
  EXPECT_NE(R.implausible.front().find("damping_ratio = 13.17"), std::string::npos) << R.implausible.front();
}

// Most samples beyond 6 noise sigma are the model's mismatch, not outlier bursts (issue 45): a
// forced record whose force has a strong third harmonic no link element makes is reported as
// mismatch, without the advice of a robust loss (it said "N outlier bursts ... refit with --loss
// huber:3" for 14 039 of 14 337 samples of a measured damper).
TEST(Plausibility, MismatchIsNotReportedAsOutlierBursts) {
  const auto dir = test::scratch_dir("plaus-mismatch");
  std::string csv = "t,x,F\n";
  for (int i = 0; i <= 4000; ++i) {
    const double t = i / 100.0, w = 2 * 3.14159265358979 * 0.5;
    const double x = 0.02 * std::sin(w * t), F = 2e5 * x + 2000 * (std::cos(w * t) > 0 ? 1 : -1) + 1500 * std::sin(3 * w * t);
    char row[96];
    std::snprintf(row, sizeof row, "%.2f,%.5f,%.1f\n", t, x * 1e3, F);
    csv += row;
  }
  test::write(dir / "odd.csv", csv);
  test::write(dir / "odd.toml", "[test]\nname = \"odd\"\nkind = \"forced\"\ndirection = \"lateral\"\n[rig]\nmass = 3391\n"
                                "[channels]\ntime = \"t\"\ndisplacement = \"x\"\nforce = \"F\"\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\nforce = \"N\"\n");
  const fit::FitResult r = fit::fit_tests({read_measurement(dir / "odd.csv")}, {});
  bool mismatch = false;
  for (const auto& w : r.warnings) {
    EXPECT_EQ(w.find("outlier burst"), std::string::npos) << w;
    mismatch = mismatch || w.find("lie beyond 6 noise sigma: that is model mismatch, not outliers") != std::string::npos;
  }
  EXPECT_TRUE(mismatch);
  EXPECT_EQ(r.termination.find("huber"), std::string::npos) << r.termination;
  fs::remove_all(dir);
}

TEST(Plausibility, ForceRatiosNameTheirSlip) {
  EXPECT_EQ(fit::likely_unit_slip(1.0), "a mass or a force calibration off by that factor?");
  EXPECT_NE(fit::likely_unit_slip(1000.0).find("a mass in tonnes"), std::string::npos);
  EXPECT_NE(fit::likely_unit_slip(1e-3).find("a displacement in mm declared m"), std::string::npos);
  EXPECT_NE(fit::likely_unit_slip(1e6).find("a record in ms declared s"), std::string::npos);
  EXPECT_NE(fit::likely_unit_slip(1e-6).find("a record in s declared ms"), std::string::npos);
  EXPECT_NE(fit::likely_unit_slip(-1.0).find("sign"), std::string::npos);
}

}  // namespace
}  // namespace uicfit
