// The result of a fit with another element than coulomb (fit --element): what it writes and reads
// back, the fitted series the loops and pages draw, and the plain fit's hint. Records from the
// independent simulator of element_sim.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.hpp"
#include "fit/element_sim.hpp"
#include "fit/fit.hpp"
#include "fit/model_eval.hpp"
#include "fit/result_json.hpp"
#include "fit/result_read.hpp"
#include "friction/element.hpp"
#include "test_util.hpp"

namespace uicfit::fit {
namespace {

Measurement record(const std::vector<test::SimBranch>& br, unsigned seed) {
  const double m = 3391, k = 2.08e5, c = 850, x0 = 0.012, rate = 200, t_rel = 0.5013;
  Measurement M;
  M.name = "sim", M.kind = TestKind::decay, M.direction = Direction::lateral, M.mass = m, M.sample_rate = rate;
  std::vector<double> tau;
  for (int i = 0; i <= 9 * 200; ++i) M.t.push_back(i / rate), tau.push_back(i / rate - t_rel);
  const auto x = test::simulate(m, k, c, br, x0, tau, 2e-6);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 20e-6);
  for (double xi : x) M.x.push_back(xi + 0.003 + n(rng));
  return M;
}

// Written and read back: the element, its parameters in its order, every candidate with its
// parameters in its element's order and its own nuisances.
TEST(ElementResult, ItsJsonReadsBackAsWritten) {
  const auto dir = test::scratch_dir("element-json");
  FitOptions o;
  o.element = "auto";
  FitResult R = fit_tests({record({{1.0e6, 650, 650}, {5.0e5, 1300, 1300}}, 3)}, o);
  ASSERT_EQ(R.element, "sliders:2");
  write_fit(R, dir);
  const FitResult B = read_fit(dir / "sim.json");
  EXPECT_EQ(B.element, "sliders:2");
  ASSERT_EQ(B.params.size(), R.params.size());
  for (size_t i = 0; i < R.params.size(); ++i) {
    EXPECT_EQ(B.params[i].name, R.params[i].name);
    EXPECT_EQ(B.params[i].value, R.params[i].value);
  }
  ASSERT_EQ(B.element_candidates.size(), R.element_candidates.size());
  for (size_t c = 0; c < R.element_candidates.size(); ++c) {
    EXPECT_EQ(B.element_candidates[c].params, R.element_candidates[c].params) << R.element_candidates[c].element;
    ASSERT_EQ(B.element_candidates[c].nuisance.size(), 1u);
    EXPECT_EQ(B.element_candidates[c].nuisance[0].get("x0"), R.element_candidates[c].nuisance[0].get("x0"));
  }
  EXPECT_EQ(B.element_chosen, "sliders:2");
  std::filesystem::remove_all(dir);
}

// The series the loops draw is the element's own motion: the fitted parameters run through the
// independent simulator give the same displacement (to 0.1 um, the noise is 20 um), and its force
// obeys Newton's law, k x + f + c v = -m a (central second differences of the fitted motion away
// from the events, to 1 % of the peak force).
TEST(ElementResult, TheFittedSeriesIsTheElementsMotion) {
  for (const std::string el : {"coulomb", "sliders:2", "two-level"}) {
    FitOptions o;
    o.element = el;
    const Measurement M = el == "two-level" ? record({{1.55e6, 4100, 2050}}, 4)
                          : el == "coulomb" ? record({{1.55e6, 2050, 2050}}, 4)
                                            : record({{1.0e6, 650, 650}, {5.0e5, 1300, 1300}}, 4);
    const FitResult R = fit_tests({M}, o);
    ASSERT_TRUE(R.converged) << el << ": " << R.termination;
    ASSERT_EQ(R.element, el);
    const FitSeries s = evaluate_fit(R, 0, M);
    std::vector<double> p;
    for (const auto& q : R.params) p.push_back(q.value);
    std::vector<test::SimBranch> br;
    if (el == "two-level") br = {{p[1], p[2], p[3]}};
    else
      for (size_t b = 1; b + 1 < p.size(); b += 2) br.push_back({p[b], p[b + 1], p[b + 1]});
    std::vector<double> tau;
    for (double t : M.t) tau.push_back(t - s.release_time);
    const auto x = test::simulate(M.mass, p[0], p.back(), br, R.nuisance[0].get("x0"), tau, 1e-6);
    double dx = 0;
    for (size_t i = 0; i < x.size(); ++i) dx = std::max(dx, std::abs(x[i] - s.x_elem_fit[i]));
    EXPECT_LT(dx, 1e-7) << el << ": the fitted series is not the element's motion";
    double worst = 0, peak = 0;
    const double h = 1.0 / M.sample_rate;
    for (size_t i = s.release_index + 1; i + 1 < s.t.size(); ++i) {
      peak = std::max(peak, std::abs(s.F_fit[i]));
      if (s.phase_fit[i - 1] != s.phase_fit[i] || s.phase_fit[i] != s.phase_fit[i + 1]) continue;  // an event in the stencil
      const double a = (s.x_elem_fit[i + 1] - 2 * s.x_elem_fit[i] + s.x_elem_fit[i - 1]) / (h * h);
      worst = std::max(worst, std::abs(s.F_fit[i] + M.mass * a));
    }
    EXPECT_LT(worst, 0.01 * peak) << el << ": the force is not -m a of the motion";
  }
}

// The predictive bands' parameter draws of a richer element (model_eval.hpp, ParameterDraws):
// every draw keeps the element's order; over 4000 draws the sample mean and standard deviation
// of each parameter are the fit's estimate and standard error (to 4 standard errors of the
// mean, and 10 % of the deviation), and the drawn trajectory at the estimate's draw is the
// fitted series' (the element's own decay).
TEST(ElementResult, ParameterDrawsFollowTheFitsCovariance) {
  for (const std::string el : {"sliders:2", "two-level"}) {
    FitOptions o;
    o.element = el;
    const Measurement M = el == "two-level" ? record({{1.55e6, 4100, 2050}}, 5) : record({{1.0e6, 650, 650}, {5.0e5, 1300, 1300}}, 5);
    const FitResult R = fit_tests({M}, o);
    ASSERT_TRUE(R.converged) << el << ": " << R.termination;
    const ParameterDraws draws(R);
    ASSERT_FALSE(draws.empty()) << el;
    const Element e = Element::parse(el);
    const size_t n = R.params.size(), N = 4000;
    std::vector<double> sum(n, 0.0), sum2(n, 0.0);
    std::mt19937_64 rng(17);
    for (size_t d = 0; d < N; ++d) {
      const std::vector<double> v = draws(rng);
      ASSERT_EQ(v.size(), n);
      EXPECT_NO_THROW(e.check(v)) << el;
      for (size_t j = 0; j < n; ++j) sum[j] += v[j], sum2[j] += v[j] * v[j];
    }
    for (size_t j = 0; j < n; ++j) {
      const ParamEstimate& p = R.params[j];
      ASSERT_TRUE(p.std_error) << el << " " << p.name;
      const double mean = sum[j] / N, sd = std::sqrt(std::max(0.0, sum2[j] / N - mean * mean));
      EXPECT_NEAR(mean, p.value, 4 * *p.std_error / std::sqrt(double(N))) << el << " " << p.name;
      EXPECT_NEAR(sd, *p.std_error, 0.1 * *p.std_error) << el << " " << p.name;
    }
    // The trajectory of the estimate itself is the fitted series.
    std::vector<double> at;
    for (const auto& q : R.params) at.push_back(q.value);
    const auto x = decay_trajectory(R, 0, at, M.mass, M.t);
    const FitSeries s = evaluate_fit(R, 0, M);
    ASSERT_TRUE(static_cast<bool>(s.draw_trajectory)) << el;
    double dx = 0;
    for (size_t i = 0; i < x.size(); ++i) dx = std::max(dx, std::abs(x[i] - s.x_fit[i]));
    EXPECT_LT(dx, 1e-12) << el;
  }
}

// --fix, --bound and --start by an element's parameter names: a two-level fit with c held at the
// truth holds it exactly (no standard error, "fixed by the user"), its other estimates stay within
// 3 standard errors of the free fit's, and its cost is at least the free fit's (a constraint
// cannot fit better); a bound that excludes the free optimum is active at the optimum; names of
// another element, and any of them with auto, are refused naming the option.
// (A bound that cuts the static peak T0s itself is not tested: there the trust region crawls along
// the kinked cost and stops at its iteration limit, reported as not converged.)
TEST(ElementResult, FixBoundAndStartActOnTheElementsParameters) {
  const Measurement M = record({{1.55e6, 4100, 2050}}, 6);
  FitOptions o;
  o.element = "two-level";
  const FitResult free = fit_tests({M}, o);
  ASSERT_TRUE(free.converged) << free.termination;
  FitOptions f = o;
  f.fix["c"] = 850.0;
  f.start["T0s"] = 3000.0;
  const FitResult held = fit_tests({M}, f);
  ASSERT_TRUE(held.converged) << held.termination;
  ASSERT_EQ(held.params.size(), 5u);
  EXPECT_EQ(held.params[4].value, 850.0);
  EXPECT_TRUE(held.params[4].fixed);
  EXPECT_FALSE(held.params[4].std_error);
  for (size_t i = 0; i < 4; ++i)
    EXPECT_NEAR(held.params[i].value, free.params[i].value, 3 * *free.params[i].std_error) << held.params[i].name;
  auto cost = [](const FitResult& R) {
    for (const auto& c : R.element_candidates)
      if (c.element == "two-level") return c.cost;
    return -1.0;
  };
  EXPECT_GE(cost(held), cost(free) * (1 - 1e-9));
  // A bound around the free optimum changes nothing; one on c below its free estimate is active.
  FitOptions wide = o;
  wide.bounds["T0s"] = Bound{3000.0, 6000.0};
  const FitResult inside = fit_tests({M}, wide);
  ASSERT_TRUE(inside.converged) << inside.termination;
  for (size_t i = 0; i < 5; ++i) EXPECT_NEAR(inside.params[i].value, free.params[i].value, 0.05 * *free.params[i].std_error) << free.params[i].name;
  FitOptions b = o;
  const double cap = free.params[4].value - 5 * *free.params[4].std_error;
  b.bounds["c"] = Bound{std::nullopt, cap};
  const FitResult bounded = fit_tests({M}, b);
  ASSERT_TRUE(bounded.converged) << bounded.termination;
  EXPECT_NEAR(bounded.params[4].value, cap, 1e-6 * cap);
  EXPECT_GE(bounded.params[2].value, bounded.params[3].value);  // T0s >= T0k kept
  // Names that are not the element's, and auto with any of them.
  FitOptions wrong = o;
  wrong.fix["x_p"] = 0.1;
  EXPECT_THROW(fit_tests({M}, wrong), Error);
  FitOptions au;
  au.element = "auto";
  au.fix["c"] = 850.0;
  try {
    fit_tests({M}, au);
    ADD_FAILURE() << "auto took --fix";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("name the element"), std::string::npos) << e.what();
  }
}

// A plain coulomb fit of a record with a static peak twice the kinetic limit leaves systematic
// residuals; it asks the family and names --element auto. A plain record gets no such line.
TEST(ElementResult, APlainFitOfARicherLinkNamesElementAuto) {
  auto hint = [](const FitResult& R) {
    for (const auto& w : R.warnings)
      if (w.find("--element auto") != std::string::npos) return true;
    return false;
  };
  const FitResult rich = fit_tests({record({{1.55e6, 4100, 2050}}, 8)}, {});
  EXPECT_EQ(rich.element, "coulomb");
  EXPECT_TRUE(rich.model_mismatch);
  EXPECT_TRUE(hint(rich)) << "no hint on a record the two-level element explains";
  EXPECT_EQ(rich.element_chosen, "two-level");
  const FitResult plain = fit_tests({record({{1.55e6, 2050, 2050}}, 8)}, {});
  EXPECT_FALSE(hint(plain));
}

}  // namespace
}  // namespace uicfit::fit
