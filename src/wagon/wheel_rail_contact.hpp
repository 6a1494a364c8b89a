#pragma once
// WheelRailContact, for one wheelset. At standstill the rails carry the vertical wheel loads:
// half the wheelset weight plus the vertical spring force of the axle box on that side. Creep
// forces and the contact geometry for running come with the running model (issue #7).
#include <array>

namespace uicfit::wagon {

struct WheelRailContact {
  double wheelset_weight;  // N

  // Q (N) on the left and right wheel from the vertical box forces (N) on each side.
  std::array<double, 2> standstill_wheel_loads(double box_left, double box_right) const {
    return {box_left + 0.5 * wheelset_weight, box_right + 0.5 * wheelset_weight};
  }
};

}  // namespace uicfit::wagon
