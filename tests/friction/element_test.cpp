// The element family's declarations and their decay solutions: each richer element reduces to
// coulomb where it nests it, the declarations parse and refuse as stated.
#include <gtest/gtest.h>
#include <ceres/jet.h>

#include <cmath>
#include <vector>

#include "common/error.hpp"
#include "friction/element.hpp"

namespace uicfit {
namespace {

std::vector<double> decay(const Element& e, const std::vector<double>& p, const std::vector<double>& tau) {
  std::vector<double> x(tau.size());
  sample_decay<double>(e, p.data(), 3391.0, 0.012, 0.0, tau, [&](size_t i, double xi) { x[i] = xi; });
  return x;
}

TEST(Element, NamesParseAndDeclareTheirParameters) {
  for (const char* n : {"coulomb", "sliders:2", "sliders:4", "two-level", "progressive", "iwan", "clearance"}) EXPECT_EQ(Element::parse(n).name(), n);
  EXPECT_EQ(Element::parse("coulomb").size(), 4u);
  EXPECT_EQ(Element::parse("sliders:3").size(), 8u);  // k, 3 x (k1, T0), c
  EXPECT_EQ(Element::parse("two-level").size(), 5u);
  const auto s = Element::parse("sliders:2").specs();
  EXPECT_EQ(s[3].name, "k1_2");
  EXPECT_EQ(s[4].unit, "N");
  EXPECT_EQ(s.back().name, "c");
  for (const char* bad : {"sliders:1", "sliders:5", "sliders:x", "iwan:2", ""}) EXPECT_THROW(Element::parse(bad), Error) << bad;
  EXPECT_FALSE(Element::parse("coulomb").nests_coulomb());
  EXPECT_TRUE(Element::parse("sliders:2").nests_coulomb());
}

TEST(Element, ConstraintsMakeTheLabelsIdentifiable) {
  const Element s2 = Element::parse("sliders:2"), tl = Element::parse("two-level");
  EXPECT_NO_THROW(s2.check(std::vector<double>{2e5, 1.2e6, 700, 6e5, 1300, 400}));
  try {  // branch 2 breaks away first: the labels are swapped
    s2.check(std::vector<double>{2e5, 6e5, 1300, 1.2e6, 700, 400});
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("T0_2 / k1_2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(tl.check(std::vector<double>{2e5, 2e6, 2900, 3000, 0}), Error);  // T0s < T0k
  EXPECT_THROW(s2.check(std::vector<double>{2e5, 1.2e6, 700, 6e5, 1300}), Error);  // one short
  EXPECT_THROW(s2.check(std::vector<double>{-2e5, 1.2e6, 700, 6e5, 1300, 400}), Error);
}

// Where a richer element nests coulomb its decay is coulomb's: two-level with T0s = T0k exactly,
// sliders:2 in the limit of a second branch of vanishing stiffness, progressive in the limit of
// an infinite progression length.
TEST(Element, RicherElementsReduceToCoulombWhereTheyNestIt) {
  std::vector<double> tau;
  for (double t = -0.1; t < 3.0; t += 0.01) tau.push_back(t);
  const std::vector<double> coul = decay(Element::parse("coulomb"), {2e5, 2e6, 1200, 300}, tau);
  const std::vector<double> two = decay(Element::parse("two-level"), {2e5, 2e6, 1200, 1200, 300}, tau);
  // A second branch of vanishing stiffness (k1_2 = 1e-3 N/m) changes nothing measurable.
  const std::vector<double> sl = decay(Element::parse("sliders:2"), {2e5, 2e6, 1200, 1e-3, 1e6, 300}, tau);
  for (size_t i = 0; i < tau.size(); ++i) {
    EXPECT_NEAR(two[i], coul[i], 1e-14) << tau[i];
    EXPECT_NEAR(sl[i], coul[i], 1e-8) << tau[i];
  }
  // A static peak changes the decay (it is not a relabelling of the same motion).
  const std::vector<double> peak = decay(Element::parse("two-level"), {2e5, 2e6, 1500, 1200, 300}, tau);
  double most = 0;
  for (size_t i = 0; i < tau.size(); ++i) most = std::max(most, std::abs(peak[i] - coul[i]));
  EXPECT_GT(most, 1e-4);
  // Progressive with a progression length far beyond the motion: coulomb's, to its integration error.
  const std::vector<double> prog = decay(Element::parse("progressive"), {2e5, 2e6, 1200, 300, 1e4}, tau);
  for (size_t i = 0; i < tau.size(); ++i) EXPECT_NEAR(prog[i], coul[i], 2e-8) << tau[i];
}

// Jets flow through every written element's solution (the fitter's derivatives).
TEST(Element, JetsFlowThroughTheSolutions) {
  using J = ceres::Jet<double, 1>;
  const std::vector<double> tau{0.3, 0.9};
  for (const auto& [name, p] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"coulomb", {2e5, 2e6, 1200, 300}}, {"two-level", {2e5, 2e6, 1500, 1200, 300}}, {"sliders:2", {2e5, 1.2e6, 700, 6e5, 1300, 400}},
           {"progressive", {2e5, 2e6, 1200, 300, 0.015}}}) {
    const Element e = Element::parse(name);
    std::vector<J> pj(p.size());
    for (size_t i = 0; i < p.size(); ++i) pj[i] = J(p[i]);
    pj[0].v[0] = 1.0;  // d/dk
    std::vector<J> x(tau.size());
    sample_decay<J>(e, pj.data(), J(3391.0), J(0.012), J(0.0), tau, [&](size_t i, const J& xi) { x[i] = xi; });
    auto up = p, dn = p;
    up[0] *= 1 + 1e-6, dn[0] *= 1 - 1e-6;
    const auto xu = decay(e, up, tau), xd = decay(e, dn, tau);
    for (size_t i = 0; i < tau.size(); ++i) {
      const double fd = (xu[i] - xd[i]) / (2e-6 * p[0]);
      EXPECT_NEAR(x[i].v[0], fd, 1e-4 * std::abs(fd) + 1e-15) << name << " at " << tau[i];
    }
  }
}

}  // namespace
}  // namespace uicfit
