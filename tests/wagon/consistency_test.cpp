// A parameter set held to its own laws (issue 49): every bundled wagon set obeys its pendulum and
// Coulomb laws in both directions; the loaded set with the empty wagon's longitudinal link (the
// bundled sets before issue 49) is caught; the damping ratios and the box load against hand
// calculations; the principal-moment triangle inequality; and the check's exit status and text.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "cli_util.hpp"
#include "common/format.hpp"
#include "io/param_file.hpp"
#include "test_util.hpp"
#include "wagon/consistency.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

wagon::Parameters bundled(const std::string& set) { return wagon::Parameters::read(test::source_dir() / "params" / ("hbbills311-" + set + ".toml")); }

const wagon::Finding& finding(const wagon::ConsistencyReport& R, const std::string& prefix) {
  for (const auto& f : R.findings)
    if (f.check.rfind(prefix, 0) == 0) return f;
  throw std::runtime_error("no finding " + prefix);
}

TEST(Consistency, EveryBundledWagonSetObeysItsOwnLaws) {
  for (const std::string set : {"empty", "h2o", "au", "packed"}) {
    const auto R = wagon::check_consistency(bundled(set));
    for (const auto& l : wagon::warning_lines(R)) ADD_FAILURE() << set << ": " << l;
    // Both directions' laws were checked (not skipped).
    for (const char* k : {"suspension.lateral.k ", "suspension.lateral.T0 ", "suspension.longitudinal.k ", "suspension.longitudinal.T0 "})
      EXPECT_NO_THROW(finding(R, k)) << set << " " << k;
  }
}

// The loaded sets as they were: the lateral link at the loaded law, the longitudinal at the empty
// wagon's 400 kN/m and 3000 N. The static box load is a quarter of body and freight times g (the
// equilibrium's invariant), so the laws give N / 0.085 m and 0.09 N by hand.
TEST(Consistency, TheLoadedSetWithTheEmptyLongitudinalLinkContradictsItself) {
  auto P = bundled("h2o");
  auto& L = P.values().longitudinal;
  L.main.k = 400e3, L.main.T0 = 3000;
  const auto R = wagon::check_consistency(P);
  const double N = (13563.0 + 20000.0) * 9.81 / 4;
  EXPECT_NEAR(R.box_load_N, N, 1e-6 * N);
  EXPECT_EQ(R.warnings(), 2u);
  const auto& k = finding(R, "suspension.longitudinal.k ");
  EXPECT_TRUE(k.warning);
  EXPECT_NE(k.expected.find(num::plain(N / 0.085, 4)), std::string::npos) << k.expected;
  // 400 / 968.4 - 1 = -58.7 %
  EXPECT_NE(k.detail.find(num::plain(100 * (1 - 400e3 / (N / 0.085)), 3) + " % below"), std::string::npos) << k.detail;
  EXPECT_NE(k.detail.find("below"), std::string::npos) << k.detail;
  EXPECT_TRUE(finding(R, "suspension.longitudinal.T0 ").warning);
  EXPECT_FALSE(finding(R, "suspension.lateral.k ").warning);
  // A load-dependent link follows its laws by construction.
  L.load_dependent = true;
  EXPECT_EQ(wagon::check_consistency(P).warnings(), 0u);
}

// The vertical damping ratio at the parabolic spring's second stage (the loaded set's static
// deflection is past the 50 mm knee), by hand: c / (2 sqrt(k2 N / g)).
TEST(Consistency, DampingRatiosByHand) {
  const auto P = bundled("h2o");
  const auto R = wagon::check_consistency(P);
  const double N = (13563.0 + 20000.0) * 9.81 / 4, m = N / 9.81;
  const double zeta_z = 4000 / (2 * std::sqrt(2.5e6 * m));
  const auto& v = finding(R, "suspension.vertical.c as a damping ratio");
  EXPECT_NE(v.value.find(num::plain(100 * zeta_z, 3)), std::string::npos) << v.value << " against " << 100 * zeta_z << " %";
  EXPECT_FALSE(v.warning);
  const double zeta_lat = 2000 / (2 * std::sqrt((500e3 + 3.5e6) * m));
  EXPECT_NE(finding(R, "suspension.lateral.c as").value.find(num::plain(100 * zeta_lat, 3)), std::string::npos);
  // Undamped vertically: outside the stated range.
  auto Q = P;
  Q.values().cz = 100;
  EXPECT_TRUE(finding(wagon::check_consistency(Q), "suspension.vertical.c as").warning);
}

TEST(Consistency, MassesAndInertiasThatDoNotAddUp) {
  auto P = bundled("empty");
  const auto R = wagon::check_consistency(P);
  EXPECT_NEAR(R.total_mass_kg, 13563.0 + 2 * 1400.0, 1e-9);
  EXPECT_EQ(R.warnings(), 0u);
  P.values().I_roll = P.values().I_pitch + P.values().I_yaw + 1;  // no rigid body has these
  const auto bad = wagon::check_consistency(P);
  EXPECT_TRUE(finding(bad, "car body I_pitch + I_yaw >= I_roll").warning);
  EXPECT_TRUE(finding(bad, "car body radius of gyration sqrt(I_roll").warning);  // 7.8 m in a 2.9 m wide body
  auto heavy = bundled("empty");
  heavy.values().freight_mass = 30000, heavy.values().freight_density = 1000;
  const auto H = wagon::check_consistency(heavy);
  EXPECT_TRUE(finding(H, "freight.mass").warning);   // above the 28.5 t load limit
  EXPECT_TRUE(finding(H, "axle load").warning);      // (13563 + 30000) / 2 + 1400 = 23.2 t > 22.5 t
  EXPECT_TRUE(finding(H, "suspension.lateral.k ").warning);  // the empty set's links under 30 t
}

TEST(Consistency, ParamsCheckCommand) {
  const std::string dir = (test::source_dir() / "params").string();
  const auto ok = test::uicfit("params check " + dir + "/hbbills311-empty.toml " + dir + "/hbbills311-h2o.toml");
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_NE(ok.out.find("consistent"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("total mass 16\u202f363 kg"), std::string::npos) << ok.out;
  // The loaded set as it was: refused with the two laws named, on params check and on every
  // command that reads it.
  const auto d = test::scratch_dir("params-check");
  std::string text = test::slurp(dir + "/hbbills311-h2o.toml");
  text = std::regex_replace(text, std::regex(R"(\nk = 968000\.0 )"), "\nk = 400000.0 ");
  text = std::regex_replace(text, std::regex(R"(\nT0 = 7410\.0 )"), "\nT0 = 3000.0 ");
  test::write(d / "old-h2o.toml", text);
  const auto bad = test::uicfit("params check " + (d / "old-h2o.toml").string());
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_NE(bad.out.find("WARNING suspension.longitudinal.k against N / pendulum_length"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("WARNING suspension.longitudinal.T0 against mu N"), std::string::npos) << bad.out;
  const auto st = test::uicfit("wagon static --params " + (d / "old-h2o.toml").string());
  EXPECT_EQ(st.status, 0) << st.out;
  EXPECT_NE(st.out.find("uicfit: warning: " + (d / "old-h2o.toml").string() + " contradicts itself in 2 place(s)"), std::string::npos) << st.out;
  const auto js = test::uicfit("params check --json " + (d / "old-h2o.toml").string());
  const auto j = nlohmann::json::parse(js.out);
  EXPECT_EQ(j.begin().value().at("warnings").get<int>(), 2);
  fs::remove_all(d);
}

// wagon static's masses: the sprung mass (body and freight) and the total with both wheelsets
// (issue 49: total_mass_kg left the wheelsets out, 13 563 against 16 363 kg).
TEST(Consistency, WagonStaticPrintsTheTotalMassWithTheWheelsets) {
  const auto r = test::uicfit("wagon static --params " + (test::source_dir() / "params/hbbills311-empty.toml").string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j.at("total_mass_kg").get<double>(), 16363.0);
  EXPECT_DOUBLE_EQ(j.at("sprung_mass_kg").get<double>(), 13563.0);
}

}  // namespace
}  // namespace uicfit
