#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <regex>

#include "fit/fit.hpp"
#include "fit/model_eval.hpp"
#include "fit/result_json.hpp"
#include "fit/result_read.hpp"
#include "fit/synth.hpp"
#include "friction/rig.hpp"
#include "test_util.hpp"
#include "report/demo.hpp"
#include "report/fit_report.hpp"
#include "report/loops.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

// W = 4 T0 (A - T0/k1) for the parallelogram loop of a sine of amplitude A > T0/k1 (c = 0).
TEST(Loops, ParallelogramAreaMatchesTheClosedForm) {
  for (const auto& [A, k, k1, T0] : std::vector<std::array<double, 4>>{
           {0.02, 2e5, 1.5e6, 2000}, {0.01, 5e5, 3.5e6, 5000}, {0.03, 1e5, 1e6, 1000}}) {
    const RigTrace tr = simulate_forced_sine(LinkParams<double>{k, k1, T0, 0.0}, A, 0.5, 6.0, 400.0);
    const auto L = report::loop_metrics(tr.t, tr.x, tr.F, 1e-4);
    ASSERT_GE(L.cycles.size(), 2u);
    const double W = 4 * T0 * (A - T0 / k1);
    for (const auto& c : L.cycles) EXPECT_NEAR(c.energy / W, 1.0, 0.005) << "A " << A;
    // For the figure: the last cycle (t > 4 s) and the closed form's parallelogram.
    const std::string tag = std::to_string(static_cast<int>(std::lround(A * 1e3)));
    test::ValidationData loop("loop-" + tag, "x_m,F_N,W_closed_J,W_last_cycle_J");
    for (size_t i = 0; loop.on() && i < tr.t.size(); ++i)
      if (tr.t[i] >= 4.0) loop.row({tr.x[i], tr.F[i], W, L.cycles.back().energy});
    test::ValidationData corners("loop-" + tag + "-closed-form", "x_m,F_N");
    const double d = 2 * T0 / k1;  // m, the stick phase's travel
    for (const auto [x, f] : std::vector<std::pair<double, double>>{{A, T0}, {A - d, -T0}, {-A, -T0}, {-A + d, T0}, {A, T0}})
      corners.row({x, k * x + f});
    // Slopes and breakout of the ideal loop: k + k1 sticking, k slipping, breakout T0.
    EXPECT_NEAR(*L.cycles[1].slip_stiffness / k, 1.0, 1e-3);
    EXPECT_NEAR(*L.cycles[1].breakout_force / T0, 1.0, 0.02);
    // Equivalent viscous damping W / (pi omega A^2).
    EXPECT_NEAR(L.cycles[1].c_eq, W / (std::numbers::pi * (2 * std::numbers::pi * 0.5) * A * A), 1e-3 * L.cycles[1].c_eq);
  }
}

fit::FitResult truth_fit(const test::SynthCase& c, const std::string& csv) {
  fit::FitResult r;
  r.name = c.name;
  r.tests = {c.name};
  r.kind = "decay";
  r.direction = "lateral";
  r.masses = {c.m};
  const double v[4] = {c.link.k, c.link.k1, c.link.T0, c.link.c};
  for (int i = 0; i < 4; ++i) {
    fit::ParamEstimate p;
    p.name = kLinkNames[i];
    p.unit = "-";
    p.value = v[i];
    r.params.push_back(p);
  }
  r.nuisance = {{c.name, {{"x0", c.x0}, {"offset", c.offset}, {"release_time", c.hold + 0.0013}, {"drift", 0.0}}}};
  r.sources = {{csv, "", "", ""}};
  return r;
}

// Sampled at 2 kHz: the loop has kinks at stick-slip breakaway (dF/dt jumps by k1 v), and at
// 200 Hz they are sharper than a sample step allows any differentiator to follow to 1 %.
TEST(Loops, ForceFromCleanDisplacementMatchesTheModel) {
  const auto dir = test::scratch_dir("force");
  for (const test::SynthCase& c : {test::SynthCase{"clean-empty", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05, 0.0, 3e-3, 0.0, 0.5, 2000.0},
                                   test::SynthCase{"clean-loaded", 8391, {5.0e5, 3.5e6, 5000, 2000}, 0.055, 0.0, 3e-3, 0.0, 0.5, 2000.0}}) {
    const auto csv = test::write_decay(dir, c, 1);
    const Measurement m = read_measurement(csv);
    const auto s = fit::evaluate_fit(truth_fit(c, csv.string()), 0, m);
    double peak = 0, worst = 0;
    for (double F : s.F_fit) peak = std::max(peak, std::abs(F));
    // Away from the release (the held segment has no acceleration) and the record's ends.
    const double t_rel = c.hold + 0.0013, guard = (s.sg_half + 1) / m.sample_rate;
    for (size_t i = 0; i < s.t.size(); ++i)
      if (s.t[i] > t_rel + guard && s.t[i] < s.t.back() - guard) worst = std::max(worst, std::abs(s.F_meas[i] - s.F_fit[i]));
    EXPECT_LE(worst, 0.01 * peak) << c.name << ": worst " << worst << " N of peak " << peak << " N";
  }
  fs::remove_all(dir);
}

bool xml_well_formed(const fs::path& p) {
  const std::string cmd = "xmllint --noout '" + p.string() + "' 2>/dev/null";
  return std::system(cmd.c_str()) == 0;
}

// Every href/src in an HTML page resolves to a file.
void expect_links_resolve(const fs::path& page) {
  const std::string html = test::slurp(page);
  const std::regex re("(?:href|src)=\"([^\"#]+)\"");
  int n = 0;
  for (std::sregex_iterator it(html.begin(), html.end(), re), end; it != end; ++it, ++n)
    EXPECT_TRUE(fs::exists(page.parent_path() / (*it)[1].str())) << page << " links to missing " << (*it)[1];
  EXPECT_GT(n, 0) << page;
}

TEST(Report, PagesFiguresAndLinks) {
  const auto dir = test::scratch_dir("report");
  const fs::path fits = dir / "fits", reports = dir / "reports";
  for (const char* n : {"lat-empty-decay-02", "lat-empty-forced-01"}) {
    const auto m = read_measurement(test::source_dir() / "measurements" / (std::string(n) + ".csv"));
    fit::write_fit(fit::fit_tests({m}, {}), fits);
    report::write_fit_report(fit::read_fit(fits / (std::string(n) + ".json")), fits / (std::string(n) + ".json"), reports);
    int svgs = 0;
    for (const auto& e : fs::directory_iterator(reports / n / "figures"))
      if (e.path().extension() == ".svg") {
        ++svgs;
        EXPECT_TRUE(xml_well_formed(e.path())) << e.path();
        const std::string svg = test::slurp(e.path());
        if (e.path().string().find("trace3d") == std::string::npos) {
          // "measured", or "measured (-m a)" where a decay's force is the differentiated displacement.
          EXPECT_TRUE(svg.find(">measured<") != std::string::npos || svg.find(">measured (-m a)<") != std::string::npos) << e.path();
          EXPECT_NE(svg.find(">fitted<"), std::string::npos) << e.path();
        }
        EXPECT_NE(svg.find("<path"), std::string::npos) << e.path();
      }
    // A forced test's page also draws its own cycles against the element's (issue 45).
    EXPECT_EQ(svgs, std::string(n).find("decay") != std::string::npos ? 4 : 2) << n;
  }
  report::write_dry_friction_demo(pulled_out_setup(1.0, LinkParams<double>{3.8, 6.0, 0.1, 0.0}, 0.5), 50.0, 100.0,
                                  reports / "dry-friction-demo");
  report::write_index(reports);
  expect_links_resolve(reports / "dry-friction-demo/index.html");
  for (const char* n : {"lat-empty-decay-02", "lat-empty-forced-01"}) expect_links_resolve(reports / n / "index.html");
  expect_links_resolve(reports / "index.html");
  const std::string idx = test::slurp(reports / "index.html");
  EXPECT_NE(idx.find("lat-empty-decay-02"), std::string::npos);
  EXPECT_NE(idx.find("seed chapter 8"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Report, LongSeriesAreThinnedInTheFigureData) {
  const auto dir = test::scratch_dir("thin");
  report::Series big{"big", {}, {}, {}, "lines", 0};
  for (int i = 0; i < 100000; ++i) big.x.push_back(i), big.y.push_back(std::sin(i * 1e-3));
  const auto out = report::render(report::Figure{"big", "", {report::Panel{"", "x", "y", "", {big}}}}, dir);
  ASSERT_TRUE(out.ok) << out.error;
  const std::string dat = test::slurp(dir / "big.dat");
  const auto lines = std::count(dat.begin(), dat.end(), '\n');
  EXPECT_LE(lines, 20005);
  EXPECT_GE(lines, 19000);
  fs::remove_all(dir);
}

// A figure's title is a name (a profile file's, a test's), not gnuplot markup: an underscore
// stays an underscore in the SVG instead of turning the next character into a subscript.
TEST(Report, FigureTitlesAreShownAsWritten) {
  const auto dir = test::scratch_dir("title");
  report::Series s{"s", {0, 1}, {0, 1}, {}, "lines", 0};
  const auto out = report::render(report::Figure{"t", "Car7216_0001r.whl on MBench_UIC60_v3.ban", {report::Panel{"", "x", "y", "", {s}}}}, dir);
  ASSERT_TRUE(out.ok) << out.error;
  const std::string svg = test::slurp(out.svg);
  EXPECT_NE(svg.find("Car7216_0001r.whl on MBench_UIC60_v3.ban"), std::string::npos) << "the title is not in the SVG as written";
  fs::remove_all(dir);
}

TEST(Report, AFigureThatCannotBeMadeIsSaid) {
  const auto dir = test::scratch_dir("nofig");
  report::Figure f{"bad", "", {report::Panel{"", "x", "y", "", {{"s", {0, 1}, {0, 1}, {}, "nonsense-style", 0}}}}};
  const auto out = report::render(f, dir);
  EXPECT_FALSE(out.ok);
  EXPECT_NE(out.error.find("gnuplot failed"), std::string::npos) << out.error;
  EXPECT_FALSE(fs::exists(dir / "bad.svg"));
  fs::remove_all(dir);
}

TEST(FitJson, ReadBackGivesTheSameResult) {
  const auto dir = test::scratch_dir("rt");
  const auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements/lat-empty-decay-small.csv")}, {});
  fit::write_fit(r, dir);
  const auto back = fit::read_fit(dir / (r.name + ".json"));
  EXPECT_EQ(fit::to_json(back)["parameters"].dump(), fit::to_json(r)["parameters"].dump());
  EXPECT_EQ(fit::to_json(back)["nuisance"].dump(), fit::to_json(r)["nuisance"].dump());
  test::write(dir / "broken.json", "{\"tests\": [\"a\"]}");
  try {
    fit::read_fit(dir / "broken.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("missing key"), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
