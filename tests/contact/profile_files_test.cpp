// Profiles as measuring devices and simulators write them (issue 28): the Manchester benchmark's
// SIMPACK and MiniProf files against the bundled CSVs made from them, a measured MiniProf wheel
// against its own raw numbers, each format's conventions turned into uicfit's, and malformed files.
#include "contact/profile_files.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.hpp"
#include "contact/geometry.hpp"
#include "test_util.hpp"

namespace uicfit::contact {
namespace {
namespace fs = std::filesystem;

fs::path data(const std::string& f) { return test::source_dir() / "tests/data/contact" / f; }
fs::path fmt(const std::string& f) { return data("formats/" + f); }

std::shared_ptr<const Profile> file(const std::string& f, ProfileRole role) {
  return std::make_shared<TableProfile>(read_profile_file(fmt(f), role));
}
std::shared_ptr<const Profile> csv(const std::string& f) { return std::make_shared<TableProfile>(TableProfile::read(data(f))); }

// Rolling-radius difference and roll of the rigid contact from -10 to 10 mm.
void expect_same_geometry(std::shared_ptr<const Profile> w, std::shared_ptr<const Profile> r, std::shared_ptr<const Profile> w_ref,
                          std::shared_ptr<const Profile> r_ref) {
  const ContactGeometry a(w, r, TrackSettings{}), b(w_ref, r_ref, TrackSettings{});
  for (double y = -10e-3; y <= 10.0001e-3; y += 0.5e-3) {
    const ContactPoint p = a.solve(y), q = b.solve(y);
    const double dr_p = p.right.p[0].r - p.left.p[0].r, dr_q = q.right.p[0].r - q.left.p[0].r;
    EXPECT_NEAR(p.roll, q.roll, 1e-6) << "y = " << y * 1e3 << " mm";
    EXPECT_NEAR(dr_p, dr_q, 1e-6) << "y = " << y * 1e3 << " mm";
  }
}

TEST(ProfileFiles, ManchesterSimpackAndMiniProfFilesGiveTheBundledCsvsGeometry) {
  const auto w_csv = csv("s1002-manchester-v3.csv"), r_csv = csv("uic60-manchester-v3-uncanted.csv");
  expect_same_geometry(file("MBench_S1002_v3.prw", ProfileRole::wheel), file("MBench_UIC60_v3.prr", ProfileRole::rail), w_csv, r_csv);
  expect_same_geometry(file("MBench_S1002_v3.prw", ProfileRole::wheel), file("MBench_UIC60_v3.ban", ProfileRole::rail), w_csv, r_csv);
}

TEST(ProfileFiles, TheCantedRailFilesAreRecognisedAndRotatedBack) {
  for (const char* f : {"MBench_UIC60_v3.prr", "MBench_UIC60_v3.ban"}) {
    std::vector<std::string> notes;
    const TableProfile p = read_profile_file(fmt(f), ProfileRole::rail, &notes);
    bool said = false;
    for (const auto& n : notes) said |= n.find("canted 1:40") != std::string::npos;
    EXPECT_TRUE(said) << f;
    // The uncanted head is symmetric: UIC60's width at 14 mm is 72 mm (71.96 mm in these tables).
    EXPECT_NEAR(p.z(-10.0), p.z(10.0), 2e-3) << f;
    EXPECT_NEAR(p.z(-25.0), p.z(25.0), 2e-3) << f;
  }
}

// A measured wheel: y = 70 mm - X and the file's height less its height at the tape circle. The
// flange tip of Car7216_0001r.whl is the file's point (15.8950, 27.8119) mm.
TEST(ProfileFiles, AMeasuredMiniProfWheelSitsWhereItsFileSays) {
  std::vector<std::string> notes;
  const TableProfile w = read_profile_file(fmt("Car7216_0001r.whl"), ProfileRole::wheel, &notes);
  EXPECT_NEAR(w.z(0.0), 0.0, 1e-12);
  // The file's height at X = 70 mm, interpolated between its points (69.6637, 0.1102) and (70.1182, 0.0897).
  const double z70 = 0.1102 + (70.0 - 69.6637) / (70.1182 - 69.6637) * (0.0897 - 0.1102);
  EXPECT_NEAR(w.z(70.0 - 15.8950), 27.8119 - z70, 1e-9);
  double top = -1e9, at = 0;
  for (double y = 0; y < 70; y += 0.001)
    if (w.z(y) > top) top = w.z(y), at = y;
  EXPECT_NEAR(at, 70.0 - 15.8950, 1e-3);
  // On the rail it gives a contact geometry and an equivalent conicity (a worn tread near 1:20:
  // between 0.02 and 0.2 up to 5 mm), and the flange at 6 mm as S1002 does.
  const ContactGeometry g(std::make_shared<TableProfile>(w), file("MBench_UIC60_v3.prr", ProfileRole::rail), TrackSettings{});
  for (double A : {2e-3, 3e-3, 5e-3}) {
    const double c = g.equivalent_conicity(A);
    EXPECT_GT(c, 0.02) << A;
    EXPECT_LT(c, 0.2) << A;
  }
  EXPECT_GT(g.equivalent_conicity(6e-3), 0.5);
}

// The same profile in another orientation (mirrored, z turned, order inverted) reads the same.
std::string simpack(const std::vector<std::pair<double, double>>& pts, int type, const std::string& opts = "") {
  std::string s = "! SIMPACK profile written by a test\nheader.begin\n  version = 1\n  type = " + std::to_string(type) +
                  "\nheader.end\nspline.begin\n" + opts + "  point.begin\n";
  char b[64];
  for (auto [y, z] : pts) std::snprintf(b, sizeof b, "%.9f %.9f\n", y, z), s += b;
  return s + "  point.end\nspline.end\n";
}

std::vector<std::pair<double, double>> points_of(const fs::path& f) {
  std::istringstream in(test::slurp(f));
  std::string l;
  std::getline(in, l);
  std::vector<std::pair<double, double>> v;
  double y, z;
  while (std::getline(in, l))
    if (std::sscanf(l.c_str(), "%lf,%lf", &y, &z) == 2) v.push_back({y, z});
  return v;
}

// Largest height difference over [lo, hi] mm, heights taken from each profile's z(0) (a rail's
// top is its highest sample, which a table made another way may put 0.1 um off).
double max_diff(const Profile& a, const Profile& b, double lo, double hi) {
  double d = 0;
  for (double y = lo; y <= hi; y += 0.05) d = std::max(d, std::abs((a.z(y) - a.z(0)) - (b.z(y) - b.z(0))));
  return d;
}

TEST(ProfileFiles, EveryOrientationOfAFileGivesTheSameProfile) {
  const auto dir = test::scratch_dir("orient");
  const TableProfile ref_w = TableProfile::read(data("s1002-manchester-v3.csv"));
  const TableProfile ref_r = TableProfile::read(data("uic60-manchester-v3-uncanted.csv"));
  // Wheel: mirrored in y and with z turned by the spline options, and the raw points inverted.
  auto w = points_of(data("s1002-manchester-v3.csv"));
  std::vector<std::pair<double, double>> wm;
  for (auto [y, z] : w) wm.push_back({-y, -z});
  test::write(dir / "w.prw", simpack(wm, 1, "  mirror.y = 1\n  mirror.z = 1\n  units.len.f = 1000\n"));
  EXPECT_LT(max_diff(read_profile_file(dir / "w.prw", ProfileRole::wheel), ref_w, -59, 69), 1e-9);
  std::reverse(wm.begin(), wm.end());
  test::write(dir / "w2.prw", simpack(wm, 1));  // no options: uicfit turns it by its flange
  EXPECT_LT(max_diff(read_profile_file(dir / "w2.prw", ProfileRole::wheel), ref_w, -59, 69), 1e-9);
  // Rail: canted 1:20 towards +y, z up, in metres (units.len.f = 1).
  const double d = std::atan(1.0 / 20);
  std::vector<std::pair<double, double>> r;
  for (auto [u, z] : points_of(data("uic60-manchester-v3-uncanted.csv"))) {
    const double y = -u;  // gauge side to +y
    r.push_back({(y * std::cos(-d) - z * std::sin(-d)) * 1e-3, -(y * std::sin(-d) + z * std::cos(-d)) * 1e-3});
  }
  test::write(dir / "r.prr", simpack(r, 0, "  units.len.f = 1\n"));
  std::vector<std::string> notes;
  const TableProfile rr = read_profile_file(dir / "r.prr", ProfileRole::rail, &notes);
  EXPECT_LT(max_diff(rr, ref_r, -30, 30), 1e-6);
  bool said = false;
  for (const auto& n : notes) said |= n.find("canted 1:20") != std::string::npos;
  EXPECT_TRUE(said);
  fs::remove_all(dir);
}

std::string expect_refused(const std::string& name, const std::string& text, ProfileRole role) {
  const auto dir = test::scratch_dir("badprof");
  test::write(dir / name, text);
  std::string what;
  try {
    read_profile_file(dir / name, role);
    ADD_FAILURE() << name << " was read";
  } catch (const Error& e) {
    what = e.what();
  }
  fs::remove_all(dir);
  return what;
}

TEST(ProfileFiles, MalformedFilesAreRefusedWithTheirLine) {
  const std::string prw = test::slurp(fmt("MBench_S1002_v3.prw"));
  // A tread point (file line 260) moved 100 lines down: it jumps away from its neighbours there.
  std::vector<std::string> lines;
  std::istringstream in(prw);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 400u);
  const std::string moved = lines[259];
  lines.erase(lines.begin() + 259);
  lines.insert(lines.begin() + 359, moved);
  std::string shuffled;
  for (const auto& l : lines) shuffled += l + "\n";
  const std::string e1 = expect_refused("moved.prw", shuffled, ProfileRole::wheel);
  EXPECT_NE(e1.find("moved.prw:360"), std::string::npos) << e1;
  EXPECT_NE(e1.find("out of order"), std::string::npos) << e1;
  // No header block.
  std::string no_header = prw;
  no_header.erase(no_header.find("  header.begin"), no_header.find("header.end") + 10 - no_header.find("  header.begin"));
  const std::string e2 = expect_refused("nohead.prw", no_header, ProfileRole::wheel);
  EXPECT_NE(e2.find("nohead.prw:"), std::string::npos) << e2;
  EXPECT_NE(e2.find("header.begin"), std::string::npos) << e2;
  // A malformed point.
  std::string bad = prw;
  bad.replace(bad.find("6.8837884E+01"), 13, "6.88x7884E+01");
  const std::string e3 = expect_refused("bad.prw", bad, ProfileRole::wheel);
  EXPECT_NE(e3.find("bad.prw:46"), std::string::npos) << e3;
  // A rail given as the wheel.
  const std::string e4 = expect_refused("rail.prr", test::slurp(fmt("MBench_UIC60_v3.prr")), ProfileRole::wheel);
  EXPECT_NE(e4.find("rail profile given as the wheel"), std::string::npos) << e4;
  // MiniProf with its Key=Value header gone.
  std::string ban = test::slurp(fmt("MBench_UIC60_v3.ban"));
  ban = ban.substr(ban.find("ColumnDef"));
  ban = ban.substr(ban.find('\n') + 1);
  const std::string e5 = expect_refused("nohead.ban", "Rail profile\n" + ban, ProfileRole::rail);
  EXPECT_NE(e5.find("nohead.ban:"), std::string::npos) << e5;
}

TEST(ProfileFiles, TheFormatComesFromTheContentNotTheExtension) {
  const auto dir = test::scratch_dir("ext");
  fs::copy_file(fmt("MBench_S1002_v3.prw"), dir / "wheel.txt");
  fs::copy_file(data("s1002-manchester-v3.csv"), dir / "wheel.prw");
  EXPECT_LT(max_diff(read_profile_file(dir / "wheel.txt", ProfileRole::wheel), read_profile_file(dir / "wheel.prw", ProfileRole::wheel), -59, 69),
            1e-4);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::contact
