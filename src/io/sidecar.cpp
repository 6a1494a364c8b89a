#include "io/sidecar.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "common/plausibility.hpp"
#include "common/strings.hpp"
#include "io/binary_data.hpp"
#include "io/dialect.hpp"
#include "io/grid.hpp"
#include "io/sheet_files.hpp"
#include "io/timestamp.hpp"
#include "io/text_file.hpp"
#include "io/units.hpp"

namespace uicfit::io {
namespace fs = std::filesystem;

namespace {

constexpr std::array<const char*, 3> kOption{"--time-channel", "--displacement-channel", "--force-channel"};
constexpr std::array<const char*, 3> kUnitOption{"--time-unit", "--displacement-unit", "--force-unit"};

std::string one_of(const std::string& v, std::initializer_list<const char*> allowed, const std::string& what) {
  for (const char* a : allowed)
    if (v == a) return v;
  std::string list;
  for (const char* a : allowed) list += std::string(list.empty() ? "" : " | ") + a;
  throw Error("sidecar: unknown " + what + " '" + v + "': expected " + list);
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// TOML basic string.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o.push_back('\\');
    if (c == '\t') {
      o += "\\t";
      continue;
    }
    o.push_back(c);
  }
  return o + "\"";
}

// One channel the file offers: its label as the sidecar names it, the unit the file writes
// with it and where, and its values as written.
struct Column {
  std::string label;  // header cell / dataset path / variable ("3" for column 3 of a file without header)
  HeaderCell cell;    // the label's name and unit
  std::string file_unit, unit_from;
  std::vector<double> values;  // the numbers as written (time stamps: seconds from the first)
  bool stamps = false, serial_days = false;  // a time column of clock stamps / date-formatted cells
};

struct Offer {
  std::vector<Column> columns;
  std::string format_toml;  // the [format] table
  std::vector<std::string> notes;
  bool headerless = false;
  std::optional<StatedRate> rate;  // from the preamble
};

// The columns of a grid under a sniffed layout: values, stamps recognised.
void fill_columns(const Grid& g, const SniffedLayout& s, const std::string& file, Offer& o) {
  for (size_t i = 0; i < s.header.size(); ++i) {
    Column c;
    c.label = s.header[i].text;
    c.cell = s.header[i];
    c.file_unit = c.cell.unit, c.unit_from = c.cell.unit_from;
    if (i < s.unit_row.size() && !s.unit_row[i].empty() && s.unit_row[i] != "-") {
      if (!c.file_unit.empty() && any_unit(c.file_unit) && any_unit(s.unit_row[i]) &&
          any_unit(c.file_unit)->second.name != any_unit(s.unit_row[i])->second.name)
        throw Error(Location{file, s.layout.header_row + 1, c.label, static_cast<long>(i + 1), Named::column},
                    "the unit row says '" + s.unit_row[i] + "' where the header cell says '" + c.file_unit + "'");
      c.file_unit = s.unit_row[i], c.unit_from = "unit row";
    }
    o.columns.push_back(std::move(c));
  }
  const DataRows d = data_rows(g, s.layout, file);
  std::vector<std::vector<Stamp>> stamps(o.columns.size());
  for (size_t k : d.rows)
    for (size_t i = 0; i < o.columns.size() && i < g.rows[k].size(); ++i) {
      const Cell& cell = g.rows[k][i];
      if (auto v = cell_value(cell, s.numbers)) {
        o.columns[i].values.push_back(*v);
        o.columns[i].serial_days |= cell.date;
      } else if (auto st = parse_stamp(cell.text)) {
        stamps[i].push_back(*st);
      }
    }
  for (size_t i = 0; i < o.columns.size(); ++i) {
    if (stamps[i].size() > o.columns[i].values.size()) {
      o.columns[i].values = seconds_from_first(stamps[i]);
      o.columns[i].stamps = true;
    } else if (o.columns[i].serial_days && !o.columns[i].values.empty()) {
      const double d0 = o.columns[i].values.front();
      for (double& v : o.columns[i].values) v = (v - d0) * kSecondsPerDay;
    }
  }
  o.headerless = s.layout.header_row == 0;
  o.rate = rate_in_preamble(s.preamble);
  o.notes.insert(o.notes.end(), s.notes.begin(), s.notes.end());
}

std::string layout_toml(const Layout& l) {
  std::string t;
  t += "header_line = " + std::to_string(l.header_row) + "  # line naming the channels; lines above are preamble (0: no header)\n";
  if (l.header_row == 0) t += "data_line = " + std::to_string(l.data_row) + "  # first line of data\n";
  t += std::string("unit_row = ") + (l.unit_row ? "true" : "false") + "  # the line under the header names the units\n";
  if (l.footer_rows > 0) t += "footer_lines = " + std::to_string(l.footer_rows) + "  # lines after the data (a trailer, summary rows)\n";
  return t;
}

Offer offer_text(const fs::path& data, const SidecarRequest& r) {
  const std::string file = data.string();
  std::optional<Encoding> enc;
  if (r.encoding) {
    enc = parse_encoding(*r.encoding);
    if (!enc) throw Error("sidecar: unknown --encoding '" + *r.encoding + "': expected utf-8 | latin-1 | cp1250");
  }
  const TextLines text = decode_text(read_text_file_bytes(data), file, enc);
  std::optional<NumberFormat> given;
  if (r.decimal || r.thousands) given = NumberFormat{r.decimal.value_or('.'), r.thousands.value_or(0)};
  const SniffedText s = sniff_text(text, file, given);
  Offer o;
  fill_columns(grid_from_text(text, s.format.delimiter), s.layout, file, o);
  const TextFormat& f = s.format;
  o.format_toml = "\n[format]  # how the file is written (detected by 'uicfit sidecar'; edit if wrong)\ntype = \"text\"\n";
  o.format_toml += "delimiter = " + quoted(delimiter_name(f.delimiter)) + "  # \",\" | \";\" | \"\\t\" | \"whitespace\"\n";
  o.format_toml += "decimal = " + quoted(std::string(1, f.decimal)) + "  # \".\" | \",\"\n";
  if (f.thousands) o.format_toml += "thousands = " + quoted(std::string(1, f.thousands)) + "  # the thousands separator: \"none\" | \".\" | \",\" | \"'\" | \" \"\n";
  o.format_toml += layout_toml(s.layout.layout);
  o.format_toml += "encoding = " + quoted(to_string(f.encoding)) + "  # \"utf-8\" | \"latin-1\" | \"cp1250\"\n";
  return o;
}

Offer offer_sheet(const fs::path& data, SheetKind kind, const SidecarRequest& r) {
  const std::string file = data.string();
  std::string used;
  const Grid g = kind == SheetKind::xlsx ? read_xlsx(data, r.sheet, &used) : read_json_rows(data, r.key, &used);
  const SniffedLayout s = sniff_layout(g, NumberFormat{}, file);
  Offer o;
  o.notes.push_back(kind == SheetKind::xlsx ? "xlsx workbook, sheet '" + used + "'" + (r.sheet ? " (--sheet)" : " (the first)")
                                            : "JSON, rows in " + (used.empty() ? std::string("the top array") : "'" + used + "'"));
  fill_columns(g, s, file, o);
  o.format_toml = std::string("\n[format]  # detected by 'uicfit sidecar'; edit if wrong\ntype = \"") + to_string(kind) + "\"\nfile = " +
                  quoted(data.filename().string()) + "\n";
  if (kind == SheetKind::xlsx) o.format_toml += "sheet = " + io::quoted(used) + "\n";
  else if (!used.empty()) o.format_toml += "key = " + io::quoted(used) + "  # the member holding the rows\n";
  o.format_toml += layout_toml(s.layout);
  return o;
}

Offer offer_binary(const fs::path& data, BinaryKind kind) {
  Offer o;
  std::string list;
  std::vector<std::string> vectors;
  for (const auto& ch : list_channels(data, kind)) {
    list += (list.empty() ? "" : ", ") + ch.name + (ch.length ? " (" + std::to_string(ch.length) + ")" : " (" + ch.note + ")") +
            (ch.unit.empty() ? "" : " [" + ch.unit + "]");
    if (ch.length == 0) continue;
    Column c;
    c.label = ch.name;
    const size_t slash = ch.name.rfind('/');
    c.cell = parse_header_cell(slash == std::string::npos ? ch.name : ch.name.substr(slash + 1));
    c.file_unit = c.cell.unit, c.unit_from = c.cell.unit_from;
    if (!ch.unit.empty()) c.file_unit = ch.unit, c.unit_from = "unit attribute";
    vectors.push_back(ch.name);
    o.columns.push_back(std::move(c));
  }
  auto values = read_channels(data, kind, vectors);
  for (size_t i = 0; i < values.size(); ++i) o.columns[i].values = std::move(values[i].values);
  o.notes.push_back(std::string(kind == BinaryKind::hdf5 ? "HDF5 file, datasets: " : "MAT-file, variables: ") + (list.empty() ? "none" : list));
  o.format_toml = std::string("\n[format]\ntype = \"") + to_string(kind) + "\"\nfile = " + quoted(data.filename().string()) + "\n";
  return o;
}

// The column for quantity q: the one the option names, else the first whose name says q.
std::optional<size_t> choose(const Offer& o, size_t q, const std::optional<std::string>& option, const fs::path& data,
                             bool required, std::vector<std::string>& notes) {
  std::vector<std::string> labels;
  for (const auto& c : o.columns) labels.push_back(c.label);
  std::string list;
  for (const auto& l : labels) list += (list.empty() ? "'" : ", '") + l + "'";
  if (option) {
    auto i = find_column(labels, *option);
    // A column number: "2" names the second column wherever no column is labelled "2".
    if (!i && !option->empty() && std::all_of(option->begin(), option->end(), [](char c) { return c >= '0' && c <= '9'; })) {
      const auto n = parse_finite(*option);
      if (n && *n >= 1 && *n <= static_cast<double>(labels.size())) i = static_cast<size_t>(*n - 1);
      else throw Error(Location{data.string()}, std::string(kOption[q]) + " " + *option + ": the file has columns 1 to " + std::to_string(labels.size()));
    }
    if (!i) throw Error(Location{data.string()}, std::string(kOption[q]) + " '" + *option + "' is not a channel of the file; it has " + list);
    notes.push_back(std::string(to_string(kChannels[q])) + " channel '" + labels[*i] + "' (" + kOption[q] + ")");
    return i;
  }
  if (o.headerless) {
    if (!required) return std::nullopt;
    throw Error(Location{data.string()}, std::string("the file has no header row naming its channels (columns 1 to ") +
                                             std::to_string(labels.size()) + "): give the " + to_string(kChannels[q]) + " channel's column number, " +
                                             kOption[q] + " N");
  }
  std::vector<size_t> hits;
  for (size_t i = 0; i < o.columns.size(); ++i)
    if (channel_quantity(o.columns[i].cell.name) == kChannels[q]) hits.push_back(i);
  // A name that says the quantity with a unit that does not ("T [degC]" beside a stated rate) is
  // another channel: columns whose unit fits come first, and a time column is not needed when
  // the preamble states the rate.
  std::vector<size_t> fitting;
  for (size_t i : hits)
    if (o.columns[i].file_unit.empty() || find_unit(kChannels[q], o.columns[i].file_unit) || o.columns[i].stamps) fitting.push_back(i);
  if (!fitting.empty()) hits = fitting;
  else if (!hits.empty() && q == 0 && o.rate) hits.clear();
  if (hits.empty()) {
    // Names that say nothing ("Kanal 1 [mm]"): the one column whose unit is of the quantity.
    for (size_t i = 0; i < o.columns.size(); ++i)
      if (!o.columns[i].file_unit.empty() && find_unit(kChannels[q], o.columns[i].file_unit)) hits.push_back(i);
    if (q == 0)
      for (size_t i = 0; i < o.columns.size(); ++i)
        if (o.columns[i].stamps || o.columns[i].serial_days) hits.push_back(i);
    if (hits.size() == 1) {
      notes.push_back(std::string(to_string(kChannels[q])) + " channel '" + labels[hits[0]] + "' (by its unit " + o.columns[hits[0]].file_unit +
                      (o.columns[hits[0]].stamps ? "clock stamps" : "") + ": its name says nothing; " + kOption[q] + " picks another)");
      return hits[0];
    }
    if (!required) return std::nullopt;
    throw Error(Location{data.string()}, std::string("no channel named as a ") + to_string(kChannels[q]) +
                                             " channel (in English, German, Polish, Czech, French, Italian or Swedish: t, time, zeit, czas, "
                                             "temps; x, disp, weg, przemieszczenie, posun, déplacement; F, force, kraft, siła, effort, forza) among " +
                                             list + ": name it with " + kOption[q] + " (a name or a column number)");
  }
  std::string why = "(by its name";
  if (hits.size() > 1) {
    why += "; the first of";
    for (size_t i : hits) why += " '" + labels[i] + "'";
    why += ", " + std::string(kOption[q]) + " picks another";
  }
  notes.push_back(std::string(to_string(kChannels[q])) + " channel '" + labels[hits[0]] + "' " + why + ")");
  return hits[0];
}

double span(const std::vector<double>& v) {
  if (v.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

double median_step(const std::vector<double>& t) {
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  if (dt.empty()) return 0;
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// What the record looks like in unit u, and whether that is a plausible rig record.
struct Reading {
  std::string text;
  bool plausible;
};

Reading read_as(size_t q, const UnitDef& u, const std::array<const Column*, 3>& cols, const std::array<double, 3>& to_si) {
  using plausible::range;
  if (q == 0) {
    const double h = median_step(cols[0]->values) * u.to_si, T = span(cols[0]->values) * u.to_si;
    const double rate = h > 0 ? 1 / h : 0;
    return {"as " + std::string(u.name) + " the record is " + fmt("%.4g", rate) + " Hz for " + fmt("%.4g", T) + " s",
            range("sample_rate").admits(rate) && range("duration").admits(T)};
  }
  if (q == 1) {
    const double d = span(cols[1]->values) * u.to_si;
    return {"as " + std::string(u.name) + " the displacement spans " + fmt("%.4g", d * 1e3) + " mm",
            range("displacement_span").admits(d)};
  }
  const double F = span(cols[2]->values) * u.to_si, d = span(cols[1]->values) * to_si[1];
  const double k = d > 0 ? F / d : 0;
  return {"as " + std::string(u.name) + " the force spans " + fmt("%.4g", F * 1e-3) + " kN, " + fmt("%.3g", k) + " N/m over the stroke",
          range("force_span").admits(F) && range("apparent_stiffness").admits(k)};
}

std::string plausible_rule(size_t q) {
  using plausible::range;
  using plausible::span_text;
  if (q == 0) return span_text(range("sample_rate")) + " and " + span_text(range("duration"));
  if (q == 1) return "a span of " + span_text(range("displacement_span"));
  return "a span of " + span_text(range("force_span")) + " and " + span_text(range("apparent_stiffness"));
}

struct Settled {
  UnitDef unit;
  std::string from;  // for the sidecar's comment
};

// The channel's unit: the option, else what the file writes, else the one plausible candidate.
Settled settle_unit(size_t q, const Column& c, const std::optional<std::string>& option, const std::array<const Column*, 3>& cols,
                    const std::array<double, 3>& to_si, const fs::path& data, std::vector<std::string>& notes) {
  const Quantity Q = kChannels[q];
  const std::string what = to_string(Q);
  std::optional<UnitDef> from_file;
  if (!c.file_unit.empty()) {
    from_file = find_unit(Q, c.file_unit);
    if (!from_file && !option)
      throw Error(Location{data.string(), std::nullopt, c.label, std::nullopt, Named::column},
                  "the " + c.unit_from + " gives the unit '" + c.file_unit + "', which is not a " + what + " unit (" + unit_list(Q) +
                      "): a raw or scaled channel needs converting first, or " + kUnitOption[q] + " if the label is wrong");
  }
  if (option) {
    const auto u = find_unit(Q, *option);
    if (!u) throw Error("sidecar: unknown " + std::string(kUnitOption[q]) + " '" + *option + "': expected " + unit_list(Q));
    if (from_file && from_file->name != u->name)
      throw Error(Location{data.string(), std::nullopt, c.label, std::nullopt, Named::column},
                  std::string(kUnitOption[q]) + " " + std::string(u->name) + " contradicts the " + c.unit_from + ", which says " +
                      std::string(from_file->name) + ": one of them is wrong");
    notes.push_back(what + " unit " + std::string(u->name) + " (" + kUnitOption[q] + ")");
    return {*u, std::string("given as ") + kUnitOption[q]};
  }
  if (from_file) {
    const Reading r = read_as(q, *from_file, cols, to_si);
    notes.push_back(what + " unit " + std::string(from_file->name) + " (" + c.unit_from + ")" +
                    (r.plausible ? "" : "; warning: " + r.text + ", outside " + plausible_rule(q)));
    return {*from_file, "from the " + c.unit_from};
  }
  std::vector<UnitDef> ok;
  std::string all;
  for (const auto& u : units_of(Q)) {
    if (!u.guessed) continue;
    const Reading r = read_as(q, u, cols, to_si);
    all += (all.empty() ? "" : "; ") + r.text;
    if (r.plausible) ok.push_back(u);
  }
  if (ok.size() == 1) {
    notes.push_back(what + " unit " + std::string(ok[0].name) + " (guessed: no unit in the file; " + all + "; only " +
                    std::string(ok[0].name) + " gives " + plausible_rule(q) + ")");
    return {ok[0], "guessed: the only unit that gives a plausible rig record"};
  }
  const std::string why = ok.empty() ? "no unit gives a plausible rig record (" + plausible_rule(q) + ")"
                                     : std::to_string(ok.size()) + " units stay plausible (" + plausible_rule(q) + ")";
  throw Error(Location{data.string(), std::nullopt, c.label, std::nullopt, Named::column},
              "the file names no " + what + " unit and " + why + ": " + all + ". Give " + kUnitOption[q] + " " + unit_list(Q));
}

}  // namespace

SidecarDraft draft_sidecar(const fs::path& data, const SidecarRequest& r) {
  const std::string kind = one_of(r.kind, {"decay", "forced"}, "--kind");
  const std::string dir = one_of(r.direction, {"lateral", "longitudinal"}, "--direction");
  // A forced test's model has no mass: --mass is optional there and, when given, not judged.
  const bool mass_given = r.mass != 0;
  if (kind == "decay" && !mass_given) throw Error("sidecar: a decay test needs --mass KG (its model is m xddot + F = 0)");
  if (mass_given && !(r.mass > 0)) throw Error("sidecar: --mass must be > 0 kg");
  if (const auto w = plausible::outside("rig.mass", r.mass); kind == "decay" && !w.empty())
    throw Error("sidecar: --mass " + fmt("%g", r.mass) + " kg: " + w + (r.mass < 300 ? "; --mass is in kg (a mass in tonnes?)" : ""));
  if (!fs::exists(data)) throw Error(Location{data.string()}, "cannot open the recording");
  const auto bkind = binary_kind(data);
  const auto skind = bkind ? std::nullopt : sheet_kind(data);
  Offer o = bkind ? offer_binary(data, *bkind) : skind ? offer_sheet(data, *skind, r) : offer_text(data, r);
  SidecarDraft d;
  d.notes = o.notes;
  const bool forced = kind == "forced";
  const std::array<std::optional<std::string>, 3> ch_opt{r.time_channel, r.displacement_channel, r.force_channel};
  const std::array<std::optional<std::string>, 3> unit_opt{r.time_unit, r.displacement_unit, r.force_unit};
  std::array<std::optional<size_t>, 3> col;
  // No time channel: the rate given, else the one the preamble states.
  std::optional<double> dt;
  if (r.rate) {
    if (!(*r.rate > 0)) throw Error("sidecar: --rate must be > 0 Hz");
    dt = 1.0 / *r.rate;
  }
  for (size_t q = 0; q < 3; ++q) {
    if (q == 0 && dt) continue;
    col[q] = choose(o, q, ch_opt[q], data, (q == 0 && !o.rate) || q == 1 || forced, d.notes);
  }
  if (r.rate) d.notes.push_back("no time channel: " + fmt("%.6g", *r.rate) + " Hz (--rate)");
  else if (!col[0] && o.rate) {
    dt = o.rate->dt;
    d.notes.push_back("no time channel: " + fmt("%.6g", 1.0 / *dt) + " Hz (guessed from the preamble's '" + o.rate->text + "'; --rate overrides)");
  }
  for (size_t q = 1; q < 3; ++q)
    for (size_t p = 0; p < q; ++p)
      if (col[q] && col[p] && *col[q] == *col[p])
        throw Error(Location{data.string()}, std::string("the ") + to_string(kChannels[p]) + " and " + to_string(kChannels[q]) +
                                                 " channels are the same column '" + o.columns[*col[q]].label + "': name one with " + kOption[q]);
  std::array<const Column*, 3> cols{};
  for (size_t q = 0; q < 3; ++q) cols[q] = col[q] ? &o.columns[*col[q]] : nullptr;
  // A time channel of stamps, serial days or none at all is in seconds already.
  Column rate_time;
  if (dt) {
    for (size_t i = 0; i < cols[1]->values.size(); ++i) rate_time.values.push_back(static_cast<double>(i) * *dt);
    cols[0] = &rate_time;
  }
  const bool timed = dt || cols[0]->stamps || cols[0]->serial_days;
  if (cols[0]->values.size() < 3) throw Error(Location{data.string()}, "expected at least 3 samples of the time channel");
  if (timed && r.time_unit) throw Error("sidecar: --time-unit with a time of clock stamps, serial days or a rate (they are in seconds)");
  if (cols[0]->stamps) d.notes.push_back("time: clock stamps, taken as seconds from the first sample (detected)");
  if (cols[0]->serial_days) d.notes.push_back("time: spreadsheet serial days (date-formatted cells), taken as seconds from the first sample (detected)");
  std::array<double, 3> to_si{1, 1, 1};
  std::array<Settled, 3> unit{};
  for (size_t q = 0; q < 3; ++q) {
    if (!cols[q] || (q == 0 && timed)) continue;
    unit[q] = settle_unit(q, *cols[q], unit_opt[q], cols, to_si, data, d.notes);
    to_si[q] = unit[q].unit.to_si;
  }

  std::string s = "# Sidecar written by 'uicfit sidecar' from " + data.filename().string() +
                  ". The format, channels and units\n# were detected or guessed as the comments say: check them; the rest is what you gave.\n\n";
  s += "[test]\nname = " + quoted(data.stem().string()) + "\nkind = \"" + kind + "\"  # decay | forced\ndirection = \"" + dir +
       "\"  # lateral | longitudinal\n\n[rig]\n";
  if (mass_given) s += "mass = " + fmt("%.6g", r.mass) + "  # kg, moving mass\n";
  else s += "# mass = 3391  # kg, moving mass (optional for a forced test: its model has no mass)\n";
  if (r.vertical_load) s += "vertical_load = " + fmt("%.6g", *r.vertical_load) + "  # N per axle box\n";
  else s += "# vertical_load = 33265.7  # N per axle box (optional)\n";
  s += o.headerless ? "\n[channels]  # column numbers (the file has no header)\n" : "\n[channels]  # as the file names them\n";
  for (size_t q = 0; q < 3; ++q)
    if (col[q]) s += std::string(to_string(kChannels[q])) + " = " + (o.headerless ? std::to_string(*col[q] + 1) : quoted(cols[q]->label)) + "\n";
  s += "\n[units]  # " + std::string("time: ") + unit_list(Quantity::time) + "; displacement: " + unit_list(Quantity::length) +
       "; force: " + unit_list(Quantity::force) + "\n";
  for (size_t q = 0; q < 3; ++q) {
    if (!col[q] || (q == 0 && timed)) continue;
    s += std::string(to_string(kChannels[q])) + " = " + quoted(std::string(unit[q].unit.name)) + "  # " + unit[q].from + "\n";
  }
  s += o.format_toml;
  if (dt) s += "rate = " + fmt("%.10g", 1.0 / *dt) + "  # Hz: the file has no time channel\n";
  else if (cols[0]->stamps) s += "time = \"stamps\"  # clock stamps, seconds from the first sample\n";
  else if (cols[0]->serial_days) s += "time = \"serial-days\"  # spreadsheet dates, seconds from the first sample\n";
  d.toml = s;
  return d;
}

fs::path write_sidecar_template(const fs::path& data, const SidecarRequest& r, std::vector<std::string>* notes) {
  fs::path toml = data;
  toml.replace_extension(".toml");
  if (fs::exists(toml)) throw Error(Location{toml.string()}, "a sidecar exists already: it is not overwritten");
  SidecarDraft d = draft_sidecar(data, r);
  write_file_atomic(toml, d.toml);
  if (notes) *notes = std::move(d.notes);
  return toml;
}

}  // namespace uicfit::io
