#pragma once
// Recordings written by spreadsheets and scripts rather than DAQ text exports: an Excel workbook
// (.xlsx, Office Open XML: a zip of XML parts, read with libzip and expat) and a JSON array of
// rows (nlohmann_json). Both become a Grid (io/grid.hpp), so their header, unit row, preamble
// and footer are found as in a text file; numbers stay numbers, never read through the text a
// spreadsheet would display.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/grid.hpp"

namespace uicfit::io {

enum class SheetKind { xlsx, json };
const char* to_string(SheetKind k);
// By content: a zip with xl/workbook.xml is a workbook; text starting with '[' or '{' is JSON.
std::optional<SheetKind> sheet_kind(const std::filesystem::path& p);

// The sheets of a workbook in their order.
std::vector<std::string> xlsx_sheets(const std::filesystem::path& p);
// One sheet as a grid (row i = sheet row i + 1; cells by column letter, missing cells empty).
// Numbers in a date or time format are marked `date` (serial days). `sheet` absent: the first.
Grid read_xlsx(const std::filesystem::path& p, const std::optional<std::string>& sheet, std::string* sheet_used = nullptr);

// A JSON array of rows: at the top, or under `key` (dotted path "results.data"); absent: the top
// array, else the one array-valued member of the top object. A row is an array of numbers,
// strings and nulls (gaps), or an object (its keys the header, in the file's order).
Grid read_json_rows(const std::filesystem::path& p, const std::optional<std::string>& key, std::string* key_used = nullptr);

}  // namespace uicfit::io
