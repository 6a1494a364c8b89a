#include "contact/profiles.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "test_util.hpp"

namespace uicfit::contact {
namespace {
namespace fs = std::filesystem;

// The Manchester tables, copied into the project with their provenance (tests/data/contact/README.md).
fs::path shared_profile(const char* name) { return test::source_dir() / "tests/data/contact" / name; }

TEST(Profiles, S1002ClosedFormMatchesTheManchesterTable) {
  const auto p = shared_profile("s1002-manchester-v3.csv");
  ASSERT_TRUE(fs::exists(p)) << p;
  const auto T = TableProfile::read(p);
  const S1002Wheel w;
  double worst = 0;
  for (size_t i = 0; i < T.ys().size(); ++i) worst = std::max(worst, std::abs(w.z(T.ys()[i]) - T.zs()[i]));
  std::printf("S1002: max deviation %.2e mm over %zu points\n", worst, T.ys().size());
  EXPECT_LE(worst, 0.01);
}

TEST(Profiles, Uic60ArcsMatchTheUncantedManchesterTable) {
  const auto p = shared_profile("uic60-manchester-v3-uncanted.csv");
  ASSERT_TRUE(fs::exists(p)) << p;
  const std::string text = test::slurp(p);
  const Uic60Rail r;
  double worst = 0;
  int n = 0;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    double y, z;
    if (std::sscanf(line.c_str(), "%lf,%lf", &y, &z) != 2) continue;
    if (z > 37.0) continue;  // below the flanks' end in the table
    worst = std::max(worst, r.distance(y, z));
    ++n;
  }
  std::printf("UIC60: max normal deviation %.3f mm over %d points\n", worst, n);
  EXPECT_GT(n, 400);
  EXPECT_LE(worst, 0.05);
}

TEST(Profiles, Uic60IsSymmetricAndContinuous) {
  const Uic60Rail r;
  for (double y = 0; y < 35; y += 0.01) {
    EXPECT_DOUBLE_EQ(r.z(y), r.z(-y));
    EXPECT_LT(std::abs(r.z(y + 0.01) - r.z(y)), 0.25);  // no jump (flank slope 20: 0.2 mm per 0.01 mm)
  }
  // Head width 72 mm at 14 mm below the crown (60E1).
  double y14 = 0;
  while (r.z(y14) < 14.0) y14 += 1e-4;
  EXPECT_NEAR(2 * y14, 72.0, 0.1);
}

}  // namespace
}  // namespace uicfit::contact
