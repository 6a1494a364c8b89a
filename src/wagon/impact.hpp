#pragma once
// Impact: the axle-guard stops. Inside the clearance nothing acts; beyond it a stiff spring and
// damper push back:
//   F = k_stop (|d| - gap) sign(d) + c_stop ddot   for |d| > gap,   0 otherwise,
// for the relative displacement d of car body and axle box in that direction. Contact starts
// and ends are CVODE roots (d -/+ gap), so the integrator never steps across a stiffness jump.
#include <cmath>

namespace uicfit::wagon {

struct Impact {
  double gap_lat, gap_long;  // m
  double k_stop, c_stop;     // N/m, N s/m

  double force(double d, double ddot, double gap) const {
    if (std::abs(d) <= gap) return 0.0;
    return k_stop * (std::abs(d) - gap) * (d > 0 ? 1 : -1) + c_stop * ddot;
  }
};

}  // namespace uicfit::wagon
