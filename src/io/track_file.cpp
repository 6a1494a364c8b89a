#include "io/track_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/strings.hpp"
#include "io/dialect.hpp"
#include "io/text_file.hpp"
#include "io/toml_util.hpp"

namespace uicfit::io {

namespace {
namespace fs = std::filesystem;

enum Col { kChainage, kAlignment, kVertical, kCrossLevel, kGauge, kCols };
constexpr const char* kKeys[kCols] = {"chainage", "alignment", "vertical", "cross_level", "gauge"};

// Names a recording car's export gives each column (lower case, UTF-8), English and German.
const std::vector<std::string>& aliases(int c) {
  static const std::array<std::vector<std::string>, kCols> a = {{
      {"chainage", "s", "position", "station", "km", "kilometer", "kilometrierung", "streckenkilometer", "lage", "ort"},
      {"alignment", "lateral", "richtung", "pfeilhöhe", "pfeilhoehe", "seitenlage"},
      {"vertical", "level", "longitudinal level", "höhe", "hoehe", "längshöhe", "laengshoehe", "höhenlage"},
      {"cross_level", "cross-level", "crosslevel", "cross level", "cant", "überhöhung", "ueberhoehung", "querhöhe", "querhoehe"},
      {"gauge", "spurweite", "spur"},
  }};
  return a[static_cast<size_t>(c)];
}

// Lower case for ASCII (lower_ascii) and the German capitals (UTF-8 'Ä' 'Ö' 'Ü' -> 'ä' 'ö' 'ü').
std::string lower(std::string_view text) {
  std::string s = lower_ascii(text);
  for (size_t i = 0; i + 1 < s.size(); ++i)
    if (static_cast<unsigned char>(s[i]) == 0xC3) {
      const auto v = static_cast<unsigned char>(s[i + 1]);
      if (v == 0x84 || v == 0x96 || v == 0x9C) s[i + 1] = static_cast<char>(v + 0x20);
      ++i;
    }
  return s;
}

// The column a header cell names: by its name without the unit, or the whole cell when it is all name.
std::optional<int> column_kind(const HeaderCell& cell) {
  const std::string n = lower(cell.name.empty() ? cell.text : cell.name);
  for (int c = 0; c < kCols; ++c)
    for (const auto& a : aliases(c))
      if (n == a) return c;
  return std::nullopt;
}

// SI factor of a unit as a track file writes it: the chainage in m or km, the rest in mm or m, the
// lengths' factors and spellings from the units' one declaration (io/units.hpp), km beside them.
std::optional<double> factor(int c, const std::string& unit) {
  if (c == kChainage && lower(unit) == "km") return 1e3;
  const auto u = find_unit(Quantity::length, unit);
  if (!u || (u->name != "m" && (c == kChainage || u->name != "mm"))) return std::nullopt;
  return u->to_si;
}
std::string units_of(int c) { return c == kChainage ? "m | km" : "mm | m"; }

struct Layout {
  TextFormat format;
  bool encoding_declared = false;
  std::array<std::optional<std::string>, kCols> units;  // from the sidecar's [units]
  fs::path sidecar;
};

Layout read_layout(const fs::path& path) {
  Layout L;
  fs::path side = path;
  side.replace_extension(".toml");
  if (side == path || !fs::exists(side)) return L;
  L.sidecar = side;
  const auto doc = TomlDoc::parse_file(side);
  // A rig record given as a track file brings its own sidecar: say what it is, not which key is unknown.
  for (const char* rig : {"test", "rig", "channels"})
    if (doc.root().contains(rig))
      throw Error(Location{side.string()}, std::string("track geometry: this sidecar has a [") + rig +
                                               "] table: it is a rig record's, and " + path.filename().string() +
                                               " a rig recording, not a track file (a track file's sidecar holds only [format] and [units])");
  doc.only_tables({"format", "units"});
  if (const auto* f = doc.table_opt("format")) {
    doc.only_keys(*f, "format", {"delimiter", "decimal", "header_line", "unit_row", "encoding"});
    read_text_format(doc, *f, L.format);
    L.encoding_declared = f->contains("encoding");
  }
  if (const auto* u = doc.table_opt("units")) {
    doc.only_keys(*u, "units", {"chainage", "alignment", "vertical", "cross_level", "gauge"});
    for (int c = 0; c < kCols; ++c)
      if (auto v = doc.string_opt(*u, "units", kKeys[c])) {
        if (!factor(c, *v)) throw Error(doc.where(u->get(kKeys[c]), std::string("units.") + kKeys[c]), "unknown unit '" + *v + "': expected " + units_of(c));
        L.units[static_cast<size_t>(c)] = *v;
      }
  }
  return L;
}

struct Columns {
  std::array<std::optional<size_t>, kCols> index;
  std::array<double, kCols> factor{};
};

// Each column by its name, its unit from the sidecar, the header cell or the unit row.
Columns find_columns(const std::vector<HeaderCell>& header, const std::vector<std::string>& unit_row, const Layout& L, const std::string& file,
                     long header_line, std::vector<std::string>& notes) {
  Columns C;
  for (size_t i = 0; i < header.size(); ++i) {
    const auto k = column_kind(header[i]);
    if (!k) continue;
    const auto c = static_cast<size_t>(*k);
    if (C.index[c])
      throw Error(Location{file, header_line, header[i].text, static_cast<long>(i + 1), Named::column},
                  std::string("track geometry: a second ") + kKeys[c] + " column");
    C.index[c] = i;
    std::string unit = header[i].unit, from = header[i].unit_from;
    if (i < unit_row.size() && !unit_row[i].empty()) unit = unit_row[i], from = "unit row";
    if (L.units[c]) unit = *L.units[c], from = "sidecar " + L.sidecar.filename().string();
    if (unit.empty())
      throw Error(Location{file, header_line, header[i].text, static_cast<long>(i + 1), Named::column},
                  std::string("track geometry: the ") + kKeys[c] + " column states no unit (expected " + units_of(*k) +
                      " in the header cell, a unit row or the sidecar's [units] " + kKeys[c] + ")");
    const auto f = factor(*k, unit);
    if (!f)
      throw Error(Location{file, header_line, header[i].text, static_cast<long>(i + 1), Named::column},
                  std::string("track geometry: '") + unit + "' is not a unit of the " + kKeys[c] + " (expected " + units_of(*k) + ")");
    C.factor[c] = *f;
    notes.push_back(std::string(kKeys[c]) + ": column " + std::to_string(i + 1) + " '" + header[i].text + "' in " + unit + " (" + from + ")");
  }
  for (int c = 0; c < kGauge; ++c)
    if (!C.index[static_cast<size_t>(c)]) {
      std::string names;
      for (const auto& h : header) names += (names.empty() ? "'" : ", '") + h.text + "'";
      throw Error(Location{file, header_line}, std::string("track geometry: no ") + kKeys[c] + " column among " + names +
                                                   " (expected chainage, alignment, vertical and cross-level columns, English or German)");
    }
  return C;
}

// The values against what running track and a recording car can give (kTrackRanges).
void check_plausible(const TrackGeometry& g, const std::string& file, const Columns& C) {
  std::vector<double> steps;
  for (size_t i = 1; i < g.s.size(); ++i) steps.push_back(g.s[i] - g.s[i - 1]);
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
  const double step = steps[steps.size() / 2];
  const ParamSpec& st = kTrackRanges[0];
  if (!st.admits(step)) {
    const bool km = C.factor[kChainage] == 1.0 && step * 1e3 >= st.min && step * 1e3 <= st.max;
    throw Error(Location{file}, "track geometry: the rows are " + num::shown(step, "m", 3) + " apart (median), outside " +
                                    num::plain(st.min) + " to " + num::plain(st.max) + " m (" + std::string(st.doc) + ")" +
                                    (km ? ": the chainage reads as kilometres, state its unit as km" : ": check the chainage's unit"));
  }
  const ParamSpec& ir = kTrackRanges[1];
  for (auto [name, v] : {std::pair{"alignment", &g.alignment}, std::pair{"vertical", &g.vertical}, std::pair{"cross_level", &g.cross_level},
                         std::pair{"gauge", &g.gauge}}) {
    double m = 0;
    for (double x : *v) m = std::max(m, std::abs(x));
    if (!ir.admits(m))
      throw Error(Location{file}, std::string("track geometry: the ") + name + " reaches " + num::shown(m, "m", 3) + ", more than " +
                                      num::plain(ir.max) + " m (" + std::string(ir.doc) + "): millimetres under a metre unit?");
  }
}

// The dialect from the file, tolerant of bad rows (they are refused later with their line): the
// header is the first line that, split at ',' ';' or tab, names a chainage and an alignment column;
// the decimal mark is ',' when the delimiter is not and a data cell reads only with it; a unit row
// is a line under the header with no number and at least one unit.
struct Detected {
  TextFormat format;
  std::vector<HeaderCell> header;
  std::vector<std::string> unit_row;
};
Detected detect(const TextLines& text, const std::string& file, std::vector<std::string>& notes) {
  for (size_t k = 0; k < text.lines.size() && k < 200; ++k)
    for (char d : {';', '\t', ','}) {
      std::vector<HeaderCell> h;
      for (const auto& c : split_cells(text.lines[k], d)) h.push_back(parse_header_cell(c));
      bool chainage = false, alignment = false;
      for (const auto& c : h) {
        const auto kind = column_kind(c);
        chainage |= kind == kChainage, alignment |= kind == kAlignment;
      }
      if (!chainage || !alignment) continue;
      Detected D;
      D.format.delimiter = d, D.format.header_line = static_cast<long>(k + 1), D.header = std::move(h);
      size_t data = k + 1;
      if (data < text.lines.size()) {
        const auto cells = split_cells(text.lines[data], d);
        // No cell a number and some cell a unit: a unit row, its cells each checked as its column's
        // unit later (an unknown one, "inch", is refused there by name, not taken for no unit).
        const auto is_unit = [](const std::string& c) { return any_unit(c) || lower(c) == "km"; };
        const bool units = std::none_of(cells.begin(), cells.end(), [](const std::string& c) { return parse_number(c, '.') || parse_number(c, ','); }) &&
                           std::any_of(cells.begin(), cells.end(), is_unit);
        if (units && !cells.empty()) D.format.unit_row = true, D.unit_row = cells, ++data;
      }
      for (size_t r = data; r < text.lines.size() && r < data + 20 && d != ','; ++r)
        for (const auto& c : split_cells(text.lines[r], d))
          if (!parse_number(c, '.') && parse_number(c, ',')) D.format.decimal = ',';
      notes.push_back("delimiter " + delimiter_label(d) + ", decimal '" + std::string(1, D.format.decimal) + "', header line " +
                      std::to_string(k + 1) + (k ? " (" + std::to_string(k) + " preamble lines)" : "") + (D.format.unit_row ? ", unit row" : "") +
                      ", " + to_string(text.encoding) + (text.crlf ? ", CRLF" : "") + " (detected)");
      return D;
    }
  throw Error(Location{file}, "track geometry: no header line naming a chainage and an alignment column (expected chainage, alignment, "
                              "vertical and cross-level columns, English or German, e.g. chainage_m,alignment_mm,vertical_mm,cross_level_mm)");
}

}  // namespace

TrackGeometry read_track_geometry(const fs::path& path) {
  const std::string file = path.string();
  const Layout L = read_layout(path);
  const TextLines text = decode_text(read_text_file_bytes(path), file, L.encoding_declared ? std::optional(L.format.encoding) : std::nullopt);
  TrackGeometry g;
  TextFormat f = L.format;
  std::vector<HeaderCell> header;
  std::vector<std::string> unit_row;
  if (L.sidecar.empty()) {  // the dialect from the file
    Detected D = detect(text, file, g.notes);
    f = D.format, header = std::move(D.header), unit_row = std::move(D.unit_row);
  } else {
    const auto h = static_cast<size_t>(f.header_line - 1);
    if (h >= text.lines.size()) throw Error(Location{file}, "track geometry: the file ends before the header line " + std::to_string(f.header_line));
    const size_t data = h + 1 + (f.unit_row ? 1 : 0);
    const size_t ncol = data < text.lines.size() ? split_cells(text.lines[data], f.delimiter).size() : 0;
    for (const auto& c : split_header(text.lines[h], f.delimiter, ncol)) header.push_back(parse_header_cell(c));
    if (f.unit_row && h + 1 < text.lines.size()) unit_row = split_header(text.lines[h + 1], f.delimiter, header.size());
    g.notes.push_back("dialect from the sidecar " + L.sidecar.string());
  }
  const Columns C = find_columns(header, unit_row, L, file, f.header_line, g.notes);
  const size_t first = static_cast<size_t>(f.header_line) + (f.unit_row ? 1 : 0);
  for (size_t k = first; k < text.lines.size(); ++k) {
    const auto& l = text.lines[k];
    const auto nb = l.find_first_not_of(" \t");
    if (nb == std::string::npos || l[nb] == '#') continue;
    const long ln = static_cast<long>(k + 1);
    const auto row = split_cells(l, f.delimiter);
    std::array<double, kCols> v{};
    for (int c = 0; c < kCols; ++c) {
      const auto& i = C.index[static_cast<size_t>(c)];
      if (!i) continue;
      const std::string name = header[*i].text;
      if (*i >= row.size()) throw Error(Location{file, ln}, "track geometry: short row, the " + std::string(kKeys[c]) + " column is " + std::to_string(*i + 1));
      const auto x = parse_number(row[*i], f.decimal);
      if (!x || !std::isfinite(*x))
        throw Error(Location{file, ln, name, static_cast<long>(*i + 1), Named::column}, "track geometry: expected a number, got '" + row[*i] + "'");
      v[static_cast<size_t>(c)] = *x * C.factor[static_cast<size_t>(c)];
    }
    if (!g.s.empty() && !(v[kChainage] > g.s.back()))
      throw Error(Location{file, ln, header[*C.index[kChainage]].text, static_cast<long>(*C.index[kChainage] + 1), Named::column},
                  "track geometry: the chainage must increase (" + num::with_unit(v[kChainage], "m", 8) + " after " + num::with_unit(g.s.back(), "m", 8) + ")");
    g.s.push_back(v[kChainage]);
    g.alignment.push_back(v[kAlignment]), g.vertical.push_back(v[kVertical]), g.cross_level.push_back(v[kCrossLevel]);
    if (C.index[kGauge]) g.gauge.push_back(v[kGauge]);
  }
  if (g.s.size() < 2) throw Error(Location{file}, "track geometry: expected at least two rows of data");
  check_plausible(g, file, C);
  return g;
}

void check_track_covers(const TrackGeometry& g, const fs::path& path, double s0, double s1) {
  if (s0 >= g.s.front() && s1 <= g.s.back()) return;
  throw Error(Location{path.string()}, "track geometry: the run covers s = " + num::plain(s0, 6) + " to " + num::with_unit(s1, "m", 6) +
                                           " (both wheelsets), the file " + num::plain(g.s.front(), 6) + " to " + num::with_unit(g.s.back(), "m", 6) +
                                           ": shorten the run (--duration) or give a file that covers it");
}

}  // namespace uicfit::io
