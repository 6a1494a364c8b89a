#include "contact/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "io/text_file.hpp"

namespace uicfit::contact {

double S1002Wheel::height_S(double S) {
  if (S > 32.15796) return 1.364323640 - 0.066666667 * S;  // A
  if (S > -26.0) {                                          // B
    const double c[] = {0.0, -3.358537058e-2, 1.565681624e-3, -2.810427944e-5, 5.844240864e-8,
                        -1.562379023e-8, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13};
    double z = 0, p = 1;
    for (double ci : c) z += ci * p, p *= S;
    return z;
  }
  if (S > -35.0) {  // C
    const double c[] = {4.320221063e3, 1.038384026e3, 1.065501873e2, 6.051367875, 2.054332446e-1,
                        4.169739389e-3, 4.687195829e-5, 2.252755540e-7};
    double z = 0, p = 1;
    for (double ci : c) z -= ci * p, p *= S;
    return z;
  }
  if (S > -38.426669071) return 16.446 - std::sqrt(13.0 * 13.0 - std::pow(S + 26.210665, 2));                    // D
  if (S > -39.764473993) return -93.576667419 - 2.747477419 * S;                                                 // E
  if (S > -49.662510381) return 8.834924130 + std::sqrt(20.0 * 20.0 - std::pow(S + 58.558326413, 2));            // F
  if (S > -62.764705882) return 16.0 + std::sqrt(12.0 * 12.0 - std::pow(S + 55.0, 2));                           // G
  return 9.519259302 + std::sqrt(20.5 * 20.5 - std::pow(S + 49.5, 2));                                           // H
}

Uic60Rail::Uic60Rail() {
  // Right half; centres in (y, z) with z downward. R300 centred at (0, 300).
  y1_ = 20.456 / 2;
  const double a1 = std::asin(y1_ / 300.0);
  c80y_ = 220.0 * std::sin(a1), c80z_ = 300.0 - 220.0 * std::cos(a1);
  y2_ = 52.053 / 2;
  const double a2 = std::asin((y2_ - c80y_) / 80.0);
  c13y_ = c80y_ + 67.0 * std::sin(a2), c13z_ = c80z_ - 67.0 * std::cos(a2);
  // The flank heads outward 1 in 20 downward: tangent to R13 where tan(alpha) = 20.
  const double a3 = std::atan(20.0);
  y3_ = c13y_ + 13.0 * std::sin(a3);
  z3_ = c13z_ - 13.0 * std::cos(a3);
  y_end_ = y3_ + (40.0 - z3_) / 20.0;  // down to 40 mm below the crown
}

double Uic60Rail::z(double y) const {
  const double u = std::abs(y);
  if (u <= y1_) return 300.0 - std::sqrt(300.0 * 300.0 - u * u);
  if (u <= y2_) return c80z_ - std::sqrt(80.0 * 80.0 - (u - c80y_) * (u - c80y_));
  if (u <= y3_) return c13z_ - std::sqrt(std::max(0.0, 13.0 * 13.0 - (u - c13y_) * (u - c13y_)));
  return z3_ + 20.0 * (u - y3_);
}

double Uic60Rail::distance(double y, double z) const {
  const double u = std::abs(y);
  auto arc = [&](double cy, double cz, double R, double lo, double hi) {
    // Closest point on the arc of centre (cy, cz) between lateral limits lo..hi (upper half).
    const double ang = std::atan2(u - cy, cz - z);  // from the upward direction
    double py = cy + R * std::sin(ang), pz = cz - R * std::cos(ang);
    if (py < lo || py > hi) {
      const double ey = py < lo ? lo : hi;
      py = ey, pz = cz - std::sqrt(std::max(0.0, R * R - (ey - cy) * (ey - cy)));
    }
    return std::hypot(u - py, z - pz);
  };
  double d = arc(0.0, 300.0, 300.0, 0.0, y1_);
  d = std::min(d, arc(c80y_, c80z_, 80.0, y1_, y2_));
  d = std::min(d, arc(c13y_, c13z_, 13.0, y2_, y3_));
  // Flank line through (y3, z3) with direction (1, 20)/sqrt(401).
  const double dy = 1 / std::sqrt(401.0), dz = 20 / std::sqrt(401.0);
  const double s = std::max(0.0, (u - y3_) * dy + (z - z3_) * dz);
  d = std::min(d, std::hypot(u - (y3_ + s * dy), z - (z3_ + s * dz)));
  return d;
}

TableProfile TableProfile::read(const std::filesystem::path& csv) {
  const std::string text = io::read_text_file(csv);
  TableProfile p;
  p.name_ = csv.filename().string();
  size_t pos = 0;
  long line = 0;
  while (pos < text.size()) {
    const size_t e = text.find('\n', pos);
    const std::string l = text.substr(pos, e == std::string::npos ? std::string::npos : e - pos);
    pos = e == std::string::npos ? text.size() : e + 1;
    ++line;
    if (line == 1 || l.empty()) continue;  // header
    double y, z;
    if (std::sscanf(l.c_str(), "%lf,%lf", &y, &z) != 2 || !std::isfinite(y) || !std::isfinite(z))
      throw Error(Location{csv.string(), line}, "expected 'y_mm,z_mm', got '" + l + "'");
    p.y_.push_back(y), p.z_.push_back(z);
  }
  if (p.y_.size() < 2) throw Error(Location{csv.string()}, "a profile needs at least two points");
  return from_points(p.name_, p.y_, p.z_);
}

TableProfile TableProfile::from_points(std::string name, const std::vector<double>& ys, const std::vector<double>& zs) {
  TableProfile p;
  p.name_ = std::move(name);
  // Tables may run in either direction; keep y increasing, drop repeated y (vertical parts).
  std::vector<size_t> idx(ys.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return ys[a] < ys[b]; });
  for (size_t i : idx)
    if (p.y_.empty() || ys[i] > p.y_.back()) p.y_.push_back(ys[i]), p.z_.push_back(zs[i]);
  if (p.y_.size() < 2) throw Error("profile " + p.name_ + ": a profile needs at least two points of different y");
  return p;
}

double TableProfile::z(double y) const {
  if (y <= y_.front()) return z_.front();
  if (y >= y_.back()) return z_.back();
  const auto it = std::upper_bound(y_.begin(), y_.end(), y);
  const size_t i = static_cast<size_t>(it - y_.begin()) - 1;
  const double a = (y - y_[i]) / (y_[i + 1] - y_[i]);
  return (1 - a) * z_[i] + a * z_[i + 1];
}

}  // namespace uicfit::contact
