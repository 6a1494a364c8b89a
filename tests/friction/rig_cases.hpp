#pragma once
// Rig cases spread over the ranges the fits must cover (empty/loaded, lateral/longitudinal).
#include <vector>

#include "friction/rig_exact.hpp"

namespace uicfit::test {

struct RigCase {
  const char* name;
  double m;
  LinkParams<double> link;
  double x0;
};

inline std::vector<RigCase> rig_cases() {
  return {
      {"lat-empty", 3391.0, {2.0e5, 2.0e6, 3000.0, 500.0}, 0.05},
      {"lat-empty-stiff", 3000.0, {6.0e5, 4.0e6, 6000.0, 300.0}, 0.04},
      {"lat-loaded", 8391.0, {4.0e5, 3.0e6, 5500.0, 3000.0}, 0.055},
      {"long-empty", 3391.0, {1.0e5, 1.0e6, 1000.0, 1000.0}, 0.03},
      {"long-loaded", 9000.0, {3.0e5, 1.5e6, 4000.0, 2000.0}, 0.06},
      {"undamped", 5000.0, {2.5e5, 2.5e6, 2500.0, 0.0}, 0.05},
  };
}

}  // namespace uicfit::test
