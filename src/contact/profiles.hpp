#pragma once
// Wheel and rail profiles as height functions z(y) in mm (the only unit conversion of this
// folder is at its CSV edge).
//
// S1002 wheel: the closed-form definition (8 sections A..H, lateral coordinate S in mm, height
// in mm), see the reference facts; the coordinate tables use y = -S (flange at +y).
// UIC60 (60E1) rail head, crown at (0, 0), z downward: an R300 crown for |y| <= 10.228 mm, tangent
// R80 arcs to |y| = 26.0265 mm, tangent R13 gauge-corner arcs until the flank's slope of 1 in 20
// from the vertical, then the straight flanks (EN 13674-1 head geometry).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace uicfit::contact {

class Profile {
 public:
  virtual ~Profile() = default;
  virtual double z(double y_mm) const = 0;  // mm
  virtual double y_min() const = 0;
  virtual double y_max() const = 0;
  virtual std::string name() const = 0;
};

class S1002Wheel : public Profile {
 public:
  // Height in mm at lateral coordinate y (mm, table convention y = -S).
  double z(double y) const override { return height_S(-y); }
  double y_min() const override { return -60.0; }
  double y_max() const override { return 70.0; }
  std::string name() const override { return "S1002 (closed form)"; }
  static double height_S(double S);  // the closed form in its own coordinate S
};

class Uic60Rail : public Profile {
 public:
  Uic60Rail();
  double z(double y) const override;
  double y_min() const override { return -y_end_; }
  double y_max() const override { return y_end_; }
  std::string name() const override { return "UIC60 / 60E1 (arcs)"; }
  // Closest distance (mm) of point (y, z) to the profile curve, for comparisons with tables.
  double distance(double y, double z) const;

 private:
  double y1_, y2_, y3_, y_end_;               // breakpoints (mm)
  double c80y_, c80z_, c13y_, c13z_;          // arc centres (mm), right half
  double z3_;                                 // height at the start of the flank
};

// A profile read from a CSV of (y_mm, z_mm), linearly interpolated.
class TableProfile : public Profile {
 public:
  static TableProfile read(const std::filesystem::path& csv);
  // From points in uicfit's convention, in any order: sorted by y, repeated y dropped.
  static TableProfile from_points(std::string name, const std::vector<double>& y, const std::vector<double>& z);
  double z(double y) const override;
  double y_min() const override { return y_.front(); }
  double y_max() const override { return y_.back(); }
  std::string name() const override { return name_; }
  const std::vector<double>& ys() const { return y_; }
  const std::vector<double>& zs() const { return z_; }

 private:
  std::vector<double> y_, z_;
  std::string name_;
};

}  // namespace uicfit::contact
