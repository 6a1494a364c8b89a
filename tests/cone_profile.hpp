#pragma once
// A conical wheel profile of slope gamma for the tests: the radius grows by gamma per unit
// lateral distance towards the flange side (table y = -S), over +/- 40 mm.
#include <string>

#include "contact/profiles.hpp"

namespace uicfit::test {

struct Cone : contact::Profile {
  double gamma;
  explicit Cone(double g) : gamma(g) {}
  double z(double y) const override { return gamma * y; }
  double y_min() const override { return -40.0; }
  double y_max() const override { return 40.0; }
  std::string name() const override { return "cone " + std::to_string(gamma); }
};

}  // namespace uicfit::test
