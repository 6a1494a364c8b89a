#include "registry/registry.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/plausibility.hpp"
#include "common/strings.hpp"
#include "io/dialect.hpp"
#include "io/text_file.hpp"
#include "io/toml_util.hpp"

namespace uicfit::registry {
namespace fs = std::filesystem;

// ---------------------------------------------------------------- wagon numbers and positions

int check_digit(const std::string& eleven) {
  int sum = 0;
  for (size_t i = 0; i < eleven.size(); ++i) {
    const int p = (eleven[i] - '0') * (i % 2 == 0 ? 2 : 1);
    sum += p / 10 + p % 10;
  }
  return (10 - sum % 10) % 10;
}

std::string wagon_number(const std::string& text) {
  std::string d;
  for (char c : text) {
    if (c == ' ' || c == '-') continue;
    if (c < '0' || c > '9') throw Error("wagon number '" + text + "': expected 12 digits (\"31 80 2744 123-3\"), found '" + std::string(1, c) + "'");
    d.push_back(c);
  }
  if (d.size() != 12) throw Error("wagon number '" + text + "': " + std::to_string(d.size()) + " digits, expected 12 (\"31 80 2744 123-3\")");
  const int want = check_digit(d.substr(0, 11));
  if (d[11] - '0' != want)
    throw Error("wagon number '" + text + "': the self-check digit is " + std::string(1, d[11]) + ", the first eleven digits give " +
                std::to_string(want) + " (UIC 438-2): a digit is mistyped");
  return d;
}

std::string format_wagon(const std::string& d) {
  if (d.size() != 12) return d;
  return d.substr(0, 2) + " " + d.substr(2, 2) + " " + d.substr(4, 4) + " " + d.substr(8, 3) + "-" + d.substr(11);
}

std::string position(const std::string& text) {
  std::string p = text;
  for (char& c : p) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (auto k : kPositions)
    if (p == k) return p;
  throw Error("unknown position '" + text + "': expected 1L | 1R | 2L | 2R (wheelset 1 or 2, left or right)");
}

const char* to_string(Status s) { return s == Status::ok ? "ok" : s == Status::not_converged ? "not-converged" : "implausible"; }

const Param* Row::param(const std::string& n) const {
  for (const auto& p : params)
    if (p.name == n) return &p;
  return nullptr;
}

namespace {

Status parse_status(const std::string& s) {
  if (s == "ok") return Status::ok;
  if (s == "not-converged") return Status::not_converged;
  if (s == "implausible") return Status::implausible;
  throw Error("unknown status '" + s + "': expected ok | not-converged | implausible");
}

std::string direction_of(const std::string& d) {
  if (d == "lateral" || d == "longitudinal") return d;
  throw Error("unknown direction '" + d + "': expected lateral | longitudinal");
}

// A calendar date as ISO 8601 (YYYY-MM-DD), checked.
std::string iso_date(const std::string& d) {
  const bool shape = d.size() == 10 && d[4] == '-' && d[7] == '-' &&
                     std::all_of(d.begin(), d.end(), [](char c) { return c == '-' || (c >= '0' && c <= '9'); });
  const int m = shape ? std::atoi(d.substr(5, 2).c_str()) : 0, day = shape ? std::atoi(d.substr(8, 2).c_str()) : 0;
  if (!shape || m < 1 || m > 12 || day < 1 || day > 31) throw Error("date '" + d + "': expected YYYY-MM-DD (2026-11-03)");
  return d;
}

std::string today() {
  const auto now = std::chrono::system_clock::now();
  const std::chrono::year_month_day ymd{std::chrono::floor<std::chrono::days>(now)};
  char b[16];
  std::snprintf(b, sizeof b, "%04d-%02u-%02u", static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()));
  return b;
}

// ---------------------------------------------------------------- SQLite, with RAII

constexpr int kApplicationId = 0x75696366;  // "uicf"

class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql, const std::string& where) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK)
      throw Error(where + ": " + sqlite3_errmsg(db) + " (in: " + sql.substr(0, 60) + ")");
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, const std::string& v) { return ok(sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT)); }
  Stmt& bind(int i, double v) { return ok(sqlite3_bind_double(s_, i, v)); }
  Stmt& bind(int i, long v) { return ok(sqlite3_bind_int64(s_, i, v)); }
  Stmt& bind_null(int i) { return ok(sqlite3_bind_null(s_, i)); }
  Stmt& bind(int i, const std::optional<double>& v) { return v ? bind(i, *v) : bind_null(i); }
  // true while there is a row; false when done; an Error otherwise.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(std::string("registry: ") + sqlite3_errmsg(db_));
  }
  void reset() { sqlite3_reset(s_), sqlite3_clear_bindings(s_); }
  std::string text(int c) const {
    const auto* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double real(int c) const { return sqlite3_column_double(s_, c); }
  long integer(int c) const { return static_cast<long>(sqlite3_column_int64(s_, c)); }
  bool null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::optional<double> opt(int c) const { return null(c) ? std::nullopt : std::optional(real(c)); }

 private:
  Stmt& ok(int rc) {
    if (rc != SQLITE_OK) throw Error(std::string("registry: ") + sqlite3_errmsg(db_));
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

void exec(sqlite3* db, const std::string& sql, const std::string& where) {
  char* msg = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &msg) != SQLITE_OK) {
    const std::string m = msg ? msg : sqlite3_errmsg(db);
    sqlite3_free(msg);
    throw Error(where + ": " + m);
  }
}

long pragma(sqlite3* db, const char* name, const std::string& where) {
  Stmt s(db, std::string("PRAGMA ") + name, where);
  return s.step() ? s.integer(0) : 0;
}

// A transaction that rolls back unless committed (an exception, or the process's end).
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& where) : db_(db), where_(where) { exec(db, "BEGIN IMMEDIATE", where); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    exec(db_, "COMMIT", where_);
    done_ = true;
  }

 private:
  sqlite3* db_;
  std::string where_;
  bool done_ = false;
};

// Each migration takes the schema from version i + 1 to i + 2.
const char* const kMigrations[] = {
    // 1 -> 2: the rig and a note per fit; the parameters as rows, filled from the stored JSON.
    "ALTER TABLE fits ADD COLUMN rig TEXT NOT NULL DEFAULT '';"
    "ALTER TABLE fits ADD COLUMN note TEXT NOT NULL DEFAULT '';"
    "CREATE TABLE params(fit_id INTEGER NOT NULL REFERENCES fits(id) ON DELETE CASCADE, name TEXT NOT NULL, value REAL NOT NULL,"
    " std_error REAL, unit TEXT NOT NULL DEFAULT '', PRIMARY KEY(fit_id, name));"
    "INSERT INTO params SELECT f.id, p.key, json_extract(p.value, '$.value'), json_extract(p.value, '$.std_error'),"
    " coalesce(json_extract(p.value, '$.unit'), '') FROM fits f, json_each(f.json, '$.parameters') p;"
    "CREATE INDEX params_name ON params(name, fit_id);",
};
static_assert(std::size(kMigrations) == kSchemaVersion - 1);

void migrate(sqlite3* db, long from, const std::string& where) {
  Transaction t(db, where);
  for (long v = from; v < kSchemaVersion; ++v) exec(db, kMigrations[v - 1], where + ": migrating the schema from version " + std::to_string(v));
  exec(db, "PRAGMA user_version = " + std::to_string(kSchemaVersion), where);
  t.commit();
}

// The fit's JSON as a row to store.
struct FitFacts {
  std::string text, sha256, direction, element, name;
  std::optional<double> load_n;
  Status status = Status::ok;
  std::vector<Param> params;
};

FitFacts read_fit_json(const fs::path& p) {
  FitFacts f;
  f.text = io::read_text_file(p);
  f.sha256 = io::sha256_hex(f.text);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f.text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(Location{p.string()}, std::string("not a fit's JSON: ") + e.what());
  }
  for (const char* k : {"direction", "parameters", "converged"})
    if (!j.is_object() || !j.contains(k)) throw Error(Location{p.string(), std::nullopt, k}, "not a fit's JSON (uicfit fit --out writes them): no key");
  try {
    f.direction = direction_of(j["direction"].get<std::string>());
    f.element = j.value("element", "coulomb");
    f.name = p.stem().string();  // the fit's file name, as `uicfit fit --out` names it after its test
    const bool plausible = !j.contains("plausibility") || j["plausibility"].value("plausible", true);
    f.status = !plausible ? Status::implausible : j["converged"].get<bool>() ? Status::ok : Status::not_converged;
    if (j.contains("vertical_loads_n") && j["vertical_loads_n"].is_array() && !j["vertical_loads_n"].empty() && j["vertical_loads_n"][0].is_number())
      f.load_n = j["vertical_loads_n"][0].get<double>();
    for (auto it = j["parameters"].begin(); it != j["parameters"].end(); ++it) {
      Param q;
      q.name = it.key();
      q.value = it->at("value").get<double>();
      q.unit = it->value("unit", "");
      if (it->contains("std_error") && (*it)["std_error"].is_number()) q.std_error = (*it)["std_error"].get<double>();
      f.params.push_back(q);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(Location{p.string()}, std::string("not a fit's JSON: ") + e.what());
  }
  return f;
}

long insert(sqlite3* db, const AddRequest& r, const FitFacts& f, const std::string& where) {
  Stmt s(db,
         "INSERT INTO fits(wagon, position, direction, test_date, load_n, element, status, name, json, sha256, added_at, rig, note)"
         " VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), ?11, ?12)",
         where);
  s.bind(1, r.wagon).bind(2, r.position).bind(3, f.direction).bind(4, *r.date).bind(5, f.load_n).bind(6, f.element);
  s.bind(7, std::string(to_string(f.status))).bind(8, f.name).bind(9, f.text).bind(10, f.sha256);
  s.bind(11, r.rig.value_or("")).bind(12, r.note.value_or(""));
  s.step();
  const long id = static_cast<long>(sqlite3_last_insert_rowid(db));
  Stmt p(db, "INSERT INTO params(fit_id, name, value, std_error, unit) VALUES(?1, ?2, ?3, ?4, ?5)", where);
  for (const auto& q : f.params) {
    p.bind(1, id).bind(2, q.name).bind(3, q.value).bind(4, q.std_error).bind(5, q.unit);
    p.step();
    p.reset();
  }
  return id;
}

// The request checked and completed: wagon digits, position, the fit's direction, the date.
AddRequest checked(AddRequest r, const FitFacts& f) {
  r.wagon = wagon_number(r.wagon);
  r.position = position(r.position);
  if (r.direction && direction_of(*r.direction) != f.direction)
    throw Error(Location{r.fit.string()}, "the fit is " + f.direction + ", the registry entry says " + *r.direction +
                                              ": a fit of the other link of the axle box");
  r.date = iso_date(r.date.value_or(today()));
  return r;
}

const char* kRowColumns =
    "f.id, f.wagon, f.position, f.direction, f.test_date, f.rig, f.note, f.element, f.name, f.sha256, f.added_at, f.load_n, f.status,"
    " f.id = (SELECT g.id FROM fits g WHERE g.wagon = f.wagon AND g.position = f.position AND g.direction = f.direction"
    " AND g.status = 'ok' ORDER BY g.test_date DESC, g.id DESC LIMIT 1)";

Row row_of(const Stmt& s) {
  Row r;
  r.id = s.integer(0), r.wagon = s.text(1), r.position = s.text(2), r.direction = s.text(3), r.date = s.text(4);
  r.rig = s.text(5), r.note = s.text(6), r.element = s.text(7), r.name = s.text(8), r.sha256 = s.text(9), r.added_at = s.text(10);
  r.load_n = s.opt(11);
  r.status = parse_status(s.text(12));
  r.current = s.integer(13) != 0;
  return r;
}

struct Where {
  std::string sql;
  std::vector<std::string> args;
};

Where where_of(const Filter& f) {
  Where w{" WHERE 1", {}};
  auto add = [&](const std::optional<std::string>& v, const char* clause) {
    if (!v) return;
    w.args.push_back(*v);
    w.sql += std::string(" AND ") + clause + " ?" + std::to_string(w.args.size());
  };
  std::optional<std::string> wagon = f.wagon ? std::optional(wagon_number(*f.wagon)) : std::nullopt;
  std::optional<std::string> pos = f.position ? std::optional(position(*f.position)) : std::nullopt;
  std::optional<std::string> dir = f.direction ? std::optional(direction_of(*f.direction)) : std::nullopt;
  if (f.status) parse_status(*f.status);
  add(wagon, "f.wagon ="), add(pos, "f.position ="), add(dir, "f.direction =");
  add(f.from ? std::optional(iso_date(*f.from)) : std::nullopt, "f.test_date >=");
  add(f.to ? std::optional(iso_date(*f.to)) : std::nullopt, "f.test_date <=");
  add(f.status, "f.status =");
  return w;
}

}  // namespace

const char* const kSchemaV1 =
    "CREATE TABLE fits(id INTEGER PRIMARY KEY, wagon TEXT NOT NULL CHECK(length(wagon) = 12),"
    " position TEXT NOT NULL CHECK(position IN ('1L', '1R', '2L', '2R')),"
    " direction TEXT NOT NULL CHECK(direction IN ('lateral', 'longitudinal')), test_date TEXT NOT NULL, load_n REAL,"
    " element TEXT NOT NULL, status TEXT NOT NULL CHECK(status IN ('ok', 'not-converged', 'implausible')), name TEXT NOT NULL,"
    " json TEXT NOT NULL, sha256 TEXT NOT NULL, added_at TEXT NOT NULL);"
    "CREATE INDEX fits_link ON fits(wagon, position, direction, test_date);";

Registry::Registry(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
Registry::Registry(Registry&& o) noexcept : kill_after_rows(o.kill_after_rows), db_(o.db_), path_(std::move(o.path_)) { o.db_ = nullptr; }
Registry& Registry::operator=(Registry&& o) noexcept {
  std::swap(db_, o.db_), std::swap(path_, o.path_), kill_after_rows = o.kill_after_rows;
  return *this;
}
Registry::~Registry() { sqlite3_close(db_); }

Registry Registry::open(const fs::path& p, bool create) {
  const std::string where = p.string();
  const bool existed = fs::exists(p);
  if (!existed && !create) throw Error(Location{where}, "no registry here: create one with 'uicfit registry init " + where + "'");
  if (existed && create) throw Error(Location{where}, "a file exists already: 'registry init' makes a new registry and never overwrites");
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(where.c_str(), &raw, SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0), nullptr);
  Registry r(raw, where);  // closes the handle on every path out
  if (rc != SQLITE_OK) throw Error(Location{where}, std::string("cannot open the registry: ") + (raw ? sqlite3_errmsg(raw) : "out of memory"));
  sqlite3_busy_timeout(raw, 30000);  // ms: a second writer waits for the first
  try {
    const long app = pragma(raw, "application_id", where);
    const long version = pragma(raw, "user_version", where);
    if (create) {
      exec(raw, "PRAGMA application_id = " + std::to_string(kApplicationId), where);
      {
        Transaction t(raw, where);
        exec(raw, kSchemaV1, where);
        exec(raw, "PRAGMA user_version = 1", where);
        t.commit();
      }
      migrate(raw, 1, where);
    } else {
      if (app != kApplicationId)
        throw Error(Location{where}, "a SQLite database that is not a uicfit registry (application id " + std::to_string(app) +
                                         "): 'uicfit registry init' makes one");
      if (version > kSchemaVersion)
        throw Error(Location{where}, "a registry of schema version " + std::to_string(version) + ", made by a newer uicfit (this one reads up to " +
                                         std::to_string(kSchemaVersion) + ")");
      Stmt q(raw, "PRAGMA quick_check", where);
      if (q.step() && q.text(0) != "ok") throw Error(Location{where}, "the registry is damaged (SQLite's quick_check: " + q.text(0) + ")");
      if (version < kSchemaVersion) migrate(raw, version, where);
    }
    exec(raw, "PRAGMA foreign_keys = ON", where);
    Stmt wal(raw, "PRAGMA journal_mode = WAL", where);
    wal.step();
  } catch (const Error& e) {
    const std::string m = e.what();
    if (m.find("file is not a database") != std::string::npos || m.find("malformed") != std::string::npos)
      throw Error(Location{where}, "not a uicfit registry, or a damaged or truncated one (SQLite: " + std::string(sqlite3_errmsg(raw)) + ")");
    throw;
  }
  return r;
}

int Registry::schema_version() const { return static_cast<int>(pragma(db_, "user_version", path_)); }

long Registry::add(const AddRequest& req) {
  const FitFacts f = read_fit_json(req.fit);
  const AddRequest r = checked(req, f);
  Transaction t(db_, path_);
  const long id = insert(db_, r, f, path_);
  t.commit();
  return id;
}

std::vector<long> Registry::add_batch(const fs::path& csv) {
  const io::TextLines text = io::decode_text(io::read_text_file_bytes(csv), csv.string(), std::nullopt);
  if (text.lines.empty()) throw Error(Location{csv.string()}, "empty: expected a header file,wagon,position[,date,rig,note]");
  const auto header = io::split_cells(text.lines[0], ',');
  auto col = [&](const char* n) -> std::optional<size_t> {
    for (size_t i = 0; i < header.size(); ++i)
      if (lower_ascii(header[i]) == n) return i;
    return std::nullopt;
  };
  const auto cf = col("file"), cw = col("wagon"), cp = col("position"), cd = col("date"), cr = col("rig"), cn = col("note"), cdir = col("direction");
  if (!cf || !cw || !cp) throw Error(Location{csv.string(), 1}, "expected the columns file, wagon, position (and date, rig, note, direction)");
  // Every line read and checked before the first row is written.
  std::vector<std::pair<AddRequest, FitFacts>> rows;
  for (size_t k = 1; k < text.lines.size(); ++k) {
    if (trim_view(text.lines[k]).empty()) continue;
    const auto cells = io::split_cells(text.lines[k], ',');
    auto cell = [&](std::optional<size_t> c) -> std::optional<std::string> {
      if (!c || *c >= cells.size() || cells[*c].empty()) return std::nullopt;
      return cells[*c];
    };
    try {
      AddRequest r;
      r.fit = csv.parent_path() / cell(cf).value_or("");
      r.wagon = cell(cw).value_or(""), r.position = cell(cp).value_or("");
      r.date = cell(cd), r.rig = cell(cr), r.note = cell(cn), r.direction = cell(cdir);
      FitFacts f = read_fit_json(r.fit);
      rows.emplace_back(checked(r, f), std::move(f));
    } catch (const Error& e) {
      throw Error(Location{csv.string(), static_cast<long>(k + 1)}, std::string(e.what()) + " (nothing was added)");
    }
  }
  Transaction t(db_, path_);
  std::vector<long> ids;
  for (const auto& [r, f] : rows) {
    if (kill_after_rows >= 0 && static_cast<long>(ids.size()) == kill_after_rows) std::raise(SIGKILL);  // the test of a killed batch
    ids.push_back(insert(db_, r, f, path_));
  }
  t.commit();
  return ids;
}

std::vector<Row> Registry::list(const Filter& f) const {
  const Where w = where_of(f);
  Stmt s(db_, std::string("SELECT ") + kRowColumns + " FROM fits f" + w.sql + " ORDER BY f.wagon, f.position, f.direction, f.test_date, f.id", path_);
  for (size_t i = 0; i < w.args.size(); ++i) s.bind(static_cast<int>(i + 1), w.args[i]);
  std::vector<Row> rows;
  std::map<long, size_t> at;
  while (s.step()) at[s.integer(0)] = rows.size(), rows.push_back(row_of(s));
  Stmt p(db_, "SELECT p.fit_id, p.name, p.value, p.std_error, p.unit FROM params p JOIN fits f ON f.id = p.fit_id" + w.sql + " ORDER BY p.fit_id", path_);
  for (size_t i = 0; i < w.args.size(); ++i) p.bind(static_cast<int>(i + 1), w.args[i]);
  while (p.step()) {
    const auto it = at.find(p.integer(0));
    if (it != at.end()) rows[it->second].params.push_back(Param{p.text(1), p.text(4), p.real(2), p.opt(3)});
  }
  if (rows.empty() && f.wagon && !f.position && !f.direction && !f.from && !f.to && !f.status)
    throw Error(Location{path_}, "no fits of wagon " + format_wagon(wagon_number(*f.wagon)) + " in the registry");
  return rows;
}

Row Registry::show(long id) const {
  Stmt s(db_, std::string("SELECT ") + kRowColumns + " FROM fits f WHERE f.id = ?1", path_);
  s.bind(1, id);
  if (!s.step()) throw Error(Location{path_}, "no fit with id " + std::to_string(id));
  Row r = row_of(s);
  Stmt p(db_, "SELECT name, value, std_error, unit FROM params WHERE fit_id = ?1 ORDER BY rowid", path_);
  p.bind(1, id);
  while (p.step()) r.params.push_back(Param{p.text(0), p.text(3), p.real(1), p.opt(2)});
  return r;
}

std::string Registry::stored_text(long id) const {
  Stmt s(db_, "SELECT json, sha256 FROM fits WHERE id = ?1", path_);
  s.bind(1, id);
  if (!s.step()) throw Error(Location{path_}, "no fit with id " + std::to_string(id));
  std::string text = s.text(0);
  if (io::sha256_hex(text) != s.text(1)) throw Error(Location{path_}, "fit " + std::to_string(id) + ": the stored JSON does not match its SHA-256");
  return text;
}

nlohmann::json Registry::stored_json(long id) const { return nlohmann::json::parse(stored_text(id)); }

std::vector<Row> Registry::trend(const std::string& wagon, const std::string& pos, const std::string& direction) const {
  Filter f;
  f.wagon = wagon, f.position = pos, f.direction = direction;
  auto rows = list(f);  // in date order, as list orders every link's fits
  if (rows.empty())
    throw Error(Location{path_}, "no " + direction_of(direction) + " fits of wagon " + format_wagon(wagon_number(wagon)) + " at " + position(pos));
  return rows;
}

std::vector<Row> Registry::current(const std::string& wagon) const {
  Filter f;
  f.wagon = wagon;
  f.status = "ok";
  auto rows = list(f);
  std::erase_if(rows, [](const Row& r) { return !r.current; });
  return rows;
}

std::vector<std::string> Registry::wagons() const {
  Stmt s(db_, "SELECT DISTINCT wagon FROM fits ORDER BY wagon", path_);
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  return out;
}

std::vector<Limit> read_limits(const std::optional<fs::path>& file) {
  std::vector<Limit> out;
  if (!file) {
    for (const char* d : {"lateral", "longitudinal"})
      for (const char* n : {"k", "k1", "T0"}) {
        const auto& r = plausible::range(n);
        out.push_back({d, n, r.min, r.max});
      }
    return out;
  }
  const auto doc = io::TomlDoc::parse_file(*file);
  doc.only_tables({"lateral", "longitudinal"});
  for (const char* d : {"lateral", "longitudinal"}) {
    const auto* t = doc.table_opt(d);
    if (!t) continue;
    for (const auto& [key, node] : *t) {
      const auto* a = node.as_array();
      const std::string path = std::string(d) + "." + std::string(key.str());
      if (!a || a->size() != 2 || !a->get(0)->is_number() || !a->get(1)->is_number())
        throw Error(doc.where(&node, path), "expected [low, high] in the parameter's SI unit (T0 = [1500.0, 2500.0])");
      const double lo = a->get(0)->value<double>().value(), hi = a->get(1)->value<double>().value();
      if (!(lo <= hi)) throw Error(doc.where(&node, path), "expected low <= high");
      out.push_back({d, std::string(key.str()), lo, hi});
    }
  }
  return out;
}

std::vector<Finding> Registry::check(const std::vector<Limit>& limits) const {
  std::vector<Finding> out;
  const auto rows = list(Filter{});  // by link, then date: each fit after its link's previous one
  std::map<std::string, const Row*> previous;  // the ok fit before, per link
  for (const auto& row : rows) {
    const Row* r = &row;
    if (r->status != Status::ok) continue;
    const std::string link = r->wagon + r->position + r->direction;
    if (r->current)
      for (const auto& l : limits) {
        const Param* p = l.direction == r->direction ? r->param(l.param) : nullptr;
        if (p && (p->value < l.lo || p->value > l.hi))
          out.push_back({*r, l.param + " = " + num::with_unit(p->value, p->unit, 5) + " outside " + num::plain(l.lo, 5) + " to " +
                                 num::with_unit(l.hi, p->unit, 5)});
      }
    if (const auto it = previous.find(link); r->current && it != previous.end())
      for (const auto& p : r->params) {
        const Param* q = it->second->param(p.name);
        if (!q || !p.std_error || !q->std_error) continue;
        const double se = std::hypot(*p.std_error, *q->std_error), d = p.value - q->value;
        // Two combined standard errors: a move the two fits' noise leaves at about 5 %.
        if (std::abs(d) > 2 * se)
          out.push_back({*r, p.name + " moved by " + num::with_unit(d, p.unit, 4) + " (" + num::plain(std::abs(d) / se, 3) +
                                 " combined standard errors) since fit " + std::to_string(it->second->id) + " of " + it->second->date});
      }
    previous[link] = r;
  }
  return out;
}

nlohmann::json to_json(const Row& r) {
  nlohmann::json p = nlohmann::json::object();
  for (const auto& q : r.params) p[q.name] = {{"value", q.value}, {"std_error", q.std_error ? nlohmann::json(*q.std_error) : nlohmann::json()}, {"unit", q.unit}};
  return {{"id", r.id}, {"wagon", format_wagon(r.wagon)}, {"position", r.position}, {"direction", r.direction}, {"date", r.date},
          {"rig", r.rig}, {"note", r.note}, {"element", r.element}, {"name", r.name}, {"status", to_string(r.status)},
          {"current", r.current}, {"load_n", r.load_n ? nlohmann::json(*r.load_n) : nlohmann::json()}, {"sha256", r.sha256},
          {"added_at", r.added_at}, {"parameters", p}};
}

std::string csv_header() { return "id,wagon,position,direction,date,rig,note,status,current,element,load_n,k,k_se,k1,k1_se,T0,T0_se,c,c_se,name,sha256"; }

std::string to_csv(const Row& r) {
  auto q = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string o = "\"";
    for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
    return o + "\"";
  };
  auto num = [](std::optional<double> v) {
    if (!v) return std::string();
    char b[32];
    std::snprintf(b, sizeof b, "%.15g", *v);  // plain digits: a CSV cell, not a printed number
    return std::string(b);
  };
  std::string s = std::to_string(r.id) + "," + r.wagon + "," + r.position + "," + r.direction + "," + r.date + "," + q(r.rig) + "," + q(r.note) +
                  "," + to_string(r.status) + "," + (r.current ? "yes" : "no") + "," + r.element + "," + num(r.load_n);
  for (const char* n : {"k", "k1", "T0", "c"}) {
    const Param* p = r.param(n);
    s += "," + (p ? num(p->value) : "") + "," + (p ? num(p->std_error) : "");
  }
  return s + "," + q(r.name) + "," + r.sha256;
}

}  // namespace uicfit::registry
