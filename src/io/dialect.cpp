#include "io/dialect.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iconv.h>

#include "common/error.hpp"
#include "common/strings.hpp"
#include "io/text_file.hpp"

namespace uicfit::io {

const char* to_string(Encoding e) { return e == Encoding::utf8 ? "utf-8" : e == Encoding::latin1 ? "latin-1" : "cp1250"; }

std::string thousands_name(char t) { return t == 0 ? "none" : std::string(1, t); }

std::string delimiter_name(char d) {
  switch (d) {
    case '\t': return "\\t";
    case ' ': return "whitespace";
    default: return std::string(1, d);
  }
}

std::string delimiter_label(char d) {
  switch (d) {
    case '\t': return "tab";
    case ' ': return "runs of blanks";
    default: return "'" + std::string(1, d) + "'";
  }
}

namespace {

bool blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) { return trim_view(s); }

long line_at(const std::string& s, size_t pos) { return 1 + static_cast<long>(std::count(s.begin(), s.begin() + static_cast<long>(pos), '\n')); }

std::string latin1_to_utf8(const std::string& s) {
  std::string o;
  o.reserve(s.size() + s.size() / 8);
  for (char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x80) o.push_back(c);
    else o.push_back(static_cast<char>(0xC0 | (b >> 6))), o.push_back(static_cast<char>(0x80 | (b & 0x3F)));
  }
  return o;
}

// glibc's iconv, for Windows-1250 (a code page with holes, where a hand table would be one more
// thing to get wrong). An RAII handle: one conversion per call.
class Iconv {
 public:
  explicit Iconv(const char* from) : h_(iconv_open("UTF-8", from)) {}
  ~Iconv() {
    if (h_ != reinterpret_cast<iconv_t>(-1)) iconv_close(h_);
  }
  Iconv(const Iconv&) = delete;
  Iconv& operator=(const Iconv&) = delete;
  bool ok() const { return h_ != reinterpret_cast<iconv_t>(-1); }
  // The UTF-8 text, or the offset of the first byte that has no character.
  std::optional<std::string> convert(const std::string& in, size_t* bad = nullptr) {
    std::string out(in.size() * 3 + 4, '\0');
    char* src = const_cast<char*>(in.data());
    size_t left = in.size(), room = out.size();
    char* dst = out.data();
    iconv(h_, nullptr, nullptr, nullptr, nullptr);
    if (iconv(h_, &src, &left, &dst, &room) == static_cast<size_t>(-1)) {
      if (bad) *bad = static_cast<size_t>(src - in.data());
      return std::nullopt;
    }
    out.resize(out.size() - room);
    return out;
  }

 private:
  iconv_t h_;
};

// The code point of a one- to three-byte UTF-8 sequence (all a single-byte code page yields).
unsigned code_point(const std::string& u) {
  const auto b = [&](size_t i) { return static_cast<unsigned char>(u[i]); };
  if (u.size() == 1) return b(0);
  if (u.size() == 2) return ((b(0) & 0x1Fu) << 6) | (b(1) & 0x3Fu);
  if (u.size() == 3) return ((b(0) & 0x0Fu) << 12) | ((b(1) & 0x3Fu) << 6) | (b(2) & 0x3Fu);
  return 0;
}

// A letter of the Latin scripts (Latin-1 Supplement and Latin Extended-A/B), µ and the ordinals.
bool latin_letter(unsigned cp) {
  return (cp >= 0xC0 && cp <= 0x24F && cp != 0xD7 && cp != 0xF7) || cp == 0xAA || cp == 0xB5 || cp == 0xBA;
}

bool ascii_letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

// Windows-1250 or Latin-1 for bytes that are not UTF-8: a byte inside a word that one reading
// makes a letter and the other a symbol or control votes for the first.
Encoding single_byte_encoding(const std::string& text, std::string& why) {
  Iconv cp("CP1250");
  if (!cp.ok() || !cp.convert(text)) return Encoding::latin1;  // a byte cp1250 has no character for
  std::array<unsigned, 256> cp_of{};
  for (unsigned b = 0x80; b < 0x100; ++b) {
    const auto u = cp.convert(std::string(1, static_cast<char>(b)));
    cp_of[b] = u ? code_point(*u) : 0;
  }
  size_t for_cp = 0, for_latin = 0;
  unsigned example = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const auto b = static_cast<unsigned char>(text[i]);
    if (b < 0x80) continue;
    const bool in_word = (i > 0 && (ascii_letter(text[i - 1]) || static_cast<unsigned char>(text[i - 1]) >= 0x80)) ||
                         (i + 1 < text.size() && (ascii_letter(text[i + 1]) || static_cast<unsigned char>(text[i + 1]) >= 0x80));
    if (!in_word) continue;
    const bool l1 = latin_letter(b), c1250 = latin_letter(cp_of[b]);
    if (c1250 && !l1) ++for_cp, example = example ? example : b;
    if (l1 && !c1250) ++for_latin;
  }
  if (for_cp > 0 && for_latin == 0) {
    static const char* hex = "0123456789abcdef";
    why = std::to_string(for_cp) + " byte" + (for_cp > 1 ? "s" : "") + " inside words (0x" + hex[example >> 4] + hex[example & 15] +
          " first) that Windows-1250 reads as letters and Latin-1 as symbols";
    return Encoding::cp1250;
  }
  return Encoding::latin1;
}

}  // namespace

std::optional<Encoding> parse_encoding(std::string_view name) {
  const std::string n = lower_ascii(trim(name));
  if (n == "utf-8" || n == "utf8") return Encoding::utf8;
  if (n == "latin-1" || n == "latin1" || n == "iso-8859-1" || n == "iso8859-1") return Encoding::latin1;
  if (n == "cp1250" || n == "windows-1250" || n == "win1250" || n == "cp-1250") return Encoding::cp1250;
  return std::nullopt;
}

TextLines decode_text(const std::string& bytes, const std::string& file, std::optional<Encoding> declared) {
  if (const auto z = bytes.find('\0'); z != std::string::npos)
    throw Error(Location{file, line_at(bytes, z)},
                "binary data (NUL byte at offset " + std::to_string(z) +
                    "): expected a text recording; HDF5 (.h5) and MATLAB (.mat) files are read as such when the "
                    "sidecar's [format] type says so");
  TextLines out;
  std::string text;
  if (bytes.starts_with("\xEF\xBB\xBF")) {
    out.bom = true;
    text = bytes.substr(3);
    if (declared == Encoding::latin1) declared = Encoding::utf8;  // a BOM settles it
  } else {
    text = bytes;
  }
  const size_t bad = first_invalid_utf8(text);
  if (declared == Encoding::utf8 || (!declared && bad == std::string::npos)) {
    if (bad != std::string::npos)
      throw Error(Location{file, line_at(text, bad)},
                  "invalid UTF-8 byte 0x" + [&] {
                    static const char* hex = "0123456789abcdef";
                    const auto b = static_cast<unsigned char>(text[bad]);
                    return std::string{hex[b >> 4], hex[b & 15]};
                  }() + " at offset " + std::to_string(bad) +
                      ": a file written as Latin-1 (Windows DAQ programs do) needs [format] encoding = \"latin-1\"");
    out.encoding = Encoding::utf8;
  } else {
    out.encoding = declared ? *declared : single_byte_encoding(text, out.encoding_why);
    if (out.encoding == Encoding::latin1) {
      text = latin1_to_utf8(text);
    } else {
      Iconv cp("CP1250");
      size_t bad = 0;
      auto u = cp.ok() ? cp.convert(text, &bad) : std::nullopt;
      if (!u)
        throw Error(Location{file, line_at(text, bad)}, "byte at offset " + std::to_string(bad) +
                                                            " has no character in Windows-1250: the file is not cp1250 ([format] encoding)");
      text = std::move(*u);
    }
  }
  size_t pos = 0;
  while (pos < text.size()) {
    size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    std::string l = text.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back(), out.crlf = true;
    out.lines.push_back(std::move(l));
    pos = e + 1;
  }
  return out;
}

std::vector<std::string> split_cells(std::string_view line, char d) {
  std::vector<std::string> cells;
  std::string cur;
  bool quoted = false, any = false;
  size_t i = 0;
  auto flush = [&] {
    cells.emplace_back(trim(cur));
    cur.clear();
    any = false;
  };
  if (d == ' ')
    while (i < line.size() && blank(line[i])) ++i;  // leading blanks of aligned columns
  for (; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur.push_back('"'), ++i;
      else if (c == '"') quoted = false;
      else cur.push_back(c);
      continue;
    }
    if (c == '"' && trim(cur).empty()) {
      cur.clear();
      quoted = true;
      any = true;
      continue;
    }
    if (d == ' ' ? blank(c) : c == d) {
      flush();
      if (d == ' ') {
        while (i + 1 < line.size() && blank(line[i + 1])) ++i;
        if (i + 1 == line.size()) return cells;  // trailing blanks end the line
      }
      continue;
    }
    cur.push_back(c);
    any = true;
  }
  if (any || !cur.empty() || !cells.empty() || d != ' ') flush();
  return cells;
}

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// The no-break spaces French and SI typography group digits with, as one blank.
std::string plain_blanks(std::string_view s) {
  std::string o;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "\xC2\xA0") == 0) o.push_back(' '), ++i;
    else if (s.compare(i, 3, "\xE2\x80\xAF") == 0) o.push_back(' '), i += 2;
    else o.push_back(s[i]);
  }
  return o;
}

}  // namespace

std::optional<double> parse_number(std::string_view cell, const NumberFormat& f) {
  const std::string s = f.thousands == ' ' ? plain_blanks(trim_view(cell)) : std::string(trim_view(cell));
  if (s.empty() || s.size() > 64 || f.decimal == f.thousands) return std::nullopt;
  std::string norm;  // sign digits . digits e sign digits, for from_chars
  size_t i = 0;
  if (s[i] == '+' || s[i] == '-') {
    if (s[i] == '-') norm.push_back('-');
    ++i;
  }
  // The integer part: plain digits, or groups of three after a first group of one to three.
  size_t run = 0, groups = 0, int_digits = 0;
  while (i < s.size()) {
    if (is_digit(s[i])) {
      norm.push_back(s[i++]), ++run, ++int_digits;
    } else if (f.thousands != 0 && s[i] == f.thousands && run > 0 && i + 1 < s.size() && is_digit(s[i + 1])) {
      if ((groups == 0 && run > 3) || (groups > 0 && run != 3)) return std::nullopt;
      ++groups, run = 0, ++i;
    } else {
      break;
    }
  }
  if (groups > 0 && run != 3) return std::nullopt;
  size_t frac_digits = 0;
  if (i < s.size() && s[i] == f.decimal) {
    norm.push_back('.'), ++i;
    while (i < s.size() && is_digit(s[i])) norm.push_back(s[i++]), ++frac_digits;
  }
  if (int_digits + frac_digits == 0) return std::nullopt;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    norm.push_back('e'), ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) norm.push_back(s[i++]);
    size_t e = 0;
    while (i < s.size() && is_digit(s[i])) norm.push_back(s[i++]), ++e;
    if (e == 0) return std::nullopt;
  }
  if (i != s.size()) return std::nullopt;
  double v = 0;
  const auto [p, ec] = std::from_chars(norm.data(), norm.data() + norm.size(), v);
  if (ec != std::errc() || p != norm.data() + norm.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

HeaderCell parse_header_cell(std::string_view cell) {
  HeaderCell h;
  h.text = std::string(trim(cell));
  h.name = h.text;
  const std::string& s = h.text;
  auto take = [&](size_t name_end, size_t unit_begin, size_t unit_end, const char* from, bool must_know) {
    const auto unit = trim(std::string_view(s).substr(unit_begin, unit_end - unit_begin));
    const auto name = trim(std::string_view(s).substr(0, name_end));
    if (unit.empty() || name.empty() || unit.size() > 12) return false;
    if (must_know && !any_unit(unit)) return false;
    h.name = std::string(name), h.unit = std::string(unit), h.unit_from = from;
    return true;
  };
  // "Weg [mm]", "t (s)": a bracketed unit at the end, recognised or not (an unknown one is
  // reported when the channel is used, never read as part of the name).
  for (auto [open, close] : {std::pair{'[', ']'}, std::pair{'(', ')'}, std::pair{'{', '}'}})
    if (s.size() > 2 && s.back() == close) {
      const size_t o = s.rfind(open);
      if (o != std::string::npos && o > 0 && take(o, o + 1, s.size() - 1, "header cell", false)) return h;
    }
  if (const size_t sl = s.rfind('/'); sl != std::string::npos && take(sl, sl + 1, s.size(), "header cell", true)) return h;
  if (const size_t in = lower_ascii(s).rfind(" in "); in != std::string::npos && take(in, in + 4, s.size(), "header cell", true))
    return h;
  if (const size_t us = s.rfind('_'); us != std::string::npos && take(us, us + 1, s.size(), "name suffix", true)) return h;
  return h;
}

std::optional<size_t> find_column(const std::vector<std::string>& cells, const std::string& name) {
  for (size_t i = 0; i < cells.size(); ++i)
    if (cells[i] == name) return i;
  for (size_t i = 0; i < cells.size(); ++i)
    if (parse_header_cell(cells[i]).name == name) return i;
  const std::string l = lower_ascii(name);
  for (size_t i = 0; i < cells.size(); ++i)
    if (lower_ascii(cells[i]) == l || lower_ascii(parse_header_cell(cells[i]).name) == l) return i;
  return std::nullopt;
}

std::optional<Quantity> channel_quantity(std::string_view bare_name) {
  std::string n = lower_ascii(trim(bare_name));
  while (!n.empty() && (std::isdigit(static_cast<unsigned char>(n.back())) || n.back() == '_' || n.back() == ' ')) n.pop_back();
  if (n.empty()) return std::nullopt;
  auto any_of = [&](std::initializer_list<std::string_view> exact, std::initializer_list<std::string_view> prefixes) {
    for (auto e : exact)
      if (n == e) return true;
    for (auto p : prefixes)
      if (n.starts_with(p)) return true;
    return false;
  };
  // English, German, Polish, Czech, French, Italian, Swedish (UTF-8; the capitals of the
  // non-ASCII initials written out, since lower_ascii leaves them).
  auto says = [&]() -> std::optional<Quantity> {
    if (any_of({"t", "time", "zeit", "timestamp", "zeitstempel", "zeitachse", "czas", "\xc4\x8d" "as", "\xc4\x8c" "as", "temps", "tempo", "tid",
                "horodatage", "datetime", "clock", "uhrzeit"},
               {"time", "zeit", "czas", "\xc4\x8d" "as", "\xc4\x8c" "as", "temps", "tempo"}))
      return Quantity::time;
    if (any_of({"x", "s", "d", "u", "posun", "przesuni\xc4\x99" "cie", "deplacement", "d\xc3\xa9placement", "course", "corsa"},
               {"disp", "weg", "position", "ausl", "versch", "travel", "stroke", "hub", "lvdt", "przemieszcz", "przesuni", "posun",
                "posunut", "d\xc3\xa9placement", "deplacement", "spostamento", "f\xc3\xb6rskjutning", "forskjutning", "f\xc3\xb6rflyttning"}))
      return Quantity::length;
    if (any_of({"f", "fx", "fy", "si\xc5\x82" "a", "s\xc3\xadla", "effort", "forza", "kraft", "sila"},
               {"force", "kraft", "load", "last", "lastzelle", "si\xc5\x82", "s\xc3\xadl", "effort", "forza", "belastning"}))
      return Quantity::force;
    return std::nullopt;
  };
  if (auto q = says()) return q;
  // A qualifier before or after the name: "friction force", "LVDT 1", "Kraft Aktor", "siła tarcia".
  const std::string whole = n;
  for (size_t sp = whole.find(' '); sp != std::string::npos; sp = whole.find(' ', sp + 1)) {
    for (const std::string& part : {whole.substr(sp + 1), whole.substr(0, sp)}) {
      n = part;
      while (!n.empty() && (std::isdigit(static_cast<unsigned char>(n.back())) || n.back() == '_' || n.back() == ' ')) n.pop_back();
      if (n.size() < 2) continue;  // a lone letter behind a qualifier names nothing
      if (auto q = says()) return q;
    }
  }
  return std::nullopt;
}

std::vector<std::string> split_header(std::string_view line, char d, size_t ncol) {
  auto cells = split_cells(line, d);
  if (d != ' ' || cells.size() == ncol) return cells;
  std::vector<std::string> wide;
  std::string cur;
  for (size_t i = 0; i < line.size(); ++i) {
    const bool gap = line[i] == '\t' || (line[i] == ' ' && i + 1 < line.size() && blank(line[i + 1]));
    if (gap) {
      if (!trim(cur).empty()) wide.emplace_back(trim(cur));
      cur.clear();
      while (i + 1 < line.size() && blank(line[i + 1])) ++i;
    } else {
      cur.push_back(line[i]);
    }
  }
  if (!trim(cur).empty()) wide.emplace_back(trim(cur));
  return wide.size() == ncol ? wide : cells;
}

}  // namespace uicfit::io
