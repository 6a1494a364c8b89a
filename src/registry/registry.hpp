#pragma once
// A registry of fits (issue 47): which wagon, which axle box, which date and rig a fit belongs to,
// in an embedded SQLite database (Debian's libsqlite3 through its C API: the reference
// interface, stable for twenty years; a wrapper would add a dependency for a dozen calls). A fit's
// JSON and its SHA-256 are stored in the database, so that moving or deleting the file loses
// nothing. The schema is versioned (PRAGMA user_version) and migrated on open; the file carries
// uicfit's application id, so that another program's database is refused; foreign keys are on and
// the journal is WAL, so that readers never block a writer and two writers queue.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "wagon/parameters.hpp"

struct sqlite3;

namespace uicfit::registry {

// The 12-digit UIC wagon number ("31 80 2744 123-3"): blanks and the dash ignored. Its last
// digit is the self-check digit (UIC 438-2: the eleven digits weighted 2, 1, 2, ... from the left,
// the digits of the products summed, the check digit raising the sum to a multiple of ten).
// Returns the twelve digits; throws Error naming the expected check digit when it is wrong.
std::string wagon_number(const std::string& text);
int check_digit(const std::string& eleven_digits);
// "31 80 2744 123-3" from the twelve digits.
std::string format_wagon(const std::string& digits);

// An axle box: wheelset 1 or 2, left or right ("1L", "2R"), as the wagon's parameter sets name
// them (wagon::kBoxes).
inline constexpr const auto& kPositions = wagon::kBoxes;
std::string position(const std::string& text);  // normalised ("2r" -> "2R"); Error when unknown

enum class Status { ok, not_converged, implausible };
const char* to_string(Status s);

struct Param {
  std::string name, unit;
  double value = 0;
  std::optional<double> std_error;
};

struct Row {
  long id = 0;
  std::string wagon, position, direction, date, rig, note, element, name, sha256, added_at;
  std::optional<double> load_n;  // N per axle box, from the fit
  Status status = Status::ok;
  std::vector<Param> params;
  bool current = false;  // the latest fit of its link that is ok
  const Param* param(const std::string& n) const;
};

struct AddRequest {
  std::filesystem::path fit;  // the fit's JSON
  std::string wagon, position;
  std::optional<std::string> direction;  // checked against the fit's
  std::optional<std::string> date, rig, note;
};

struct Filter {
  std::optional<std::string> wagon, position, direction, from, to, status;
};

// Limits per direction and parameter, from a TOML file ([lateral] T0 = [1500, 2500]); without a
// file, the plausibility ranges of common/plausibility.hpp.
struct Limit {
  std::string direction, param;
  double lo, hi;
};
std::vector<Limit> read_limits(const std::optional<std::filesystem::path>& file);

struct Finding {
  Row row;
  std::string what;  // "T0 = 4100 N outside 1500 to 2500 N", "T0 moved by 900 N (5.1 combined SE) since fit 12 of 2024-11-03"
};

class Registry {
 public:
  // Opens (and migrates) a registry; `create` makes a new one where there is no file. A file that
  // is not a uicfit registry, or is damaged, is an Error naming it.
  static Registry open(const std::filesystem::path& db, bool create = false);
  Registry(Registry&&) noexcept;
  Registry& operator=(Registry&&) noexcept;
  ~Registry();

  long add(const AddRequest& r);  // the new row's id
  // Every line of a CSV (file, wagon, position[, date, rig, note]; files relative to the CSV) in
  // one transaction: all rows or none.
  std::vector<long> add_batch(const std::filesystem::path& csv);
  std::vector<Row> list(const Filter& f) const;
  Row show(long id) const;
  nlohmann::json stored_json(long id) const;
  std::string stored_text(long id) const;  // the fit's JSON as added, checked against its SHA-256
  // The link's fits in date order (every status; `current` marks the one in use).
  std::vector<Row> trend(const std::string& wagon, const std::string& position, const std::string& direction) const;
  // The current fit of each link of a wagon (absent links absent).
  std::vector<Row> current(const std::string& wagon) const;
  std::vector<Finding> check(const std::vector<Limit>& limits) const;
  std::vector<std::string> wagons() const;
  int schema_version() const;

  // Test hook: add_batch kills its own process (SIGKILL: no cleanup, no rollback) after writing
  // this many rows of its transaction.
  long kill_after_rows = -1;

 private:
  explicit Registry(sqlite3* db, std::string path);
  sqlite3* db_ = nullptr;
  std::string path_;
};

inline constexpr int kSchemaVersion = 2;
// The schema of version 1 (rows without rig, note or a parameter table), kept so that the
// migration from it is tested.
extern const char* const kSchemaV1;

nlohmann::json to_json(const Row& r);
std::string csv_header();
std::string to_csv(const Row& r);

}  // namespace uicfit::registry
