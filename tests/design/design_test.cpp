// uicfit design's parts against independent results: the loop quantities against their closed
// form and their derivatives against finite differences, the information against a finite-difference
// Jacobian of the decay's exact solution, the prediction against the bundled fits' own Wald
// errors (a second method: the fits' Jacobians at their optima on the measured records), the
// additivity of information, and the plan that never slips.
#include <gtest/gtest.h>

#include <cmath>

#include <ceres/jet.h>

#include "design/design.hpp"
#include "design/expected_link.hpp"
#include "fit/fit.hpp"
#include "fit/load_law.hpp"
#include "fit/result_json.hpp"
#include "fit/result_read.hpp"
#include "friction/loop_quantities.hpp"
#include "empty_link.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {

using test::empty_link;

TEST(LoopQuantities, CoulombAndTwoSlidersFollowMasingsClosedForm) {
  const double p[4] = {2e5, 1.5e6, 2000, 800};  // r = 1.333 mm
  for (double A : {0.5e-3, 1e-3, 2e-3, 5e-3, 20e-3}) {
    const auto q = loop_quantities<double>(Element::parse("coulomb"), p, A);
    const double r = p[2] / p[1];
    const double E = A > r ? 4 * p[2] * (A - r) : 0.0, K = A > r ? p[0] + p[2] / A : p[0] + p[1];
    EXPECT_NEAR(q.energy, E, 1e-5 * 4 * p[2] * A) << A;
    EXPECT_NEAR(q.secant, K, 1e-6 * K) << A;
  }
  const double s2[6] = {2e5, 1.5e6, 1200, 4e5, 900, 800};  // radii 0.8 and 2.25 mm
  for (double A : {0.5e-3, 1.5e-3, 5e-3}) {
    const auto q = loop_quantities<double>(Element::parse("sliders:2"), s2, A);
    double E = 0, K = s2[0];
    for (int b = 0; b < 2; ++b) {
      const double k1 = s2[1 + 2 * b], T0 = s2[2 + 2 * b], r = T0 / k1;
      E += A > r ? 4 * T0 * (A - r) : 0.0;
      K += A > r ? T0 / A : k1;
    }
    EXPECT_NEAR(q.energy, E, 1e-5 * 4 * 2100 * A) << A;
    EXPECT_NEAR(q.secant, K, 1e-6 * K) << A;
  }
}

TEST(LoopQuantities, DerivativesMatchFiniteDifferences) {
  using Jet = ceres::Jet<double, 4>;
  const double p[4] = {2e5, 1.5e6, 2000, 800};
  const Jet pj[4] = {Jet(p[0], 0), Jet(p[1], 1), Jet(p[2], 2), Jet(p[3], 3)};
  const auto e = Element::parse("coulomb");
  const auto q = loop_quantities<Jet>(e, pj, 3e-3);
  for (int i = 0; i < 4; ++i) {
    double up[4] = {p[0], p[1], p[2], p[3]}, dn[4] = {p[0], p[1], p[2], p[3]};
    const double h = 1e-6 * p[i];
    up[i] += h, dn[i] -= h;
    const auto a = loop_quantities<double>(e, up, 3e-3), b = loop_quantities<double>(e, dn, 3e-3);
    EXPECT_NEAR(q.energy.v[i], (a.energy - b.energy) / (2 * h), 1e-5 * std::abs(q.energy.a / p[i]) + 1e-12) << i;
    EXPECT_NEAR(q.secant.v[i], (a.secant - b.secant) / (2 * h), 1e-5 * std::abs(q.secant.a / p[i]) + 1e-9) << i;
  }
}

// The information of one decay by finite differences of the exact solution (sample_decay in
// double, central differences), the nuisances profiled out by the Schur complement.
TEST(Design, InformationMatchesAFiniteDifferenceJacobian) {
  const design::Setup s = empty_link();
  const auto c = design::Candidate::parse_decay("10@4");
  const design::TestInformation I = design::information(s, c);
  // Parameters: k, k1, T0, c (scaled by their values), x0, offset, t_rel, drift (scaled as the fit).
  const std::vector<double> base{s.link[0], s.link[1], s.link[2], s.link[3], c.x0, 0.0, s.hold, 0.0};
  const std::vector<double> scale{s.link[0], s.link[1], s.link[2], s.link[3], 0.01, 0.01, 0.1, 1e-3};
  std::vector<double> t;
  for (int i = 0; i <= 800; ++i) t.push_back(i / 200.0);
  auto model = [&](const std::vector<double>& q) {
    std::vector<double> x(t.size());
    sample_decay<double>(s.element, q.data(), s.mass, q[4], q[6], t, [&](size_t i, double xi) { x[i] = xi + q[5] + q[7] * (t[i] - q[6]); });
    return x;
  };
  Eigen::MatrixXd J(static_cast<long>(t.size()), 8);
  for (int j = 0; j < 8; ++j) {
    auto up = base, dn = base;
    const double h = 1e-6 * scale[static_cast<size_t>(j)];
    up[static_cast<size_t>(j)] += h, dn[static_cast<size_t>(j)] -= h;
    const auto a = model(up), b = model(dn);
    for (size_t i = 0; i < t.size(); ++i) J(static_cast<long>(i), j) = (a[i] - b[i]) / (2 * h) * scale[static_cast<size_t>(j)] / s.noise_x;
  }
  const Eigen::MatrixXd M = J.transpose() * J;
  const Eigen::MatrixXd Spp = M.topLeftCorner(4, 4) - M.topRightCorner(4, 4) * M.bottomRightCorner(4, 4).inverse() * M.bottomLeftCorner(4, 4);
  const Eigen::MatrixXd info = I.factor.transpose() * I.factor;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) EXPECT_NEAR(info(a, b), Spp(a, b), 1e-4 * std::sqrt(Spp(a, a) * Spp(b, b))) << a << "," << b;
}

// A bundled record's fit as `uicfit fit` writes it (fits/ is the main job's output, not in the
// repository), read back.
fit::FitResult bundled_fit(const std::filesystem::path& dir, const std::string& name) {
  fit::FitResult R = fit::fit_tests({read_measurement(test::source_dir() / "measurements" / (name + ".csv"))}, {});
  fit::write_fit(R, dir);
  return fit::read_fit(dir / (name + ".json"));
}

// The bundled fits' Wald errors come from their own Jacobians on the measured records; the design
// of the same test (pull-out, length and hold from the fit's nuisances) predicts them.
TEST(Design, PredictsTheBundledFitsOwnErrors) {
  const auto dir = test::scratch_dir("design-bundled-fits");
  for (const char* name : {"lat-empty-decay-01", "lat-empty-decay-small"}) {
    const fit::FitResult R = bundled_fit(dir, name);
    const auto path = dir / (std::string(name) + ".json");
    const design::ExpectedLink L = design::link_from_fit(path);
    design::Setup s;
    s.element = L.element, s.link = L.values, s.link_source = L.source, s.mass = *L.mass, s.noise_x = *L.noise_x;
    s.hold = R.nuisance[0].get("release_time");
    const Measurement m = read_measurement(test::source_dir() / "measurements" / (std::string(name) + ".csv"));
    design::Candidate c;
    c.x0 = R.nuisance[0].get("x0"), c.length = m.t.back() - m.t.front();
    s.rate = 1.0 / (m.t[1] - m.t[0]);
    const design::Design d = design::run_design(s, {c}, {});
    for (size_t k = 0; k < 4; ++k) {
      ASSERT_EQ(d.each[0].std_error[k].has_value(), R.params[k].identifiable) << name << " " << R.params[k].name;
      if (R.params[k].std_error) EXPECT_NEAR(*d.each[0].std_error[k] / *R.params[k].std_error, 1.0, 0.15) << name << " " << R.params[k].name;
    }
  }
}

// The bundled load law (fits/lat-decay-law-free.json: three empty decays at 33 kN and a loaded one
// at 82 kN, all four exponents free) has its errors from its own Jacobian on the measured records;
// the law's plan of the same four tests, each with its own noise, mass, pull-out, length and hold
// from its own fit, predicts them.
TEST(Design, PredictsTheBundledLoadLawsErrors) {
  const auto dir = test::scratch_dir("design-bundled-law");
  const std::vector<std::string> names{"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-03", "lat-loaded-decay-01"};
  std::vector<Measurement> records;
  for (const auto& n : names) records.push_back(read_measurement(test::source_dir() / "measurements" / (n + ".csv")));
  fit::LawOptions lo;
  lo.free_exponents = true;
  fit::LoadLawResult law_fit = fit::fit_load_law(records, lo);
  law_fit.name = "lat-decay-law-free";
  fit::write_load_law(law_fit, dir);
  const auto law_path = dir / "lat-decay-law-free.json";
  const design::ExpectedLink L = design::link_from_fit(law_path);
  design::Setup law;
  law.element = L.element, law.link = L.values, law.link_source = L.source;
  law.law = true, law.link_load = *L.load, law.exponents = *L.exponents, law.free_exponents = true;
  std::vector<design::TestInformation> info;
  for (const auto& name : names) {
    const fit::FitResult R = bundled_fit(dir, name);
    const Measurement m = read_measurement(test::source_dir() / "measurements" / (std::string(name) + ".csv"));
    design::Setup s = law;
    s.noise_x = R.noise_sigma, s.hold = R.nuisance[0].get("release_time"), s.rate = 1.0 / (m.t[1] - m.t[0]);
    design::Candidate c;
    c.x0 = R.nuisance[0].get("x0"), c.length = m.t.back() - m.t.front(), c.load = R.loads[0], c.mass = R.masses[0];
    info.push_back(design::information(s, c));
  }
  const design::Prediction P = design::predict(law, info, {0, 1, 2, 3}, {}, {});
  const fit::LoadLawResult F = fit::read_load_law(law_path);
  EXPECT_NEAR(P.N_ref, F.N_ref, 1e-6 * F.N_ref);
  for (size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(P.values[j], F.params[j].ref, 1e-9 * F.params[j].ref);
    std::printf("%s_ref predicted %.4g, the law fit's %.4g; alpha predicted %.3g, the law fit's %.3g\n", F.params[j].name.c_str(),
                *P.std_error[j], F.params[j].ref_se, *P.std_error[4 + j], F.params[j].exponent_se);
    EXPECT_NEAR(*P.std_error[j] / F.params[j].ref_se, 1.0, 0.15) << F.params[j].name;
    EXPECT_NEAR(*P.std_error[4 + j] / F.params[j].exponent_se, 1.0, 0.15) << "alpha_" << F.params[j].name;
  }
  // One load identifies no exponent.
  const design::Prediction one = design::predict(law, info, {0, 1, 2}, {}, {});
  for (size_t j = 4; j < 8; ++j) EXPECT_FALSE(one.std_error[j].has_value()) << one.names[j];
}

// A fit far from its record (residuals beyond fit::kFarAboveNoise times its noise) planned at its
// noise level is warned of; the user's own noise level silences it.
TEST(Design, WarnsWhenTheFitsNoiseUnderstatesItsModelError) {
  const auto dir = test::scratch_dir("design-mismatched-fit");
  fit::FitResult R = bundled_fit(dir, "lat-empty-decay-01");
  design::Request q;
  q.link = (dir / "lat-empty-decay-01.json").string();
  q.decays = {"48@8"};
  EXPECT_TRUE(design::run_request(q).setup.warnings.empty());
  R.residual_rms = 30 * R.noise_sigma;  // as the BRFD damper's coulomb fit (125 x)
  fit::write_fit(R, dir);
  const auto d = design::run_request(q);
  ASSERT_EQ(d.setup.warnings.size(), 1u);
  EXPECT_NE(d.setup.warnings[0].find("30 times its noise level"), std::string::npos) << d.setup.warnings[0];
  q.noise_mm = 1.0;
  EXPECT_TRUE(design::run_request(q).setup.warnings.empty());
}

TEST(Design, InformationAddsUp) {
  const design::Setup s = empty_link();
  const auto c = design::Candidate::parse_decay("10@8");
  const std::vector<design::TestInformation> info{design::information(s, c)};
  const auto one = design::predict(s, info, {0}, {}, {}), two = design::predict(s, info, {0, 0}, {}, {});
  for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(*two.std_error[k], *one.std_error[k] / std::sqrt(2.0), 1e-9 * *one.std_error[k]);
}

TEST(Design, PullOutsBelowTheSlipDisplacementDoNotSeparateK1AndT0) {
  const design::Setup s = empty_link();  // T0 / k1 = 1.32 mm
  std::vector<design::Candidate> c;
  for (const char* x : {"0.5@8", "1@8", "1.2@8"}) c.push_back(design::Candidate::parse_decay(x));
  const design::Design d = design::run_design(s, c, design::parse_targets("T0=1%,k1=5%", s));
  ASSERT_EQ(d.together.size(), 1u);
  const auto& all = d.together[0];
  EXPECT_FALSE(all.std_error[0] || all.std_error[1] || all.std_error[2]) << "k, k1 and T0 separated by tests that never slip";
  ASSERT_TRUE(all.std_error[3].has_value());  // the damping is seen in any decay
  ASSERT_EQ(all.combinations.size(), 1u);
  EXPECT_EQ(all.combinations[0].name, "k + k1");
  EXPECT_FALSE(d.targets_met);
  EXPECT_NE(d.limit.find("T0 / k1"), std::string::npos) << d.limit;
  for (const auto& I : d.info) EXPECT_FALSE(I.slips);
}

TEST(Design, SearchFindsTheSmallestPlanThatMeetsTheTargets) {
  const design::Setup s = empty_link();
  const std::vector<design::Candidate> c = test::worked_example_candidates();
  const auto targets = design::parse_targets(test::kWorkedExampleTargets, s);
  const design::Design d = design::run_design(s, c, targets);
  ASSERT_TRUE(d.targets_met && d.plan);
  // No single candidate meets them (checked here, not taken from the search), and the plan does.
  for (const auto& p : d.each) EXPECT_FALSE(p.meets);
  EXPECT_EQ(d.plan->tests.size(), 2u);
  for (const auto& t : targets) {
    const size_t k = t.param == "k" ? 0 : t.param == "k1" ? 1 : 2;
    EXPECT_LE(*d.plan->std_error[k], t.standard_error(s.link[k]));
  }
  // Every pair was evaluated: none of less rig time meets the targets.
  for (size_t i = 0; i < c.size(); ++i)
    for (size_t j = i; j < c.size(); ++j) {
      const auto p = design::predict(s, d.info, {i, j}, targets, design::loop_gradients(s));
      if (p.meets) EXPECT_GE(p.rig_time, d.plan->rig_time);
    }
}

TEST(Design, RefusesBadInputByName) {
  const auto e = Element::parse("coulomb");
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& err) {
      return std::string(err.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { design::Candidate::parse_decay("48"); }).find("PULL_OUT_MM@RECORD_S"), std::string::npos);
  EXPECT_NE(message([] { design::Candidate::parse_decay("48@x"); }).find("record length [s]"), std::string::npos);
  EXPECT_NE(message([] { design::Candidate::parse_forced("25@0.5"); }).find("AMPLITUDE_MM@FREQUENCY_HZ@CYCLES"), std::string::npos);
  EXPECT_NE(message([&] { design::parse_targets("T1=1%", empty_link()); }).find("has no parameter 'T1'"), std::string::npos);
  EXPECT_NE(message([&] { design::link_from_values("k=1,k1=2,T0=3", e); }).find("needs c"), std::string::npos);
  design::Setup s = empty_link();
  s.noise_x = 0;
  EXPECT_NE(message([&] { design::run_design(s, {design::Candidate::parse_decay("10@8")}, {}); }).find("--noise"), std::string::npos);
}

TEST(Design, ReadsTheLinkOfAParameterSet) {
  const auto L = design::link_from_set(test::source_dir() / "params" / "hbbills311-h2o.toml", "longitudinal");
  ASSERT_EQ(L.values.size(), 4u);
  EXPECT_NEAR(L.values[0], 968000, 1);  // the loaded set's longitudinal link (issue #49)
  EXPECT_NEAR(L.values[2], 7410, 1);
}

}  // namespace
}  // namespace uicfit
