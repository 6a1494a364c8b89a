#pragma once
// ContactTable: the rigid-wheelset contact geometry (ContactGeometry) precomputed on a uniform
// grid of lateral displacement y, with the per-contact quantities the creep forces need, and
// interpolated during a simulation by piecewise-cubic Hermite: with the C2 spline's slopes where
// those keep the data monotone (the smooth tread), with Fritsch-Carlson's elsewhere (extrema and
// the steep flange-contact transition, which must not overshoot). The right-hand side is C2 on
// the tread, which lets the BDF integrator use its higher orders (issue #17), and C1 everywhere.
//
// For each wheel the table holds the Hertz semi-axes at unit normal load (the ellipse shape
// depends only on the curvatures, its size on N^(1/3)):
//   a = a1 N^(1/3),  b = b1 N^(1/3),
// and Kalker's C11, C22, C23, C33 for that shape and the material's Poisson ratio.
//
// Frame: the geometry's (y to the right rail). The wagon's frame (y to the left) maps onto it in
// WheelRailContact.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "contact/geometry.hpp"

namespace uicfit::contact {

struct Material {
  double E = 2.1e11;  // Pa, Young's modulus of wheel and rail steel
  double nu = 0.28;   // -, Poisson ratio
  double G() const { return E / (2 * (1 + nu)); }  // Pa, shear modulus
};

struct PointContact {
  double yc;              // m, lateral contact position in the track (geometry frame)
  double r;               // m, rolling radius
  double delta;           // rad, contact angle (positive: rising towards the flange)
  double a1, b1;          // m N^(-1/3), Hertz semi-axes at 1 N (a along the rolling direction)
  double C11, C22, C23, C33;  // -, Kalker's linear coefficients
  double share;           // -, part of the wheel's vertical load (0: no contact)
};

// Up to two points per wheel; the rigid geometry loads point 0 only (point 1 has share 0).
struct WheelContact {
  std::array<PointContact, 2> p;
};

struct WheelsetContact {
  double roll;  // rad, wheelset roll (geometry frame: positive lifts the right wheel)
  double z;     // m, wheelset centre height relative to the centred position
  WheelContact right, left;
};

class ContactTable {
 public:
  static constexpr size_t kPointCols = 10, kCols = 2 + 4 * kPointCols;
  using Row = std::array<double, kCols>;

  ContactTable(double y_max, double step, std::vector<Row> rows);
  // Solves the geometry at every grid point in [-y_max, y_max] (with `threads` workers): rigid
  // (one point per wheel) when wheel_load is 0, else elastic at that vertical load per wheel (N).
  static ContactTable build(const ContactGeometry& g, const Material& m, double y_max, double step, int threads = 1,
                            double wheel_load = 0.0);

  // Values and their derivatives d/dy at y; outside the grid the end values hold (a simulation
  // stops there with its own root).
  WheelsetContact at(double y) const;
  WheelsetContact slope(double y) const;  // d/dy of every field
  // Both in one interpolation (either pointer may be null).
  void lookup(double y, WheelsetContact* value, WheelsetContact* slope) const;
  // The wheelset's roll and height with their slopes d/dy: what its pose needs, at a fraction
  // of a full lookup (the root functions and the box kinematics ask for it at every call).
  struct Pose {
    double roll, z, droll, dz;
  };
  Pose pose(double y) const;
  double y_max() const { return y_max_; }
  double step() const { return h_; }
  const std::vector<Row>& rows() const { return v_; }
  // Number of contact points where the Hertz angle had to be clamped to 10 degrees
  // (very elongated ellipses near conformal contact).
  size_t clamped() const { return clamped_; }

  // Text form for the cache: a key line, then one CSV row per grid point (17 digits).
  std::string serialise(const std::string& key) const;
  // Throws Error on a malformed text or a key mismatch.
  static ContactTable parse(const std::string& text, const std::string& key);

 private:
  double y_max_, h_;
  std::vector<Row> v_, d_;  // values and Hermite slopes per grid point
  size_t clamped_ = 0;
  // The first `cols` columns' values (and slopes d/dy, der may be null) at y >= 0.
  void eval(double y, size_t cols, double* val, double* der) const;
  static WheelsetContact unpack(const Row& r);
};

// The SHA-256 over the SHA-256s of src/contact's files (sorted by path, one hex digest and a
// newline each), made at build time: the code's part of the cache key.
std::string contact_code_version();
// Everything a table depends on, as text: its SHA-256 is the cache key.
std::string contact_table_key(const Profile& wheel, const Profile& rail, const TrackSettings& s, const Material& m,
                              double y_max, double step, double wheel_load = 0.0);

// The cache folder: $UICFIT_CACHE_DIR, else $XDG_CACHE_HOME/uicfit, else $HOME/.cache/uicfit;
// empty when none of these is set (no caching).
std::filesystem::path contact_cache_dir();

struct CachedTable {
  ContactTable table;
  bool from_cache;
  std::filesystem::path file;  // empty without a cache folder
};
// The table for these profiles and settings, read from the cache when an entry with the same key
// exists, otherwise built and stored (atomically; a damaged entry is rebuilt).
CachedTable cached_contact_table(std::shared_ptr<const Profile> wheel, std::shared_ptr<const Profile> rail,
                                 const TrackSettings& s, const Material& m, double y_max, double step,
                                 const std::filesystem::path& cache_dir, int threads = 1, double wheel_load = 0.0);

}  // namespace uicfit::contact
