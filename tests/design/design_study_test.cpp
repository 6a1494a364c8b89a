// The prediction holds (issue #48): for three plans on the bundled empty lateral link (a single
// large pull-out, a small one below T0 / k1, and the plan `uicfit design` recommends for a rig
// limited to 10 mm of travel), records from the tests' own independent simulator
// (tests/fit/element_sim.hpp: fixed steps, explicit stick and slip, not the solvers under test)
// with fresh noise, fitted as `uicfit fit` fits them (the CSV and sidecar read back, the default
// options, records of a plan jointly). The empirical spread of each identified parameter (and of
// k + k1 where the plan identifies only that) must lie within 20 % of the predicted standard error,
// and the fits must name the same parameters not identifiable and the same combinations.
//
// 200 realisations a plan (test::study_size): the spread's own sampling error is 1 / sqrt(2 n) =
// 5 %, so 20 % is four of its standard deviations; a prediction off by a quarter fails. The
// sanitizer build walks the same paths with 20 (there the recommended plan's study took 32 min at
// 200); the bands widen to four standard deviations of that size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "design/design.hpp"
#include "fit/fit.hpp"
#include "../fit/element_sim.hpp"
#include "empty_link.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

namespace fs = std::filesystem;

using test::empty_link;

struct Record {
  TestKind kind = TestKind::decay;
  std::vector<double> t, x, F;  // s, m, N: the clean record (F: a forced test's force)
};

// The clean record of a decay: held at x0 + offset, released at the hold (0.3 ms off the grid, as
// a rig's release is), then the independent simulator at 2 us steps.
Record clean_decay(const design::Setup& s, const design::Candidate& c) {
  Record r;
  const double t_rel = s.hold + 0.0003, offset = 2.5e-3;
  const size_t n = static_cast<size_t>(std::floor(c.length * s.rate + 1e-9)) + 1;
  std::vector<double> tau;
  for (size_t i = 0; i < n; ++i) r.t.push_back(static_cast<double>(i) / s.rate), tau.push_back(r.t.back() - t_rel);
  r.x = test::simulate(s.mass, s.link[0], s.link[3], {{s.link[1], s.link[2], s.link[2]}}, c.x0, tau, 2e-6);
  for (double& x : r.x) x += offset;
  return r;
}

// The clean record of a forced sine from the relaxed state: the independent simulator's link force
// (20 substeps a sample, explicit stick and slide), a load cell offset of 150 N.
Record clean_forced(const design::Setup& s, const design::Candidate& c) {
  Record r;
  r.kind = TestKind::forced;
  const size_t n = static_cast<size_t>(std::floor(c.duration() * s.rate + 1e-9)) + 1;
  const double w = 2 * std::numbers::pi * c.frequency;
  std::vector<double> v;
  for (size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / s.rate;
    r.t.push_back(t), r.x.push_back(c.amplitude * std::sin(w * t)), v.push_back(c.amplitude * w * std::cos(w * t));
  }
  r.F = test::simulate_forced(s.link[0], s.link[3], {{s.link[1], s.link[2], s.link[2]}}, r.x, v, 0.0);
  for (double& F : r.F) F += 150.0;
  return r;
}

fs::path write_forced(const fs::path& dir, const std::string& name, const Record& r, double noise, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, noise);
  std::string csv = "time;disp;force\n";
  char buf[96];
  for (size_t i = 0; i < r.t.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.5f;%.7f;%.7f\n", r.t[i], r.x[i] * 1e3, (r.F[i] + n(rng)) * 1e-3);
    csv += buf;
  }
  test::write(dir / (name + ".csv"), csv);
  test::write(dir / (name + ".toml"), "[test]\nname = \"" + name +
                                          "\"\nkind = \"forced\"\ndirection = \"lateral\"\n\n[rig]\nmass = 3391.0\n\n[channels]\ntime = \"time\"\n"
                                          "displacement = \"disp\"\nforce = \"force\"\n\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\nforce = \"kN\"\n\n"
                                          "[format]\ndelimiter = \";\"\n");
  return dir / (name + ".csv");
}

fs::path write_record(const fs::path& dir, const std::string& name, const Record& r, double noise, std::mt19937_64& rng) {
  if (r.kind == TestKind::forced) return write_forced(dir, name, r, noise, rng);
  std::normal_distribution<double> n(0.0, noise);
  std::string csv = "t,x\n";
  char buf[64];
  for (size_t i = 0; i < r.t.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.5f,%.6f\n", r.t[i], (r.x[i] + n(rng)) * 1e3);
    csv += buf;
  }
  test::write(dir / (name + ".csv"), csv);
  test::write(dir / (name + ".toml"), "[test]\nname = \"" + name +
                                          "\"\nkind = \"decay\"\ndirection = \"lateral\"\n\n[rig]\nmass = 3391.0\n\n[channels]\ntime = \"t\"\n"
                                          "displacement = \"x\"\n\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\n");
  return dir / (name + ".csv");
}

struct Spread {
  double n = 0, sum = 0, sq = 0;
  void add(double v) { n += 1, sum += v, sq += v * v; }
  double sd() const { return std::sqrt((sq - sum * sum / n) / (n - 1)); }
};

void study(const std::string& name, const std::vector<design::Candidate>& plan, const std::vector<design::Target>& targets = {}) {
  const design::Setup s = empty_link();
  const design::Design d = design::run_design(s, plan, {});
  const design::Prediction& P = d.together.empty() ? d.each[0] : d.together[0];
  std::vector<Record> clean;
  for (const auto& c : plan) clean.push_back(c.kind == TestKind::decay ? clean_decay(s, c) : clean_forced(s, c));
  const auto dir = test::scratch_dir("design-" + name);
  const int runs = test::study_size(200, 200, 20);
  const double band = std::max(0.2, 4.0 / std::sqrt(2.0 * runs));  // 0.2 at 200 realisations
  std::mt19937_64 rng(4800 + plan.size());
  std::vector<Spread> spread(4);
  Spread stuck;  // k + k1
  int converged = 0, same_identification = 0;
  std::vector<double> mean_fit_se(4, 0.0);
  test::ValidationData figure("design-" + name, "run,k,k1,T0,c");
  for (int i = 0; i < runs; ++i) {
    std::vector<Measurement> tests;
    for (size_t j = 0; j < plan.size(); ++j)
      tests.push_back(read_measurement(
          write_record(dir, name + "-" + std::to_string(j), clean[j], clean[j].kind == TestKind::decay ? s.noise_x : s.noise_F, rng)));
    const fit::FitResult R = fit::fit_tests(tests, {});
    converged += R.converged;
    bool same = true;
    for (size_t k = 0; k < 4; ++k) same = same && R.params[k].identifiable == P.std_error[k].has_value();
    bool fit_has_sum = false, design_has_sum = false;
    for (const auto& c : R.combinations) fit_has_sum = fit_has_sum || c.name == "k + k1";
    for (const auto& c : P.combinations) design_has_sum = design_has_sum || c.name == "k + k1";
    same = same && (!design_has_sum || fit_has_sum);
    same_identification += same;
    if (!same || !R.converged) {
      std::printf("  run %d: %s;", i, R.converged ? "converged" : "not converged");
      for (const auto& p : R.params) std::printf(" %s = %.6g (%s)", p.name.c_str(), p.value, p.identifiable ? "identified" : "not identified");
      std::printf("; release at %.4f s (truth %.4f)", R.nuisance[0].get("release_time"), s.hold + 0.0003);
      for (const auto& b : R.active_bounds) std::printf(", at its bound: %s", b.c_str());
      std::printf("\n");
      continue;  // the spread is that of the fits that identify what the design says they will
    }
    for (size_t k = 0; k < 4; ++k)
      if (P.std_error[k]) spread[k].add(R.params[k].value), mean_fit_se[k] += R.params[k].std_error.value_or(NAN);
    stuck.add(R.params[0].value + R.params[1].value);
    figure.row({double(i), R.params[0].value, R.params[1].value, R.params[2].value, R.params[3].value});
  }
  const char* names[4] = {"k", "k1", "T0", "c"};
  std::printf("design study %s, %d realisations, %d converged, %d with the predicted identification (the spreads over the %d that are both):\n",
              name.c_str(), runs, converged, same_identification, int(stuck.n));
  // A record below T0 / k1 could be fitted with a slip (issue #48 taught the fit to prefer the stuck
  // link and to place a small pull-out's release: 156 of 200 agreed before, 197 after); the rest
  // is in docs/validation.md.
  const int allowed = std::max(1, runs * 3 / 100);  // 97 %: 6 of 200
  EXPECT_GE(converged, runs - allowed);
  EXPECT_GE(same_identification, runs - allowed);
  for (size_t k = 0; k < 4; ++k) {
    if (!P.std_error[k]) {
      std::printf("  %-3s not identified (predicted and fitted)\n", names[k]);
      continue;
    }
    const double ratio = spread[k].sd() / *P.std_error[k];
    mean_fit_se[k] /= spread[k].n;
    std::printf("  %-3s predicted %.4g, empirical spread %.4g (ratio %.3f), mean of the fits' own Wald SE %.4g\n", names[k], *P.std_error[k],
                spread[k].sd(), ratio, mean_fit_se[k]);
    EXPECT_NEAR(ratio, 1.0, band) << names[k];
    for (const auto& t : targets)
      if (t.param == names[k]) {
        std::printf("      target %.4g, reached %.4g\n", t.standard_error(s.link[k]), spread[k].sd());
        EXPECT_LE(spread[k].sd(), t.standard_error(s.link[k]) * (1 + band - 0.2)) << names[k] << ": the plan misses its target in the simulation";
      }
  }
  for (const auto& c : P.combinations)
    if (c.name == "k + k1") {
      const double ratio = stuck.sd() / c.std_error;
      std::printf("  k + k1 predicted %.4g, empirical spread %.4g (ratio %.3f)\n", c.std_error, stuck.sd(), ratio);
      EXPECT_NEAR(ratio, 1.0, band);
    }
  fs::remove_all(dir);
}

TEST(DesignStudy, ASingleLargePullOut) { study("large", {design::Candidate::parse_decay("48@8")}); }

// A forced sine (not one of the three plans; the forced tests' prediction checked too).
TEST(DesignStudy, AForcedSine) { study("forced", {design::Candidate::parse_forced("10@0.5@6")}); }

// A plan of both kinds, fitted jointly (uicfit fit --joint of a decay and a forced test).
TEST(DesignStudy, ADecayAndAForcedSineJointly) {
  study("mixed", {design::Candidate::parse_decay("10@8"), design::Candidate::parse_forced("10@0.5@6")});
}

TEST(DesignStudy, ASmallPullOutBelowTheSlipDisplacement) { study("small", {design::Candidate::parse_decay("1@8")}); }

// The plan the search recommends for the rig limited to 10 mm of travel (docs/design.md's worked
// example: 10 mm + 4 mm; 10 mm + 2 mm meets the targets on paper but slips too little to be
// linear, and spread 1.8 times its prediction), which must also meet its targets in the simulation.
TEST(DesignStudy, TheRecommendedPlanMeetsItsTargets) {
  const design::Setup s = empty_link();
  const std::vector<design::Candidate> cands = test::worked_example_candidates();
  const auto targets = design::parse_targets(test::kWorkedExampleTargets, s);
  const design::Design d = design::run_design(s, cands, targets);
  ASSERT_TRUE(d.targets_met);
  std::vector<design::Candidate> plan;
  for (size_t i : d.plan->tests) plan.push_back(cands[i]);
  ASSERT_GE(plan.size(), 2u) << "no single test within 10 mm meets the targets";
  study("recommended", plan, targets);
}

}  // namespace
}  // namespace uicfit
