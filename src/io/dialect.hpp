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

enum class Encoding { utf8, latin1 };
const char* to_string(Encoding e);

struct TextFormat {
  char delimiter = ',';   // ',' ';' '\t', or ' ' for runs of blanks (fixed-width columns)
  char decimal = '.';     // '.' or ','
  long header_line = 1;   // 1-based line of the header row (lines above it are preamble)
  bool unit_row = false;  // the line under the header names the units
  Encoding encoding = Encoding::utf8;
};
// How a delimiter is written in a sidecar: ",", ";", "\t", "whitespace".
std::string delimiter_name(char d);
std::string delimiter_label(char d);  // for messages: "';'", "tab", "runs of blanks"

// A file's text as lines: decoded to UTF-8 (a BOM dropped, Latin-1 converted), CR dropped.
struct TextLines {
  std::vector<std::string> lines;  // lines[i] is file line i + 1
  Encoding encoding = Encoding::utf8;
  bool bom = false, crlf = false;
};
// `declared` absent: UTF-8 when the bytes are valid UTF-8, else Latin-1 (every byte is a Latin-1
// character). Declared UTF-8 that is not: an Error naming the line and `[format] encoding`.
// A NUL byte (binary data) is an Error.
TextLines decode_text(const std::string& bytes, const std::string& file, std::optional<Encoding> declared);

// The cells of one line: split at the delimiter (at runs of blanks for ' '), double-quoted cells
// may hold the delimiter ("" inside quotes is a quote), blanks around cells trimmed.
std::vector<std::string> split_cells(std::string_view line, char delimiter);

// Header cells: for blank-separated columns a name may hold a blank ("Weg [mm]"), so a header
// with other than `ncol` cells is split at runs of two or more blanks (or tabs) instead.
std::vector<std::string> split_header(std::string_view line, char delimiter, size_t ncol);

// A number in the dialect's decimal mark; nullopt when the cell is not one.
std::optional<double> parse_number(std::string_view cell, char decimal);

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

// What a channel's name says it is: the time, displacement or force channel, in English or
// German (t, time, zeit; x, s, disp..., weg; F, force, kraft).
std::optional<Quantity> channel_quantity(std::string_view bare_name);

// The dialect of a text recording, detected: the delimiter and decimal mark that give the longest
// block of rows of at least two numbers running to the end of the file, the header the line above
// that block (or above a unit row right under it). Every decision is in `notes`.
struct SniffedText {
  TextFormat format;
  std::vector<HeaderCell> header;
  std::vector<std::string> unit_row;  // the unit row's cells, when there is one
  std::vector<std::string> notes;     // "delimiter ';' (detected)", ...
  size_t data_rows = 0;
};
SniffedText sniff_text(const TextLines& text, const std::string& file);

}  // namespace uicfit::io
