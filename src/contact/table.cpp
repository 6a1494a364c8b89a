#include "contact/table.hpp"

#include "uicfit/contact_code_hash.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "common/error.hpp"
#include "common/param_spec.hpp"
#include "contact/hertz.hpp"
#include "contact/kalker.hpp"
#include "io/text_file.hpp"

namespace uicfit::contact {

namespace {
// Row layout: roll, z, then per wheel (right, left) and point (0, 1):
// yc, r, delta, a1, b1, C11, C22, C23, C33, share.
constexpr size_t kP = ContactTable::kPointCols;
constexpr size_t kRight = 2, kLeft = 2 + 2 * kP;

size_t fill_point(ContactTable::Row& row, size_t o, const PointGeometry& g, const Material& m) {
  double B = g.B;
  const bool clamped = clamp_hertz_curvatures(g.A, B);
  const Ellipse e = hertz_ellipse(g.A, B, 1.0, m.E, m.nu);
  const KalkerCoefficients C = kalker(e.a, e.b, m.nu);
  const double v[kP] = {g.yc, g.r, g.angle, e.a, e.b, C.C11, C.C22, C.C23, C.C33, g.share};
  std::copy(std::begin(v), std::end(v), row.begin() + static_cast<long>(o));
  return clamped && g.share > 0 ? 1 : 0;
}

size_t fill_wheel(ContactTable::Row& row, size_t o, const WheelGeometry& w, const Material& m) {
  return fill_point(row, o, w.p[0], m) + fill_point(row, o + kP, w.p[1], m);
}

// The row at -y from the row at y: roll and the lateral contact positions change sign, the
// wheels swap; a derivative row changes sign once more (d/dy of f(-y)).
ContactTable::Row mirror_row(const ContactTable::Row& r, bool derivative) {
  const double s = derivative ? -1.0 : 1.0;
  ContactTable::Row m;
  m[0] = -s * r[0], m[1] = s * r[1];
  for (size_t j = 0; j < 2 * kP; ++j) {
    const double sign = j % kP == 0 ? -s : s;  // yc
    m[kRight + j] = sign * r[kLeft + j];
    m[kLeft + j] = sign * r[kRight + j];
  }
  return m;
}

// Fritsch-Carlson: secant slopes, harmonic-mean interior slopes where the data are monotone,
// zero at local extrema; this keeps the interpolant monotone between samples.
std::vector<double> pchip_slopes(const std::vector<double>& f, double h) {
  const size_t n = f.size();
  std::vector<double> d(n, 0.0), s(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) s[i] = (f[i + 1] - f[i]) / h;
  d[0] = s[0], d[n - 1] = s[n - 2];
  for (size_t i = 1; i + 1 < n; ++i)
    d[i] = (s[i - 1] * s[i] <= 0) ? 0.0 : 2.0 / (1.0 / s[i - 1] + 1.0 / s[i]);
  return d;
}

// The slopes of the C2 cubic spline through f with end slopes equal to the end secants (the
// Hermite form with these slopes is the spline): d[i-1] + 4 d[i] + d[i+1] = 3 (f[i+1] - f[i-1]) / h,
// solved by the Thomas algorithm (diagonally dominant, no pivoting needed).
std::vector<double> spline_slopes(const std::vector<double>& f, double h) {
  const size_t n = f.size();
  std::vector<double> d(n), diag(n, 4.0), r(n);
  d[0] = (f[1] - f[0]) / h, d[n - 1] = (f[n - 1] - f[n - 2]) / h;
  for (size_t i = 1; i + 1 < n; ++i) r[i] = 3.0 * (f[i + 1] - f[i - 1]) / h;
  r[1] -= d[0], r[n - 2] -= d[n - 1];
  for (size_t i = 2; i + 1 < n; ++i) {
    diag[i] -= 1.0 / diag[i - 1];
    r[i] -= r[i - 1] / diag[i - 1];
  }
  d[n - 2] = r[n - 2] / diag[n - 2];
  for (size_t i = n - 3; i >= 1; --i) d[i] = (r[i] - d[i + 1]) / diag[i];
  return d;
}

// Slopes for the table: the spline's wherever it keeps both neighbouring intervals monotone
// (Fritsch-Carlson's sufficient condition 0 <= d / secant <= 3, and d = 0 next to a flat
// interval), the Fritsch-Carlson slope elsewhere. Where the geometry is smooth the right-hand
// side is then C2, so that CVODE's BDF runs at order 4 and 5 instead of being held near order 3
// by a jump of the second derivative at every grid point; at the flange-contact transition and
// at extrema the interpolant stays monotone and does not overshoot.
std::vector<double> table_slopes(const std::vector<double>& f, double h) {
  const size_t n = f.size();
  std::vector<double> d = spline_slopes(f, h);
  const std::vector<double> fc = pchip_slopes(f, h);
  auto keeps_monotone = [&](double slope, size_t interval) {
    const double sec = (f[interval + 1] - f[interval]) / h;
    if (sec == 0.0) return slope == 0.0;
    const double ratio = slope / sec;
    return ratio >= 0.0 && ratio <= 3.0;
  };
  for (size_t i = 0; i < n; ++i) {
    const bool ok = (i == 0 || keeps_monotone(d[i], i - 1)) && (i + 1 == n || keeps_monotone(d[i], i));
    if (!ok) d[i] = fc[i];
  }
  return d;
}
}  // namespace

ContactTable::ContactTable(double y_max, double step, std::vector<Row> rows) : y_max_(y_max), h_(step), v_(std::move(rows)) {
  if (v_.size() < 3) throw Error("contact table: fewer than 3 grid points");
  if (std::abs(-y_max_ + h_ * static_cast<double>(v_.size() - 1) - y_max_) > 1e-9 * y_max_)
    throw Error("contact table: the grid does not span [-y_max, y_max] with the given step");
  d_.resize(v_.size());
  std::vector<double> col(v_.size());
  for (size_t c = 0; c < kCols; ++c) {
    for (size_t i = 0; i < v_.size(); ++i) col[i] = v_[i][c];
    const auto d = table_slopes(col, h_);
    for (size_t i = 0; i < v_.size(); ++i) d_[i][c] = d[i];
  }
}

ContactTable ContactTable::build(const ContactGeometry& g, const Material& m, double y_max, double step, int threads,
                                 double wheel_load) {
  if (!(y_max > 0 && step > 0 && step < y_max)) throw Error("contact table: need 0 < step < y_max");
  // The wheelset and the track are mirror-symmetric: solve y >= 0 at exact multiples of the
  // step and mirror, so that a centred wheelset feels exactly no lateral force.
  const auto half = static_cast<size_t>(std::llround(y_max / step));
  const size_t n = 2 * half + 1;
  std::vector<Row> rows(n);
  std::vector<size_t> clamped(n, 0);
  auto work = [&](size_t first) {
    for (size_t k = first; k <= half; k += static_cast<size_t>(std::max(threads, 1))) {
      const double y = step * static_cast<double>(k);
      const ContactPoint c = wheel_load > 0 ? g.solve_elastic(y, wheel_load, m.E, m.nu) : g.solve(y);
      Row& r = rows[half + k];
      r[0] = c.roll, r[1] = c.z;
      clamped[half + k] += fill_wheel(r, kRight, c.right, m) + fill_wheel(r, kLeft, c.left, m);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, static_cast<size_t>(t));
  work(0);
  for (auto& t : pool) t.join();
  // At y = 0 both wheels are the same contact: average the solution with its mirror.
  const Row m0 = mirror_row(rows[half], false);
  for (size_t c = 0; c < kCols; ++c) rows[half][c] = 0.5 * (rows[half][c] + m0[c]);
  for (size_t k = 1; k <= half; ++k) rows[half - k] = mirror_row(rows[half + k], false);
  // Heights relative to the centred wheelset, so that the static equilibrium (axle at 0) holds.
  const double z0 = rows[half][1];
  for (auto& r : rows) r[1] -= z0;
  size_t n_clamped = clamped[half];
  for (size_t k = 1; k <= half; ++k) n_clamped += 2 * clamped[half + k];
  ContactTable t(half * step, step, std::move(rows));
  t.clamped_ = n_clamped;
  return t;
}

void ContactTable::eval(double y, size_t cols, double* val, double* der) const {
  const double u = std::clamp((y + y_max_) / h_, 0.0, static_cast<double>(v_.size() - 1));
  const size_t i = std::min(static_cast<size_t>(u), v_.size() - 2);
  const double t = u - static_cast<double>(i);
  const bool outside = std::abs(y) > y_max_;
  // Cubic Hermite basis on [i, i+1].
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  const double g00 = (6 * t2 - 6 * t) / h_, g10 = 3 * t2 - 4 * t + 1, g01 = (-6 * t2 + 6 * t) / h_, g11 = 3 * t2 - 2 * t;
  const Row &a = v_[i], &b = v_[i + 1], &da = d_[i], &db = d_[i + 1];
  // Branch-free loops over the columns (the running model evaluates both at every step).
  const double k10 = h10 * h_, k11 = h11 * h_;
  for (size_t c = 0; c < cols; ++c) val[c] = h00 * a[c] + k10 * da[c] + h01 * b[c] + k11 * db[c];
  if (!der) return;
  if (outside) {
    std::fill(der, der + cols, 0.0);
    return;
  }
  for (size_t c = 0; c < cols; ++c) der[c] = g00 * a[c] + g10 * da[c] + g01 * b[c] + g11 * db[c];
}

WheelsetContact ContactTable::unpack(const Row& r) {
  auto point = [&](size_t o) {
    return PointContact{r[o], r[o + 1], r[o + 2], r[o + 3], r[o + 4], r[o + 5], r[o + 6], r[o + 7], r[o + 8], r[o + 9]};
  };
  auto wheel = [&](size_t o) { return WheelContact{{point(o), point(o + kP)}}; };
  return {r[0], r[1], wheel(kRight), wheel(kLeft)};
}

// Negative y is evaluated as the mirror of +y, so that mirrored states are mirrored to the bit.
void ContactTable::lookup(double y, WheelsetContact* value, WheelsetContact* slope) const {
  Row v, d;
  eval(std::abs(y), kCols, v.data(), slope ? d.data() : nullptr);
  if (value) *value = unpack(y < 0 ? mirror_row(v, false) : v);
  if (slope) *slope = unpack(y < 0 ? mirror_row(d, true) : d);
}

// The first two columns only (roll odd in y, z even), mirrored as in lookup().
ContactTable::Pose ContactTable::pose(double y) const {
  std::array<double, 2> v, d;
  eval(std::abs(y), 2, v.data(), d.data());
  const double s = y < 0 ? -1.0 : 1.0;
  return {s * v[0], v[1], d[0], s * d[1]};
}

WheelsetContact ContactTable::at(double y) const {
  WheelsetContact v;
  lookup(y, &v, nullptr);
  return v;
}

WheelsetContact ContactTable::slope(double y) const {
  WheelsetContact d;
  lookup(y, nullptr, &d);
  return d;
}

std::string ContactTable::serialise(const std::string& key) const {
  std::string s = "# uicfit contact table " + key + "\n";
  s += "# y_max " + format_double(y_max_) + " step " + format_double(h_) + " clamped " + std::to_string(clamped_) + "\n";
  for (const auto& r : v_) {
    for (size_t c = 0; c < kCols; ++c) s += (c ? "," : "") + format_double(r[c]);
    s += "\n";
  }
  return s;
}

ContactTable ContactTable::parse(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != "# uicfit contact table " + key) throw Error("contact table cache: key mismatch");
  double y_max = 0, step = 0;
  size_t clamped = 0;
  if (!std::getline(in, line) || std::sscanf(line.c_str(), "# y_max %lf step %lf clamped %zu", &y_max, &step, &clamped) != 3)
    throw Error("contact table cache: bad second line");
  std::vector<Row> rows;
  for (size_t ln = 3; std::getline(in, line); ++ln) {
    Row r;
    std::istringstream ls(line);
    std::string cell;
    size_t c = 0;
    for (; c < kCols && std::getline(ls, cell, ','); ++c) {
      char* end = nullptr;
      r[c] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(r[c]))
        throw Error("contact table cache: line " + std::to_string(ln) + ": bad number '" + cell + "'");
    }
    if (c != kCols) throw Error("contact table cache: line " + std::to_string(ln) + ": expected " + std::to_string(kCols) + " values");
    rows.push_back(r);
  }
  ContactTable t(y_max, step, std::move(rows));
  t.clamped_ = clamped;
  return t;
}

std::string contact_code_version() { return kContactCodeHash; }

std::string contact_table_key(const Profile& wheel, const Profile& rail, const TrackSettings& s, const Material& m,
                              double y_max, double step, double wheel_load) {
  // The code version: the SHA-256 of src/contact (generated at build time), so that a change of
  // the geometry or of what a row holds can never be tested on a table the older code cached.
  std::string d = "uicfit contact table " + contact_code_version() + "\n";
  for (const Profile* p : {&wheel, &rail}) {
    d += p->name() + "\n";
    for (double y = p->y_min(); y <= p->y_max(); y += 0.1) d += format_double(p->z(y)) + ",";
    d += "\n";
  }
  for (double v : {s.gauge, s.flange_back, s.cant, s.r0, m.E, m.nu, y_max, step, wheel_load}) d += format_double(v) + ",";
  return io::sha256_hex(d);
}

std::filesystem::path contact_cache_dir() {
  if (const char* c = std::getenv("UICFIT_CACHE_DIR"); c && *c) return c;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "uicfit";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "uicfit";
  return {};
}

CachedTable cached_contact_table(std::shared_ptr<const Profile> wheel, std::shared_ptr<const Profile> rail,
                                 const TrackSettings& s, const Material& m, double y_max, double step,
                                 const std::filesystem::path& dir, int threads, double wheel_load) {
  const std::string key = contact_table_key(*wheel, *rail, s, m, y_max, step, wheel_load);
  std::filesystem::path file;
  if (!dir.empty()) {
    file = dir / ("contact-" + key.substr(0, 16) + ".csv");
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) {
      try {
        return {ContactTable::parse(io::read_text_file(file), key), true, file};
      } catch (const Error&) {
        // A damaged or foreign entry: rebuild and replace it below.
      }
    }
  }
  const ContactGeometry g(std::move(wheel), std::move(rail), s);
  ContactTable t = ContactTable::build(g, m, y_max, step, threads, wheel_load);
  if (!file.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    try {
      if (ec) throw Error(ec.message());
      io::write_file_atomic(file, t.serialise(key));
    } catch (const std::exception&) {
      file.clear();  // an unwritable cache folder costs the next run a rebuild, nothing more
    }
  }
  return {std::move(t), false, file};
}

}  // namespace uicfit::contact
