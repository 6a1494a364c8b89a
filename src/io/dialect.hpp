#pragma once
// Text dialects of rig recordings as DAQ programs write them (HBM catman, imc, DEWESoft, NI,
// MATLAB scripts): the delimiter (',' ';' tab or runs of blanks), the decimal mark, preamble
// lines above the header, a unit row under it, units inside header cells, quoted cells, UTF-8
// with or without BOM or Latin-1, CRLF line ends. One reading of a file's text serves the
// sidecar writer (which detects the dialect) and the measurement reader (which honours the
// dialect the sidecar records).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/units.hpp"

namespace uicfit::io {

enum class Encoding { utf8, latin1, cp1250 };
const char* to_string(Encoding e);

// How numbers are written: the decimal mark and the thousands separator (0: none; '.', ',', '\'' or
// ' ', which also stands for the no-break spaces U+00A0 and U+202F).
struct NumberFormat {
  char decimal = '.';
  char thousands = 0;
};
std::string thousands_name(char t);  // "none", ".", ",", "'", " "

struct TextFormat {
  char delimiter = ',';   // ',' ';' '\t', or ' ' for runs of blanks (fixed-width columns)
  char decimal = '.';     // '.' or ','
  char thousands = 0;     // 0 (none), '.', ',', '\'' or ' '
  long header_line = 1;   // 1-based line of the header row (lines above it are preamble); 0: none
  bool unit_row = false;  // the line under the header names the units
  long data_line = 0;     // first data line when there is no header (0: the line after the header)
  long footer_lines = 0;  // non-blank lines after the data (a trailer, summary rows)
  Encoding encoding = Encoding::utf8;
  NumberFormat numbers() const { return {decimal, thousands}; }
};
// How a delimiter is written in a sidecar: ",", ";", "\t", "whitespace".
std::string delimiter_name(char d);
std::string delimiter_label(char d);  // for messages: "';'", "tab", "runs of blanks"

// A file's text as lines: decoded to UTF-8 (a BOM dropped, Latin-1 converted), CR dropped.
struct TextLines {
  std::vector<std::string> lines;  // lines[i] is file line i + 1
  Encoding encoding = Encoding::utf8;
  bool bom = false, crlf = false;
  std::string encoding_why;  // what decided cp1250 over Latin-1
};
// `declared` absent: UTF-8 when the bytes are valid UTF-8, else Windows-1250 where its reading
// gives letters inside words that Latin-1 reads as symbols or controls ("si\xb3a": cp1250 "siła",
// Latin-1 "si³a") and Latin-1 nowhere does the reverse, else Latin-1 (every byte is a Latin-1
// character). `why` receives the bytes that decided. Declared UTF-8 that is not: an Error naming the line and `[format] encoding`.
// A NUL byte (binary data) is an Error.
TextLines decode_text(const std::string& bytes, const std::string& file, std::optional<Encoding> declared);
std::optional<Encoding> parse_encoding(std::string_view name);  // "utf-8", "latin-1", "cp1250", "windows-1250", ...

// The cells of one line: split at the delimiter (at runs of blanks for ' '), double-quoted cells
// may hold the delimiter ("" inside quotes is a quote), blanks around cells trimmed.
std::vector<std::string> split_cells(std::string_view line, char delimiter);

// Header cells: for blank-separated columns a name may hold a blank ("Weg [mm]"), so a header
// with other than `ncol` cells is split at runs of two or more blanks (or tabs) instead.
std::vector<std::string> split_header(std::string_view line, char delimiter, size_t ncol);

// A number in the format: an optional sign ('+' allowed), digits grouped by the thousands mark in
// threes, the decimal mark, an exponent ("1,2E-03"). nullopt when the cell is not one.
std::optional<double> parse_number(std::string_view cell, const NumberFormat& f);
inline std::optional<double> parse_number(std::string_view cell, char decimal) { return parse_number(cell, NumberFormat{decimal, 0}); }

// A header cell split into the channel's name and the unit written with it: "Weg [mm]",
// "Kraft/kN", "t (s)", "s/µm", "Zeit in ms", "x_mm", "F_kN", "t_ms".
struct HeaderCell {
  std::string text;       // the cell as written
  std::string name;       // without the unit
  std::string unit;       // the unit as written ("" when none)
  std::string unit_from;  // "header cell" | "name suffix" | ""
};
HeaderCell parse_header_cell(std::string_view cell);

// The column of channel `name` among header cells: the cell as written, else the cell without
// its unit, else either without regard to case.
std::optional<size_t> find_column(const std::vector<std::string>& cells, const std::string& name);

// What a channel's name says it is: the time, displacement or force channel, in English, German,
// Polish, Czech, French, Italian or Swedish (t, time, zeit, czas, čas, temps, tempo, tid; x, disp,
// weg, przemieszczenie, posun, déplacement, spostamento, förskjutning; F, force, kraft, siła,
// síla, effort, forza), also behind a qualifier ("friction force", "LVDT 1", "Kraft Aktor").
std::optional<Quantity> channel_quantity(std::string_view bare_name);

}  // namespace uicfit::io
