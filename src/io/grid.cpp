#include "io/grid.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <regex>

#include "common/error.hpp"
#include "common/strings.hpp"
#include "io/timestamp.hpp"

namespace uicfit::io {

bool is_gap_marker(std::string_view cell) {
  static constexpr std::string_view kMarkers[] = {
      "", "nan", "-nan", "+nan", "-", "--", "n/a", "na", "#n/a", "#nv", "null", "none", "---",
      // overload and range markers of DAQ programs and their exports
      "ovl", "+ovl", "-ovl", "overload", "overflow", "underflow", "overrange", "underrange", "over", "under",
      "inf", "+inf", "-inf", "infinity", "-infinity", "1.#inf", "-1.#inf", "1.#qnan", "####", "*****", "#####"};
  const std::string l = lower_ascii(trim_view(cell));
  if (std::find(std::begin(kMarkers), std::end(kMarkers), l) != std::end(kMarkers)) return true;
  return l.size() >= 3 && std::all_of(l.begin(), l.end(), [](char c) { return c == '#'; });
}

Grid grid_from_text(TextLines text, char delimiter) {
  Grid g;
  g.lines = std::move(text.lines);
  g.delimiter = delimiter;
  g.rows.reserve(g.lines.size());
  for (const auto& l : g.lines) {
    Row r;
    if (l.find_first_not_of(" \t") != std::string::npos)
      for (auto& c : split_cells(l, delimiter)) r.push_back(Cell{std::move(c), std::nullopt, false});
    g.rows.push_back(std::move(r));
  }
  return g;
}

std::optional<double> cell_value(const Cell& c, const NumberFormat& f) {
  if (c.value) return c.value;
  if (is_gap_marker(c.text)) return std::nullopt;
  return parse_number(c.text, f);
}

CellClass classify(const Cell& c, const NumberFormat& f) {
  if (c.value) return std::isfinite(*c.value) ? CellClass::number : CellClass::gap;
  if (is_gap_marker(c.text)) return CellClass::gap;
  if (parse_number(c.text, f)) return CellClass::number;
  if (parse_stamp(c.text)) return CellClass::stamp;
  return CellClass::text;
}

bool is_blank_row(const Row& r) {
  return std::all_of(r.begin(), r.end(), [](const Cell& c) { return !c.value && trim_view(c.text).empty(); });
}

bool is_comment_row(const Row& r) {
  if (r.empty() || r[0].value) return false;
  const auto t = trim_view(r[0].text);
  return t.starts_with('#') || t.starts_with('%') || t.starts_with("//");
}

namespace {

std::string num_text(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

bool data_row(const Row& r, const NumberFormat& f, size_t* thousands = nullptr, size_t* commas = nullptr) {
  if (r.size() < 2) return false;
  size_t values = 0;
  for (const auto& c : r) {
    const CellClass k = classify(c, f);
    if (k == CellClass::text) return false;
    if (k == CellClass::number || k == CellClass::stamp) ++values;
    if (!c.value && k == CellClass::number) {
      if (thousands && f.thousands && c.text.find(f.thousands) != std::string::npos) ++*thousands;
      if (commas && c.text.find(',') != std::string::npos) ++*commas;
    }
  }
  return values > 0;
}

struct Block {
  size_t first = 0, last = 0, rows = 0, ncol = 0;
  size_t thousands = 0, commas = 0;
};

// The longest run of data rows of one width; blank and comment rows inside do not break it.
Block longest_block(const Grid& g, const NumberFormat& f) {
  Block best, cur;
  for (size_t k = 0; k < g.rows.size(); ++k) {
    const Row& r = g.rows[k];
    if (is_blank_row(r) || (cur.rows > 0 && is_comment_row(r))) continue;
    size_t th = 0, cm = 0;
    if (data_row(r, f, &th, &cm) && (cur.rows == 0 || r.size() == cur.ncol)) {
      if (cur.rows == 0) cur = Block{k, k, 0, r.size(), 0, 0};
      cur.last = k, ++cur.rows, cur.thousands += th, cur.commas += cm;
    } else {
      if (cur.rows > best.rows) best = cur;
      cur = Block{};
      if (data_row(r, f, &th, &cm)) cur = Block{k, k, 1, r.size(), th, cm};
    }
  }
  if (cur.rows > best.rows) best = cur;
  return best;
}

bool unit_like(std::string_view cell) {
  const auto t = trim_view(cell);
  return !t.empty() && any_unit(t).has_value();
}

}  // namespace

std::vector<std::string> row_texts(const Grid& g, size_t k, size_t ncol) {
  if (g.delimiter != 0 && k < g.lines.size()) return split_header(g.lines[k], g.delimiter, ncol);
  std::vector<std::string> out;
  for (const auto& c : g.rows[k]) out.push_back(c.value ? num_text(*c.value) : c.text);
  return out;
}

size_t block_rows(const Grid& g, const NumberFormat& f, bool* thousands_used, bool* comma_used) {
  const Block b = longest_block(g, f);
  if (thousands_used) *thousands_used = b.thousands > 0;
  if (comma_used) *comma_used = b.commas > 0;
  return b.rows;
}

SniffedLayout sniff_layout(const Grid& g, const NumberFormat& f, const std::string& file) {
  const Block b = longest_block(g, f);
  if (b.rows < 3)
    throw Error(Location{file}, "found no block of rows with a number in each of two or more columns: expected a recording "
                                "with one sample per " + g.row_word + " (numbers, time stamps or gaps)");
  SniffedLayout s;
  s.numbers = f;
  s.data_rows = b.rows;
  s.ncol = b.ncol;
  // A trailing delimiter leaves an empty last column: it is no channel.
  while (s.ncol > 2 && [&] {
    for (size_t k = b.first; k <= b.last; ++k)
      if (g.rows[k].size() >= s.ncol && (g.rows[k][s.ncol - 1].value || !trim_view(g.rows[k][s.ncol - 1].text).empty())) return false;
    return true;
  }())
    --s.ncol;
  auto above = [&](size_t k) -> std::optional<size_t> {
    while (k-- > 0)
      if (!is_blank_row(g.rows[k]) && !is_comment_row(g.rows[k])) return k;
    return std::nullopt;
  };
  auto numeric = [&](size_t k) {
    return std::any_of(g.rows[k].begin(), g.rows[k].end(), [&](const Cell& c) { return classify(c, f) == CellClass::number; });
  };
  auto names_of = [&](size_t k) {
    auto cells = row_texts(g, k, s.ncol);
    while (cells.size() > s.ncol && trim_view(cells.back()).empty()) cells.pop_back();
    return cells;
  };
  const std::string row = g.row_word;
  std::optional<size_t> h = above(b.first);
  size_t preamble_end = b.first;
  if (h && !numeric(*h) && g.rows[*h].size() > 1) {
    auto cells = names_of(*h);
    const bool units = std::any_of(cells.begin(), cells.end(), unit_like) && std::all_of(cells.begin(), cells.end(), [&](const std::string& c) {
                         return trim_view(c).empty() || unit_like(c) || c == "-" || (c.size() > 2 && c.front() == '[');
                       });
    if (units) {
      s.unit_row = cells;
      s.layout.unit_row = true;
      s.notes.push_back("unit row on " + row + " " + std::to_string(*h + 1) + " (detected)");
      h = above(*h);
      if (!h || numeric(*h)) throw Error(Location{file, 1}, "a unit row but no header row above it: expected a " + row + " naming the channels");
      cells = names_of(*h);
    }
    if (cells.size() < s.ncol)
      throw Error(Location{file, static_cast<long>(*h + 1)}, "the header " + row + " has " + std::to_string(cells.size()) + " names for " +
                                                               std::to_string(s.ncol) + " columns of numbers" +
                                                               (g.delimiter ? " (delimiter " + delimiter_label(g.delimiter) + ")" : std::string()));
    for (size_t i = 0; i < s.ncol; ++i) s.header.push_back(parse_header_cell(cells[i]));
    s.layout.header_row = static_cast<long>(*h + 1);
    preamble_end = *h;
    s.notes.insert(s.notes.begin(), "header " + row + " " + std::to_string(*h + 1) + " (detected" +
                                        (*h == 0 ? std::string(")") : ": " + std::to_string(*h) + " preamble " + row + "s above it)"));
  } else {
    s.layout.header_row = 0;
    s.layout.data_row = static_cast<long>(b.first + 1);
    for (size_t i = 0; i < s.ncol; ++i) s.header.push_back(HeaderCell{std::to_string(i + 1), std::to_string(i + 1), "", ""});
    s.notes.insert(s.notes.begin(), "no header " + row + ": the data start on " + row + " " + std::to_string(b.first + 1) +
                                        ", channels by column number 1 to " + std::to_string(s.ncol) + " (detected)");
  }
  for (size_t k = 0; k < preamble_end; ++k) {
    if (k < g.lines.size()) {
      s.preamble.push_back(g.lines[k]);
      continue;
    }
    std::string joined;  // a sheet's or JSON's row, its cells joined by blanks
    for (const auto& c : row_texts(g, k, 0)) joined += (joined.empty() ? "" : " ") + c;
    s.preamble.push_back(joined);
  }
  for (size_t k = b.last + 1; k < g.rows.size(); ++k)
    if (!is_blank_row(g.rows[k])) ++s.layout.footer_rows;
  if (s.layout.footer_rows > 0)
    s.notes.push_back(std::to_string(s.layout.footer_rows) + " footer " + row + (s.layout.footer_rows > 1 ? "s" : "") + " after the data, " +
                      row + " " + std::to_string(b.last + 2) + " on (detected)");
  size_t comments = 0;
  for (size_t k = b.first; k <= b.last; ++k) comments += is_comment_row(g.rows[k]) ? 1 : 0;
  if (comments > 0) s.notes.push_back(std::to_string(comments) + " comment " + row + (comments > 1 ? "s" : "") + " inside the data (left out)");
  return s;
}

DataRows data_rows(const Grid& g, const Layout& l, const std::string& file) {
  DataRows d;
  const size_t n = g.rows.size();
  size_t first = l.data_row > 0 ? static_cast<size_t>(l.data_row - 1) : static_cast<size_t>(l.header_row) + (l.unit_row ? 1 : 0);
  if (l.header_row > 0 && static_cast<size_t>(l.header_row) > n)
    throw Error(Location{file, static_cast<long>(n)}, "the file ends before the header " + g.row_word + " " + std::to_string(l.header_row) +
                                                          " the sidecar's [format] names");
  size_t end = n;
  for (long left = l.footer_rows; left > 0 && end > first;) {
    --end;
    if (!is_blank_row(g.rows[end])) --left;
  }
  d.first = std::min(first, n), d.end = end;
  for (size_t k = d.first; k < d.end; ++k) {
    if (is_blank_row(g.rows[k])) continue;
    if (is_comment_row(g.rows[k])) d.comments.push_back(k);
    else d.rows.push_back(k);
  }
  return d;
}

namespace {

// The values of a grid's longest block under format f, cell by cell (gaps as NaN).
std::vector<double> block_values(const Grid& g, const NumberFormat& f) {
  const Block b = longest_block(g, f);
  std::vector<double> v;
  for (size_t k = b.first; k < b.first + (b.rows ? b.last - b.first + 1 : 0); ++k)
    if (!is_blank_row(g.rows[k]) && !is_comment_row(g.rows[k]))
      for (const auto& c : g.rows[k]) v.push_back(cell_value(c, f).value_or(std::nan("")));
  return v;
}

bool same_values(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
  return true;
}

// A cell the two formats read differently, for the message.
std::string differing_cell(const Grid& g, const NumberFormat& a, const NumberFormat& b) {
  for (const auto& r : g.rows)
    for (const auto& c : r) {
      const auto x = cell_value(c, a), y = cell_value(c, b);
      if (x && y && *x != *y) return "'" + c.text + "' is " + num_text(*x) + " or " + num_text(*y);
    }
  return "";
}

std::string describe(const NumberFormat& f) {
  std::string s = "decimal '";
  s += f.decimal;
  s += "'";
  s += f.thousands ? std::string(", thousands '") + f.thousands + "'" : std::string(", no thousands mark");
  return s;
}

}  // namespace

SniffedText sniff_text(const TextLines& text, const std::string& file, std::optional<NumberFormat> numbers) {
  struct Candidate {
    char d;
    NumberFormat f;
  };
  std::vector<Candidate> cands;
  for (char d : {';', '\t', ',', ' '})
    for (NumberFormat f : {NumberFormat{'.', 0}, NumberFormat{',', 0}, NumberFormat{',', '.'}, NumberFormat{'.', ','}, NumberFormat{',', ' '},
                           NumberFormat{'.', ' '}, NumberFormat{'.', '\''}, NumberFormat{',', '\''}}) {
      if ((d == ',' && (f.decimal == ',' || f.thousands == ',')) || (d == ' ' && f.thousands == ' ')) continue;
      if (numbers && (numbers->decimal != f.decimal || numbers->thousands != f.thousands)) continue;
      cands.push_back({d, f});
    }
  std::vector<Grid> grids;
  for (char d : {';', '\t', ',', ' '}) grids.push_back(grid_from_text(text, d));
  auto grid_of = [&](char d) -> const Grid& { return grids[d == ';' ? 0 : d == '\t' ? 1 : d == ',' ? 2 : 3]; };
  size_t best_rows = 0;
  std::optional<Candidate> pick;
  std::vector<std::pair<Candidate, size_t>> seen;
  for (const auto& c : cands) {
    bool th = false, comma = false;
    const size_t rows = block_rows(grid_of(c.d), c.f, &th, &comma);
    // A format whose marks the block never uses reads it as a simpler one does.
    if (!numbers && ((c.f.decimal == ',' && !c.f.thousands && !comma) || (c.f.thousands && !th))) continue;
    seen.push_back({c, rows});
    if (rows > best_rows) best_rows = rows, pick = c;
  }
  if (!pick || best_rows < 3)
    throw Error(Location{file}, "found no block of rows with a number in each of two or more columns: expected a recording with one "
                                "sample per line (delimiter ',' ';' tab or blanks, decimal '.' or ',', thousands marks, time stamps, gaps)");
  const Grid& g = grid_of(pick->d);
  if (!numbers) {
    const auto mine = block_values(g, pick->f);
    for (const auto& [c, rows] : seen)
      if (c.d == pick->d && rows == best_rows && (c.f.decimal != pick->f.decimal || c.f.thousands != pick->f.thousands) &&
          !same_values(mine, block_values(g, c.f)))
        throw Error(Location{file}, "the numbers read two ways: " + differing_cell(g, pick->f, c.f) + " (" + describe(pick->f) + ", or " +
                                        describe(c.f) + "): declare it, [format] decimal and thousands in the sidecar, or 'uicfit sidecar "
                                        "--decimal " + std::string(1, pick->f.decimal) + " --thousands " + thousands_name(pick->f.thousands) +
                                        "' (or the other reading's)");
  }
  SniffedText s;
  s.layout = sniff_layout(g, pick->f, file);
  TextFormat& f = s.format;
  f.delimiter = pick->d, f.decimal = pick->f.decimal, f.thousands = pick->f.thousands, f.encoding = text.encoding;
  f.header_line = s.layout.layout.header_row, f.unit_row = s.layout.layout.unit_row;
  f.data_line = s.layout.layout.data_row, f.footer_lines = s.layout.layout.footer_rows;
  std::string mark = "decimal mark '";
  mark += pick->f.decimal;
  mark += "'";
  if (pick->f.thousands) mark += std::string(", thousands separator '") + (pick->f.thousands == ' ' ? "blank" : std::string(1, pick->f.thousands)) + "'";
  mark += numbers ? " (given)" : " (detected)";
  auto& n = s.layout.notes;
  n.insert(n.begin(), std::move(mark));
  n.insert(n.begin(), "delimiter " + delimiter_label(pick->d) + " (detected)");
  n.push_back(std::string("encoding ") + to_string(text.encoding) + (text.bom ? " with BOM" : "") + (text.crlf ? ", CRLF line ends" : "") +
              " (detected" + (text.encoding_why.empty() ? "" : ": " + text.encoding_why) + ")");
  return s;
}

std::optional<StatedRate> rate_in_preamble(const std::vector<std::string>& lines) {
  // Lower-case ASCII, so the names match in any case; "µ" passes as its bytes.
  static const std::regex kRate(
      R"(\b(?:sample ?rate|sampling rate|sampling frequency|sample frequency|samplerate|scan rate|abtastrate|abtastfrequenz|messrate|fs|cz\xc4\x99stotliwo\xc5\x9b\xc4\x87 pr\xc3\xb3bkowania|vzorkovac\xc3\xad frekvence|fr\xc3\xa9quence d'\xc3\xa9chantillonnage|frequenza di campionamento|samplingsfrekvens)\s*[:=;,\t ]\s*([0-9]+(?:[.,][0-9]+)?)\s*(khz|hz|s/s|sps)?\b)");
  static const std::regex kInterval(
      R"(\b(?:dt|delta ?t|sampling interval|sample interval|time step|abtastintervall|abtastzeit|zeitschritt|interval)\s*[:=;,\t ]\s*([0-9]+(?:[.,][0-9]+)?(?:e[-+]?[0-9]+)?)\s*(ms|us|\xc2\xb5s|s)?\b)");
  for (const auto& raw : lines) {
    std::string l = lower_ascii(trim_view(raw));
    while (!l.empty() && (l[0] == '#' || l[0] == '%' || l[0] == '/' || l[0] == ' ')) l.erase(0, 1);
    std::smatch m;
    auto number = [](std::string v) {
      std::replace(v.begin(), v.end(), ',', '.');
      return parse_finite(v);
    };
    if (std::regex_search(l, m, kRate)) {
      auto v = number(m[1].str());
      const double scale = m[2].str() == "khz" ? 1e3 : 1.0;
      if (v && *v > 0) return StatedRate{1.0 / (*v * scale), std::string(trim_view(raw))};
    }
    if (std::regex_search(l, m, kInterval)) {
      auto v = number(m[1].str());
      const std::string u = m[2].str();
      const double scale = u == "ms" ? 1e-3 : (u == "us" || u == "\xc2\xb5s") ? 1e-6 : 1.0;
      if (v && *v > 0) return StatedRate{*v * scale, std::string(trim_view(raw))};
    }
  }
  return std::nullopt;
}

}  // namespace uicfit::io
