// Issue 47: the registry through the command line: a campaign's fits added, listed, trended,
// checked and exported; and each refusal the issue names with its message and exit status 1.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "wagon/parameters.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

TEST(CliRegistry, ACampaignThroughTheCommandLineAndEveryRefusal) {
  const auto dir = test::scratch_dir("cli-registry");
  const std::string db = (dir / "fleet.db").string();
  const std::string meas = (test::source_dir() / "measurements").string();
  ASSERT_EQ(test::uicfit("fit --quiet --out " + (dir / "fits").string() + " " + meas + "/lat-empty-decay-01.csv " + meas + "/lat-empty-decay-02.csv " +
                         meas + "/long-empty-decay-01.csv").status, 0);
  const std::string f1 = (dir / "fits/lat-empty-decay-01.json").string(), f2 = (dir / "fits/lat-empty-decay-02.json").string();
  ASSERT_EQ(test::uicfit("registry init " + db).status, 0);
  EXPECT_EQ(test::uicfit("registry init " + db).status, 1);  // never overwrites
  const std::string w = " --wagon \"31 80 2744 123-3\"";
  EXPECT_EQ(test::uicfit("registry add " + db + " " + f1 + w + " --position 2R --date 2024-11-03 --rig \"Rig A\"").status, 0);
  test::write(dir / "batch.csv", "file,wagon,position,date,note\nfits/lat-empty-decay-02.json,318027441233,2R,2026-11-03,after overhaul\n"
                                 "fits/long-empty-decay-01.json,318027441233,2R,2026-11-03,\n");
  const auto batch = test::uicfit("registry add-batch " + db + " " + (dir / "batch.csv").string());
  EXPECT_EQ(batch.status, 0) << batch.out;
  EXPECT_NE(batch.out.find("added 2 fits"), std::string::npos) << batch.out;
  const auto list = test::uicfit("registry list " + db + w + " --json");
  ASSERT_EQ(list.status, 0) << list.out;
  const auto rows = nlohmann::json::parse(list.out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1]["note"], "after overhaul");
  EXPECT_EQ(rows[1]["current"], true);
  const auto trend = test::uicfit("registry trend " + db + w + " --position 2R --direction lateral --param T0 --out " + (dir / "fig").string());
  EXPECT_EQ(trend.status, 0) << trend.out;
  EXPECT_NE(trend.out.find("2024-11-03"), std::string::npos) << trend.out;
  EXPECT_TRUE(fs::exists(dir / "fig/trend-318027441233-2R-lateral-T0.png"));
  EXPECT_EQ(test::uicfit("registry check " + db).status, 0);
  const auto exp = test::uicfit("registry export " + db + " --format csv --out " + (dir / "all.csv").string());
  EXPECT_EQ(exp.status, 0) << exp.out;
  const std::string all = test::slurp(dir / "all.csv");
  EXPECT_EQ(std::count(all.begin(), all.end(), '\n'), 4);  // the header and three fits
  // The wagon's parameter set from the registry: each current fit in its own axle box's section.
  const std::string set = (dir / "wagon.toml").string();
  const auto rg = test::uicfit("regen --base " + (test::source_dir() / "params/hbbills311-empty.toml").string() + " --registry " + db + w + " --out " + set);
  ASSERT_EQ(rg.status, 0) << rg.out;
  EXPECT_NE(rg.out.find("suspension.lateral.1L: no current fit in the registry: the base values kept"), std::string::npos) << rg.out;
  const std::string text = test::slurp(set);
  EXPECT_NE(text.find("[suspension.lateral.2R]"), std::string::npos);
  EXPECT_NE(text.find("[suspension.longitudinal.2R]"), std::string::npos);
  EXPECT_EQ(text.find("[suspension.lateral.1L]"), std::string::npos);
  const auto f2json = nlohmann::json::parse(test::slurp(f2));
  EXPECT_NE(text.find("registry " + db + " fit 2"), std::string::npos) << "the provenance names the registry row";
  const auto P = test::uicfit("params check " + set);
  EXPECT_NE(P.status, 2) << P.out;
  // The 2R lateral link is fit 2's (2026-11-03), the latest of the two: read back through the wagon's reader.
  const auto show = test::uicfit("registry show " + db + " 2");
  EXPECT_NE(show.out.find("\"current\": true"), std::string::npos) << show.out;
  const auto W = wagon::Parameters::read(set).values();
  EXPECT_EQ(W.lateral_at(3).main.T0, f2json["parameters"]["T0"]["value"].get<double>());
  EXPECT_EQ(W.lateral_at(0).main.T0, wagon::Parameters::read(test::source_dir() / "params/hbbills311-empty.toml").values().lateral.main.T0);
  // The refusals: each an error with its message and exit status 1.
  {
    std::ofstream o(dir / "foreign.db", std::ios::binary);
    o << "SQLite format 3";  // a header, no database
  }
  const std::string trunc = (dir / "trunc.db").string();
  {
    const std::string bytes = test::slurp(db);
    std::ofstream(trunc, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> refused = {
      {"registry add " + db + " " + f1 + " --wagon \"31 80 2744 123-4\" --position 2R", "the self-check digit is 4, the first eleven digits give 3"},
      {"registry list " + db + " --wagon \"21 80 2744 123-5\"", "no fits of wagon 21 80 2744 123-5"},
      {"registry add " + db + " " + f1 + w + " --position 3L", "unknown position '3L'"},
      {"registry add " + db + " " + f1 + w + " --position 2R --direction longitudinal", "the fit is lateral, the registry entry says longitudinal"},
      {"registry list " + (dir / "foreign.db").string(), "not a uicfit registry"},
      {"registry list " + trunc, "damaged or truncated"},
      {"registry list " + (dir / "nothing.db").string(), "no registry here"},
  };
  for (const auto& c : refused) {
    const auto r = test::uicfit(c.args);
    EXPECT_EQ(r.status, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
  }
  // Another program's SQLite database.
  const auto other = test::uicfit_cmd("/usr/bin/python3 -c \"import sqlite3; c = sqlite3.connect('" + (dir / "other.db").string() +
                                      "'); c.execute('create table t(a)'); c.commit()\"");
  ASSERT_EQ(other.status, 0) << other.out;
  const auto r = test::uicfit("registry list " + (dir / "other.db").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("a SQLite database that is not a uicfit registry"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit
