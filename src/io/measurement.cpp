#include "io/measurement.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "io/binary_data.hpp"
#include "io/dialect.hpp"
#include "io/grid.hpp"
#include "io/sheet_files.hpp"
#include "io/timestamp.hpp"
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
  std::optional<size_t> column;  // 0-based, when the sidecar names the column by number
  io::UnitDef unit{};      // from the sidecar's [units]
  Location unit_where;     // the sidecar line that says it
  bool present() const { return !name.empty() || column.has_value(); }
  std::string label() const { return column ? "column " + std::to_string(*column + 1) : name; }
};

enum class DataType { text, hdf5, mat, xlsx, json };
// How the time channel is written: numbers in [units] time, clock stamps, or spreadsheet serial
// days; or there is none and the sidecar states the rate.
enum class TimeMode { seconds, stamps, serial_days, rate };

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
  std::optional<std::string> sheet, key;  // xlsx sheet, JSON member
  TimeMode time = TimeMode::seconds;
  double dt = 0;                          // s, TimeMode::rate
  std::vector<Window> windows;
};

io::UnitDef unit_of(const io::TomlDoc& doc, const toml::table& units, size_t c) {
  const std::string key = key_of(c);
  const std::string u = doc.string(units, "units", key);
  if (auto d = io::find_unit(kChannels[c], u)) return *d;
  throw Error(doc.where(units.get(key), "units." + key),
              "unknown unit '" + u + "': expected " + io::unit_list(kChannels[c]));
}

void read_format(const io::TomlDoc& doc, const toml::table& fmt, Sidecar& s) {
  doc.only_keys(fmt, "format", {"type", "file", "delimiter", "decimal", "thousands", "header_line", "data_line", "footer_lines",
                                "unit_row", "encoding", "sheet", "key", "time", "rate"});
  if (auto t = doc.string_opt(fmt, "format", "type")) {
    if (*t == "text" || *t == "csv") s.type = DataType::text;
    else if (*t == "hdf5") s.type = DataType::hdf5;
    else if (*t == "mat") s.type = DataType::mat;
    else if (*t == "xlsx") s.type = DataType::xlsx;
    else if (*t == "json") s.type = DataType::json;
    else throw Error(doc.where(fmt.get("type"), "format.type"), "unknown type '" + *t + "': expected text | hdf5 | mat | xlsx | json");
  }
  s.file = doc.string_opt(fmt, "format", "file");
  s.sheet = doc.string_opt(fmt, "format", "sheet");
  s.key = doc.string_opt(fmt, "format", "key");
  io::read_text_format(doc, fmt, s.fmt);
  if (auto t = doc.string_opt(fmt, "format", "time")) {
    if (*t == "seconds") s.time = TimeMode::seconds;
    else if (*t == "stamps") s.time = TimeMode::stamps;
    else if (*t == "serial-days") s.time = TimeMode::serial_days;
    else throw Error(doc.where(fmt.get("time"), "format.time"), "unknown time '" + *t + "': expected seconds | stamps | serial-days");
  }
  if (auto r = doc.number_opt(fmt, "format", "rate")) {
    if (!(*r > 0)) throw Error(doc.where(fmt.get("rate"), "format.rate"), "rate must be > 0 Hz");
    s.time = TimeMode::rate, s.dt = 1.0 / *r;
  }
}

void read_windows(const io::TomlDoc& doc, Sidecar& s) {
  const toml::node* w = doc.root().get("windows");
  if (!w) return;
  const toml::array* a = w->as_array();
  if (!a || !a->is_array_of_tables()) throw Error(doc.where(w, "windows"), "expected [[windows]] tables (start, end in s, name)");
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::table& t = *a->get(i)->as_table();
    const std::string path = "windows[" + std::to_string(i + 1) + "]";
    doc.only_keys(t, path, {"name", "start", "end"});
    Window win;
    win.start = doc.number(t, path, "start"), win.end = doc.number(t, path, "end");
    win.name = doc.string_opt(t, path, "name").value_or(s.name + "-" + std::to_string(i + 1));
    if (!(win.end > win.start)) throw Error(doc.where(t.get("end"), path + ".end"), "a window ends after it starts (start < end, in s)");
    s.windows.push_back(win);
  }
}

Sidecar read_sidecar(const fs::path& toml_path) {
  const auto doc = io::TomlDoc::parse_file(toml_path);
  doc.only_tables({"test", "rig", "channels", "units", "format", "windows"});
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

  // A decay's model is m xddot + F = 0 and needs the moving mass; a forced test's model is the
  // link force alone, so its mass is optional (0: not given) and [rig] may be left out.
  const bool forced = s.kind == TestKind::forced;
  static const toml::table no_rig;
  const toml::table* rig_opt = doc.table_opt("rig");
  const toml::table& rig = rig_opt ? *rig_opt : no_rig;
  doc.only_keys(rig, "rig", {"mass", "vertical_load"});
  if (const auto mass = doc.number_opt(rig, "rig", "mass")) {
    s.mass = *mass;
    if (!(s.mass > 0)) throw Error(doc.where(rig.get("mass"), "rig.mass"), "mass must be > 0 kg");
  } else if (!forced) {
    throw Error(doc.where(nullptr, "rig.mass"), "a decay test needs its moving mass [rig] mass (kg): the decay's model is m xddot + F(x, xdot) = 0");
  } else {
    s.mass = 0;
  }
  s.vertical_load = doc.number_opt(rig, "rig", "vertical_load");
  if (s.vertical_load && !(*s.vertical_load > 0))
    throw Error(doc.where(rig.get("vertical_load"), "rig.vertical_load"), "vertical_load must be > 0 N");

  // A forced test needs its force channel; a decay may carry one (a free check of mass and units).
  const auto& ch = doc.table("channels");
  doc.only_keys(ch, "channels", {"time", "displacement", "force"});
  const auto& units = doc.table("units");
  doc.only_keys(units, "units", {"time", "displacement", "force"});
  if (const auto* fmt = doc.table_opt("format")) read_format(doc, *fmt, s);
  read_windows(doc, s);
  for (size_t c = 0; c < 3; ++c) {
    const std::string key = key_of(c);
    const bool timed = c == 0 && s.time != TimeMode::seconds;  // stamps, serial days or a rate carry their unit
    const bool required = (c == 0 && s.time != TimeMode::rate) || c == 1 || s.kind == TestKind::forced;
    auto spec = doc.name_or_number(ch, "channels", key);
    if (!spec) {
      if (required) doc.string(ch, "channels", key);  // the error naming the missing key
      continue;
    }
    if (c == 0 && s.time == TimeMode::rate)
      throw Error(doc.where(ch.get(key), "channels.time"), "a time channel and [format] rate: the rate is for records without one");
    if (const auto* n = std::get_if<long>(&*spec)) s.ch[c].column = static_cast<size_t>(*n - 1);
    else s.ch[c].name = std::get<std::string>(*spec);
    if (timed) {
      if (units.get(key))
        throw Error(doc.where(units.get(key), "units.time"), "time stamps and serial days carry their unit: no [units] time with [format] time");
      continue;
    }
    s.ch[c].unit = unit_of(doc, units, c);
    s.ch[c].unit_where = doc.where(units.get(key), "units." + key);
  }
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

// ---------------------------------------------------------------- text, spreadsheets, JSON

// Why a channel's column is missing, as far as the file shows it.
std::string missing_column_hint(const io::Grid& g, const Sidecar& s, const std::vector<std::string>& cells, const std::string& name) {
  const io::TextFormat& f = s.fmt;
  if (cells.size() == 1 && g.delimiter)
    for (char d : {';', '\t', ','})
      if (d != f.delimiter && cells[0].find(d) != std::string::npos)
        return ": the header row is one cell '" + cells[0] + "' with " + io::delimiter_label(d) +
               " in it: declare the delimiter in the sidecar, [format] delimiter = \"" + io::delimiter_name(d) + "\"";
  for (size_t k = 0; k < g.rows.size() && k < 200; ++k) {
    if (static_cast<long>(k + 1) == f.header_line) continue;
    std::vector<std::string> row;
    for (const auto& c : g.rows[k]) row.push_back(c.text);
    if (io::find_column(row, name))
      return ": " + g.row_word + " " + std::to_string(k + 1) + " names it: declare the header line in the sidecar, [format] header_line = " +
             std::to_string(k + 1);
  }
  std::string list;
  for (const auto& c : cells) list += (list.empty() ? "'" : ", '") + c + "'";
  return " (named in the sidecar's [channels]); the header row has " + list;
}

std::string not_a_number(const io::Cell& cell, const io::TextFormat& f, bool first_row) {
  const std::string& t = cell.text;
  std::string hint;
  if (f.decimal == '.' && io::parse_number(t, io::NumberFormat{',', 0})) hint = ": it reads as a number with a decimal comma: declare [format] decimal = \",\"";
  else if (f.decimal == ',' && f.thousands != '.' && io::parse_number(t, io::NumberFormat{',', '.'}))
    hint = ": it reads as a number with '.' as thousands separator: declare [format] thousands = \".\"";
  else if (f.decimal == '.' && f.thousands != ',' && io::parse_number(t, io::NumberFormat{'.', ','}))
    hint = ": it reads as a number with ',' as thousands separator: declare [format] thousands = \",\"";
  else if (first_row && io::any_unit(t)) hint = ": the row under the header looks like a unit row: declare [format] unit_row = true";
  else if (f.decimal == ',' && io::parse_number(t, '.')) hint = ": the sidecar declares a decimal comma, this cell has a point ([format] decimal)";
  else if (io::parse_stamp(t)) hint = ": it is a time stamp: declare [format] time = \"stamps\"";
  return "'" + t + "' is not a number" + hint;
}

struct GridSource {
  io::Grid grid;
  std::string format_note;  // "text: delimiter ';', decimal ','", "xlsx: sheet 'Messung'"
  std::string encoding_note;  // ", latin-1, CRLF" (text)
};

GridSource load_grid(const fs::path& path, DataType type, const Sidecar& s) {
  const std::string file = path.string();
  GridSource g;
  if (type == DataType::text) {
    io::TextLines text = io::decode_text(io::read_text_file_bytes(path), file, s.fmt.encoding);
    if (text.lines.empty() || (text.lines.size() == 1 && text.lines[0].empty()))
      throw Error(Location{file}, "empty file: expected a header row naming the columns");
    g.encoding_note = std::string(", ") + io::to_string(text.encoding) + (text.bom ? " with BOM" : "") + (text.crlf ? ", CRLF" : "");
    g.grid = io::grid_from_text(std::move(text), s.fmt.delimiter);  // the lines move into the grid, not copied
    const io::TextFormat& f = s.fmt;
    std::string n = "text: delimiter " + io::delimiter_label(f.delimiter) + ", decimal '" + std::string(1, f.decimal) + "'";
    if (f.thousands) n += ", thousands '" + std::string(1, f.thousands) + "'";
    g.format_note = n;
  } else if (type == DataType::xlsx) {
    std::string sheet;
    g.grid = io::read_xlsx(path, s.sheet, &sheet);
    g.format_note = "xlsx: sheet '" + sheet + "'";
  } else {
    std::string key;
    g.grid = io::read_json_rows(path, s.key, &key);
    g.format_note = "json: " + (key.empty() ? std::string("the top array") : "the array '" + key + "'");
  }
  return g;
}

// The record's samples from a grid: the channels' columns (by name or number), the rows between
// header and footer, time as the sidecar says it is written, gaps left out and listed.
void read_grid(const fs::path& path, DataType type, const Sidecar& s, Measurement& m, std::array<std::vector<double>, 3>& raw,
               std::vector<long>& lines) {
  const std::string file = path.string();
  const GridSource src = load_grid(path, type, s);
  const io::Grid& g = src.grid;
  const io::TextFormat& f = s.fmt;
  const io::Layout layout{f.header_line, f.unit_row, f.data_line, f.footer_lines};
  const io::DataRows d = io::data_rows(g, layout, file);
  const std::string word = g.row_word;
  size_t ncol = d.rows.empty() ? 0 : g.rows[d.rows.front()].size();
  std::vector<std::string> cells, unit_cells;
  if (f.header_line > 0) {
    const size_t h = static_cast<size_t>(f.header_line - 1);
    cells = io::row_texts(g, h, ncol);
    if (f.unit_row) {
      if (h + 1 >= g.rows.size()) throw Error(Location{file, f.header_line + 1}, "the sidecar declares a unit row, the file ends");
      unit_cells = io::row_texts(g, h + 1, cells.size());
    }
  }
  std::array<size_t, 3> col{};
  for (size_t c = 0; c < 3; ++c) {
    if (!s.ch[c].present()) continue;
    std::optional<size_t> i = s.ch[c].column;
    if (i && f.header_line > 0 && *i >= cells.size())
      throw Error(Location{file, f.header_line, s.ch[c].label(), std::nullopt, Named::column}, "the header has " + std::to_string(cells.size()) + " columns");
    if (!i) {
      if (f.header_line == 0)
        throw Error(Location{file, std::nullopt, s.ch[c].name, std::nullopt, Named::column},
                    "the file has no header (header_line = 0): name the " + key_of(c) + " channel by its column number, " + key_of(c) + " = 1");
      i = io::find_column(cells, s.ch[c].name);
      if (!i) throw Error(Location{file, f.header_line, s.ch[c].name, std::nullopt, Named::column}, "column not found in the header row" + missing_column_hint(g, s, cells, s.ch[c].name));
    }
    for (size_t e = 0; e < c; ++e)
      if (s.ch[e].present() && col[e] == *i)
        throw Error(Location{file, f.header_line, s.ch[c].label(), static_cast<long>(*i + 1), Named::column}, "column named twice: the " + key_of(e) + " and " +
                                                                   key_of(c) + " channels are the same column");
    col[c] = *i;
    std::string note = key_of(c) + ": column " + std::to_string(*i + 1);
    if (*i < cells.size()) note += " '" + cells[*i] + "'";
    if (c == 0 && s.time == TimeMode::stamps) note += ", clock stamps (sidecar), seconds from the first sample";
    else if (c == 0 && s.time == TimeMode::serial_days) note += ", spreadsheet serial days (sidecar), seconds from the first sample";
    else {
      note += ", " + std::string(s.ch[c].unit.name) + " (sidecar";
      if (*i < cells.size()) {
        const auto hc = io::parse_header_cell(cells[*i]);
        check_file_unit(s, c, hc.unit, "the " + hc.unit_from + " '" + cells[*i] + "'", file, m, note);
      }
      if (f.unit_row && *i < unit_cells.size())
        check_file_unit(s, c, unit_cells[*i], "the unit row (" + word + " " + std::to_string(f.header_line + 1) + ")", file, m, note);
      note += ")";
    }
    m.format_notes.push_back(note);
  }
  if (s.time == TimeMode::rate) m.format_notes.push_back("time: none in the file; " + format_time(1.0 / s.dt) + " Hz from the sidecar's [format] rate");
  const io::NumberFormat nf = f.numbers();
  std::vector<io::Stamp> stamps;
  std::vector<double> days;
  size_t index = 0, gap_rows = 0;
  for (size_t k : d.rows) {
    const io::Row& row = g.rows[k];
    const long line = static_cast<long>(k + 1);
    size_t used = row.size();
    while (used > 0 && used > ncol && row[used - 1].text.empty() && !row[used - 1].value) --used;  // a trailing delimiter
    if (f.header_line > 0 && !cells.empty() && used > std::max(cells.size(), ncol))
      throw Error(Location{file, line}, word + " has more cells than the header has columns");
    double t = 0;
    std::optional<std::string> gap_channel, gap_marker;
    for (size_t c = 0; c < 3; ++c) {
      if (c == 0 && s.time == TimeMode::rate) {
        t = static_cast<double>(index) * s.dt;
        continue;
      }
      if (!s.ch[c].present()) continue;
      const Location where{file, line, s.ch[c].label(), static_cast<long>(col[c] + 1), Named::column};
      if (col[c] >= row.size())
        throw Error(Location{file, line}, "short " + word + ": " + std::to_string(row.size()) + " cells, the " + key_of(c) + " channel is column " +
                                              std::to_string(col[c] + 1));
      const io::Cell& cell = row[col[c]];
      if (c == 0 && s.time == TimeMode::stamps) {
        const auto st = io::parse_stamp(cell.text);
        if (!st) throw Error(where, "'" + cell.text + "' is not a time stamp (expected 2026-11-03 09:41:17.250, ISO 8601 with T, or 09:41:17.250)");
        stamps.push_back(*st);
        continue;
      }
      const io::CellClass kind = io::classify(cell, nf);
      if (kind == io::CellClass::gap) {
        if (c == 0) throw Error(where, "the time of this sample is missing ('" + cell.text + "'): a sample without its time cannot be placed");
        if (!gap_channel) gap_channel = key_of(c), gap_marker = cell.text;
        raw[c].push_back(std::nan(""));
        continue;
      }
      if (kind != io::CellClass::number) throw Error(where, not_a_number(cell, f, lines.empty()));
      const double v = *io::cell_value(cell, nf);
      if (c == 0 && s.time == TimeMode::serial_days) days.push_back(v);
      raw[c].push_back(v);
    }
    if (s.time == TimeMode::rate) raw[0].push_back(t);
    lines.push_back(line);
    if (gap_channel) m.gaps.push_back(Gap{0.0, line, *gap_channel, *gap_marker}), ++gap_rows;
    ++index;
  }
  // Time as seconds on the record's axis.
  if (s.time == TimeMode::stamps) {
    std::vector<size_t> rolls;
    raw[0] = io::seconds_from_first(stamps, &rolls);
    for (size_t r : rolls) m.format_notes.push_back("time: the clock passed midnight at " + word + " " + std::to_string(lines[r]) + " (carried into the next day)");
  } else if (s.time == TimeMode::serial_days && !days.empty()) {
    const double d0 = days.front();
    for (double& v : raw[0]) v = (v - d0) * io::kSecondsPerDay;
  }
  std::string layout_note = src.format_note;
  if (f.header_line > 0) layout_note += ", header " + word + " " + std::to_string(f.header_line);
  else layout_note += ", no header (data from " + word + " " + std::to_string(f.data_line) + ")";
  if (f.header_line > 1) layout_note += " (" + std::to_string(f.header_line - 1) + " preamble " + word + "s)";
  if (f.unit_row) layout_note += ", unit row";
  if (f.footer_lines > 0) layout_note += ", " + std::to_string(f.footer_lines) + " footer " + word + (f.footer_lines > 1 ? "s" : "");
  if (!d.comments.empty()) layout_note += ", " + std::to_string(d.comments.size()) + " comment " + word + (d.comments.size() > 1 ? "s" : "") + " skipped";
  layout_note += src.encoding_note;
  m.format_notes.insert(m.format_notes.begin(), layout_note);
  if (gap_rows > 0 && static_cast<double>(gap_rows) > kMaxGapShare * static_cast<double>(lines.size()))
    throw Error(Location{file, m.gaps.front().row}, std::to_string(gap_rows) + " of " + std::to_string(lines.size()) + " samples are gaps (" +
                                                        format_time(100.0 * static_cast<double>(gap_rows) / static_cast<double>(lines.size())) +
                                                        " %, the first here): more than the " + format_time(100 * kMaxGapShare) +
                                                        " % a fit may leave out; this is no record to fit");
}

// Rows with a gap leave the record (never interpolated); each is listed with its time.
void drop_gap_rows(Measurement& m, std::array<std::vector<double>, 3>& raw, std::vector<long>& lines) {
  if (m.gaps.empty()) return;
  std::array<std::vector<double>, 3> kept;
  std::vector<long> kept_lines;
  size_t g = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const bool gap = g < m.gaps.size() && m.gaps[g].row == lines[i];
    if (gap) {
      m.gaps[g++].t = raw[0][i];
      continue;
    }
    for (size_t c = 0; c < 3; ++c)
      if (i < raw[c].size()) kept[c].push_back(raw[c][i]);
    kept_lines.push_back(lines[i]);
  }
  raw = std::move(kept), lines = std::move(kept_lines);
}

// ---------------------------------------------------------------- binary files

void read_binary(const fs::path& path, io::BinaryKind kind, const Sidecar& s, Measurement& m,
                 std::array<std::vector<double>, 3>& raw) {
  for (size_t c = 0; c < 3; ++c)
    if (s.ch[c].column) throw Error(s.ch[c].unit_where, "channels by column number are for text, .xlsx and JSON files: name the " + key_of(c) + " dataset or variable");
  if (s.time != TimeMode::seconds) throw Error(Location{path.string()}, "[format] time and rate are for text, .xlsx and JSON files");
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
      throw Error(where(i), "time is not strictly increasing (" + format_time(m.t[i - 1]) + " s then " + format_time(m.t[i]) + " s)" +
                                (dt[i - 1] < 0 ? ": the time goes backwards" : ": two samples at one time"));
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double h = sorted[sorted.size() / 2];
  m.sample_rate = 1.0 / h;
  // A step the rows left out do not explain is a jump of the clock: the record is not one run.
  auto rows_between = [&](size_t i) { return lines.empty() ? 1L : lines[i + 1] - lines[i]; };
  double worst = 0, jitter2 = 0;
  size_t worst_i = 0, regular = 0;
  for (size_t i = 0; i < dt.size(); ++i) {
    const long skipped = std::max(1L, rows_between(i));
    const double expect = h * static_cast<double>(skipped);
    if (dt[i] > 10.0 * expect && dt[i] - expect > 10.0 * h)
      throw Error(where(i + 1), "the time jumps by " + format_time(dt[i]) + " s (" + format_time(m.t[i]) + " s then " + format_time(m.t[i + 1]) +
                                    " s) where the median step is " + format_time(h) + " s: expected one continuous run (split the file at the jump)");
    if (skipped == 1) jitter2 += (dt[i] - h) * (dt[i] - h), ++regular;
    if (skipped == 1 && std::abs(dt[i] - h) > worst) worst = std::abs(dt[i] - h), worst_i = i;
  }
  const double jitter = regular ? std::sqrt(jitter2 / static_cast<double>(regular)) : 0.0;
  if (jitter > 1e-6 * h) {
    std::ostringstream j;
    j << "sampling: median step " << h << " s, jitter " << jitter * 1e6 << " us rms (" << 100.0 * jitter / h << " % of the step)";
    m.format_notes.push_back(j.str());
  }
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
  for (const char* ext : {".csv", ".txt", ".dat", ".asc", ".tsv", ".h5", ".hdf5", ".mat", ".xlsx", ".json"}) {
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
  const auto sheet = io::sheet_kind(data);
  const DataType type = sc.type ? *sc.type
                        : kind  ? (*kind == io::BinaryKind::hdf5 ? DataType::hdf5 : DataType::mat)
                        : sheet ? (*sheet == io::SheetKind::xlsx ? DataType::xlsx : DataType::json)
                                : DataType::text;
  if (type == DataType::text || type == DataType::xlsx || type == DataType::json) {
    if (type == DataType::xlsx && sheet != io::SheetKind::xlsx)
      throw Error(Location{file}, "the sidecar's [format] type says xlsx, the file is not a zip workbook");
    read_grid(data, type, sc, m, raw, lines);
  } else {
    const auto want = type == DataType::hdf5 ? io::BinaryKind::hdf5 : io::BinaryKind::mat;
    if (kind != want)
      throw Error(Location{file}, std::string("the sidecar's [format] type says ") + io::to_string(want) + ", the file is " +
                                      (kind ? io::to_string(*kind) : "not a binary file uicfit reads"));
    read_binary(data, want, sc, m, raw);
  }
  drop_gap_rows(m, raw, lines);
  auto scaled = [&](size_t c) {
    std::vector<double> v = std::move(raw[c]);
    const double k = c == 0 && sc.time != TimeMode::seconds ? 1.0 : sc.ch[c].unit.to_si;
    for (double& x : v) x *= k;
    return v;
  };
  m.t = scaled(0), m.x = scaled(1), m.force = scaled(2);
  for (auto& g : m.gaps) g.t *= sc.time != TimeMode::seconds ? 1.0 : sc.ch[0].unit.to_si;
  if (!m.gaps.empty()) {
    std::string n = std::to_string(m.gaps.size()) + " row" + (m.gaps.size() > 1 ? "s" : "") + " with a gap left out of the record and the residuals (never interpolated):";
    for (size_t i = 0; i < m.gaps.size() && i < 12; ++i)
      n += (i ? "," : "") + std::string(" ") + m.gaps[i].channel + " at " + format_time(m.gaps[i].t) + " s (line " + std::to_string(m.gaps[i].row) +
           ", '" + m.gaps[i].marker + "')";
    if (m.gaps.size() > 12) n += ", ...";
    m.warnings.push_back(file + ": " + n);
  }
  m.windows = sc.windows;
  check_time_axis(m, file, lines);
  return m;
}

Measurement cut_window(const Measurement& m, const Window& w) {
  Measurement out = m;
  out.name = w.name;
  out.windows.clear();
  out.t.clear(), out.x.clear(), out.force.clear(), out.gaps.clear();
  for (size_t i = 0; i < m.t.size(); ++i) {
    if (m.t[i] < w.start || m.t[i] > w.end) continue;
    out.t.push_back(m.t[i]), out.x.push_back(m.x[i]);
    if (i < m.force.size()) out.force.push_back(m.force[i]);
  }
  for (const auto& g : m.gaps)
    if (g.t >= w.start && g.t <= w.end) out.gaps.push_back(g);
  if (out.t.size() < kMinSamples)
    throw Error(Location{m.toml_path.string(), std::nullopt, w.name, std::nullopt, Named::key},
                "the window " + format_time(w.start) + " to " + format_time(w.end) + " s holds " + std::to_string(out.t.size()) +
                    " samples: expected at least " + std::to_string(kMinSamples) + " (the recording runs " + format_time(m.t.front()) + " to " +
                    format_time(m.t.back()) + " s)");
  out.format_notes.push_back("window '" + w.name + "': " + format_time(w.start) + " to " + format_time(w.end) + " s of the recording");
  return out;
}

std::vector<Measurement> read_tests(const fs::path& path) {
  Measurement m = read_measurement(path);
  if (m.windows.empty()) return {std::move(m)};
  std::vector<Measurement> out;
  for (const auto& w : m.windows) out.push_back(cut_window(m, w));
  return out;
}

}  // namespace uicfit
