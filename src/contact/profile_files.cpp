#include "contact/profile_files.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>

#include "common/error.hpp"
#include "common/strings.hpp"
#include "io/text_file.hpp"

namespace uicfit::contact {
namespace fs = std::filesystem;

const char* to_string(ProfileRole r) { return r == ProfileRole::wheel ? "wheel" : "rail"; }

namespace {

std::string trim(const std::string& s) { return std::string(trim_view(s)); }
std::string lower(const std::string& s) { return lower_ascii(s); }

std::string g(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The points as the file gives them (after the format's own processing), in file order, with
// the line of each.
struct RawProfile {
  std::string format;
  std::vector<double> y, z;
  std::vector<long> line;
  std::optional<ProfileRole> role;  // what the file says it is
  std::vector<std::string> notes;
};

// Numbers of a data line ("1.5 2.5", "1.5\t2.5", "1.5, 2.5"); nullopt when it is not all numbers.
std::optional<std::vector<double>> numbers(std::string s) {
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(d)) return std::nullopt;
    v.push_back(d);
  }
  return v;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    out.push_back(l);
  }
  return out;
}

// ---------------------------------------------------------------- SIMPACK .prw / .prr

using SimpackBlock = std::map<std::string, std::string>;  // lower-case key -> value

// Header and spline blocks of "key = value  ! comment" lines, then the points between
// point.begin and point.end, into p (points with their line numbers).
void read_simpack_blocks(const std::string& file, const std::vector<std::string>& lines, RawProfile& p, SimpackBlock& header,
                         SimpackBlock& spline) {
  enum { none, in_header, in_spline, in_point } where = none;
  bool saw_header = false, saw_spline = false, saw_points = false;
  for (size_t k = 0; k < lines.size(); ++k) {
    const long ln = static_cast<long>(k + 1);
    std::string s = lines[k];
    bool quoted = false;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '\'') quoted = !quoted;
      if (s[i] == '!' && !quoted) {
        s.resize(i);
        break;
      }
    }
    s = trim(s);
    if (s.empty()) continue;
    const std::string l = lower(s);
    if (l == "header.begin") { where = in_header, saw_header = true; continue; }
    if (l == "header.end") { where = none; continue; }
    if (l == "spline.begin") {
      if (!saw_header) throw Error(Location{file, ln}, "SIMPACK profile: spline.begin before any header.begin ... header.end block");
      where = in_spline, saw_spline = true;
      continue;
    }
    if (l == "spline.end") { where = none; continue; }
    if (l == "point.begin") {
      if (where != in_spline) throw Error(Location{file, ln}, "SIMPACK profile: point.begin outside a spline block");
      where = in_point, saw_points = true;
      continue;
    }
    if (l == "point.end") { where = in_spline; continue; }
    if (where == in_point) {
      const auto v = numbers(s);
      if (!v || v->size() < 2 || v->size() > 3)
        throw Error(Location{file, ln}, "SIMPACK profile: expected a point 'y z [weight]', got '" + s + "'");
      p.y.push_back((*v)[0]), p.z.push_back((*v)[1]), p.line.push_back(ln);
      continue;
    }
    const size_t eq = s.find('=');
    if (eq == std::string::npos || where == none)
      throw Error(Location{file, ln}, "SIMPACK profile: expected 'key = value' inside a header or spline block, got '" + s + "'");
    (where == in_header ? header : spline)[lower(trim(s.substr(0, eq)))] = trim(s.substr(eq + 1));
  }
  if (!saw_header) throw Error(Location{file, 1}, "SIMPACK profile: no header.begin ... header.end block");
  if (!saw_spline || !saw_points) throw Error(Location{file, static_cast<long>(lines.size())}, "SIMPACK profile: no spline block with points");
}

// The spline options, applied in the format's order: minimum point distance, shift, rotation,
// y bounds (remove), z bounds (clip), mirror y, mirror z, inversion, the units factor
// (l[file] / l[m]).
void apply_spline_options(const std::string& file, const SimpackBlock& spline, RawProfile& p) {
  auto num = [&](const char* key, double dflt) {
    const auto it = spline.find(key);
    if (it == spline.end() || it->second.empty()) return dflt;
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str()) throw Error(Location{file}, std::string("SIMPACK profile: spline option ") + key + " is not a number");
    return v;
  };
  if (num("split.dist", 0) > 1e-12) throw Error(Location{file}, "SIMPACK profile: split.dist (profiles in sections) is not supported");
  // 1: points closer than point.dist.min to the previous kept one are dropped.
  if (const double dmin = num("point.dist.min", 0); dmin > 1e-12) {
    RawProfile q = p;
    q.y = {p.y[0]}, q.z = {p.z[0]}, q.line = {p.line[0]};
    for (size_t i = 1; i < p.y.size(); ++i)
      if (std::abs(p.y[i] - q.y.back()) > dmin) q.y.push_back(p.y[i]), q.z.push_back(p.z[i]), q.line.push_back(p.line[i]);
    p = q;
    p.notes.push_back("points closer than " + g(dmin) + " dropped (point.dist.min)");
  }
  const double sy = num("shift.y", 0), sz = num("shift.z", 0);  // 2
  for (size_t i = 0; i < p.y.size(); ++i) p.y[i] += sy, p.z[i] += sz;
  const double rot = num("rotate", 0) / num("units.ang.f", 1);  // 3, in rad
  if (rot != 0) {
    for (size_t i = 0; i < p.y.size(); ++i) {
      const double y = p.y[i], z = p.z[i];
      p.y[i] = std::cos(rot) * y - std::sin(rot) * z, p.z[i] = std::sin(rot) * y + std::cos(rot) * z;
    }
    p.notes.push_back("rotated by " + g(rot) + " rad (rotate)");
  }
  if (const double lo = num("bound.y.min", 1), hi = num("bound.y.max", 0); lo < hi) {  // 4
    RawProfile q = p;
    q.y.clear(), q.z.clear(), q.line.clear();
    for (size_t i = 0; i < p.y.size(); ++i)
      if (p.y[i] >= lo && p.y[i] <= hi) q.y.push_back(p.y[i]), q.z.push_back(p.z[i]), q.line.push_back(p.line[i]);
    p = q;
  }
  if (const double lo = num("bound.z.min", 1), hi = num("bound.z.max", 0); lo < hi)  // 5
    for (double& z : p.z) z = std::clamp(z, lo, hi);
  if (num("mirror.y", 0) == 1) for (double& y : p.y) y = -y;  // 6
  if (num("mirror.z", 0) == 1) for (double& z : p.z) z = -z;
  if (num("inversion", 0) == 1) {  // 7
    std::reverse(p.y.begin(), p.y.end()), std::reverse(p.z.begin(), p.z.end()), std::reverse(p.line.begin(), p.line.end());
  }
  const double f = num("units.len.f", 1000.0);  // 8: lengths unit per metre; uicfit's tables are mm
  if (!(f > 0)) throw Error(Location{file}, "SIMPACK profile: units.len.f must be > 0");
  for (size_t i = 0; i < p.y.size(); ++i) p.y[i] *= 1000.0 / f, p.z[i] *= 1000.0 / f;
}

RawProfile read_simpack(const std::string& file, const std::vector<std::string>& lines) {
  RawProfile p;
  p.format = "SIMPACK";
  SimpackBlock header, spline;
  read_simpack_blocks(file, lines, p, header, spline);
  if (header.count("type")) p.role = std::atoi(header["type"].c_str()) == 1 ? ProfileRole::wheel : ProfileRole::rail;
  apply_spline_options(file, spline, p);
  return p;
}

// ---------------------------------------------------------------- MiniProf

// Three dialects: the current one (Key=Value header with ColumnDef, points after an empty line),
// the older one ("MINIPROF" in the first lines, free-text header, points after the first empty
// line) and multi-part .mpt files ([Section] headers, points under [...Points]; the first profile
// is read). A '"', '!' or '%' starts a comment (MiniProf marks left-out points with '"').
RawProfile read_miniprof(const std::string& file, const std::vector<std::string>& lines, const fs::path& path) {
  RawProfile p;
  enum { current, old, multipart } kind = current;
  for (size_t k = 0; k < std::min<size_t>(3, lines.size()); ++k) {
    if (lines[k].find("MINIPROF") != std::string::npos || lines[k].find("MINIWHEELPROF") != std::string::npos) kind = old;
    if (lines[k].find("[FileInfo]") != std::string::npos) kind = multipart;
  }
  p.format = kind == old ? "MiniProf (older text format)" : kind == multipart ? "MiniProf multi-part (.mpt)" : "MiniProf";
  const std::string ext = lower(path.extension().string());
  if (ext == ".whl" || (!lines.empty() && lines[0].find("MINIWHEELPROF") != std::string::npos)) p.role = ProfileRole::wheel;
  else if (ext == ".ban") p.role = ProfileRole::rail;
  std::string columns = "X,Y";
  bool in_data = false, saw_key = false;
  int section = 0;
  for (size_t k = 0; k < lines.size(); ++k) {
    const long ln = static_cast<long>(k + 1);
    std::string s = lines[k];
    if (kind == multipart && trim(s).starts_with("[")) {
      if (in_data) break;  // the next section: the first profile is complete
      if (s.find("Points]") != std::string::npos) in_data = true, ++section;
      continue;
    }
    const size_t c = s.find_first_of("\"!%");
    if (c != std::string::npos) s.resize(c);
    s = trim(s);
    if (kind != multipart && s.empty()) {
      if (lines[k].find_first_of("\"!%") == std::string::npos && !in_data && (saw_key || kind == old)) in_data = true;
      continue;
    }
    if (s.empty()) continue;
    if (const size_t eq = s.find('='); eq != std::string::npos) {  // points never hold '='
      saw_key = true;
      const std::string key = lower(trim(s.substr(0, eq)));
      if (key == "columndef") columns = trim(s.substr(eq + 1));
      continue;
    }
    if (!in_data) {
      if (kind == current && !saw_key && k > 2) kind = old;  // no Key=Value header: an older file
      continue;
    }
    const auto v = numbers(s);
    if (!v || v->size() < 2) throw Error(Location{file, ln}, "MiniProf profile: expected a point 'X Y ...', got '" + s + "'");
    // ColumnDef names the columns: X lateral, Y vertical (A, C, N, K further quantities).
    std::vector<std::string> cols;
    std::string cur;
    for (char ch : columns + ",") {
      if (ch == ',') cols.push_back(trim(cur)), cur.clear();
      else cur += ch;
    }
    const auto ix = std::find(cols.begin(), cols.end(), "X") - cols.begin(), iy = std::find(cols.begin(), cols.end(), "Y") - cols.begin();
    if (static_cast<size_t>(ix) >= cols.size() || static_cast<size_t>(iy) >= cols.size())
      throw Error(Location{file}, "MiniProf profile: ColumnDef '" + columns + "' names no X and Y columns");
    if (static_cast<size_t>(std::max(ix, iy)) >= v->size())
      throw Error(Location{file, ln}, "MiniProf profile: fewer numbers than ColumnDef '" + columns + "' names");
    p.y.push_back((*v)[static_cast<size_t>(ix)]), p.z.push_back((*v)[static_cast<size_t>(iy)]), p.line.push_back(ln);
  }
  if (kind == current && !saw_key) throw Error(Location{file, 1}, "MiniProf profile: no header (Key=Value lines or a MINIPROF line) above the points");
  return p;
}

// ---------------------------------------------------------------- to uicfit's convention

// A point out of order (a line moved, a stray sample): the contour jumps away from its
// neighbours and back, or its lateral coordinate runs back by more than five point spacings on
// a segment that is not a side face. Measured contours jitter by a spacing or two (MiniProf at a
// worn flange tip), which passes.
void check_order(const RawProfile& p, const std::string& file) {
  const size_t n = p.y.size();
  std::vector<double> seg(n - 1);
  for (size_t i = 1; i < n; ++i) seg[i - 1] = std::hypot(p.y[i] - p.y[i - 1], p.z[i] - p.z[i - 1]);
  std::vector<double> sorted = seg;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double med = std::max(sorted[sorted.size() / 2], 1e-9);
  auto fail = [&](size_t i, const std::string& why) {
    throw Error(Location{file, p.line[i]}, "profile point out of order: " + why + " (the points' median spacing is " + g(med) + " mm)");
  };
  for (size_t i = 1; i + 1 < n; ++i)
    if (seg[i - 1] > 10 * med && seg[i] > 10 * med && std::hypot(p.y[i + 1] - p.y[i - 1], p.z[i + 1] - p.z[i - 1]) < 3 * med)
      fail(i, "(" + g(p.y[i]) + ", " + g(p.z[i]) + ") lies " + g(seg[i - 1]) + " mm away from both its neighbours");
  int dir = 0;
  for (size_t i = 1; i < n; ++i) {
    const double dy = p.y[i] - p.y[i - 1], dz = p.z[i] - p.z[i - 1];
    if (dy == 0 || std::abs(dz) > 5 * std::abs(dy)) continue;
    const int d = dy > 0 ? 1 : -1;
    if (dir != 0 && d != dir && std::abs(dy) > 5 * med)
      fail(i, "y runs back from " + g(p.y[i - 1]) + " to " + g(p.y[i]) + " mm on a segment that is not a side face");
    dir = d;
  }
}

bool interior(size_t i, size_t n) { return i > n / 50 && i + n / 50 + 1 < n; }

// Lateral positions where the polyline crosses height z = level (file order).
std::vector<double> crossings(const std::vector<double>& y, const std::vector<double>& z, double level) {
  std::vector<double> out;
  for (size_t i = 1; i < y.size(); ++i)
    if ((z[i - 1] - level) * (z[i] - level) <= 0 && z[i] != z[i - 1])
      out.push_back(y[i - 1] + (level - z[i - 1]) * (y[i] - y[i - 1]) / (z[i] - z[i - 1]));
  return out;
}

// The drift of the head's centre with depth (z down): d centre / d depth, from the widths 2 to
// 14 mm below the top. A symmetric head canted by delta drifts by -tan(delta) per mm.
double centre_drift(const std::vector<double>& y, const std::vector<double>& z) {
  const double top = *std::min_element(z.begin(), z.end());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (double d = 2; d <= 14; d += 1) {
    const auto c = crossings(y, z, top + d);
    if (c.size() < 2) continue;
    const double m = 0.5 * (*std::min_element(c.begin(), c.end()) + *std::max_element(c.begin(), c.end()));
    sx += d, sy += m, sxx += d * d, sxy += d * m, ++n;
  }
  if (n < 3) return 0;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

void rotate(std::vector<double>& y, std::vector<double>& z, double th) {
  for (size_t i = 0; i < y.size(); ++i) {
    const double a = y[i], b = z[i];
    y[i] = a * std::cos(th) - b * std::sin(th), z[i] = a * std::sin(th) + b * std::cos(th);
  }
}

void to_rail_convention(RawProfile& p, const std::string& file) {
  const size_t n = p.y.size();
  // z downward: the top of the head is the smallest z, in the interior.
  const size_t lo = static_cast<size_t>(std::min_element(p.z.begin(), p.z.end()) - p.z.begin());
  const size_t hi = static_cast<size_t>(std::max_element(p.z.begin(), p.z.end()) - p.z.begin());
  if (!interior(lo, n) && interior(hi, n)) {
    for (double& z : p.z) z = -z;
    p.notes.push_back("z pointed up in the file: turned downward");
  } else if (!interior(lo, n)) {
    throw Error(Location{file}, "rail profile: no head top inside the profile (its lowest and highest points are at its ends)");
  }
  // Canted? The head's centre drifts with depth; a standard cant is rotated back exactly.
  auto drift_at = [&](double t) {
    std::vector<double> y = p.y, z = p.z;
    rotate(y, z, t);
    return centre_drift(y, z);
  };
  // The rotation that makes the head's centre stand still with depth (secant iteration).
  double t0 = 0, d0 = drift_at(0), t1 = 0.02, d1 = drift_at(0.02);
  for (int it = 0; it < 8 && d1 != d0 && std::abs(d1) > 1e-9; ++it) {
    const double t2 = t1 - d1 * (t1 - t0) / (d1 - d0);
    t0 = t1, d0 = d1, t1 = std::clamp(t2, -0.2, 0.2), d1 = drift_at(t1);
  }
  const double th = d0 == 0 && d1 == 0 ? 0.0 : t1;  // no widths on both sides: nothing to tell
  // The gauge side, in the file's y: +1 or -1.
  int gauge_sign = 0;
  double cant = 0;
  for (double c : {1.0 / 20, 1.0 / 30, 1.0 / 40})
    if (std::abs(std::abs(th) - std::atan(c)) < 0.003) cant = std::copysign(std::atan(c), th);
  if (cant != 0) {
    rotate(p.y, p.z, cant);
    // Rotating by +delta lifted the -y side: the file's head leaned to +y, its gauge side.
    gauge_sign = cant > 0 ? +1 : -1;
    p.notes.push_back("the file's rail is canted 1:" + g(std::round(1 / std::tan(std::abs(cant)))) +
                      " (the head's centre drifts with depth): rotated back; the head leaned to its gauge side");
  } else if (std::abs(th) > 0.003) {
    p.notes.push_back("the head is asymmetric (its centre drifts by " + g(th) + " rad, no standard cant): taken as uncanted");
  }
  const size_t itop = static_cast<size_t>(std::min_element(p.z.begin(), p.z.end()) - p.z.begin());
  const double top = p.z[itop];
  if (gauge_sign == 0) {
    // A device measures the gauge face down past the gauge point, the field side often less:
    // a side covered 3 mm deeper is the gauge side. Else the format's side.
    double deep_minus = top, deep_plus = top;
    for (size_t i = 0; i < n; ++i) (p.y[i] < p.y[itop] ? deep_minus : deep_plus) = std::max(p.y[i] < p.y[itop] ? deep_minus : deep_plus, p.z[i]);
    if (std::abs(deep_plus - deep_minus) > 3.0) {
      gauge_sign = deep_plus > deep_minus ? +1 : -1;
      p.notes.push_back("gauge side: the side measured deeper (" + g(std::max(deep_plus, deep_minus) - top) + " against " +
                        g(std::min(deep_plus, deep_minus) - top) + " mm below the top)");
    } else {
      gauge_sign = p.format == "SIMPACK" ? +1 : -1;
      p.notes.push_back(std::string("gauge side: the format's (") + (p.format == "SIMPACK" ? "SIMPACK: +y" : "MiniProf: -X") + ")");
    }
  }
  if (gauge_sign > 0)
    for (double& y : p.y) y = -y;
  // u = 0 at the head's centre at the gauge-point depth (or the deepest depth both sides reach;
  // a profile measured over one side only: at its top).
  double mid = p.y[itop], depth = 0;
  for (double d = 14.0; d >= 5.0; d -= 1.0) {
    const auto c = crossings(p.y, p.z, top + d);
    if (c.size() < 2) continue;
    mid = 0.5 * (*std::min_element(c.begin(), c.end()) + *std::max_element(c.begin(), c.end()));
    depth = d;
    break;
  }
  for (size_t i = 0; i < n; ++i) p.y[i] -= mid, p.z[i] -= top;
  p.notes.push_back("rail: top at z = 0, z down, gauge side at -y, y = 0 " +
                    (depth > 0 ? "at the head's centre " + g(depth) + " mm below the top" : std::string("at the top (one side measured)")));
}

void to_wheel_convention(RawProfile& p, const std::string& file) {
  const size_t n = p.y.size();
  // The flange tip is an interior extreme of z; the side faces end the profile.
  const size_t lo = static_cast<size_t>(std::min_element(p.z.begin(), p.z.end()) - p.z.begin());
  const size_t hi = static_cast<size_t>(std::max_element(p.z.begin(), p.z.end()) - p.z.begin());
  size_t tip = hi;
  if (!interior(hi, n) && interior(lo, n)) {
    for (double& z : p.z) z = -z;
    tip = lo;
    p.notes.push_back("the flange pointed to -z in the file: z turned to the radius increase");
  } else if (!interior(hi, n)) {
    throw Error(Location{file}, "wheel profile: no flange tip inside the profile (its extreme points are at its ends)");
  }
  const auto [ymin, ymax] = std::minmax_element(p.y.begin(), p.y.end());
  const bool flange_low = p.y[tip] < 0.5 * (*ymin + *ymax);
  if (flange_low) {
    for (double& y : p.y) y = -y;
    p.notes.push_back("the flange was at -y in the file: y mirrored (flange at +y)");
  }
  if (p.format.starts_with("MiniProf")) {
    // X from the flange back (X = 0), the tape circle 70 mm from it (EN 13715): y = 70 mm - X.
    // A file with its flange at large X has no such origin: its flange back is its largest y.
    const double back = flange_low ? 0.0 : *std::max_element(p.y.begin(), p.y.end());
    for (double& y : p.y) y -= back - 70.0;
    std::vector<double> ys = p.y, zs = p.z;
    const double z0 = TableProfile::from_points("", ys, zs).z(0.0);
    for (double& z : p.z) z -= z0;
    p.notes.push_back(std::string("wheel: y = 70 mm - X (the tape circle 70 mm from the flange back") +
                      (flange_low ? "" : ", taken as the largest y") + "), z shifted by " + g(-z0) + " mm to z(0) = 0");
  }
}

bool looks_simpack(const std::vector<std::string>& lines) {
  for (size_t k = 0; k < std::min<size_t>(lines.size(), 60); ++k) {
    const std::string l = lower(trim(lines[k]));
    if (l == "header.begin" || l == "spline.begin" || l.find("simpack") != std::string::npos) return true;
  }
  return false;
}

bool looks_miniprof(const std::vector<std::string>& lines) {
  for (size_t k = 0; k < std::min<size_t>(lines.size(), 60); ++k) {
    const std::string& l = lines[k];
    if (l.find("MINIPROF") != std::string::npos || l.find("MINIWHEELPROF") != std::string::npos ||
        l.find("[FileInfo]") != std::string::npos || l.starts_with("ColumnDef=") || l.starts_with("XYPoints=") ||
        l.starts_with("MPTypeNo="))
      return true;
  }
  return false;
}

}  // namespace

TableProfile read_profile_file(const fs::path& path, ProfileRole role, std::vector<std::string>* notes) {
  const std::string file = path.string();
  const std::string text = io::read_text_file(path);
  const auto lines = lines_of(text);
  const bool simpack = looks_simpack(lines), miniprof = !simpack && looks_miniprof(lines);
  if (!simpack && !miniprof) {
    if (notes) notes->push_back(file + ": uicfit CSV (y_mm, z_mm) in uicfit's convention");
    return TableProfile::read(path);
  }
  RawProfile p = simpack ? read_simpack(file, lines) : read_miniprof(file, lines, path);
  if (p.role && *p.role != role)
    throw Error(Location{file}, std::string(p.format) + " file of a " + to_string(*p.role) + " profile given as the " + to_string(role));
  if (p.y.size() < 10) throw Error(Location{file}, p.format + " profile: " + std::to_string(p.y.size()) + " points, expected at least 10");
  check_order(p, file);
  if (role == ProfileRole::rail) to_rail_convention(p, file);
  else to_wheel_convention(p, file);
  if (notes) {
    notes->push_back(file + ": " + p.format + " " + to_string(role) + " profile, " + std::to_string(p.y.size()) + " points");
    for (const auto& n : p.notes) notes->push_back("  " + n);
  }
  return TableProfile::from_points(path.filename().string(), p.y, p.z);
}

}  // namespace uicfit::contact
