// fit --element on records made by a simulator written here (fixed time steps with
// explicit stick/slip states: no event location, not the solvers under test): plain links are
// left as coulomb, two-slider and two-level links are recognised, over seeded noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "fit/element_sim.hpp"
#include "fit/fit.hpp"
#include "friction/element.hpp"
#include "test_util.hpp"

namespace uicfit::fit {
namespace {

using test::SimBranch;
using test::simulate;

// x_p (m): a progressive main spring; 0: linear.
Measurement record(const std::vector<SimBranch>& br, unsigned seed, double x_p = 0) {
  const double m = 3391, k = 2.08e5, c = 850, x0 = 0.012, rate = 200, duration = 9, t_rel = 0.5013, noise = 20e-6;
  Measurement M;
  M.name = "sim-" + std::to_string(seed), M.kind = TestKind::decay, M.direction = Direction::lateral, M.mass = m;
  M.sample_rate = rate;
  std::vector<double> tau;
  for (int i = 0; i <= static_cast<int>(duration * rate); ++i) M.t.push_back(i / rate), tau.push_back(i / rate - t_rel);
  // The noise-free decay of a link is the same for every seed: simulated once per link (4.25
  // million steps of 2 us), so that a study of 200 realisations pays for its fits, not 200 runs.
  using Key = std::vector<double>;
  static std::map<Key, std::vector<double>> clean;
  Key key{x_p};
  for (const auto& b : br) key.insert(key.end(), {b.k1, b.T0s, b.T0k});
  auto it = clean.find(key);
  if (it == clean.end()) it = clean.emplace(key, simulate(m, k, c, br, x0, tau, 2e-6, x_p)).first;
  const std::vector<double>& x = it->second;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (double xi : x) M.x.push_back(xi + 0.003 + n(rng));
  return M;
}

// The truth of a link in an element's parameter order (friction/element.hpp): coulomb and
// sliders:N from the branches, two-level from the one branch's two limits.
std::vector<double> truth(const std::vector<SimBranch>& br, const std::string& element, double x_p = 0) {
  const double k = 2.08e5, c = 850;
  if (element == "two-level") return {k, br[0].k1, br[0].T0s, br[0].T0k, c};
  if (element == "progressive") return {k, br[0].k1, br[0].T0k, c, x_p};
  std::vector<double> p{k};
  for (const auto& b : br) p.push_back(b.k1), p.push_back(b.T0k);
  p.push_back(c);
  return p;
}

// Parameters of R within two standard errors of the truth, and how many were compared.
std::pair<int, int> within_two_se(const FitResult& R, const std::vector<double>& t) {
  int in = 0, n = 0;
  for (size_t i = 0; i < R.params.size() && i < t.size(); ++i)
    if (R.params[i].std_error) ++n, in += std::abs(R.params[i].value - t[i]) <= 2 * *R.params[i].std_error;
  return {in, n};
}

// fit --element auto: the chosen element is the result's, its parameters compared with the truth.
std::string chosen(const std::vector<SimBranch>& br, unsigned seed, std::pair<int, int>* near = nullptr, double x_p = 0) {
  FitOptions o;
  o.element = "auto";
  o.threads = 1;
  const FitResult R = fit_tests({record(br, seed, x_p)}, o);
  EXPECT_EQ(R.element, R.element_chosen) << "the result is not the chosen element's";
  EXPECT_EQ(R.params.size(), Element::parse(R.element).size());
  if (near && R.element != "coulomb") {
    const auto [in, n] = within_two_se(R, truth(br, R.element, x_p));
    near->first += in, near->second += n;
  }
  if (br.size() == 1 && br[0].T0s == br[0].T0k) EXPECT_TRUE(R.converged) << R.termination;  // a plain link: coulomb fits it
  if (std::getenv("UICFIT_ELEMENT_DEBUG"))
    for (const auto& c : R.element_candidates)
      std::printf("  seed %u %s: bic %.1f cost %.1f converged %d %s\n", seed, c.element.c_str(), c.bic, c.cost, c.converged, c.termination.c_str());
  return R.element_chosen;
}

// Plain links (k1 1.55e6 N/m, T0 2050 N, as the bundled empty lateral link) are left as coulomb in
// at least 38 of 40 seeds (95 %): the choice does not cry wolf. The sanitizer build walks the same
// paths with 4 seeds (3 of 4).
TEST(ElementFit, PlainLinksStayCoulomb) {
  const int seeds = test::study_size(40, 40, 4);
  int coulomb = 0;
  for (int s = 1; s <= seeds; ++s) coulomb += chosen({{1.55e6, 2050, 2050}}, static_cast<unsigned>(s)) == "coulomb";
  std::printf("plain links: coulomb chosen in %d of %d seeds\n", coulomb, seeds);
  EXPECT_GE(coulomb, seeds - std::max(1, seeds / 20));
}

// Two spring-slider branches (radii 0.65 and 2.6 mm) are recognised as sliders:2 in at least 9
// of 10 seeds; a static peak twice the kinetic limit as two-level in at least 9 of 10 (a peak of
// 25 % is not seen in a free decay: the coulomb fit reaches the noise on it; 60 % is seen in 9 of 10).
TEST(ElementFit, TwoSliderAndTwoLevelLinksAreRecognised) {
  int two_sliders = 0, two_level = 0, progressive = 0;
  std::pair<int, int> near{0, 0};
  const int seeds = test::study_size(10, 10, 2);  // the sanitizer build: 2 seeds of each (1 of 2)
  for (unsigned s = 1; s <= static_cast<unsigned>(seeds); ++s) {
    two_sliders += chosen({{1.0e6, 650, 650}, {5.0e5, 1300, 1300}}, 100 + s, &near) == "sliders:2";
    two_level += chosen({{1.55e6, 4100, 2050}}, 200 + s, &near) == "two-level";
    progressive += chosen({{1.55e6, 2050, 2050}}, 300 + s, &near, 0.015) == "progressive";
  }
  std::printf("two-slider links: sliders:2 chosen in %d of %d seeds; two-level links: two-level in %d; progressive links "
              "(x_p 15 mm): progressive in %d; parameters within 2 SE of the truth: %d of %d\n", two_sliders, seeds, two_level,
              progressive, near.first, near.second);
  EXPECT_GE(two_sliders, seeds - 1);
  EXPECT_GE(two_level, seeds - 1);
  EXPECT_GE(progressive, seeds - 1);
  // Two standard errors hold 95.4 % of a Gaussian estimate: 90 % of the pairs at least (a bias
  // of the chosen element's fit, or standard errors too small by a third, fall below it).
  EXPECT_GE(near.first, 0.9 * near.second);
}

}  // namespace
}  // namespace uicfit::fit

namespace uicfit::fit {
namespace {

using test::SimBranch;

// The Wald intervals of a sliders:2 fit over 200 noise realisations of one two-slider link: each
// parameter's 95 % interval covers the truth in 181 to 199 of them (2.9 binomial standard
// deviations about 190, as the coulomb coverage test).
TEST(ElementFit, TwoSliderIntervalsCoverTheTruth) {
  const std::vector<SimBranch> br{{1.0e6, 650, 650}, {5.0e5, 1300, 1300}};
  const std::vector<double> t = truth(br, "sliders:2");
  FitOptions o;
  o.element = "sliders:2";
  const int runs = test::study_size(200, 200, 20);
  std::vector<int> cover(t.size(), 0);
  int fitted = 0;
  for (int i = 0; i < runs; ++i) {
    const FitResult R = fit_tests({record(br, 9000 + static_cast<unsigned>(i))}, o);
    ASSERT_EQ(R.element, "sliders:2");
    fitted += R.converged;
    if (std::getenv("UICFIT_ELEMENT_DEBUG"))
      for (size_t j = 0; j < t.size(); ++j)
        std::printf("  run %d %s: %.6g +- %.3g (truth %.6g)\n", i, R.params[j].name.c_str(), R.params[j].value, R.params[j].std_error.value_or(NAN), t[j]);
    for (size_t j = 0; j < t.size(); ++j) cover[j] += R.params[j].ci95 && (*R.params[j].ci95)[0] <= t[j] && t[j] <= (*R.params[j].ci95)[1];
  }
  std::printf("sliders:2, 95 %% Wald intervals covering the truth in %d realisations (%d converged):", runs, fitted);
  for (size_t j = 0; j < t.size(); ++j) std::printf(" %s %d", std::string(Element::parse("sliders:2").specs()[j].name).c_str(), cover[j]);
  std::printf("\n");
  const test::Band band = test::binomial_band(runs);
  EXPECT_EQ(fitted, runs);
  for (size_t j = 0; j < t.size(); ++j) {
    EXPECT_GE(cover[j], band.lo) << "parameter " << j << ": intervals too narrow";
    EXPECT_LE(cover[j], band.hi) << "parameter " << j << ": intervals too wide";
  }
}

}  // namespace
}  // namespace uicfit::fit

namespace uicfit::fit {
namespace {

// A forced test (25 mm, 0.25 Hz sine at 100 Hz, 12 s) of a link from the independent simulator,
// with 30 N of force noise.
Measurement forced_record(const std::vector<SimBranch>& br, unsigned seed, double x_p = 0) {
  const double k = 2.08e5, c = 850, A = 0.025, f = 0.25, rate = 100;
  Measurement M;
  M.name = "forced-" + std::to_string(seed), M.kind = TestKind::forced, M.direction = Direction::lateral, M.mass = 3391;
  M.sample_rate = rate;
  std::vector<double> v;
  for (int i = 0; i <= 12 * 100; ++i) {
    const double t = i / rate, w = 2 * std::numbers::pi * f;
    M.t.push_back(t), M.x.push_back(A * std::sin(w * t)), v.push_back(A * w * std::cos(w * t));
  }
  const auto F = test::simulate_forced(k, c, br, M.x, v, 0.0, x_p);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 30.0);
  for (double Fi : F) M.force.push_back(Fi + 150 + n(rng));
  return M;
}

// Forced tests in the choice: plain links stay coulomb in at least 38 of 40 seeds; two-slider,
// two-level and progressive links are recognised in at least 9 of 10 each.
TEST(ElementFit, ForcedTestsChooseTheirElement) {
  auto pick = [](const Measurement& M) {
    FitOptions o;
    o.element = "auto";
    o.threads = 1;
    const FitResult R = fit_tests({M}, o);
    EXPECT_EQ(R.element, R.element_chosen);
    return R.element;
  };
  int plain = 0, two_sliders = 0, two_level = 0, progressive = 0;
  for (unsigned s = 1; s <= 40; ++s) plain += pick(forced_record({{1.55e6, 2050, 2050}}, 400 + s)) == "coulomb";
  for (unsigned s = 1; s <= 10; ++s) {
    two_sliders += pick(forced_record({{1.0e6, 650, 650}, {5.0e5, 1300, 1300}}, 500 + s)) == "sliders:2";
    two_level += pick(forced_record({{1.55e6, 4100, 2050}}, 600 + s)) == "two-level";
    progressive += pick(forced_record({{1.55e6, 2050, 2050}}, 700 + s, 0.03)) == "progressive";
  }
  std::printf("forced tests: plain links coulomb in %d of 40; sliders:2 %d, two-level %d, progressive %d of 10\n", plain, two_sliders,
              two_level, progressive);
  EXPECT_GE(plain, 38);
  EXPECT_GE(two_sliders, 9);
  EXPECT_GE(two_level, 9);
  EXPECT_GE(progressive, 9);
}

// Profile-likelihood intervals of a named element (--element NAME --intervals profile) over 40
// noise realisations in the main job (20 in the test suite, test::study_size) each of a
// progressive link (x_p = 15 mm) and a two-level link (static peak twice the kinetic limit): each
// parameter's interval covers the truth at least 2.9 binomial standard deviations below 95 % (34
// of 40, 16 of 20); where the likelihood is close to quadratic the profile ends lie within a tenth
// of the Wald width of Wald's in all but two (the asymptotic agreement of the two, a second
// method): every two-level parameter but the static peak, and progressive's k1 and c (its k and
// T0 share the progression's curvature through their correlation with x_p, whose profile is far
// from Wald's, the reason to profile).
TEST(ElementFit, ProfileIntervalsCoverTheTruth) {
  struct Kind {
    std::string element;
    std::vector<SimBranch> br;
    double x_p;
    std::vector<std::string> quadratic;
  };
  for (const Kind& K : {Kind{"progressive", {{1.55e6, 2050, 2050}}, 0.015, {"k1", "c"}},
                        Kind{"two-level", {{1.55e6, 4100, 2050}}, 0.0, {"k", "k1", "T0k", "c"}}}) {
    const std::vector<double> t = truth(K.br, K.element, K.x_p);
    FitOptions o;
    o.element = K.element;
    o.profile = true;
    const int runs = test::study_size(40, 20, 6);
    std::vector<int> cover(t.size(), 0), near_wald(t.size(), 0);
    const auto specs = Element::parse(K.element).specs();
    for (int i = 0; i < runs; ++i) {
      const FitResult R = fit_tests({record(K.br, 12000 + static_cast<unsigned>(i), K.x_p)}, o);
      ASSERT_EQ(R.element, K.element);
      ASSERT_TRUE(R.converged) << K.element << " run " << i << ": " << R.termination;
      for (size_t j = 0; j < t.size(); ++j) {
        const ParamEstimate& p = R.params[j];
        ASSERT_TRUE(p.profiled) << p.name;
        cover[j] += (!p.profile_lo || *p.profile_lo <= t[j]) && (!p.profile_hi || t[j] <= *p.profile_hi);
        if (p.ci95 && p.profile_lo && p.profile_hi) {
          const double w = (*p.ci95)[1] - (*p.ci95)[0];
          near_wald[j] += std::abs(*p.profile_lo - (*p.ci95)[0]) < 0.1 * w && std::abs(*p.profile_hi - (*p.ci95)[1]) < 0.1 * w;
        }
      }
    }
    std::printf("%s, 95 %% profile intervals covering the truth in %d realisations:", K.element.c_str(), runs);
    for (size_t j = 0; j < t.size(); ++j) std::printf(" %s %d (Wald-like %d)", std::string(specs[j].name).c_str(), cover[j], near_wald[j]);
    std::printf("\n");
    for (size_t j = 0; j < t.size(); ++j) {
      EXPECT_GE(cover[j], test::binomial_band(runs).lo) << K.element << " " << specs[j].name << ": profile intervals too narrow";
      if (std::find(K.quadratic.begin(), K.quadratic.end(), std::string(specs[j].name)) != K.quadratic.end())
        EXPECT_GE(near_wald[j], runs - 2) << K.element << " " << specs[j].name << ": the profile strays from Wald where the likelihood is quadratic";
    }
  }
}

}  // namespace
}  // namespace uicfit::fit

namespace uicfit::fit {
namespace {

// A rounded link (issue 45): the main spring and damper of record()'s link and `n` spring-slider
// branches of equal stiffness, their slip displacements at the midpoints of n equal parts of
// 0.2 to 2.4 mm, summing to T0 = 2050 N, so that the stick stiffness fades gradually as the
// branches break away one after another (Masing's rule; Jönsson's exponential loops have this
// shape). In the limit of many branches it is the iwan element with k1 = 2050 N / 1.3 mm and
// spread 1.1 / 1.3.
constexpr double kRoundR1 = 0.2e-3, kRoundR2 = 2.4e-3, kRoundT0 = 2050.0;
std::vector<SimBranch> rounded_link(int n = 96) {
  std::vector<SimBranch> br;
  const double k1 = kRoundT0 / (0.5 * (kRoundR1 + kRoundR2)) / n;
  for (int i = 0; i < n; ++i) {
    const double r = kRoundR1 + (kRoundR2 - kRoundR1) * (i + 0.5) / n;
    br.push_back({k1, k1 * r, k1 * r});
  }
  return br;
}

// The rounded link's own loop quantities at amplitude A (Masing's closed form over its branches):
// E = sum 4 T0_i (A - r_i) over the branches that slip, K_s = k + sum min(k1_i A, T0_i) / A.
struct TrueLoop {
  double energy, secant;
};
TrueLoop true_loop(const std::vector<SimBranch>& br, double A) {
  TrueLoop L{0, 2.08e5};
  for (const auto& b : br) {
    const double r = b.T0k / b.k1;
    if (A > r) L.energy += 4 * b.T0k * (A - r);
    L.secant += std::min(b.k1 * A, b.T0k) / A;
  }
  return L;
}

// How often the reported 95 % intervals (Newey-West where the residuals show mismatch) and the
// white-noise Wald ones of a fit with the nearest simpler element (sliders:2) cover the rounded
// link's truth: k, the summed slider limit (the breakout force) and the loop quantities at the
// amplitudes the records reach. Counts printed for docs/validation.md.
struct Coverage {
  std::map<std::string, int> reported, wald;
  std::map<std::string, double> bias, se_sum;  // sums of (value - truth) / truth and se / truth
  int runs = 0, mismatch = 0, converged = 0;
  void count(const std::string& what, double value, double truth, const std::optional<double>& se, const std::optional<double>& wald_se) {
    bias[what] += (value - truth) / truth;
    if (se) se_sum[what] += *se / truth;
    if (se) reported[what] += std::abs(value - truth) <= 1.959964 * *se;
    if (wald_se) wald[what] += std::abs(value - truth) <= 1.959964 * *wald_se;
  }
};
void cover(Coverage& C, const FitResult& R, const std::vector<SimBranch>& br, double reach) {
  ++C.runs, C.mismatch += R.model_mismatch, C.converged += R.converged;
  C.count("k", R.params[0].value, 2.08e5, R.params[0].std_error, R.params[0].wald_se);
  // The Wald errors of a loop quantity: the reported ones scaled by the fit's error ratio on the
  // breakout force is no second method, so only the reported intervals of loop quantities count.
  for (const auto& q : R.loops) {
    if (q.amplitude > reach) continue;  // beyond the records the loop is extrapolated
    const double truth = q.name == "breakout force" ? 2050.0 : q.name == "energy per cycle" ? true_loop(br, q.amplitude).energy
                                                                                                : true_loop(br, q.amplitude).secant;
    const std::string what = q.name + (q.amplitude > 0 ? " " + std::to_string(static_cast<int>(std::lround(q.amplitude * 1e3))) + " mm" : "");
    C.count(what, q.value, truth, q.std_error, std::nullopt);
  }
}
void print(const char* kind, const char* element, const Coverage& C) {
  std::printf("rounded link, %s, %s, %d realisations (%d converged, %d with model mismatch): reported 95 %% intervals covering the truth:",
              kind, element, C.runs, C.converged, C.mismatch);
  for (const auto& [w, n] : C.reported)
    std::printf(" %s %d (mean error %+.2f %%, mean se %.2f %%);", w.c_str(), n, 100 * C.bias.at(w) / C.runs, 100 * C.se_sum.at(w) / C.runs);
  std::printf(" white-noise Wald:");
  for (const auto& [w, n] : C.wald) std::printf(" %s %d;", w.c_str(), n);
  std::printf("\n");
}

FitOptions one_thread(const char* element) {
  FitOptions o;
  o.element = element;
  o.threads = 1;
  return o;
}

TEST(RoundedLink, TheNearestSimplerElementsIntervals) {
  const auto br = rounded_link();
  const int runs = test::study_size(200, 20, 6);
  const FitOptions o = one_thread("sliders:2");
  Coverage decay, forced;
  for (int i = 0; i < runs; ++i) {
    cover(decay, fit_tests({record(br, 20000 + static_cast<unsigned>(i))}, o), br, 0.012);
    cover(forced, fit_tests({forced_record(br, 30000 + static_cast<unsigned>(i))}, o), br, 0.025);
  }
  print("decay", "sliders:2", decay);
  print("forced", "sliders:2", forced);
  // The decays' mismatch is seen in every record, and there the reported (Newey-West) interval of
  // k covers the truth; the simpler element's loop at 1 and 5 mm, biased by -39 % and +7 % against
  // errors of 3 and 2 %, in none: no error of an element that is not the link's loop covers its
  // bias (docs/validation.md), which is why iwan is in the family (the next test).
  EXPECT_GE(decay.mismatch, runs * 9 / 10);
  EXPECT_GE(decay.reported["k"], test::binomial_band(runs).lo);
  EXPECT_LE(decay.reported["energy per cycle 1 mm"], runs / 10);
}

// The same rounded links fitted with the distributed-slider element (iwan), which they are in the
// limit of many branches: every interval, of the parameters and of the loop quantities, covers
// the truth as a 95 % interval does, and `--element auto` chooses iwan and reaches the noise.
TEST(RoundedLink, TheDistributedSliderElementIsItsLoop) {
  const auto br = rounded_link();
  const int runs = test::study_size(200, 20, 6);
  const FitOptions o = one_thread("iwan");
  Coverage decay, forced;
  const double spread = (kRoundR2 - kRoundR1) / (kRoundR2 + kRoundR1), k1 = kRoundT0 / (0.5 * (kRoundR1 + kRoundR2));
  std::map<std::string, int> params_decay, params_forced;
  auto params = [&](std::map<std::string, int>& c, const FitResult& R) {
    const double truth[] = {2.08e5, k1, kRoundT0, 850.0, spread};
    for (size_t j = 0; j < 5; ++j) c[R.params[j].name] += R.params[j].ci95 && (*R.params[j].ci95)[0] <= truth[j] && truth[j] <= (*R.params[j].ci95)[1];
  };
  for (int i = 0; i < runs; ++i) {
    const FitResult D = fit_tests({record(br, 40000 + static_cast<unsigned>(i))}, o), F = fit_tests({forced_record(br, 50000 + static_cast<unsigned>(i))}, o);
    cover(decay, D, br, 0.012), cover(forced, F, br, 0.025), params(params_decay, D), params(params_forced, F);
  }
  print("decay", "iwan", decay);
  print("forced", "iwan", forced);
  for (auto* c : {&params_decay, &params_forced}) {
    std::printf("iwan parameters covered:");
    for (const auto& [n, k] : *c) std::printf(" %s %d", n.c_str(), k);
    std::printf("\n");
  }
  const test::Band band = test::binomial_band(runs);
  for (const auto* C : {&decay, &forced}) {
    EXPECT_EQ(C->converged, runs);
    for (const auto& [what, n] : C->reported) EXPECT_GE(n, band.lo) << what;
  }
  for (const auto* c : {&params_decay, &params_forced})
    for (const auto& [n, k] : *c) EXPECT_GE(k, band.lo) << n;
  // auto on a few of them: iwan chosen, the residuals the noise.
  const FitOptions a = one_thread("auto");
  int chosen = 0, at_noise = 0;
  const int seeds = test::study_size(20, 4, 2);
  for (int i = 0; i < seeds; ++i)
    for (const Measurement& M : {record(br, 60000 + static_cast<unsigned>(i)), forced_record(br, 61000 + static_cast<unsigned>(i))}) {
      const FitResult R = fit_tests({M}, a);
      chosen += R.element == "iwan";
      at_noise += R.residual_rms / R.noise_sigma <= 1.1 && std::abs(R.diagnostics[0].runs_z) <= 3;
      if (std::getenv("UICFIT_ELEMENT_DEBUG")) std::printf("  auto %s: %s rms/noise %.3f runs z %.2f\n", M.name.c_str(), R.element.c_str(), R.residual_rms / R.noise_sigma, R.diagnostics[0].runs_z);
    }
  std::printf("rounded links, --element auto: iwan chosen in %d of %d records (decays and forced tests), residuals at the noise in %d\n", chosen,
              2 * seeds, at_noise);
  EXPECT_GE(chosen, 2 * seeds * 9 / 10);
  EXPECT_GE(at_noise, 2 * seeds * 9 / 10);
}

}  // namespace
}  // namespace uicfit::fit
