#include "io/measurement.hpp"

#define CSV_IO_NO_THREAD
#include <libfccp/csv.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "io/text_file.hpp"
#include "io/toml_util.hpp"

namespace uicfit {
namespace fs = std::filesystem;

const char* to_string(TestKind k) { return k == TestKind::decay ? "decay" : "forced"; }
const char* to_string(Direction d) { return d == Direction::lateral ? "lateral" : "longitudinal"; }

namespace {

std::string format_time(double t) {
  std::ostringstream s;
  s.precision(10);
  s << t;
  return s.str();
}

struct Sidecar {
  std::string name;
  TestKind kind;
  Direction direction;
  double mass;
  std::optional<double> vertical_load;
  std::string ch_time, ch_disp, ch_force;  // ch_force empty for decay tests
  double time_scale, disp_scale, force_scale;  // to SI
  char delimiter = ',';
};

double unit_scale(const io::TomlDoc& doc, const toml::table& units, std::string_view key,
                  std::initializer_list<std::pair<std::string_view, double>> allowed) {
  const std::string u = doc.string(units, "units", key);
  std::string list;
  for (auto& [name, s] : allowed) {
    if (u == name) return s;
    list += (list.empty() ? "" : " | ") + std::string(name);
  }
  throw Error(doc.where(units.get(key), "units." + std::string(key)),
              "unknown unit '" + u + "': expected " + list);
}

Sidecar read_sidecar(const fs::path& toml_path) {
  const auto doc = io::TomlDoc::parse_file(toml_path);
  doc.only_tables({"test", "rig", "channels", "units", "format"});
  Sidecar s;
  const auto& test = doc.table("test");
  doc.only_keys(test, "test", {"name", "kind", "direction"});
  s.name = doc.string(test, "test", "name");
  const std::string kind = doc.string(test, "test", "kind");
  if (kind == "decay") s.kind = TestKind::decay;
  else if (kind == "forced") s.kind = TestKind::forced;
  else throw Error(doc.where(test.get("kind"), "test.kind"), "unknown kind '" + kind + "': expected decay | forced");
  const std::string dir = doc.string(test, "test", "direction");
  if (dir == "lateral") s.direction = Direction::lateral;
  else if (dir == "longitudinal") s.direction = Direction::longitudinal;
  else throw Error(doc.where(test.get("direction"), "test.direction"),
                   "unknown direction '" + dir + "': expected lateral | longitudinal");

  const auto& rig = doc.table("rig");
  doc.only_keys(rig, "rig", {"mass", "vertical_load"});
  s.mass = doc.number(rig, "rig", "mass");
  if (!(s.mass > 0)) throw Error(doc.where(rig.get("mass"), "rig.mass"), "mass must be > 0 kg");
  s.vertical_load = doc.number_opt(rig, "rig", "vertical_load");
  if (s.vertical_load && !(*s.vertical_load > 0))
    throw Error(doc.where(rig.get("vertical_load"), "rig.vertical_load"), "vertical_load must be > 0 N");

  const bool forced = s.kind == TestKind::forced;
  const auto& ch = doc.table("channels");
  doc.only_keys(ch, "channels", {"time", "displacement", "force"});
  s.ch_time = doc.string(ch, "channels", "time");
  s.ch_disp = doc.string(ch, "channels", "displacement");
  if (forced) s.ch_force = doc.string(ch, "channels", "force");

  const auto& units = doc.table("units");
  doc.only_keys(units, "units", {"time", "displacement", "force"});
  s.time_scale = unit_scale(doc, units, "time", {{"s", 1.0}, {"ms", 1e-3}});
  s.disp_scale = unit_scale(doc, units, "displacement", {{"m", 1.0}, {"mm", 1e-3}});
  s.force_scale = forced ? unit_scale(doc, units, "force", {{"N", 1.0}, {"kN", 1e3}}) : 1.0;

  if (const auto* fmt = doc.table_opt("format")) {
    doc.only_keys(*fmt, "format", {"delimiter"});
    if (auto d = doc.string_opt(*fmt, "format", "delimiter")) {
      if (*d == ",") s.delimiter = ',';
      else if (*d == ";") s.delimiter = ';';
      else if (*d == "\t" || *d == "tab") s.delimiter = '\t';
      else throw Error(doc.where(fmt->get("delimiter"), "format.delimiter"),
                       "unknown delimiter '" + *d + "': expected \",\" | \";\" | \"\\t\"");
    }
  }
  return s;
}

double parse_cell(const char* cell, const std::string& file, long line, const std::string& col) {
  const char* end = cell + std::strlen(cell);
  if (cell == end) throw Error(Location{file, line, col}, "empty cell: expected a number");
  double v = 0;
  auto [p, ec] = std::from_chars(cell, end, v);
  if (ec == std::errc::result_out_of_range)
    throw Error(Location{file, line, col}, "'" + std::string(cell) + "' is out of the range of a double");
  if (ec != std::errc() || p != end)
    throw Error(Location{file, line, col}, "'" + std::string(cell) + "' is not a number");
  if (!std::isfinite(v))
    throw Error(Location{file, line, col}, "'" + std::string(cell) + "': NaN or Inf is not a valid sample");
  return v;
}

// Translates libfccp's exceptions (which carry file, line and column) into the project error.
[[noreturn]] void rethrow_fccp(const std::string& file, long line) {
  try {
    throw;
  } catch (const ::io::error::header_missing&) {
    throw Error(Location{file}, "empty file: expected a header row naming the columns");
  } catch (const ::io::error::missing_column_in_header& e) {
    throw Error(Location{file, 1, std::string(e.column_name)},
                "column not found in the header row (named in the sidecar's [channels])");
  } catch (const ::io::error::duplicated_column_in_header& e) {
    throw Error(Location{file, 1, std::string(e.column_name)}, "column named twice in the header row");
  } catch (const ::io::error::too_few_columns&) {
    throw Error(Location{file, line}, "short row: fewer cells than the header has columns");
  } catch (const ::io::error::too_many_columns&) {
    throw Error(Location{file, line}, "row has more cells than the header has columns");
  } catch (const ::io::error::base& e) {
    throw Error(Location{file, line}, std::string("CSV error: ") + e.what());
  }
}

template <unsigned N, char Sep>
void read_columns(const std::string& file, const std::string& text, const Sidecar& sc,
                  std::vector<double>& t, std::vector<double>& x, std::vector<double>& f) {
  using Trim = std::conditional_t<Sep == '\t', ::io::trim_chars<' '>, ::io::trim_chars<' ', '\t'>>;
  ::io::CSVReader<N, Trim, ::io::no_quote_escape<Sep>> csv(file, text.data(), text.data() + text.size());
  const std::string names[3] = {sc.ch_time, sc.ch_disp, sc.ch_force};
  long line = 1;
  try {
    if constexpr (N == 2) csv.read_header(::io::ignore_extra_column, names[0], names[1]);
    else csv.read_header(::io::ignore_extra_column, names[0], names[1], names[2]);
    char *c0 = nullptr, *c1 = nullptr, *c2 = nullptr;
    while (true) {
      bool got;
      if constexpr (N == 2) got = csv.read_row(c0, c1);
      else got = csv.read_row(c0, c1, c2);
      line = csv.get_file_line();
      if (!got) break;
      t.push_back(parse_cell(c0, file, line, names[0]) * sc.time_scale);
      x.push_back(parse_cell(c1, file, line, names[1]) * sc.disp_scale);
      if constexpr (N == 3) f.push_back(parse_cell(c2, file, line, names[2]) * sc.force_scale);
    }
  } catch (const ::io::error::base&) {
    rethrow_fccp(file, static_cast<long>(csv.get_file_line()));
  }
}

template <char Sep>
void read_columns_n(const std::string& file, const std::string& text, const Sidecar& sc,
                    std::vector<double>& t, std::vector<double>& x, std::vector<double>& f) {
  if (sc.ch_force.empty()) read_columns<2, Sep>(file, text, sc, t, x, f);
  else read_columns<3, Sep>(file, text, sc, t, x, f);
}

void check_time_axis(Measurement& m, const std::string& file) {
  if (m.t.size() < kMinSamples)
    throw Error(Location{file}, "only " + std::to_string(m.t.size()) + " samples: expected at least " +
                                    std::to_string(kMinSamples));
  std::vector<double> dt(m.t.size() - 1);
  for (size_t i = 1; i < m.t.size(); ++i) {
    dt[i - 1] = m.t[i] - m.t[i - 1];
    if (!(dt[i - 1] > 0))
      // line = header (1) + sample index (0-based) + 1
      throw Error(Location{file, static_cast<long>(i + 2), std::string("time")},
                  "time is not strictly increasing (" + format_time(m.t[i - 1]) + " s then " +
                      format_time(m.t[i]) + " s)");
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double h = sorted[sorted.size() / 2];
  m.sample_rate = 1.0 / h;
  double worst = 0;
  size_t worst_i = 0;
  for (size_t i = 0; i < dt.size(); ++i)
    if (std::abs(dt[i] - h) > worst) worst = std::abs(dt[i] - h), worst_i = i;
  if (worst > 0.01 * h) {
    std::ostringstream w;
    w << file << ":" << worst_i + 3 << ": irregular sampling: step deviates by "
      << 100.0 * worst / h << " % from the median step " << h << " s";
    m.warnings.push_back(w.str());
  }
}

}  // namespace

Measurement read_measurement(const fs::path& path) {
  fs::path csv = path, toml = path;
  if (path.extension() == ".toml") csv.replace_extension(".csv");
  else toml.replace_extension(".toml");
  if (!fs::exists(toml))
    throw Error(Location{toml.string()}, "missing sidecar: every NAME.csv needs NAME.toml beside it; write a template with "
                                         "'uicfit sidecar " + csv.string() + " --kind decay|forced --direction lateral|longitudinal "
                                         "--mass KG' and check it");
  if (!fs::exists(csv))
    throw Error(Location{csv.string()}, "missing data file: the sidecar's NAME.csv is not there");
  const Sidecar sc = read_sidecar(toml);
  const std::string file = csv.string();
  const std::string text = io::read_text_file(csv);

  Measurement m;
  m.name = sc.name;
  m.kind = sc.kind;
  m.direction = sc.direction;
  m.mass = sc.mass;
  m.vertical_load = sc.vertical_load;
  m.csv_path = csv;
  m.toml_path = toml;
  switch (sc.delimiter) {
    case ';': read_columns_n<';'>(file, text, sc, m.t, m.x, m.force); break;
    case '\t': read_columns_n<'\t'>(file, text, sc, m.t, m.x, m.force); break;
    default: read_columns_n<','>(file, text, sc, m.t, m.x, m.force); break;
  }
  check_time_axis(m, file);
  return m;
}

}  // namespace uicfit
