// The load law through the command (issue 29): the bundled empty and loaded lateral decays as one
// law, a 6 t set regenerated from it that the wagon runs, and the load-state rule's two ways on.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "test_util.hpp"
#include "wagon/consistency.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

std::string src(const std::string& p) { return (test::source_dir() / p).string(); }
const std::string kRecords = src("measurements/lat-empty-decay-01.csv") + " " + src("measurements/lat-empty-decay-02.csv") + " " +
                             src("measurements/lat-empty-decay-03.csv") + " " + src("measurements/lat-loaded-decay-01.csv");

TEST(CliLoadLaw, TheBundledLateralDecaysAsOneLawToASixTonneSet) {
  const auto dir = test::scratch_dir("cli-law");
  const std::string out = (dir / "fits").string();
  // Coulomb and pendulum laws held: the records reject them (T0 grows more slowly than N).
  const auto held = test::uicfit("fit --load-law --name law " + kRecords + " --out " + out);
  EXPECT_EQ(held.status, 1) << held.out;
  EXPECT_NE(held.out.find("the records violate the law"), std::string::npos) << held.out;
  // Freed: consistent, and usable.
  const auto free = test::uicfit("fit --load-law --free-exponents --name law-free " + kRecords + " --out " + out);
  ASSERT_EQ(free.status, 0) << free.out;
  const auto j = nlohmann::json::parse(test::slurp(dir / "fits/law-free.json"));
  EXPECT_EQ(j["kind"], "load-law");
  EXPECT_FALSE(j["likelihood_ratio"]["rejected"].get<bool>());
  EXPECT_EQ(j["records"].size(), 4u);
  // The set at 6 t of freight: the law at its box load, said in its sources; the wagon runs it.
  const std::string set = (dir / "law-6t.toml").string();
  const auto rg = test::uicfit("regen --base " + src("params/hbbills311-empty.toml") + " --fit lateral=" + out + "/law-free.json" +
                               " --freight-mass 6000 --out " + set);
  ASSERT_EQ(rg.status, 0) << rg.out;
  EXPECT_EQ(rg.out.find("extrapolated"), std::string::npos) << rg.out;  // 48 kN: inside the tested 33 to 82 kN
  const std::string written = test::slurp(set);
  EXPECT_NE(written.find("load law"), std::string::npos);
  EXPECT_NE(written.find("at the static box load 47" "\u202f" "978.3 N: k1 = "), std::string::npos) << written;  // (13563 + 6000) / 4 x 9.81
  EXPECT_NE(written.find("(1 sigma, the law's covariance)"), std::string::npos);
  // 30 t: 106.8 kN, 29.8 % above the highest tested load: said.
  const auto far = test::uicfit("regen --base " + src("params/hbbills311-empty.toml") + " --fit " + out + "/law-free.json" +
                                " --freight-mass 30000 --out " + (dir / "law-30t.toml").string());
  ASSERT_EQ(far.status, 0) << far.out;
  EXPECT_NE(far.out.find("extrapolated: the set's static box load 106" "\u202f" "838 N is 29.79"), std::string::npos) << far.out;
  EXPECT_EQ(test::uicfit("wagon static --params " + set).status, 0);
  const auto cs = test::uicfit("wagon critical-speed --params " + set + " --from 120 --to 60 --step 30 --out " + (dir / "cs").string());
  EXPECT_EQ(cs.status, 0) << cs.out;
  EXPECT_TRUE(fs::exists(dir / "cs/critical-speed.json"));
  // --load-dependent needs the exponents of the pendulum and Coulomb laws.
  const auto ld = test::uicfit("regen --base " + src("params/hbbills311-empty.toml") + " --fit " + out + "/law-free.json" +
                               " --load-dependent --out " + (dir / "ld.toml").string());
  EXPECT_EQ(ld.status, 1) << ld.out;
  EXPECT_NE(ld.out.find("k = N / l and T0 = mu N"), std::string::npos) << ld.out;
  // The page of the law.
  const auto rp = test::uicfit("report " + out + "/law-free.json --out " + (dir / "reports").string());
  ASSERT_EQ(rp.status, 0) << rp.out;
  const std::string page = test::slurp(dir / "reports/law-free/index.html");
  EXPECT_NE(page.find("id=\"law\""), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "reports/law-free/figures/load-law.svg"));
  fs::remove_all(dir);
}

TEST(CliLoadLaw, ARecordAtAnotherLoadNamesBothWaysOn) {
  const auto dir = test::scratch_dir("cli-loadstate");
  const std::string out = (dir / "fits").string();
  ASSERT_EQ(test::uicfit("fit " + src("measurements/lat-loaded-decay-01.csv") + " --out " + out).status, 0);
  const std::string fit = out + "/lat-loaded-decay-01.json";
  const auto bad = test::uicfit("regen --base " + src("params/hbbills311-empty.toml") + " --fit " + fit + " --out " + (dir / "x.toml").string());
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.out.find("load state mismatch: the fit's record was tested at a vertical load of 82" "\u202f" "315.7 N"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("uicfit fit --load-law"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("--at-record-load"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(dir / "x.toml"));
  const auto at = test::uicfit("regen --base " + src("params/hbbills311-empty.toml") + " --fit " + fit + " --at-record-load --out " +
                               (dir / "x.toml").string());
  ASSERT_EQ(at.status, 0) << at.out;
  // 8391 kg of rig mass is a quarter of the 13563 kg body and 20001 kg of freight.
  EXPECT_NE(at.out.find("freight set to 20" "\u202f" "001 kg"), std::string::npos) << at.out;
  // The longitudinal link no fit gave follows the new load (issue 49: it kept the empty wagon's
  // 400 kN/m under 20 t): 400 kN/m x 82 316 / 33 263 N, and the set agrees with its own laws.
  EXPECT_NE(at.out.find("suspension.longitudinal: no fit, and the freight changed: its link scaled with the static box load"), std::string::npos)
      << at.out;
  EXPECT_EQ(at.out.find("contradicts itself"), std::string::npos) << at.out;
  const auto P = wagon::Parameters::read(dir / "x.toml");
  const double N = (13563.0 + P.values().freight_mass) * 9.81 / 4, N0 = 13563.0 * 9.81 / 4;
  EXPECT_NEAR(P.values().longitudinal.main.k, 400e3 * N / N0, 1e-6 * 400e3 * N / N0);
  EXPECT_NEAR(P.values().longitudinal.main.T0, 3000 * N / N0, 1e-6 * 3000 * N / N0);
  EXPECT_EQ(wagon::check_consistency(P).warnings(), 0u);
  const auto ck = test::uicfit("params check " + (dir / "x.toml").string());
  EXPECT_EQ(ck.status, 0) << ck.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
