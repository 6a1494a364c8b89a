#include "io/measurement.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::write;

const char* kDecayToml = R"([test]
name = "t1"
kind = "decay"
direction = "lateral"

[rig]
mass = 3391.0
vertical_load = 33265.7

[channels]
time = "t"
displacement = "x"

[units]
time = "s"
displacement = "mm"
)";

std::string decay_csv(int n = 30, double dt = 0.005) {
  std::string s = "t,x\n";
  for (int i = 0; i < n; ++i) s += std::to_string(i * dt) + "," + std::to_string(10.0 + 0.1 * i) + "\n";
  return s;
}

// Writes a test pair and expects read_measurement to fail with all `needles` in the message.
void expect_error(const std::string& toml, const std::string& csv, std::vector<std::string> needles,
                  const std::string& which = "csv") {
  auto d = test::scratch_dir("meas");
  write(d / "t1.toml", toml);
  write(d / "t1.csv", csv);
  try {
    read_measurement(d / ("t1." + which));
    ADD_FAILURE() << "expected an error containing " << needles[0];
  } catch (const Error& e) {
    for (const auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what() << " lacks " << n;
  }
  fs::remove_all(d);
}

std::string replace(std::string s, const std::string& a, const std::string& b) {
  auto p = s.find(a);
  EXPECT_NE(p, std::string::npos) << a;
  return s.replace(p, a.size(), b);
}

TEST(Measurement, EveryBundledRecordingReadsInSI) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(test::source_dir() / "measurements")) {
    if (e.path().extension() != ".csv") continue;
    const Measurement m = read_measurement(e.path());
    EXPECT_GE(m.t.size(), kMinSamples) << m.name;
    EXPECT_EQ(m.name, e.path().stem().string());
    EXPECT_GT(m.mass, 1000.0);
    // Rig displacements are tens of mm, never metres: the unit conversion happened.
    for (double x : m.x) ASSERT_LT(std::abs(x), 0.2) << m.name;
    if (m.kind == TestKind::forced) {
      ASSERT_EQ(m.force.size(), m.t.size());
    }
    EXPECT_TRUE(m.warnings.empty()) << m.name;
    ++n;
  }
  EXPECT_EQ(n, 9);
}

TEST(Measurement, MillisecondsAndMillimetresAreConverted) {
  const Measurement m = read_measurement(test::source_dir() / "measurements/lat-empty-decay-03.toml");
  EXPECT_NEAR(m.duration(), 10.0, 0.01);
  EXPECT_NEAR(m.x.front(), 0.061, 0.001);
  EXPECT_NEAR(m.sample_rate, 500.0, 1e-6);
}

TEST(Measurement, SemicolonDelimiterAndKilonewtons) {
  const Measurement m = read_measurement(test::source_dir() / "measurements/lat-empty-forced-01.csv");
  EXPECT_EQ(m.kind, TestKind::forced);
  EXPECT_NEAR(m.force[1], 583.63, 1e-9);  // 0.58363 kN
  EXPECT_NEAR(m.x[1], 1.14160e-3, 1e-12);
}

TEST(Measurement, BlanksAroundCellsAreTrimmedAndExtraColumnsIgnored) {
  auto d = test::scratch_dir("trim");
  std::string csv = "  t , extra, x \n";
  for (int i = 0; i < 25; ++i) csv += " " + std::to_string(i * 0.01) + " ,7,\t" + std::to_string(i) + " \n";
  write(d / "t1.toml", kDecayToml);
  write(d / "t1.csv", csv);
  const Measurement m = read_measurement(d / "t1.csv");
  EXPECT_EQ(m.t.size(), 25u);
  EXPECT_DOUBLE_EQ(m.x[3], 3e-3);
  fs::remove_all(d);
}

TEST(Measurement, TabDelimiter) {
  auto d = test::scratch_dir("tab");
  std::string csv = "t\tx\n";
  for (int i = 0; i < 25; ++i) csv += std::to_string(i * 0.01) + "\t" + std::to_string(i) + "\n";
  write(d / "t1.toml", std::string(kDecayToml) + "\n[format]\ndelimiter = \"\\t\"\n");
  write(d / "t1.csv", csv);
  EXPECT_EQ(read_measurement(d / "t1.toml").t.size(), 25u);
  fs::remove_all(d);
}

TEST(MeasurementErrors, MissingSidecar) {
  auto d = test::scratch_dir("nosidecar");
  write(d / "t1.csv", decay_csv());
  try {
    read_measurement(d / "t1.csv");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("t1.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("missing sidecar"), std::string::npos);
  }
  fs::remove_all(d);
}

TEST(MeasurementErrors, MissingKey) {
  expect_error(replace(kDecayToml, "kind = \"decay\"\n", ""), decay_csv(), {"t1.toml", "missing key 'kind'"});
}
TEST(MeasurementErrors, UnknownKey) {
  expect_error(replace(kDecayToml, "kind = \"decay\"", "kind = \"decay\"\nknd = 1"), decay_csv(),
               {"t1.toml:4", "unknown key 'knd'"});
}
TEST(MeasurementErrors, UnknownKind) {
  expect_error(replace(kDecayToml, "\"decay\"", "\"sweep\""), decay_csv(), {"t1.toml:3", "unknown kind 'sweep'"});
}
TEST(MeasurementErrors, UnknownDirection) {
  expect_error(replace(kDecayToml, "\"lateral\"", "\"vertical\""), decay_csv(),
               {"t1.toml:4", "unknown direction 'vertical'"});
}
TEST(MeasurementErrors, UnknownUnit) {
  expect_error(replace(kDecayToml, "displacement = \"mm\"", "displacement = \"furlong\""), decay_csv(),
               {"t1.toml:16", "unknown unit 'furlong'", "m | mm"});
}
TEST(MeasurementErrors, MassMissingZeroNegative) {
  expect_error(replace(kDecayToml, "mass = 3391.0\n", ""), decay_csv(), {"t1.toml", "rig.mass", "a decay test needs its moving mass"});
  expect_error(replace(kDecayToml, "mass = 3391.0", "mass = 0.0"), decay_csv(), {"t1.toml:7", "mass must be > 0"});
  expect_error(replace(kDecayToml, "mass = 3391.0", "mass = -5"), decay_csv(), {"t1.toml:7", "mass must be > 0"});
}
TEST(MeasurementErrors, ChannelColumnAbsent) {
  expect_error(kDecayToml, replace(decay_csv(), "t,x", "t,y"), {"t1.csv:1", "column 'x'", "not found"});
}
TEST(MeasurementErrors, CellNotANumber) {
  expect_error(kDecayToml, replace(decay_csv(), "0.015000,10.300000", "0.015000,10.3a"),
               {"t1.csv:5", "column 'x'", "'10.3a' is not a number"});
}
// Issue 46: a NaN sample is a gap (its row left out and listed); a time that is not there is an error.
TEST(MeasurementErrors, NanAndInf) {
  expect_error(kDecayToml, replace(decay_csv(), "0.010000,10.200000", "inf,10.2"),
               {"t1.csv:4", "column 't'", "time of this sample is missing"});
}
TEST(MeasurementErrors, ShortRow) {
  expect_error(kDecayToml, replace(decay_csv(), "0.015000,10.300000", "0.015000"), {"t1.csv:5", "short line"});
}
TEST(MeasurementErrors, EmptyFileAndTooFewSamples) {
  expect_error(kDecayToml, "", {"t1.csv", "empty file"});
  expect_error(kDecayToml, decay_csv(19), {"t1.csv", "only 19 samples", "at least 20"});
}
TEST(MeasurementErrors, TimeNotStrictlyIncreasing) {
  expect_error(kDecayToml, replace(decay_csv(), "0.015000,", "0.010000,"),
               {"t1.csv:5", "column 'time'", "not strictly increasing"});
}
TEST(MeasurementErrors, BinaryAndNonUtf8) {
  expect_error(kDecayToml, replace(decay_csv(), "0.015000,10.300000", std::string("0.0150\0", 7) + "00,1"),
               {"t1.csv:5", "binary data"});
  expect_error(kDecayToml, replace(decay_csv(), "0.015000,10.300000", "0.015000,10.3\xff"),
               {"t1.csv:5", "invalid UTF-8"});
  expect_error(std::string(kDecayToml) + "# \xc3\x28\n", decay_csv(), {"t1.toml", "invalid UTF-8"});
}
TEST(MeasurementErrors, InvalidTomlSyntax) {
  expect_error(replace(kDecayToml, "mass = 3391.0", "mass = = 3"), decay_csv(), {"t1.toml:7", "invalid TOML"});
}
TEST(Measurement, IrregularSamplingIsAWarning) {
  auto d = test::scratch_dir("jitter");
  write(d / "t1.toml", kDecayToml);
  write(d / "t1.csv", replace(decay_csv(), "0.015000,", "0.015200,"));  // 4 % of the step
  const Measurement m = read_measurement(d / "t1.csv");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("irregular sampling"), std::string::npos);
  fs::remove_all(d);
}

}  // namespace
}  // namespace uicfit
