#include "contact/table.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "common/error.hpp"
#include "io/text_file.hpp"
#include "test_util.hpp"

namespace uicfit::contact {
namespace {

const ContactTable& s1002_table() {
  static const ContactTable t = [] {
    const ContactGeometry g(std::make_shared<S1002Wheel>(), std::make_shared<Uic60Rail>(), TrackSettings{});
    return ContactTable::build(g, Material{}, 0.012, 2e-4, 2);
  }();
  return t;
}

// At the grid points the interpolant is the geometry itself; y >= 0 is solved, y < 0 mirrored.
TEST(ContactTable, NodesAreTheGeometryAndTheTableIsMirrorSymmetric) {
  const ContactGeometry g(std::make_shared<S1002Wheel>(), std::make_shared<Uic60Rail>(), TrackSettings{});
  const auto& T = s1002_table();
  for (double y : {0.0014, 0.0062, 0.0100}) {
    const ContactPoint c = g.solve(y);
    const auto t = T.at(y);
    EXPECT_NEAR(t.right.p[0].r, c.right.p[0].r, 1e-12) << y;
    EXPECT_NEAR(t.left.p[0].r, c.left.p[0].r, 1e-12) << y;
    EXPECT_NEAR(t.right.p[0].delta, c.right.p[0].angle, 1e-12) << y;
    EXPECT_NEAR(t.roll, c.roll, 1e-12) << y;
    EXPECT_NEAR(t.right.p[0].yc, c.right.p[0].yc, 1e-12) << y;
  }
  for (double y : {0.0, 0.00037, 0.0031, 0.0067, 0.0113}) {
    const auto p = T.at(y), m = T.at(-y);
    EXPECT_EQ(p.right.p[0].r, m.left.p[0].r) << y;
    EXPECT_EQ(p.right.p[0].delta, m.left.p[0].delta) << y;
    EXPECT_EQ(p.right.p[0].yc, -m.left.p[0].yc) << y;
    EXPECT_EQ(p.roll, -m.roll) << y;
    EXPECT_EQ(p.z, m.z) << y;
    EXPECT_EQ(p.right.p[0].C22, m.left.p[0].C22) << y;
  }
  EXPECT_EQ(T.at(0.0).z, 0.0);
}

// The pose lookup (two columns) is the full lookup's roll and height, to the bit, on both sides.
TEST(ContactTable, PoseIsTheFullLookupsRollAndHeight) {
  const auto& T = s1002_table();
  for (double y : {-0.0113, -0.0031, -0.00037, 0.0, 0.00037, 0.0031, 0.0067, 0.0113, 0.02}) {
    const auto p = T.pose(y);
    WheelsetContact v, d;
    T.lookup(y, &v, &d);
    EXPECT_EQ(p.roll, v.roll) << y;
    EXPECT_EQ(p.z, v.z) << y;
    EXPECT_EQ(p.droll, d.roll) << y;
    EXPECT_EQ(p.dz, d.z) << y;
  }
}

// Fritsch-Carlson keeps every column inside the range of its two neighbouring samples (no
// overshoot at the flange jump), and the slope is the derivative of the interpolant.
TEST(ContactTable, InterpolantIsMonotoneBetweenSamplesAndSlopeIsItsDerivative) {
  const auto& T = s1002_table();
  const auto& rows = T.rows();
  const double h = T.step(), y0 = -T.y_max();
  for (size_t i = 0; i + 1 < rows.size(); ++i)
    for (double f : {0.13, 0.5, 0.87}) {
      const double y = y0 + (static_cast<double>(i) + f) * h;
      const auto v = T.at(y);
      const double r_lo = std::min(rows[i][3], rows[i + 1][3]), r_hi = std::max(rows[i][3], rows[i + 1][3]);  // right r
      EXPECT_GE(v.right.p[0].r, r_lo - 1e-15);
      EXPECT_LE(v.right.p[0].r, r_hi + 1e-15);
      const double d_lo = std::min(rows[i][4], rows[i + 1][4]), d_hi = std::max(rows[i][4], rows[i + 1][4]);  // right delta
      EXPECT_GE(v.right.p[0].delta, d_lo - 1e-15);
      EXPECT_LE(v.right.p[0].delta, d_hi + 1e-15);
    }
  for (double y : {-0.0071, -0.0023, 0.00051, 0.0049, 0.0087}) {
    const double e = 1e-8;
    const double fd = (T.at(y + e).right.p[0].r - T.at(y - e).right.p[0].r) / (2 * e);
    EXPECT_NEAR(T.slope(y).right.p[0].r, fd, 1e-6 * std::max(1.0, std::abs(fd))) << y;
    const double fz = (T.at(y + e).z - T.at(y - e).z) / (2 * e);
    EXPECT_NEAR(T.slope(y).z, fz, 1e-6) << y;
  }
}

// A table whose every column is the same function of y, for the interpolation tests.
ContactTable synthetic_table(double y_max, double h, const std::function<double(double)>& f) {
  const auto n = static_cast<size_t>(std::llround(2 * y_max / h)) + 1;
  std::vector<ContactTable::Row> rows(n);
  for (size_t i = 0; i < n; ++i) rows[i].fill(f(-y_max + h * static_cast<double>(i)));
  return ContactTable(y_max, h, std::move(rows));
}

// Second derivative of the interpolant just left and right of y (inside one interval each),
// from difference quotients of its exact slope.
std::array<double, 2> second_derivative_sides(const ContactTable& T, double y) {
  const double e = 1e-3 * T.step();
  return {(T.slope(y - e).z - T.slope(y - 2 * e).z) / e, (T.slope(y + 2 * e).z - T.slope(y + e).z) / e};
}

// On smooth data the interpolant is the C2 spline (issue #17: the integrator's order depends on
// it): its second derivative is continuous at the grid points, and it is fourth-order accurate.
// Against a closed form, f = cos(y / L), f'' = -f / L^2.
TEST(ContactTable, SmoothDataGiveASecondDerivativeThatIsContinuousAtTheGridPoints) {
  const double L = 0.003, h = 1e-4;
  const auto T = synthetic_table(0.012, h, [&](double y) { return std::cos(y / L); });
  const double f2_max = 1 / (L * L);
  double jump_max = 0, err_max = 0;
  for (double y = -0.008; y <= 0.008; y += 7 * h) {
    const double node = h * std::round(y / h);
    const auto [l, r] = second_derivative_sides(T, node);
    jump_max = std::max(jump_max, std::abs(r - l));
    EXPECT_NEAR(l, -std::cos(node / L) * f2_max, 0.01 * f2_max) << node;
    err_max = std::max(err_max, std::abs(T.at(y + 0.37 * h).z - std::cos((y + 0.37 * h) / L)));
  }
  // A C1 interpolant jumps by O(h |f'''|), a few percent of |f''| here; the spline by round-off.
  EXPECT_LT(jump_max, 1e-3 * f2_max);
  // The spline's error bound 5/384 h^4 |f''''| (with a margin of 2).
  EXPECT_LT(err_max, 2 * 5.0 / 384 * std::pow(h / L, 4));
}

// Where the data have a kink (a column that is zero up to the flange contact, then rises) the
// spline would undershoot; the interpolant stays within each interval's samples there.
TEST(ContactTable, KinkedDataAreInterpolatedWithoutOvershoot) {
  const double h = 1e-4, y_kink = 0.00625;
  const auto T = synthetic_table(0.012, h, [&](double y) { return std::abs(y) > y_kink ? 3.0 * (std::abs(y) - y_kink) / h : 0.0; });
  const auto& rows = T.rows();
  for (size_t i = 0; i + 1 < rows.size(); ++i)
    for (double f : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      const double y = -T.y_max() + (static_cast<double>(i) + f) * h, z = T.at(y).z;
      EXPECT_GE(z, std::min(rows[i][1], rows[i + 1][1]) - 1e-14) << y;
      EXPECT_LE(z, std::max(rows[i][1], rows[i + 1][1]) + 1e-14) << y;
    }
  // Away from the kink the spline is exact for the linear and the constant pieces.
  EXPECT_NEAR(T.at(0.0101).z, 3.0 * (0.0101 - y_kink) / h, 1e-9);
  EXPECT_EQ(T.at(-0.005).z, 0.0);
}

// The rolling radius difference from the table is the geometry's between the grid points too.
TEST(ContactTable, InterpolationErrorOnTheTreadIsSmall) {
  const ContactGeometry g(std::make_shared<S1002Wheel>(), std::make_shared<Uic60Rail>(), TrackSettings{});
  const auto& T = s1002_table();
  for (double y : {0.0011, 0.0023, 0.0035}) {
    const auto c = g.solve(y);
    EXPECT_NEAR(T.at(y).right.p[0].r - T.at(y).left.p[0].r, c.right.p[0].r - c.left.p[0].r, 3e-6) << y;  // m, against ~1 mm
  }
}

TEST(ContactTable, CacheStoresReadsAndRebuildsADamagedEntry) {
  const auto dir = test::scratch_dir("contact-cache");
  auto wheel = std::make_shared<S1002Wheel>();
  auto rail = std::make_shared<Uic60Rail>();
  const TrackSettings s{};
  const auto a = cached_contact_table(wheel, rail, s, Material{}, 0.004, 5e-4, dir);
  EXPECT_FALSE(a.from_cache);
  ASSERT_TRUE(std::filesystem::exists(a.file));
  const auto b = cached_contact_table(wheel, rail, s, Material{}, 0.004, 5e-4, dir);
  EXPECT_TRUE(b.from_cache);
  ASSERT_EQ(a.table.rows().size(), b.table.rows().size());
  for (size_t i = 0; i < a.table.rows().size(); ++i) EXPECT_EQ(a.table.rows()[i], b.table.rows()[i]);
  // A different rail inclination is a different key.
  TrackSettings s2 = s;
  s2.cant = 1.0 / 20.0;
  EXPECT_NE(contact_table_key(*wheel, *rail, s, Material{}, 0.004, 5e-4), contact_table_key(*wheel, *rail, s2, Material{}, 0.004, 5e-4));
  // A truncated entry is rebuilt, not trusted.
  const std::string text = test::slurp(a.file);
  test::write(a.file, text.substr(0, text.size() / 2) + "1,2\n");
  const auto c = cached_contact_table(wheel, rail, s, Material{}, 0.004, 5e-4, dir);
  EXPECT_FALSE(c.from_cache);
  EXPECT_EQ(c.table.rows().back(), a.table.rows().back());
  EXPECT_THROW(ContactTable::parse(text, std::string(64, '0')), Error);
  std::filesystem::remove_all(dir);
}

// The cache key's code part is the digest of the code in src/contact as it is now, recomputed
// here from the files: an edit of the geometry (or of anything in src/contact) changes the key,
// so no test runs on a table the older code cached.
TEST(ContactTable, TheKeysCodeVersionIsTheDigestOfTheContactSources) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(test::source_dir() / "src/contact"))
    if (e.path().extension() == ".cpp" || e.path().extension() == ".hpp") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 10u);
  std::string all;
  for (const auto& f : files) all += io::sha256_file(f) + "\n";
  EXPECT_EQ(contact_code_version(), io::sha256_hex(all)) << "the build's contact_code_hash.hpp is not of these sources";
}

}  // namespace
}  // namespace uicfit::contact
