#include "fit/fit.hpp"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fit/result_json.hpp"
#include "fit/synth.hpp"
#include "fit/uncertainty.hpp"
#include "io/measurement.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;
using test::SynthCase;

const fit::ParamEstimate& param(const fit::FitResult& r, const std::string& n) {
  for (const auto& p : r.params)
    if (p.name == n) return p;
  throw std::runtime_error("no param " + n);
}

// Six cases over the required ranges: masses 3-9 t, k 1e5-6e5 N/m, k1 1e6-4e6 N/m,
// T0 1-6 kN, c 300-3000 N s/m, empty and loaded, lateral and longitudinal. x0 is chosen so that
// the link slips for a few half cycles (the rig operator pulls out far enough).
std::vector<SynthCase> recovery_cases() {
  return {
      {"s-lat-empty", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05},
      {"s-lat-empty-soft", 3000, {1.0e5, 1.0e6, 1000, 300}, 0.04, 50e-6, -4e-3},
      {"s-lat-loaded", 8391, {5.0e5, 3.5e6, 5000, 2000}, 0.055, 50e-6, 2e-3},
      {"s-lat-loaded-heavy", 9000, {6.0e5, 4.0e6, 6000, 3000}, 0.06, 50e-6, 5e-3, 1e-5},
      {"s-long-empty", 3391, {4.0e5, 2.5e6, 3000, 1200}, 0.035, 50e-6, -2e-3, 0.0, 0.5, 250, 8.0, false},
      {"s-long-loaded", 7000, {3.0e5, 2.0e6, 4000, 1500}, 0.06, 50e-6, 3.5e-3, 0.0, 0.6, 250, 8.0, false},
  };
}

TEST(Fit, RecoversKnownParametersFromSyntheticDecays) {
  const auto dir = test::scratch_dir("recovery");
  for (const auto& c : recovery_cases()) {
    const Measurement m = read_measurement(test::write_decay(dir, c, 11));
    const fit::FitResult r = fit::fit_tests({m}, {});
    EXPECT_TRUE(r.converged) << c.name << ": " << r.termination;
    std::printf("%-20s rel. error k %+.2e k1 %+.2e T0 %+.2e c %+.2e (%.0f ms)\n", c.name.c_str(),
                param(r, "k").value / c.link.k - 1, param(r, "k1").value / c.link.k1 - 1,
                param(r, "T0").value / c.link.T0 - 1, param(r, "c").value / c.link.c - 1, 1e3 * r.seconds);
    EXPECT_NEAR(param(r, "k").value / c.link.k, 1.0, 0.02) << c.name;
    EXPECT_NEAR(param(r, "k1").value / c.link.k1, 1.0, 0.02) << c.name;
    EXPECT_NEAR(param(r, "T0").value / c.link.T0, 1.0, 0.02) << c.name;
    EXPECT_NEAR(param(r, "c").value / c.link.c, 1.0, 0.10) << c.name;
    EXPECT_FALSE(r.model_mismatch) << c.name;
    // The zero shift: the fitted offset is the sensor offset, not the final centre.
    EXPECT_NEAR(r.nuisance[0].values[1].second, c.offset, 2e-4) << c.name;
  }
  fs::remove_all(dir);
}

TEST(Fit, NinetyFivePercentIntervalsCoverTheTruth) {
  const auto dir = test::scratch_dir("coverage");
  const SynthCase c{"cov", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05, 50e-6, 2e-3, 0.0, 0.5, 200, 6.0};
  int covered[3] = {0, 0, 0};
  const int runs = 50;
  const fit::FitOptions o;  // the defaults a user gets (8 starts)
  for (int i = 0; i < runs; ++i) {
    const fit::FitResult r = fit::fit_tests({read_measurement(test::write_decay(dir, c, 1000 + i))}, o);
    const double truth[3] = {c.link.k, c.link.k1, c.link.T0};
    for (int j = 0; j < 3; ++j) {
      const auto& ci = r.params[j].ci95;
      ASSERT_TRUE(ci.has_value());
      covered[j] += (*ci)[0] <= truth[j] && truth[j] <= (*ci)[1];
    }
  }
  std::printf("95 %% intervals covered the truth: k %d/50, k1 %d/50, T0 %d/50\n", covered[0], covered[1], covered[2]);
  for (int j = 0; j < 3; ++j) EXPECT_GE(covered[j], 45) << "parameter " << j << " covered " << covered[j] << "/50";
  fs::remove_all(dir);
}

TEST(Fit, ForcedLoopsRecoverTheLink) {
  const auto dir = test::scratch_dir("forced");
  const std::vector<SynthCase> cases = {
      {"f-empty", 3391, {2.0e5, 1.5e6, 2000, 500}, 0.0, 30.0, 0, 0, 0, 100, 20.0},
      {"f-loaded", 8391, {5.0e5, 3.5e6, 5000, 1500}, 0.0, 60.0, 0, 0, 0, 100, 20.0},
      {"f-stiff", 5000, {6.0e5, 4.0e6, 1500, 300}, 0.0, 30.0, 0, 0, 0, 100, 20.0},
  };
  for (const auto& c : cases) {
    const fit::FitResult r = fit::fit_tests({read_measurement(test::write_forced(dir, c, 0.025, 0.25, 5))}, {});
    EXPECT_TRUE(r.converged) << c.name;
    std::printf("%-10s forced rel. error k %+.2e k1 %+.2e T0 %+.2e\n", c.name.c_str(), param(r, "k").value / c.link.k - 1,
                param(r, "k1").value / c.link.k1 - 1, param(r, "T0").value / c.link.T0 - 1);
    EXPECT_NEAR(param(r, "k").value / c.link.k, 1.0, 0.02) << c.name;
    EXPECT_NEAR(param(r, "k1").value / c.link.k1, 1.0, 0.02) << c.name;
    EXPECT_NEAR(param(r, "T0").value / c.link.T0, 1.0, 0.02) << c.name;
  }
  fs::remove_all(dir);
}

// A decay and a forced test of the same link fitted jointly (issue #48: a test plan of both kinds):
// the link recovered, the residuals pooled in noise sigmas, each record its own nuisances; the
// joint errors no larger than either record's alone.
TEST(Fit, JoinsADecayAndAForcedTest) {
  const auto dir = test::scratch_dir("decay-and-forced");
  const SynthCase d{"j-decay", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.05, 50e-6, 2e-3, 0.0, 0.5, 200, 6.0};
  const SynthCase f{"j-forced", 3391, {2.0e5, 1.5e6, 2000, 800}, 0.0, 30.0, 0, 0, 0, 100, 20.0};
  const Measurement md = read_measurement(test::write_decay(dir, d, 11)), mf = read_measurement(test::write_forced(dir, f, 0.025, 0.25, 12));
  const fit::FitResult r = fit::fit_tests({md, mf}, {}), rd = fit::fit_tests({md}, {}), rf = fit::fit_tests({mf}, {});
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_EQ(r.kind, "decay+forced");
  EXPECT_EQ(r.data_unit, "sigma");
  EXPECT_NEAR(r.residual_rms / r.noise_sigma, 1.0, 0.1);
  ASSERT_EQ(r.nuisance.size(), 2u);
  EXPECT_EQ(r.nuisance[0].values.size(), 4u);  // x0, offset, release time, drift
  EXPECT_EQ(r.nuisance[1].values.size(), 2u);  // force offset, initial branch state
  const double truth[4] = {2.0e5, 1.5e6, 2000, 800};
  const char* names[4] = {"k", "k1", "T0", "c"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(param(r, names[i]).value / truth[i], 1.0, i == 3 ? 0.1 : 0.02) << names[i];
    EXPECT_LE(*param(r, names[i]).std_error, 1.001 * std::min(*param(rd, names[i]).std_error, *param(rf, names[i]).std_error)) << names[i];
  }
  fs::remove_all(dir);
}

fit::FitResult fit_bundled(const std::string& name, const fit::FitOptions& o = {});

// The loop quantities of a fit (issue #45) against Masing's closed form for coulomb at the fitted
// values, E = 4 T0 (A - T0/k1) and K = k + T0/A beyond T0/k1, with errors by the delta method
// on the covariance rebuilt from the reported standard errors and correlations (analytic
// gradients, not the Jets); a record that never slipped leaves the loop beyond its excursion
// unidentified.
TEST(Fit, LoopQuantitiesFollowMasingAndTheCovariance) {
  const fit::FitResult r = fit_bundled("lat-empty-decay-01");
  const double k = param(r, "k").value, k1 = param(r, "k1").value, T0 = param(r, "T0").value;
  Eigen::Matrix3d C;
  const char* names[3] = {"k", "k1", "T0"};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) C(a, b) = r.correlation[static_cast<size_t>(a)][static_cast<size_t>(b)] * *param(r, names[a]).std_error * *param(r, names[b]).std_error;
  ASSERT_FALSE(r.loops.empty());
  int checked = 0;
  for (const auto& q : r.loops) {
    Eigen::Vector3d g;
    double value;
    if (q.name == "breakout force") value = T0, g = {0, 0, 1};
    else if (q.amplitude <= T0 / k1) continue;
    else if (q.name == "energy per cycle") value = 4 * T0 * (q.amplitude - T0 / k1), g = {0, 4 * T0 * T0 / (k1 * k1), 4 * (q.amplitude - 2 * T0 / k1)};
    else value = k + T0 / q.amplitude, g = {1, 0, 1 / q.amplitude};
    ASSERT_TRUE(q.std_error.has_value()) << q.name << " " << q.amplitude;
    EXPECT_NEAR(q.value, value, 1e-5 * std::abs(value)) << q.name << " " << q.amplitude;
    // The trapezoid's derivative errs by O(1 / steps) in the step where the slip starts: 0.14 % at 5 mm.
    EXPECT_NEAR(*q.std_error, std::sqrt(g.dot(C * g)), 3e-3 * std::sqrt(g.dot(C * g))) << q.name << " " << q.amplitude;
    ++checked;
  }
  EXPECT_EQ(checked, 13 - 2);  // 1 mm is below T0/k1 = 1.32 mm
  const fit::FitResult small = fit_bundled("lat-empty-decay-small");
  for (const auto& q : small.loops) {
    if (q.name == "breakout force" || q.amplitude > 1.2e-3) EXPECT_FALSE(q.std_error.has_value()) << q.name << " " << q.amplitude;
    if (q.name == "secant stiffness" && q.amplitude < 1.08e-3) EXPECT_TRUE(q.std_error.has_value());  // stuck: k + k1
  }
}

fit::FitResult fit_bundled(const std::string& name, const fit::FitOptions& o) {
  return fit::fit_tests({read_measurement(test::source_dir() / "measurements" / (name + ".csv"))}, o);
}

TEST(FitBundled, EveryDecayRecordingConverges) {
  for (const char* n : {"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-03", "lat-loaded-decay-01",
                        "long-empty-decay-01"}) {
    const auto r = fit_bundled(n);
    EXPECT_TRUE(r.converged) << n;
    EXPECT_FALSE(r.model_mismatch) << n;
    for (const auto& p : r.params) EXPECT_TRUE(p.identifiable) << n << " " << p.name;
    EXPECT_LT(r.residual_rms / r.noise_sigma, 1.6) << n;
  }
}

TEST(FitBundled, SmallAmplitudeNeverSlipsSoOnlyTheStickStiffnessIsIdentified) {
  const auto r = fit_bundled("lat-empty-decay-small");
  EXPECT_TRUE(r.converged);
  EXPECT_FALSE(param(r, "k").identifiable);
  EXPECT_FALSE(param(r, "k1").identifiable);
  EXPECT_FALSE(param(r, "T0").identifiable);
  EXPECT_FALSE(param(r, "T0").std_error.has_value());
  EXPECT_FALSE(param(r, "T0").ci95.has_value());
  ASSERT_TRUE(param(r, "T0").lower_bound.has_value());
  EXPECT_TRUE(param(r, "c").identifiable);
  ASSERT_EQ(r.combinations.size(), 1u);
  EXPECT_EQ(r.combinations[0].name, "k + k1");
  // The stick stiffness agrees with the large-amplitude tests of the same link.
  const auto big = fit_bundled("lat-empty-decay-02");
  const double K = param(big, "k").value + param(big, "k1").value;
  EXPECT_NEAR(r.combinations[0].value / K, 1.0, 0.01);
  EXPECT_GT(r.combinations[0].std_error, 0.0);
  const nlohmann::json j = fit::to_json(r);
  EXPECT_TRUE(j["parameters"]["T0"]["std_error"].is_null());
  EXPECT_FALSE(j["parameters"]["T0"]["identifiable"].get<bool>());
}

TEST(FitBundled, WornLinkIsFlaggedAsModelMismatch) {
  const auto r = fit_bundled("lat-empty-decay-worn");
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(r.model_mismatch);
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("model mismatch") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(FitBundled, SameJsonWhateverTheThreadCount) {
  fit::FitOptions one, two;
  one.threads = 1, two.threads = 2;
  auto a = fit::to_json(fit_bundled("lat-empty-decay-01", one));
  auto b = fit::to_json(fit_bundled("lat-empty-decay-01", two));
  a.erase("seconds"), b.erase("seconds");
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(FitBundled, JointFitOfTheThreeEmptyLateralDecays) {
  std::vector<Measurement> ms;
  for (const char* n : {"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-03"})
    ms.push_back(read_measurement(test::source_dir() / "measurements" / (std::string(n) + ".csv")));
  fit::FitOptions o;
  o.name = "lat-empty-joint";
  const auto r = fit::fit_tests(ms, o);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.nuisance.size(), 3u);
  // Each single fit lies within a few joint standard errors of the joint estimate.
  const auto single = fit_bundled("lat-empty-decay-02");
  for (int i = 0; i < 3; ++i) {
    const double se = std::hypot(*r.params[i].std_error, *single.params[i].std_error);
    EXPECT_LT(std::abs(r.params[i].value - single.params[i].value), 5 * se) << r.params[i].name;
  }
}

TEST(FitOptions, FixBoundStartAndErrors) {
  fit::FitOptions o;
  fit::parse_fix("c=0", o);
  fit::parse_bound("T0=1000:5000", o);
  fit::parse_start("k=2e5", o);
  EXPECT_EQ(o.fix.at("c"), 0.0);
  EXPECT_EQ(*o.bounds.at("T0").lo, 1000.0);
  EXPECT_THROW(fit::parse_fix("q=1", o), Error);
  EXPECT_THROW(fit::parse_fix("c", o), Error);
  EXPECT_THROW(fit::parse_bound("T0=5000:1000", o), Error);
  EXPECT_THROW(fit::parse_bound("T0=abc:1", o), Error);
  EXPECT_THROW(fit::validate_loss("huber"), Error);
  EXPECT_THROW(fit::validate_loss("tukey:1"), Error);
  EXPECT_NO_THROW(fit::validate_loss("cauchy:2.5"));
  const auto r = fit_bundled("lat-empty-decay-02", o);
  EXPECT_TRUE(param(r, "c").fixed);
  EXPECT_EQ(param(r, "c").value, 0.0);
  EXPECT_GE(param(r, "T0").value, 1000.0);
}

TEST(FitOptions, DifferentDirectionsCannotBeJoined) {
  std::vector<Measurement> ms = {read_measurement(test::source_dir() / "measurements/lat-empty-decay-01.csv"),
                                 read_measurement(test::source_dir() / "measurements/long-empty-decay-01.csv")};
  try {
    fit::fit_tests(ms, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("different direction"), std::string::npos);
  }
}

// Second method: the SVD covariance equals Ceres' own covariance on a full-rank problem.
struct Exp {
  double t, y;
  template <class T>
  bool operator()(const T* p, T* r) const {
    r[0] = p[0] * exp(-p[1] * T(t)) + p[2] - T(y);
    return true;
  }
};
TEST(Uncertainty, MatchesCeresCovarianceOnAFullRankProblem) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.01);
  double p[3] = {1, 1, 0};
  ceres::Problem pb;
  std::vector<double> res;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.02 * i;
    pb.AddResidualBlock(new ceres::AutoDiffCostFunction<Exp, 1, 3>(new Exp{t, 2 * std::exp(-1.5 * t) + 0.3 + n(rng)}),
                        nullptr, p);
  }
  ceres::Solver::Options so;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &pb, &sum);
  ceres::CRSMatrix crs;
  double cost;
  pb.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &res, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  const auto U = fit::analyse_uncertainty(J, Eigen::Map<Eigen::VectorXd>(res.data(), 200), {1, 1, 1},
                                          {false, false, false}, {p[0], p[1], p[2]});
  ceres::Covariance::Options co;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{p, p}};
  ASSERT_TRUE(cov.Compute(blocks, &pb));
  double C[9];
  cov.GetCovarianceBlock(p, p, C);
  const double s2 = 2 * cost / (200 - 3);  // Ceres' covariance is unscaled (J^T J)^-1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(U.covariance(i, j), s2 * C[3 * i + j], 1e-9 * std::abs(s2 * C[3 * i + i]) + 1e-14);
  EXPECT_EQ(U.rank, 3);
}

TEST(Uncertainty, RankDeficiencyNamesTheIdentifiableCombination) {
  // Residuals depend on k + k1 only and not at all on T0.
  Eigen::MatrixXd J(50, 4);
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 50; ++i) {
    const double a = n(rng), c = n(rng);
    J.row(i) << a, a, 0.0, c;
  }
  Eigen::VectorXd r = Eigen::VectorXd::Ones(50);
  const auto U = fit::analyse_uncertainty(J, r, {1, 1, 1, 1}, {false, false, false, false}, {1, 1, 1, 1});
  EXPECT_EQ(U.rank, 2);
  EXPECT_FALSE(U.identifiable[0]);
  EXPECT_FALSE(U.identifiable[1]);
  EXPECT_FALSE(U.identifiable[2]);
  EXPECT_TRUE(U.identifiable[3]);
  ASSERT_FALSE(U.combinations.empty());
  EXPECT_EQ(U.combinations[0].name, "k + k1");
}

// Residuals that depend on k, c and T0 / k1 only (or T0 / k only): that ratio is named, the
// others not, and its standard error equals the one of the regression written directly in
// (k, T0 / k1, c), s^2 ((J'^T J')^-1) with J' the Jacobian in those three.
TEST(Uncertainty, RankDeficiencyNamesTheRatioTheDataDetermine) {
  const std::vector<double> v = {2e5, 2e6, 2000, 900};  // k, k1, T0, c (SI); also the scales
  for (const int partner : {1, 0}) {                     // T0 / k1, then T0 / k
    Eigen::MatrixXd J(60, 4), Jr(60, 3);
    Eigen::VectorXd r(60);
    std::mt19937 rng(5 + partner);
    std::normal_distribution<double> n(0, 1);
    const int other = 1 - partner;
    const double q = v[2] / v[partner];
    for (int i = 0; i < 60; ++i) {
      const double a = n(rng), b = n(rng), c = n(rng);  // d r / d(other), d r / dq, d r / dc (SI)
      Eigen::RowVector4d row;
      row[other] = a, row[partner] = -b * q / v[partner], row[2] = b / v[partner], row[3] = c;
      for (int j = 0; j < 4; ++j) J(i, j) = row[j] * v[j];  // theta = p / scale
      Jr.row(i) << a, b, c;
      r[i] = n(rng);
    }
    const auto U = fit::analyse_uncertainty(J, r, v, {false, false, false, false}, v);
    EXPECT_EQ(U.rank, 3);
    EXPECT_FALSE(U.identifiable[static_cast<size_t>(partner)]);
    EXPECT_FALSE(U.identifiable[2]);
    EXPECT_TRUE(U.identifiable[static_cast<size_t>(other)]);
    EXPECT_TRUE(U.identifiable[3]);
    const std::string want = partner == 1 ? "T0 / k1" : "T0 / k";
    ASSERT_EQ(U.combinations.size(), 1u) << want;
    EXPECT_EQ(U.combinations[0].name, want);
    EXPECT_DOUBLE_EQ(U.combinations[0].value, q);
    const double s2 = r.squaredNorm() / (60 - 3);
    const Eigen::Matrix3d C = s2 * (Jr.transpose() * Jr).inverse();
    EXPECT_NEAR(U.combinations[0].std_error, std::sqrt(C(1, 1)), 1e-8 * std::sqrt(C(1, 1))) << want;
  }
}

TEST(Diagnostics, WhiteResidualsPassAndASlowWaveIsFlagged) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  std::vector<double> r(2000), t(2000), wave(2000);
  for (int i = 0; i < 2000; ++i) t[i] = 0.005 * i, r[i] = n(rng), wave[i] = r[i] + 0.8 * std::sin(2 * t[i] * 6.28);
  EXPECT_FALSE(fit::residual_diagnostics(r, t, 1.0, 0.0, 10.0, 14).systematic_misfit);
  EXPECT_TRUE(fit::residual_diagnostics(wave, t, 1.0, 0.0, 10.0, 14).systematic_misfit);
}

}  // namespace
}  // namespace uicfit
