// Unit and mass slips (issue 28): each one fits "as well as the truth", since the element scales
// with it; each must come out implausible, naming the slip, and none may reach a parameter set.
#include "fit/plausibility.hpp"

#include <gtest/gtest.h>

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
