#include "io/sheet_files.hpp"

#include <expat.h>
#include <zip.h>

#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/strings.hpp"
#include "io/text_file.hpp"

namespace uicfit::io {
namespace fs = std::filesystem;

const char* to_string(SheetKind k) { return k == SheetKind::xlsx ? "xlsx" : "json"; }

namespace {

// ---------------------------------------------------------------- zip (libzip)

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
using Zip = std::unique_ptr<zip_t, ZipCloser>;

Zip open_zip(const fs::path& p) {
  int err = 0;
  zip_t* z = zip_open(p.c_str(), ZIP_RDONLY, &err);
  if (!z) {
    zip_error_t e;
    zip_error_init_with_code(&e, err);
    const std::string what = zip_error_strerror(&e);
    zip_error_fini(&e);
    throw Error(Location{p.string()}, "not a readable .xlsx workbook (zip: " + what + ")");
  }
  return Zip(z);
}

std::optional<std::string> zip_member(zip_t* z, const std::string& name, const fs::path& p) {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(z, name.c_str(), 0, &st) != 0) return std::nullopt;
  // Read in chunks, never trusting the declared size: a damaged or hostile archive may claim
  // gigabytes (or inflate to them). 512 MiB of XML is some five million cells, beyond any rig record.
  constexpr zip_int64_t kMaxPart = zip_int64_t{512} << 20;
  const Location where{p.string(), std::nullopt, name, std::nullopt, Named::dataset};
  std::unique_ptr<zip_file_t, int (*)(zip_file_t*)> f(zip_fopen(z, name.c_str(), 0), zip_fclose);
  if (!f) throw Error(where, "cannot open this part of the workbook");
  std::string s;
  char buf[1 << 16];
  for (;;) {
    const zip_int64_t n = zip_fread(f.get(), buf, sizeof buf);
    if (n < 0) throw Error(where, "the workbook part is truncated or corrupt");
    if (n == 0) break;
    if (static_cast<zip_int64_t>(s.size()) + n > kMaxPart) throw Error(where, "the workbook part inflates beyond 512 MiB: not a rig record");
    s.append(buf, static_cast<size_t>(n));
  }
  return s;
}

// ---------------------------------------------------------------- XML (expat)

// One pass over an XML document: element starts (local name, attributes), ends and text.
struct XmlHandler {
  std::function<void(std::string_view, const char**)> start = [](std::string_view, const char**) {};
  std::function<void(std::string_view)> end = [](std::string_view) {};
  std::function<void(std::string_view)> text = [](std::string_view) {};
};

std::string_view local(const char* name) {
  std::string_view n(name);
  const size_t c = n.rfind(':');
  return c == std::string_view::npos ? n : n.substr(c + 1);
}

const char* attr(const char** a, std::string_view key) {
  for (; a && *a; a += 2)
    if (local(a[0]) == key) return a[1];
  return nullptr;
}

void parse_xml(const std::string& xml, XmlHandler& h, const fs::path& p, const std::string& part) {
  struct Parser {
    XML_Parser p;
    ~Parser() { XML_ParserFree(p); }
  } parser{XML_ParserCreate("UTF-8")};
  XML_SetUserData(parser.p, &h);
  XML_SetElementHandler(
      parser.p, [](void* u, const char* n, const char** a) { static_cast<XmlHandler*>(u)->start(local(n), a); },
      [](void* u, const char* n) { static_cast<XmlHandler*>(u)->end(local(n)); });
  XML_SetCharacterDataHandler(parser.p, [](void* u, const char* s, int len) {
    static_cast<XmlHandler*>(u)->text(std::string_view(s, static_cast<size_t>(len)));
  });
  if (XML_Parse(parser.p, xml.data(), static_cast<int>(xml.size()), 1) == XML_STATUS_ERROR)
    throw Error(Location{p.string(), static_cast<long>(XML_GetCurrentLineNumber(parser.p)), part, std::nullopt, Named::dataset},
                std::string("malformed workbook XML: ") + XML_ErrorString(XML_GetErrorCode(parser.p)));
}

// ---------------------------------------------------------------- workbook parts

struct SheetRef {
  std::string name, target;
};

std::vector<SheetRef> workbook_sheets(zip_t* z, const fs::path& p) {
  const auto wb = zip_member(z, "xl/workbook.xml", p);
  if (!wb) throw Error(Location{p.string()}, "a zip without xl/workbook.xml: expected an .xlsx workbook (Office Open XML)");
  std::vector<std::pair<std::string, std::string>> sheets;  // name, relationship id
  XmlHandler h;
  h.start = [&](std::string_view n, const char** a) {
    if (n == "sheet") {
      const char* name = attr(a, "name");
      const char* id = attr(a, "id");
      if (name && id) sheets.emplace_back(name, id);
    }
  };
  parse_xml(*wb, h, p, "xl/workbook.xml");
  std::map<std::string, std::string> target;
  if (const auto rels = zip_member(z, "xl/_rels/workbook.xml.rels", p)) {
    XmlHandler r;
    r.start = [&](std::string_view n, const char** a) {
      if (n == "Relationship" && attr(a, "Id") && attr(a, "Target")) target[attr(a, "Id")] = attr(a, "Target");
    };
    parse_xml(*rels, r, p, "xl/_rels/workbook.xml.rels");
  }
  std::vector<SheetRef> out;
  for (size_t i = 0; i < sheets.size(); ++i) {
    std::string t = target.count(sheets[i].second) ? target[sheets[i].second] : "worksheets/sheet" + std::to_string(i + 1) + ".xml";
    if (t.starts_with("/")) t = t.substr(1);
    else if (!t.starts_with("xl/")) t = "xl/" + t;
    out.push_back({sheets[i].first, t});
  }
  if (out.empty()) throw Error(Location{p.string(), std::nullopt, "xl/workbook.xml", std::nullopt, Named::dataset}, "the workbook has no sheets");
  return out;
}

std::vector<std::string> shared_strings(zip_t* z, const fs::path& p) {
  std::vector<std::string> out;
  const auto xml = zip_member(z, "xl/sharedStrings.xml", p);
  if (!xml) return out;
  bool in_t = false, in_rph = false;
  XmlHandler h;
  h.start = [&](std::string_view n, const char**) {
    if (n == "si") out.emplace_back();
    else if (n == "rPh") in_rph = true;  // phonetic guides are not the cell's text
    else if (n == "t" && !in_rph) in_t = true;
  };
  h.end = [&](std::string_view n) {
    if (n == "t") in_t = false;
    else if (n == "rPh") in_rph = false;
  };
  h.text = [&](std::string_view s) {
    if (in_t && !out.empty()) out.back() += s;
  };
  parse_xml(*xml, h, p, "xl/sharedStrings.xml");
  return out;
}

// A number format shows a date or time when its code has y, m, d, h or s outside quotes,
// brackets other than elapsed time, and escapes (Excel's own rule for its date formats).
bool date_format_code(std::string_view code) {
  bool in_quote = false;
  for (size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '"') in_quote = !in_quote;
    else if (in_quote) continue;
    else if (c == '\\' || c == '_' || c == '*') ++i;
    else if (c == '[') {
      const size_t e = code.find(']', i);
      const std::string in = lower_ascii(code.substr(i + 1, e == std::string_view::npos ? 0 : e - i - 1));
      if (in == "h" || in == "hh" || in == "m" || in == "mm" || in == "s" || in == "ss") return true;
      if (e == std::string_view::npos) return false;
      i = e;
    } else if (std::string_view("yYmMdDhHsS").find(c) != std::string_view::npos) {
      return true;
    }
  }
  return false;
}

// Per cell style (the `s` attribute's index into cellXfs): whether it shows a date or time.
std::vector<bool> date_styles(zip_t* z, const fs::path& p) {
  std::vector<bool> out;
  const auto xml = zip_member(z, "xl/styles.xml", p);
  if (!xml) return out;
  std::map<long, bool> custom;
  bool in_xfs = false;
  XmlHandler h;
  h.start = [&](std::string_view n, const char** a) {
    if (n == "numFmt" && attr(a, "numFmtId") && attr(a, "formatCode"))
      custom[std::atol(attr(a, "numFmtId"))] = date_format_code(attr(a, "formatCode"));
    else if (n == "cellXfs") in_xfs = true;
    else if (n == "xf" && in_xfs) {
      const long id = attr(a, "numFmtId") ? std::atol(attr(a, "numFmtId")) : 0;
      const bool builtin = (id >= 14 && id <= 22) || (id >= 45 && id <= 47) || (id >= 27 && id <= 36) || (id >= 50 && id <= 58);
      out.push_back(custom.count(id) ? custom[id] : builtin);
    }
  };
  h.end = [&](std::string_view n) {
    if (n == "cellXfs") in_xfs = false;
  };
  parse_xml(*xml, h, p, "xl/styles.xml");
  return out;
}

// "BC12" -> column 54 (0-based 54), row 12; nullopt when malformed.
std::optional<std::pair<size_t, size_t>> cell_ref(std::string_view r) {
  size_t col = 0, i = 0;
  while (i < r.size() && std::isalpha(static_cast<unsigned char>(r[i]))) {
    col = col * 26 + static_cast<size_t>(std::toupper(static_cast<unsigned char>(r[i])) - 'A' + 1);
    if (++i > 3) return std::nullopt;
  }
  size_t row = 0, d = 0;
  while (i < r.size() && std::isdigit(static_cast<unsigned char>(r[i]))) {
    row = row * 10 + static_cast<size_t>(r[i++] - '0');
    if (++d > 7) return std::nullopt;
  }
  if (col == 0 || row == 0 || i != r.size()) return std::nullopt;
  return std::pair{col - 1, row};
}

}  // namespace

std::optional<SheetKind> sheet_kind(const fs::path& p) {
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) return std::nullopt;
  char head[64] = {};
  const size_t n = std::fread(head, 1, sizeof head, f);
  std::fclose(f);
  if (n >= 4 && head[0] == 'P' && head[1] == 'K' && head[2] == 3 && head[3] == 4) return SheetKind::xlsx;
  size_t i = 0;
  if (n >= 3 && static_cast<unsigned char>(head[0]) == 0xEF && static_cast<unsigned char>(head[1]) == 0xBB) i = 3;
  while (i < n && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  if (i < n && (head[i] == '{' || head[i] == '[')) {
    // '[' also starts an INI-style preamble ("[Header]"); JSON follows it with a value.
    size_t j = i + 1;
    while (j < n && std::isspace(static_cast<unsigned char>(head[j]))) ++j;
    if (head[i] == '{' || (j < n && (head[j] == '[' || head[j] == '{' || head[j] == ']' || head[j] == '-' || head[j] == '"' ||
                                     std::isdigit(static_cast<unsigned char>(head[j])))))
      return SheetKind::json;
  }
  return std::nullopt;
}

std::vector<std::string> xlsx_sheets(const fs::path& p) {
  const Zip z = open_zip(p);
  std::vector<std::string> out;
  for (const auto& s : workbook_sheets(z.get(), p)) out.push_back(s.name);
  return out;
}

Grid read_xlsx(const fs::path& p, const std::optional<std::string>& sheet, std::string* sheet_used) {
  const Zip z = open_zip(p);
  const auto sheets = workbook_sheets(z.get(), p);
  const SheetRef* ref = &sheets.front();
  if (sheet) {
    auto it = std::find_if(sheets.begin(), sheets.end(), [&](const SheetRef& s) { return s.name == *sheet; });
    if (it == sheets.end()) {
      std::string list;
      for (const auto& s : sheets) list += (list.empty() ? "'" : ", '") + s.name + "'";
      throw Error(Location{p.string(), std::nullopt, *sheet, std::nullopt, Named::dataset}, "no such sheet; the workbook has " + list);
    }
    ref = &*it;
  }
  if (sheet_used) *sheet_used = ref->name;
  const auto strings = shared_strings(z.get(), p);
  const auto dates = date_styles(z.get(), p);
  const auto xml = zip_member(z.get(), ref->target, p);
  if (!xml) throw Error(Location{p.string(), std::nullopt, ref->target, std::nullopt, Named::dataset}, "the sheet's part is missing from the workbook");
  Grid g;
  g.row_word = "row";
  constexpr size_t kMaxRows = 1'048'576, kMaxCols = 16384;  // Excel's own limits of a sheet
  std::optional<std::pair<size_t, size_t>> at;
  std::string type, value, inline_text;
  bool date = false, in_v = false, in_is_t = false;
  size_t next_row = 1, next_col = 0;
  auto where = [&] { return Location{p.string(), std::nullopt, ref->name + "!" + std::to_string(at ? at->second : next_row), std::nullopt, Named::dataset}; };
  XmlHandler h;
  h.start = [&](std::string_view n, const char** a) {
    if (n == "row") {
      const char* r = attr(a, "r");
      next_row = r ? static_cast<size_t>(std::atol(r)) : g.rows.size() + 1;
      if (next_row == 0 || next_row > kMaxRows) throw Error(where(), "row number out of range");
      next_col = 0;
    } else if (n == "c") {
      const char* r = attr(a, "r");
      at = r ? cell_ref(r) : std::optional(std::pair{next_col, next_row});
      if (!at || at->first >= kMaxCols) throw Error(where(), std::string("malformed cell reference '") + (r ? r : "") + "'");
      const char* t = attr(a, "t");
      type = t ? t : "n";
      const char* s = attr(a, "s");
      const long style = s ? std::atol(s) : 0;
      date = style >= 0 && static_cast<size_t>(style) < dates.size() && dates[static_cast<size_t>(style)];
      value.clear(), inline_text.clear();
    } else if (n == "v") {
      in_v = true;
    } else if (n == "t" && at) {
      in_is_t = true;
    }
  };
  h.text = [&](std::string_view s) {
    if (in_v) value += s;
    else if (in_is_t) inline_text += s;
  };
  h.end = [&](std::string_view n) {
    if (n == "v") in_v = false;
    else if (n == "t") in_is_t = false;
    else if (n == "c" && at) {
      const auto [col, row] = *at;
      if (g.rows.size() < row) g.rows.resize(row);
      auto& r = g.rows[row - 1];
      if (r.size() <= col) r.resize(col + 1);
      Cell& c = r[col];
      if (type == "s") {
        const auto i = parse_finite(value);
        if (!i || *i < 0 || static_cast<size_t>(*i) >= strings.size()) throw Error(where(), "shared string index '" + value + "' out of range");
        c.text = strings[static_cast<size_t>(*i)];
      } else if (type == "inlineStr") {
        c.text = inline_text;
      } else if (type == "str" || type == "e" || type == "d") {
        c.text = value;  // a formula's text, an error (#N/A: a gap), an ISO date string
      } else if (type == "b") {
        c.text = value == "1" ? "TRUE" : "FALSE";
      } else if (!value.empty()) {
        const auto v = parse_finite(value);
        if (!v) throw Error(where(), "cell " + std::string(1, static_cast<char>('A' + col % 26)) + " holds '" + value + "', not a number");
        c.value = *v;
        c.date = date;
        c.text = value;
      }
      next_col = col + 1;
      at.reset();
    }
  };
  parse_xml(*xml, h, p, ref->target);
  return g;
}

Grid read_json_rows(const fs::path& p, const std::optional<std::string>& key, std::string* key_used) {
  const std::string text = read_text_file(p);
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    long line = 1;
    for (size_t i = 0; i < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    throw Error(Location{p.string(), line}, std::string("malformed JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {  // a number beyond double (out_of_range 406), found by json_rows_fuzz
    throw Error(Location{p.string()}, std::string("unreadable JSON: ") + e.what());
  }
  const nlohmann::ordered_json* rows = &j;
  std::string used;
  if (key) {
    for (const auto& part : split(*key, '.')) {
      if (!rows->is_object() || !rows->contains(part))
        throw Error(Location{p.string(), std::nullopt, *key, std::nullopt, Named::key}, "no such member in the JSON (at '" + part + "')");
      rows = &(*rows)[part];
    }
    used = *key;
  } else if (j.is_object()) {
    const nlohmann::ordered_json* found = nullptr;
    std::string names;
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it->is_array()) {
        names += (names.empty() ? "'" : ", '") + it.key() + "'";
        if (!found) found = &*it, used = it.key();
        else found = nullptr;
      }
    if (!found)
      throw Error(Location{p.string()}, names.empty() ? "the JSON object has no array of rows"
                                                      : "the JSON object has several arrays (" + names + "): name one, [format] key");
    rows = found;
  }
  if (!rows->is_array()) throw Error(Location{p.string(), std::nullopt, used, std::nullopt, Named::key}, "expected an array of rows");
  if (key_used) *key_used = used;
  Grid g;
  g.row_word = "row";
  auto cell = [&](const nlohmann::ordered_json& v, size_t r) {
    Cell c;
    if (v.is_number()) c.value = v.get<double>(), c.text = v.dump();
    else if (v.is_string()) c.text = v.get<std::string>();
    else if (v.is_null()) c.text = "";
    else throw Error(Location{p.string(), std::nullopt, used + "[" + std::to_string(r) + "]", std::nullopt, Named::key},
                     std::string("a ") + v.type_name() + " in a row: expected numbers, strings or null");
    return c;
  };
  bool objects = false;
  std::vector<std::string> keys;
  for (size_t r = 0; r < rows->size(); ++r) {
    const auto& row = (*rows)[r];
    Row out;
    if (row.is_array()) {
      for (const auto& v : row) out.push_back(cell(v, r));
    } else if (row.is_object()) {
      if (!objects) {
        objects = true;
        Row header;
        for (auto it = row.begin(); it != row.end(); ++it) keys.push_back(it.key()), header.push_back(Cell{it.key(), std::nullopt, false});
        g.rows.push_back(std::move(header));
      }
      for (const auto& k : keys) out.push_back(row.contains(k) ? cell(row[k], r) : Cell{});
    } else {
      out.push_back(cell(row, r));  // a column of single values: one channel
    }
    g.rows.push_back(std::move(out));
  }
  return g;
}

}  // namespace uicfit::io
