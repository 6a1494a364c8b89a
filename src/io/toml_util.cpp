#include "io/toml_util.hpp"

#include <cmath>

#include "io/text_file.hpp"

namespace uicfit::io {

TomlDoc TomlDoc::parse_file(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  try {
    return TomlDoc(path.string(), toml::parse(text, path.string()));
  } catch (const toml::parse_error& e) {
    Location w{path.string(), static_cast<long>(e.source().begin.line), std::nullopt, static_cast<long>(e.source().begin.column)};
    throw Error(w, "invalid TOML: " + std::string(e.description()));
  }
}

Location TomlDoc::where(const toml::node* node, std::string key) const {
  Location w{file_, std::nullopt, std::move(key)};
  if (node && node->source().begin.line > 0) w.line = static_cast<long>(node->source().begin.line);
  if (node && node->source().begin.column > 0) w.column = static_cast<long>(node->source().begin.column);
  return w;
}

const toml::table* TomlDoc::table_opt(std::string_view key) const {
  const toml::node* n = root_.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw Error(where(n, std::string(key)), "expected a table [" + std::string(key) + "]");
  return n->as_table();
}

const toml::table& TomlDoc::table(std::string_view key) const {
  const toml::table* t = table_opt(key);
  if (!t) throw Error(Location{file_, std::nullopt, std::string(key)},
                      "missing table [" + std::string(key) + "]");
  return *t;
}

namespace {
std::string join(std::initializer_list<std::string_view> allowed) {
  std::string list;
  for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  return list;
}
bool contains(std::initializer_list<std::string_view> allowed, std::string_view k) {
  for (auto a : allowed)
    if (a == k) return true;
  return false;
}
}  // namespace

void TomlDoc::only_keys(const toml::table& t, std::string_view path,
                        std::initializer_list<std::string_view> allowed) const {
  for (const auto& [k, v] : t)
    if (!contains(allowed, k.str()))
      throw Error(where(&v, std::string(path) + "." + std::string(k.str())),
                  "unknown key '" + std::string(k.str()) + "' in [" + std::string(path) + "]: expected one of " + join(allowed));
}

void TomlDoc::only_tables(std::initializer_list<std::string_view> allowed) const {
  for (const auto& [k, v] : root_)
    if (!contains(allowed, k.str()))
      throw Error(where(&v, std::string(k.str())), "unknown table or key '" + std::string(k.str()) + "': expected one of " + join(allowed));
}

std::optional<std::string> TomlDoc::string_opt(const toml::table& t, std::string_view path,
                                               std::string_view key) const {
  const toml::node* n = t.get(key);
  if (!n) return std::nullopt;
  if (!n->is_string())
    throw Error(where(n, std::string(path) + "." + std::string(key)), "expected a string");
  return std::string(n->as_string()->get());
}

std::string TomlDoc::string(const toml::table& t, std::string_view path, std::string_view key) const {
  auto s = string_opt(t, path, key);
  if (!s) throw Error(Location{file_, std::nullopt, std::string(path) + "." + std::string(key)},
                      "missing key '" + std::string(key) + "' in [" + std::string(path) + "]");
  return *s;
}

std::optional<double> TomlDoc::number_opt(const toml::table& t, std::string_view path,
                                          std::string_view key) const {
  const toml::node* n = t.get(key);
  if (!n) return std::nullopt;
  std::optional<double> v;
  if (n->is_floating_point()) v = n->as_floating_point()->get();
  else if (n->is_integer()) v = static_cast<double>(n->as_integer()->get());
  if (!v) throw Error(where(n, std::string(path) + "." + std::string(key)), "expected a number");
  if (!std::isfinite(*v))
    throw Error(where(n, std::string(path) + "." + std::string(key)), "expected a finite number, got nan or inf");
  return v;
}

double TomlDoc::number(const toml::table& t, std::string_view path, std::string_view key) const {
  auto v = number_opt(t, path, key);
  if (!v) throw Error(Location{file_, std::nullopt, std::string(path) + "." + std::string(key)},
                      "missing key '" + std::string(key) + "' in [" + std::string(path) + "]");
  return *v;
}

std::optional<bool> TomlDoc::boolean_opt(const toml::table& t, std::string_view path, std::string_view key) const {
  const toml::node* n = t.get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) throw Error(where(n, std::string(path) + "." + std::string(key)), "expected true or false");
  return n->as_boolean()->get();
}

std::optional<std::variant<std::string, long>> TomlDoc::name_or_number(const toml::table& t, std::string_view path, std::string_view key) const {
  const toml::node* n = t.get(key);
  if (!n) return std::nullopt;
  if (n->is_string()) return std::variant<std::string, long>(n->as_string()->get());
  if (n->is_integer() && n->as_integer()->get() >= 1) return std::variant<std::string, long>(static_cast<long>(n->as_integer()->get()));
  throw Error(where(n, std::string(path) + "." + std::string(key)), "expected a channel's name (a string) or its column number (an integer >= 1)");
}

void read_text_format(const TomlDoc& doc, const toml::table& fmt, TextFormat& f) {
  auto bad = [&](const char* key, const std::string& v, const std::string& expected) {
    return Error(doc.where(fmt.get(key), std::string("format.") + key), "unknown " + std::string(key) + " '" + v + "': expected " + expected);
  };
  if (auto d = doc.string_opt(fmt, "format", "delimiter")) {
    if (*d == "," || *d == ";") f.delimiter = (*d)[0];
    else if (*d == "\t" || *d == "\\t" || *d == "tab") f.delimiter = '\t';
    else if (*d == "whitespace" || *d == " ") f.delimiter = ' ';
    else throw bad("delimiter", *d, "\",\" | \";\" | \"\\t\" | \"whitespace\"");
  }
  if (auto d = doc.string_opt(fmt, "format", "decimal")) {
    if (*d == "." || *d == ",") f.decimal = (*d)[0];
    else throw bad("decimal", *d, "\".\" | \",\"");
  }
  if (f.decimal == ',' && f.delimiter == ',')
    throw Error(doc.where(fmt.get("decimal"), "format.decimal"), "a decimal comma needs another delimiter (\";\", \"\\t\" or \"whitespace\")");
  if (auto t = doc.string_opt(fmt, "format", "thousands")) {
    if (*t == "none" || t->empty()) f.thousands = 0;
    else if (*t == "." || *t == "," || *t == "'" || *t == " ") f.thousands = (*t)[0];
    else throw bad("thousands", *t, "\"none\" | \".\" | \",\" | \"'\" | \" \"");
  }
  if (f.thousands != 0 && f.thousands == f.decimal)
    throw Error(doc.where(fmt.get("thousands"), "format.thousands"), "the thousands separator cannot be the decimal mark");
  if (f.thousands != 0 && f.thousands == f.delimiter)
    throw Error(doc.where(fmt.get("thousands"), "format.thousands"), "the thousands separator cannot be the delimiter");
  auto line_no = [&](const char* key, long& out, long lo) {
    if (auto h = doc.number_opt(fmt, "format", key)) {
      if (!(*h >= static_cast<double>(lo)) || *h != std::floor(*h) || *h > 1e7)
        throw Error(doc.where(fmt.get(key), std::string("format.") + key), "expected a whole number >= " + std::to_string(lo));
      out = static_cast<long>(*h);
    }
  };
  line_no("header_line", f.header_line, 0);
  line_no("data_line", f.data_line, 1);
  line_no("footer_lines", f.footer_lines, 0);
  if (f.header_line == 0 && f.data_line == 0) f.data_line = 1;
  if (auto u = doc.boolean_opt(fmt, "format", "unit_row")) f.unit_row = *u;
  if (f.unit_row && f.header_line == 0)
    throw Error(doc.where(fmt.get("unit_row"), "format.unit_row"), "a unit row needs a header line (header_line = 0 says there is none)");
  if (auto e = doc.string_opt(fmt, "format", "encoding")) {
    if (auto enc = parse_encoding(*e)) f.encoding = *enc;
    else throw bad("encoding", *e, "\"utf-8\" | \"latin-1\" | \"cp1250\"");
  }
}

}  // namespace uicfit::io
