#pragma once
// A recording as rows of cells, whatever wrote it: a text file split at its delimiter, a
// spreadsheet's sheet (io/xlsx.hpp), a JSON array of rows (io/json_rows.hpp). One layout finder
// serves them all: the block of data rows (numbers, time stamps and gaps), the header above it
// (or none), a unit row, preamble above and a footer below, comment rows inside. The sidecar
// writer detects a layout; the measurement reader honours the one its sidecar records.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/dialect.hpp"

namespace uicfit::io {

// A sample the recorder did not take: an empty cell, NaN, "-", "n/a", "#N/A", a DAQ's overload
// marker (OVL, overload, overrange, "####", Inf). Declared once here; docs/data.md lists them.
bool is_gap_marker(std::string_view cell);

struct Cell {
  std::string text;              // as written (a spreadsheet's string, a number's text)
  std::optional<double> value;   // a number stored as a number (spreadsheet, JSON): never through its text
  bool date = false;             // a spreadsheet number in a date or time format (serial days)
};
using Row = std::vector<Cell>;

struct Grid {
  std::vector<Row> rows;   // rows[i] is line (or sheet row) i + 1; an empty row is a blank line
  std::string row_word = "line";  // "line" (text), "row" (sheet, JSON)
  // Text grids: the lines as written and their delimiter, for a header whose names hold blanks.
  std::vector<std::string> lines;
  char delimiter = 0;
};
Grid grid_from_text(TextLines text, char delimiter);  // the lines move into the grid

// Row k's cells as text: a text grid's line split for a header (names may hold blanks in
// blank-separated files, io/dialect.hpp split_header), else each cell's text or number.
std::vector<std::string> row_texts(const Grid& g, size_t k, size_t ncol);

enum class CellClass { number, stamp, gap, text };
CellClass classify(const Cell& c, const NumberFormat& f);
std::optional<double> cell_value(const Cell& c, const NumberFormat& f);  // the number, native or parsed
bool is_comment_row(const Row& r);   // its first cell starts with '#', '%' or "//"
bool is_blank_row(const Row& r);

// Where the data sits in a grid. Row numbers are 1-based (lines or sheet rows).
struct Layout {
  long header_row = 1;   // 0: no header (channels by column number)
  bool unit_row = false; // the row under the header names the units
  long data_row = 0;     // first data row; 0: the row after the header (and unit row)
  long footer_rows = 0;  // non-blank rows after the data (a trailer, summary rows)
};
// The data rows the layout gives: the rows after the header (and unit row) up to the footer,
// without blank and comment rows; `ncol` the cells of the first such row.
struct DataRows {
  std::vector<size_t> rows;      // 0-based indices into grid.rows
  std::vector<size_t> comments;  // comment rows inside the data
  size_t first = 0, end = 0;     // [first, end): the data span, 0-based
};
DataRows data_rows(const Grid& g, const Layout& l, const std::string& file);

struct SniffedLayout {
  Layout layout;
  NumberFormat numbers;
  size_t ncol = 0, data_rows = 0;
  std::vector<HeaderCell> header;       // "1", "2", ... when there is no header
  std::vector<std::string> unit_row;
  std::vector<std::string> notes;       // every decision
  std::vector<std::string> preamble;    // the rows above the header (or data), as text
};
// The layout of a grid whose number format is known (spreadsheets, JSON, or one candidate of a
// text file): the longest block of data rows. Throws Error when there is none.
SniffedLayout sniff_layout(const Grid& g, const NumberFormat& f, const std::string& file);

// The number of data rows the longest block in `g` has under format f (0 when none), for
// choosing among a text file's candidate dialects.
size_t block_rows(const Grid& g, const NumberFormat& f, bool* thousands_used = nullptr, bool* comma_used = nullptr);

// A text file's dialect, detected: among the delimiters and number formats, the one that gives the
// longest block of data rows (on equal blocks ';' before tab before ',' before blanks, and a
// format without a thousands mark first). Two number formats that read the same block to
// different values (every "1.234" a decimal point or a thousands mark) are refused, naming the
// options that settle it; `numbers` given settles it beforehand.
struct SniffedText {
  TextFormat format;
  SniffedLayout layout;
};
SniffedText sniff_text(const TextLines& text, const std::string& file, std::optional<NumberFormat> numbers = std::nullopt);

// A sample rate or interval a preamble states ("sample rate: 500 Hz", "Abtastrate;500 Hz",
// "dt = 0.002 s", "Sampling interval 2 ms"): the interval and the line that says it.
struct StatedRate {
  double dt = 0;      // s, the sampling interval (as stated, or 1 / the stated rate)
  std::string text;   // the preamble line that states it
};
std::optional<StatedRate> rate_in_preamble(const std::vector<std::string>& lines);

}  // namespace uicfit::io
