// Issue 47: the registry of fits. The UIC check digit against its definition and a published
// number, rows that survive two writers at once, a killed batch and a migration from schema 1,
// and the queries against the fits they were given.
#include "registry/registry.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "common/error.hpp"
#include "fit/fit.hpp"
#include "fit/result_json.hpp"
#include "io/measurement.hpp"
#include "test_util.hpp"

namespace uicfit::registry {
namespace {
namespace fs = std::filesystem;

constexpr const char* kWagon = "31 80 2744 123-3";  // the wagon

// Fits of bundled records, written as `uicfit fit --out` writes them (fits/ is the demo's, not the tests').
fs::path fit_json(const fs::path& dir, const std::string& record) {
  const fs::path out = dir / "fits";
  if (!fs::exists(out / (record + ".json"))) {
    const auto r = fit::fit_tests({read_measurement(test::source_dir() / "measurements" / (record + ".csv"))}, {});
    fit::write_fit(r, out);
  }
  return out / (record + ".json");
}

// A copy of a fit's JSON with one change (a fit that did not converge, another value).
fs::path edited(const fs::path& json, const fs::path& to, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = nlohmann::json::parse(test::slurp(json));
  edit(j);
  test::write(to, j.dump(2));
  return to;
}

TEST(WagonNumber, TheCheckDigitOfUic438) {
  EXPECT_EQ(wagon_number(kWagon), "318027441233");
  EXPECT_EQ(check_digit("31802744123"), 3);
  try {
    wagon_number("31 80 2744 123-4");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("give 3"), std::string::npos) << e.what();
  }
  // Its defining property: every single mistyped digit is caught (weights 2 and 1, digit sums).
  const std::string base = "3180274412";
  for (size_t i = 0; i < 11; ++i)
    for (char d = '0'; d <= '9'; ++d) {
      std::string eleven = base + "3";
      if (eleven[i] == d) continue;
      std::string typo = eleven;
      typo[i] = d;
      EXPECT_NE(check_digit(typo), check_digit(eleven)) << typo;
    }
  EXPECT_THROW(wagon_number("31 80 2744 123"), Error);    // 11 digits
  EXPECT_THROW(wagon_number("31 80 2744 12X-3"), Error);  // a letter
  EXPECT_EQ(format_wagon("318027441233"), kWagon);
}

TEST(Registry, AddListTrendCheckExport) {
  const auto dir = test::scratch_dir("registry");
  const fs::path db = dir / "r.db";
  auto R = Registry::open(db, true);
  EXPECT_EQ(R.schema_version(), kSchemaVersion);
  const auto f1 = fit_json(dir, "lat-empty-decay-01"), f2 = fit_json(dir, "lat-empty-decay-02"), fl = fit_json(dir, "long-empty-decay-01");
  const auto failed = edited(f2, dir / "failed.json", [](nlohmann::json& j) { j["converged"] = false; });
  const auto moved = edited(f2, dir / "moved.json", [](nlohmann::json& j) { j["parameters"]["T0"]["value"] = j["parameters"]["T0"]["value"].get<double>() * 0.8; });
  const long a = R.add({f1, kWagon, "2R", std::nullopt, "2024-11-03", "Rig A", "after overhaul"});
  const long b = R.add({failed, kWagon, "2R", "lateral", "2025-06-01", std::nullopt, std::nullopt});
  const long c = R.add({fl, kWagon, "2R", std::nullopt, "2025-06-01", std::nullopt, std::nullopt});
  // The not-converged fit is stored and marked, never current.
  EXPECT_EQ(R.show(b).status, Status::not_converged);
  EXPECT_FALSE(R.show(b).current);
  EXPECT_TRUE(R.show(a).current);
  EXPECT_EQ(R.show(c).direction, "longitudinal");
  EXPECT_EQ(R.show(a).rig, "Rig A");
  // The stored JSON is the file's, byte for byte (its SHA-256), and survives the file's removal.
  const std::string text = test::slurp(f1);
  fs::remove(f1);
  EXPECT_EQ(R.stored_json(a), nlohmann::json::parse(text));
  EXPECT_EQ(R.check(read_limits(std::nullopt)).size(), 0u);
  const long d = R.add({moved, kWagon, "2R", std::nullopt, "2026-11-03", std::nullopt, std::nullopt});
  EXPECT_TRUE(R.show(d).current);
  EXPECT_FALSE(R.show(a).current);
  const auto trend = R.trend(kWagon, "2r", "lateral");
  ASSERT_EQ(trend.size(), 3u);
  EXPECT_EQ(trend[0].id, a);
  EXPECT_EQ(trend[2].id, d);
  // T0 fell by a fifth: far beyond two combined standard errors since fit a.
  const auto findings = R.check(read_limits(std::nullopt));
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_NE(findings[0].what.find("T0 moved by"), std::string::npos) << findings[0].what;
  EXPECT_NE(findings[0].what.find("since fit " + std::to_string(a)), std::string::npos) << findings[0].what;
  // Stated limits that T0 is outside.
  test::write(dir / "limits.toml", "[lateral]\nT0 = [1800.0, 2500.0]\n");
  const auto limited = R.check(read_limits(dir / "limits.toml"));
  EXPECT_EQ(limited.size(), 2u);  // outside 1800 to 2500 N, and moved
  Filter f;
  f.direction = "lateral";
  f.from = "2025-01-01";
  EXPECT_EQ(R.list(f).size(), 2u);
  f.status = "ok";
  EXPECT_EQ(R.list(f).size(), 1u);
  EXPECT_EQ(R.current(kWagon).size(), 2u);  // 2R lateral (d) and 2R longitudinal (c)
  const std::string csv = to_csv(R.show(d));
  EXPECT_NE(csv.find(",318027441233,2R,lateral,2026-11-03,"), std::string::npos) << csv;
  fs::remove_all(dir);
}

TEST(Registry, TwoProcessesAddingAtOnceLoseNothing) {
  const auto dir = test::scratch_dir("registry-two");
  const fs::path db = dir / "r.db";
  { auto R = Registry::open(db, true); }
  const auto f = fit_json(dir, "lat-empty-decay-01");
  pid_t kids[2];
  for (int k = 0; k < 2; ++k) {
    kids[k] = fork();
    ASSERT_GE(kids[k], 0);
    if (kids[k] == 0) {
      int rc = 0;
      try {
        auto R = Registry::open(db);
        for (int i = 0; i < 500; ++i) R.add({f, kWagon, k == 0 ? "1L" : "2R", std::nullopt, "2026-11-03", std::nullopt, std::nullopt});
      } catch (const std::exception& e) {
        std::fprintf(stderr, "child %d: %s\n", k, e.what());
        rc = 1;
      }
      std::_Exit(rc);
    }
  }
  for (pid_t p : kids) {
    int st = 0;
    waitpid(p, &st, 0);
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  }
  const auto R = Registry::open(db);
  EXPECT_EQ(R.list(Filter{}).size(), 1000u);
  Filter one;
  one.position = "1L";
  EXPECT_EQ(R.list(one).size(), 500u);
  fs::remove_all(dir);
}

TEST(Registry, AKilledBatchLeavesTheRegistryAsItWas) {
  const auto dir = test::scratch_dir("registry-kill");
  const fs::path db = dir / "r.db";
  const auto f = fit_json(dir, "lat-empty-decay-01");
  {
    auto R = Registry::open(db, true);
    R.add({f, kWagon, "1L", std::nullopt, "2026-01-01", std::nullopt, std::nullopt});
  }
  std::string csv = "file,wagon,position,date\n";
  for (int i = 0; i < 300; ++i) csv += "fits/lat-empty-decay-01.json,318027441233," + std::string(kPositions[i % 4]) + ",2026-11-03\n";
  test::write(dir / "batch.csv", csv);
  const pid_t kid = fork();
  ASSERT_GE(kid, 0);
  if (kid == 0) {
    auto R = Registry::open(db);
    R.kill_after_rows = 150;
    R.add_batch(dir / "batch.csv");
    std::_Exit(0);  // not reached
  }
  int st = 0;
  waitpid(kid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL) << "the batch was not killed";
  auto R = Registry::open(db);
  EXPECT_EQ(R.list(Filter{}).size(), 1u) << "a killed batch left rows";
  EXPECT_EQ(R.add_batch(dir / "batch.csv").size(), 300u);  // and the whole batch goes in afterwards
  EXPECT_EQ(R.list(Filter{}).size(), 301u);
  // A batch with one bad line adds nothing, and names the line.
  test::write(dir / "bad.csv", "file,wagon,position\nfits/lat-empty-decay-01.json,318027441233,2R\nfits/lat-empty-decay-01.json,318027441234,2R\n");
  try {
    R.add_batch(dir / "bad.csv");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
  EXPECT_EQ(R.list(Filter{}).size(), 301u);
  fs::remove_all(dir);
}

TEST(Registry, ASchemaOneRegistryMigratesAndKeepsEveryRow) {
  const auto dir = test::scratch_dir("registry-v1");
  const fs::path db = dir / "old.db";
  const auto f = fit_json(dir, "lat-empty-decay-01");
  const std::string text = test::slurp(f);
  // A registry as version 1 wrote it, by SQLite itself.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, (std::string("PRAGMA application_id = 1969840998; ") + kSchemaV1 + "PRAGMA user_version = 1;").c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "INSERT INTO fits(wagon, position, direction, test_date, load_n, element, status, name, json, sha256, added_at)"
                                    " VALUES('318027441233', ?1, 'lateral', ?2, 33265.7, 'coulomb', 'ok', 'old', ?3, 'x', '2025-01-01')",
                               -1, &s, nullptr),
            SQLITE_OK);
  for (int i = 0; i < 3; ++i) {
    sqlite3_bind_text(s, 1, kPositions[i].data(), static_cast<int>(kPositions[i].size()), SQLITE_TRANSIENT);
    const std::string date = "2025-0" + std::to_string(i + 1) + "-01";
    sqlite3_bind_text(s, 2, date.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 3, text.c_str(), -1, SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(s), SQLITE_DONE);
    sqlite3_reset(s);
  }
  sqlite3_finalize(s);
  sqlite3_close(raw);
  const auto R = Registry::open(db);
  EXPECT_EQ(R.schema_version(), kSchemaVersion);
  const auto rows = R.list(Filter{});
  ASSERT_EQ(rows.size(), 3u);
  // The journal is WAL from now on (a property of the file, seen from another connection).
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA journal_mode", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 0))), "wal");
  sqlite3_finalize(s);
  sqlite3_close(raw);
  // The parameters, a table of version 2, filled from the stored JSON.
  const nlohmann::json j = nlohmann::json::parse(text);
  for (const auto& r : rows) {
    ASSERT_NE(r.param("T0"), nullptr);
    EXPECT_EQ(r.param("T0")->value, j["parameters"]["T0"]["value"].get<double>());
    EXPECT_EQ(r.param("T0")->std_error, j["parameters"]["T0"]["std_error"].get<double>());
    EXPECT_EQ(r.rig, "");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::registry
