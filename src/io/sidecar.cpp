#include "io/sidecar.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "common/error.hpp"
#include "io/text_file.hpp"

namespace uicfit::io {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& line, char d) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == d) out.push_back(cur), cur.clear();
    else if (c != '\r') cur += c;
  }
  out.push_back(cur);
  for (auto& s : out) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(s.begin());
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  }
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The first column whose lower-case name starts with one of `prefixes`, else `fallback`.
size_t find_column(const std::vector<std::string>& cols, std::initializer_list<const char*> prefixes, size_t fallback) {
  for (const char* p : prefixes)
    for (size_t i = 0; i < cols.size(); ++i)
      if (lower(cols[i]).rfind(p, 0) == 0) return i;
  return std::min(fallback, cols.size() - 1);
}

std::string one_of(const std::string& v, std::initializer_list<const char*> allowed, const std::string& what) {
  for (const char* a : allowed)
    if (v == a) return v;
  std::string list;
  for (const char* a : allowed) list += std::string(list.empty() ? "" : " | ") + a;
  throw Error("sidecar: unknown " + what + " '" + v + "': expected " + list);
}

}  // namespace

std::string sidecar_template(const fs::path& csv, const SidecarRequest& r) {
  const std::string kind = one_of(r.kind, {"decay", "forced"}, "--kind");
  const std::string dir = one_of(r.direction, {"lateral", "longitudinal"}, "--direction");
  if (!(r.mass > 0)) throw Error("sidecar: --mass must be > 0 kg");
  std::ifstream in(csv);
  if (!in) throw Error(Location{csv.string()}, "cannot open the recording");
  std::string header;
  std::getline(in, header);
  const char delim = header.find(';') != std::string::npos ? ';' : (header.find('\t') != std::string::npos ? '\t' : ',');
  const auto cols = split(header, delim);
  const size_t need = kind == "forced" ? 3 : 2;
  if (cols.size() < need || cols[0].empty())
    throw Error(Location{csv.string(), 1}, "expected a header row with at least " + std::to_string(need) +
                                               " column names (time, displacement" + (kind == "forced" ? ", force" : "") + ")");
  const size_t ct = find_column(cols, {"t", "time", "zeit"}, 0);
  const size_t cx = find_column(cols, {"x", "disp", "weg", "s"}, ct == 0 ? 1 : 0);
  const size_t cf = kind == "forced" ? find_column(cols, {"f", "force", "kraft"}, 2) : 0;
  // The first rows: time step and displacement range.
  std::vector<double> t;
  double xmax = 0;
  std::string line;
  for (size_t row = 2; t.size() < 200 && std::getline(in, line); ++row) {
    const auto v = split(line, delim);
    if (v.size() < cols.size()) continue;
    try {
      t.push_back(std::stod(v[ct]));
      xmax = std::max(xmax, std::abs(std::stod(v[cx])));
    } catch (const std::exception&) {
      throw Error(Location{csv.string(), static_cast<long>(row)}, "expected numbers in columns '" + cols[ct] + "' and '" + cols[cx] + "'");
    }
  }
  if (t.size() < 3) throw Error(Location{csv.string()}, "expected at least 3 data rows below the header");
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  const double step = dt[dt.size() / 2];
  // A rig records at 10 Hz to 100 kHz: a step of 0.05 or more is milliseconds.
  const std::string tu = r.time_unit ? one_of(*r.time_unit, {"s", "ms"}, "--time-unit") : (step >= 0.05 ? "ms" : "s");
  // Rig strokes are some tens of millimetres: values above 1 are millimetres.
  const std::string du = r.displacement_unit ? one_of(*r.displacement_unit, {"m", "mm"}, "--displacement-unit")
                                             : (xmax > 1.0 ? "mm" : "m");
  const std::string fu = r.force_unit ? one_of(*r.force_unit, {"N", "kN"}, "--force-unit") : "kN";
  const double rate = 1.0 / (step * (tu == "ms" ? 1e-3 : 1.0));
  char b[200];
  std::string s = "# Sidecar written by 'uicfit sidecar' from " + csv.filename().string() +
                  ". Check every line: the units and\n# channels were guessed from the CSV (see the comments), the rest is what you gave.\n\n";
  s += "[test]\nname = \"" + csv.stem().string() + "\"\nkind = \"" + kind + "\"  # decay | forced\ndirection = \"" + dir +
       "\"  # lateral | longitudinal\n\n[rig]\n";
  std::snprintf(b, sizeof b, "mass = %.6g  # kg, moving mass\n", r.mass);
  s += b;
  if (r.vertical_load) std::snprintf(b, sizeof b, "vertical_load = %.6g  # N per axle box\n", *r.vertical_load), s += b;
  else s += "# vertical_load = 33265.7  # N per axle box (optional)\n";
  s += "\n[channels]  # column names in the CSV header\ntime = \"" + cols[ct] + "\"\ndisplacement = \"" + cols[cx] + "\"\n";
  if (kind == "forced") s += "force = \"" + cols[cf] + "\"\n";
  std::snprintf(b, sizeof b, "\n[units]\ntime = \"%s\"  # s | ms; guessed from the step %.6g (%.4g Hz if %s)\n", tu.c_str(), step,
                rate, tu.c_str());
  s += b;
  std::snprintf(b, sizeof b, "displacement = \"%s\"  # m | mm; guessed from the largest value %.4g in the first rows\n", du.c_str(),
                xmax);
  s += b;
  if (kind == "forced") s += "force = \"" + fu + "\"  # N | kN" + (r.force_unit ? "" : "; not guessed, check it") + "\n";
  if (delim != ',') s += std::string("\n[format]\ndelimiter = \"") + (delim == ';' ? ";" : "\\t") + "\"\n";
  return s;
}

fs::path write_sidecar_template(const fs::path& csv, const SidecarRequest& r) {
  fs::path toml = csv;
  toml.replace_extension(".toml");
  if (fs::exists(toml)) throw Error(Location{toml.string()}, "a sidecar exists already: it is not overwritten");
  const std::string text = sidecar_template(csv, r);
  write_file_atomic(toml, text);
  return toml;
}

}  // namespace uicfit::io
