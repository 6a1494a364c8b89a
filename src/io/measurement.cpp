#include "io/measurement.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "io/binary_data.hpp"
#include "io/dialect.hpp"
#include "io/text_file.hpp"
#include "io/toml_util.hpp"
#include "io/units.hpp"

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

using io::kChannels;
// The sidecar key of channel c: "time", "displacement", "force".
std::string key_of(size_t c) { return io::to_string(kChannels[c]); }

struct Channel {
  std::string name;        // column name / dataset path / variable ("" : absent)
  io::UnitDef unit{};      // from the sidecar's [units]
  Location unit_where;     // the sidecar line that says it
};

enum class DataType { text, hdf5, mat };

struct Sidecar {
  std::string name;
  TestKind kind;
  Direction direction;
  double mass;
  std::optional<double> vertical_load;
  std::array<Channel, 3> ch;  // time, displacement, force (force absent when not recorded)
  std::optional<DataType> type;
  std::optional<std::string> file;
  io::TextFormat fmt;
};

io::UnitDef unit_of(const io::TomlDoc& doc, const toml::table& units, size_t c) {
  const std::string key = key_of(c);
  const std::string u = doc.string(units, "units", key);
  if (auto d = io::find_unit(kChannels[c], u)) return *d;
  throw Error(doc.where(units.get(key), "units." + key),
              "unknown unit '" + u + "': expected " + io::unit_list(kChannels[c]));
}

void read_format(const io::TomlDoc& doc, const toml::table& fmt, Sidecar& s) {
  doc.only_keys(fmt, "format", {"type", "file", "delimiter", "decimal", "header_line", "unit_row", "encoding"});
  if (auto t = doc.string_opt(fmt, "format", "type")) {
    if (*t == "text" || *t == "csv") s.type = DataType::text;
    else if (*t == "hdf5") s.type = DataType::hdf5;
    else if (*t == "mat") s.type = DataType::mat;
    else throw Error(doc.where(fmt.get("type"), "format.type"), "unknown type '" + *t + "': expected text | hdf5 | mat");
  }
  s.file = doc.string_opt(fmt, "format", "file");
  io::read_text_format(doc, fmt, s.fmt);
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

  // A forced test needs its force channel; a decay may carry one (a free check of mass and units).
  const auto& ch = doc.table("channels");
  doc.only_keys(ch, "channels", {"time", "displacement", "force"});
  const auto& units = doc.table("units");
  doc.only_keys(units, "units", {"time", "displacement", "force"});
  for (size_t c = 0; c < 3; ++c) {
    const std::string key = key_of(c);
    const bool required = c < 2 || s.kind == TestKind::forced;
    auto name = required ? std::optional(doc.string(ch, "channels", key)) : doc.string_opt(ch, "channels", key);
    if (!name) continue;
    s.ch[c].name = *name;
    s.ch[c].unit = unit_of(doc, units, c);
    s.ch[c].unit_where = doc.where(units.get(key), "units." + key);
  }
  if (const auto* fmt = doc.table_opt("format")) read_format(doc, *fmt, s);
  return s;
}

// ---------------------------------------------------------------- units written in the file

// A unit the data file states for a channel (unit row, header cell, name suffix, HDF5 attribute)
// must agree with the sidecar's: a disagreement is the unit slip this reader exists to catch.
void check_file_unit(const Sidecar& s, size_t c, const std::string& file_unit, const std::string& where_in_file,
                     const std::string& file, Measurement& m, std::string& note) {
  if (file_unit.empty()) return;
  const auto u = io::find_unit(kChannels[c], file_unit);
  if (!u) {
    m.warnings.push_back(file + ": " + where_in_file + " gives the " + key_of(c) + " channel the unit '" + file_unit +
                         "', which is not a " + io::to_string(kChannels[c]) + " unit (" + io::unit_list(kChannels[c]) +
                         "): the sidecar's '" + std::string(s.ch[c].unit.name) + "' is taken");
    note += "; " + where_in_file + " says '" + file_unit + "' (not a unit uicfit knows)";
    return;
  }
  if (u->name != s.ch[c].unit.name) {
    const double factor = s.ch[c].unit.to_si / u->to_si;
    std::ostringstream f;
    f << (factor >= 1 ? factor : 1 / factor);
    throw Error(s.ch[c].unit_where, "the sidecar says " + key_of(c) + " = \"" + std::string(s.ch[c].unit.name) +
                                        "\" but " + where_in_file + " of " + file + " says " + std::string(u->name) +
                                        ": one of them is wrong, and every " + key_of(c) +
                                        " would be off by a factor " + f.str() + " (correct the sidecar's [units])");
  }
  note += "; " + where_in_file + " agrees";
}

// ---------------------------------------------------------------- text files

// Why a channel's column is missing, as far as the file shows it.
std::string missing_column_hint(const io::TextLines& text, const Sidecar& s, const std::vector<std::string>& cells,
                                const std::string& name) {
  const io::TextFormat& f = s.fmt;
  if (cells.size() == 1)
    for (char d : {';', '\t', ','})
      if (d != f.delimiter && cells[0].find(d) != std::string::npos)
        return ": the header row is one cell '" + cells[0] + "' with " + io::delimiter_label(d) +
               " in it: declare the delimiter in the sidecar, [format] delimiter = \"" + io::delimiter_name(d) + "\"";
  for (size_t k = 0; k < text.lines.size() && k < 200; ++k) {
    if (static_cast<long>(k + 1) == f.header_line) continue;
    if (io::find_column(io::split_cells(text.lines[k], f.delimiter), name))
      return ": line " + std::to_string(k + 1) + " names it: declare the header line in the sidecar, [format] header_line = " +
             std::to_string(k + 1);
  }
  std::string list;
  for (const auto& c : cells) list += (list.empty() ? "'" : ", '") + c + "'";
  return " (named in the sidecar's [channels]); the header row has " + list;
}

double parse_sample(const std::string& cell, const io::TextFormat& f, const Location& where, bool first_row) {
  if (cell.empty()) throw Error(where, "empty cell: expected a number");
  const auto v = io::parse_number(cell, f.decimal);
  if (!v) {
    std::string hint;
    if (f.decimal == '.' && io::parse_number(cell, ',')) hint = ": it reads as a number with a decimal comma: declare [format] decimal = \",\"";
    else if (first_row && io::any_unit(cell)) hint = ": the row under the header looks like a unit row: declare [format] unit_row = true";
    else if (f.decimal == ',' && io::parse_number(cell, '.')) hint = ": the sidecar declares a decimal comma, this cell has a point ([format] decimal)";
    throw Error(where, "'" + cell + "' is not a number" + hint);
  }
  if (!std::isfinite(*v)) throw Error(where, "'" + cell + "': NaN or Inf is not a valid sample");
  return *v;
}

void read_text(const fs::path& path, const Sidecar& s, Measurement& m, std::array<std::vector<double>, 3>& raw,
               std::vector<long>& lines) {
  const std::string file = path.string();
  const io::TextFormat& f = s.fmt;
  const io::TextLines text = io::decode_text(io::read_text_file_bytes(path), file, f.encoding);
  const size_t h = static_cast<size_t>(f.header_line - 1);
  if (text.lines.empty() || (text.lines.size() == 1 && text.lines[0].empty()))
    throw Error(Location{file}, "empty file: expected a header row naming the columns");
  if (h >= text.lines.size())
    throw Error(Location{file, static_cast<long>(text.lines.size())},
                "the file ends before the header line " + std::to_string(f.header_line) + " the sidecar's [format] header_line names");
  const size_t first = h + 1 + (f.unit_row ? 1 : 0);
  size_t ncol = 0;
  for (size_t k = first; k < text.lines.size() && ncol == 0; ++k) ncol = io::split_cells(text.lines[k], f.delimiter).size();
  const auto cells = io::split_header(text.lines[h], f.delimiter, ncol);
  std::vector<std::string> unit_cells;
  if (f.unit_row) {
    if (h + 1 >= text.lines.size()) throw Error(Location{file, f.header_line + 1}, "the sidecar declares a unit row, the file ends");
    unit_cells = io::split_header(text.lines[h + 1], f.delimiter, cells.size());
  }
  std::array<size_t, 3> col{};
  for (size_t c = 0; c < 3; ++c) {
    if (s.ch[c].name.empty()) continue;
    const auto i = io::find_column(cells, s.ch[c].name);
    if (!i) throw Error(Location{file, f.header_line, s.ch[c].name, std::nullopt, Named::column}, "column not found in the header row" + missing_column_hint(text, s, cells, s.ch[c].name));
    for (size_t d = 0; d < c; ++d)
      if (!s.ch[d].name.empty() && col[d] == *i)
        throw Error(Location{file, f.header_line, s.ch[c].name, static_cast<long>(*i + 1), Named::column}, "column named twice: the " + key_of(d) + " and " +
                                                                   key_of(c) + " channels are the same column");
    col[c] = *i;
    const auto hc = io::parse_header_cell(cells[*i]);
    std::string note = key_of(c) + ": column " + std::to_string(*i + 1) + " '" + cells[*i] + "', " +
                       std::string(s.ch[c].unit.name) + " (sidecar";
    check_file_unit(s, c, hc.unit, "the " + hc.unit_from + " '" + cells[*i] + "'", file, m, note);
    if (f.unit_row && *i < unit_cells.size())
      check_file_unit(s, c, unit_cells[*i], "the unit row (line " + std::to_string(f.header_line + 1) + ")", file, m, note);
    m.format_notes.push_back(note + ")");
  }
  for (size_t k = first; k < text.lines.size(); ++k) {
    const auto& l = text.lines[k];
    if (l.find_first_not_of(" \t") == std::string::npos) continue;
    const long line = static_cast<long>(k + 1);
    auto row = io::split_cells(l, f.delimiter);
    while (row.size() > cells.size() && row.back().empty()) row.pop_back();  // a trailing delimiter
    if (row.size() > cells.size()) throw Error(Location{file, line}, "row has more cells than the header has columns");
    for (size_t c = 0; c < 3; ++c) {
      if (s.ch[c].name.empty()) continue;
      if (col[c] >= row.size())
        throw Error(Location{file, line}, "short row: " + std::to_string(row.size()) + " cells, the " + key_of(c) +
                                              " channel is column " + std::to_string(col[c] + 1));
      raw[c].push_back(parse_sample(row[col[c]], f, Location{file, line, s.ch[c].name, static_cast<long>(col[c] + 1), Named::column}, lines.empty()));
    }
    lines.push_back(line);
  }
  std::string fmt = "text: delimiter " + io::delimiter_label(f.delimiter) + ", decimal '" + std::string(1, f.decimal) +
                    "', header line " + std::to_string(f.header_line);
  if (f.header_line > 1) fmt += " (" + std::to_string(f.header_line - 1) + " preamble lines)";
  if (f.unit_row) fmt += ", unit row";
  fmt += std::string(", ") + io::to_string(text.encoding) + (text.bom ? " with BOM" : "") + (text.crlf ? ", CRLF" : "");
  m.format_notes.insert(m.format_notes.begin(), fmt);
}

// ---------------------------------------------------------------- binary files

void read_binary(const fs::path& path, io::BinaryKind kind, const Sidecar& s, Measurement& m,
                 std::array<std::vector<double>, 3>& raw) {
  m.format_notes.push_back(std::string(io::to_string(kind)) + " file");
  std::vector<std::string> names;
  for (size_t c = 0; c < 3; ++c)
    if (!s.ch[c].name.empty()) names.push_back(s.ch[c].name);
  std::vector<io::ChannelData> got = io::read_channels(path, kind, names);
  size_t k = 0;
  for (size_t c = 0; c < 3; ++c) {
    if (s.ch[c].name.empty()) continue;
    io::ChannelData& d = got[k++];
    std::string note = key_of(c) + ": " + (kind == io::BinaryKind::hdf5 ? "dataset '" : "variable '") + s.ch[c].name +
                       "', " + std::string(s.ch[c].unit.name) + " (sidecar";
    check_file_unit(s, c, d.unit, "the dataset's unit attribute", path.string(), m, note);
    m.format_notes.push_back(note + ")");
    for (size_t i = 0; i < d.values.size(); ++i)
      if (!std::isfinite(d.values[i]))
        throw Error(Location{path.string(), std::nullopt, s.ch[c].name, std::nullopt, Named::dataset}, "sample " + std::to_string(i + 1) + " is NaN or Inf");
    raw[c] = std::move(d.values);
  }
  for (size_t c = 1; c < 3; ++c)
    if (!s.ch[c].name.empty() && raw[c].size() != raw[0].size())
      throw Error(Location{path.string(), std::nullopt, s.ch[c].name, std::nullopt, Named::dataset},
                  std::to_string(raw[c].size()) + " samples where the time channel '" + s.ch[0].name + "' has " +
                      std::to_string(raw[0].size()) + ": expected channels of one length");
}

// ---------------------------------------------------------------- time axis

void check_time_axis(Measurement& m, const std::string& file, const std::vector<long>& lines) {
  if (m.t.size() < kMinSamples)
    throw Error(Location{file}, "only " + std::to_string(m.t.size()) + " samples: expected at least " +
                                    std::to_string(kMinSamples));
  auto where = [&](size_t i) {
    return lines.empty() ? Location{file, std::nullopt, "time, sample " + std::to_string(i + 1), std::nullopt, Named::dataset}
                         : Location{file, lines[i], std::string("time"), std::nullopt, Named::column};
  };
  std::vector<double> dt(m.t.size() - 1);
  for (size_t i = 1; i < m.t.size(); ++i) {
    dt[i - 1] = m.t[i] - m.t[i - 1];
    if (!(dt[i - 1] > 0))
      throw Error(where(i), "time is not strictly increasing (" + format_time(m.t[i - 1]) + " s then " + format_time(m.t[i]) + " s)");
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double h = sorted[sorted.size() / 2];
  m.sample_rate = 1.0 / h;
  double worst = 0;
  size_t worst_i = 0;
  for (size_t i = 0; i < dt.size(); ++i)
    if (std::abs(dt[i] - h) > worst) worst = std::abs(dt[i] - h), worst_i = i;
  if (worst > 0.01 * h) {
    std::ostringstream w;
    w << file << ":" << (lines.empty() ? static_cast<long>(worst_i + 2) : lines[worst_i + 1])
      << ": irregular sampling: step deviates by " << 100.0 * worst / h << " % from the median step " << h << " s";
    m.warnings.push_back(w.str());
  }
}

// The data file beside a sidecar: [format] file, else the one file of the sidecar's stem with a
// data extension.
fs::path data_file_for(const fs::path& toml, const Sidecar& s) {
  if (s.file) return toml.parent_path() / *s.file;
  for (const char* ext : {".csv", ".txt", ".dat", ".asc", ".tsv", ".h5", ".hdf5", ".mat"}) {
    fs::path p = toml;
    p.replace_extension(ext);
    if (fs::exists(p)) return p;
  }
  fs::path p = toml;
  return p.replace_extension(".csv");
}

}  // namespace

Measurement read_measurement(const fs::path& path) {
  fs::path toml = path;
  toml.replace_extension(".toml");
  if (!fs::exists(toml))
    throw Error(Location{toml.string()}, "missing sidecar: every recording NAME.csv (or .h5, .mat) needs NAME.toml beside it; "
                                         "write one with 'uicfit sidecar " + path.string() + " --kind decay|forced "
                                         "--direction lateral|longitudinal --mass KG' and check it");
  const Sidecar sc = read_sidecar(toml);
  const fs::path data = path.extension() == ".toml" ? data_file_for(toml, sc) : path;
  if (!fs::exists(data))
    throw Error(Location{data.string()}, "missing data file: the sidecar " + toml.filename().string() +
                                             " has no NAME.csv (or .txt, .dat, .h5, .mat) beside it, nor a [format] file");
  const std::string file = data.string();

  Measurement m;
  m.name = sc.name;
  m.kind = sc.kind;
  m.direction = sc.direction;
  m.mass = sc.mass;
  m.vertical_load = sc.vertical_load;
  m.csv_path = data;
  m.toml_path = toml;
  std::array<std::vector<double>, 3> raw;
  std::vector<long> lines;
  const auto kind = io::binary_kind(data);
  const DataType type = sc.type ? *sc.type : !kind ? DataType::text : *kind == io::BinaryKind::hdf5 ? DataType::hdf5 : DataType::mat;
  if (type == DataType::text) {
    read_text(data, sc, m, raw, lines);
  } else {
    const auto want = type == DataType::hdf5 ? io::BinaryKind::hdf5 : io::BinaryKind::mat;
    if (kind != want)
      throw Error(Location{file}, std::string("the sidecar's [format] type says ") + io::to_string(want) + ", the file is " +
                                      (kind ? io::to_string(*kind) : "not a binary file uicfit reads"));
    read_binary(data, want, sc, m, raw);
  }
  auto scaled = [&](size_t c) {
    std::vector<double> v = std::move(raw[c]);
    for (double& x : v) x *= sc.ch[c].unit.to_si;
    return v;
  };
  m.t = scaled(0), m.x = scaled(1), m.force = scaled(2);
  check_time_axis(m, file, lines);
  return m;
}

}  // namespace uicfit
