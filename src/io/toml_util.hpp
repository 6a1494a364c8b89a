#pragma once
// Strict TOML access: every lookup names the file, line and key path when it fails, and unknown
// keys are errors (a typo must not pass silently).
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include <toml++/toml.h>

#include "common/error.hpp"
#include "io/dialect.hpp"

namespace uicfit::io {

class TomlDoc {
 public:
  // Parses a file (text checked for binary/UTF-8 first).
  static TomlDoc parse_file(const std::filesystem::path& path);

  const toml::table& root() const { return root_; }
  const std::string& file() const { return file_; }

  Location where(const toml::node* node, std::string key) const;

  // Required / optional sub-table of root (or of `parent`).
  const toml::table& table(std::string_view key) const;
  const toml::table* table_opt(std::string_view key) const;

  // Every key of `t` (named `path`) must be in `allowed`.
  void only_keys(const toml::table& t, std::string_view path,
                 std::initializer_list<std::string_view> allowed) const;
  // Same for the root: only these tables.
  void only_tables(std::initializer_list<std::string_view> allowed) const;

  std::string string(const toml::table& t, std::string_view path, std::string_view key) const;
  std::optional<std::string> string_opt(const toml::table& t, std::string_view path,
                                        std::string_view key) const;
  double number(const toml::table& t, std::string_view path, std::string_view key) const;
  std::optional<double> number_opt(const toml::table& t, std::string_view path,
                                   std::string_view key) const;
  std::optional<bool> boolean_opt(const toml::table& t, std::string_view path, std::string_view key) const;
  // A channel named by its column number (a TOML integer) or its name (a string).
  std::optional<std::variant<std::string, long>> name_or_number(const toml::table& t, std::string_view path, std::string_view key) const;

 private:
  TomlDoc(std::string file, toml::table root) : file_(std::move(file)), root_(std::move(root)) {}
  std::string file_;
  toml::table root_;
};

// The text-dialect keys of a sidecar's [format] table (delimiter, decimal, thousands, header_line
// (0: no header), data_line, footer_lines, unit_row, encoding) into `f`, each checked with its key's location; the table's other keys are the
// caller's to allow (TomlDoc::only_keys). Rig records and track files share it.
void read_text_format(const TomlDoc& doc, const toml::table& fmt, TextFormat& f);

}  // namespace uicfit::io
