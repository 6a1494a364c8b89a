#pragma once
// Impact: the axle-guard stops. Inside the clearance nothing acts; beyond it a stiff spring and
// damper push back:
//   F = k_stop (|d| - gap) sign(d) + c_stop ddot   for |d| > gap,   0 otherwise,
// for the relative displacement d of car body and axle box in that direction. Contact starts
// and ends are CVODE roots (d -/+ gap), so the integrator never steps across a stiffness jump.
#include <cmath>

#include "friction/scalar.hpp"

namespace uicfit::wagon {

struct Impact {
  double gap_lat, gap_long;  // m
  double k_stop, c_stop;     // N/m, N s/m

  template <class T>
  T force(const T& d, const T& ddot, double gap) const {
    const double dv = value_of(d);
    if (std::abs(dv) <= gap) return T(0.0);
    return dv > 0 ? k_stop * (d - gap) + c_stop * ddot : k_stop * (d + gap) + c_stop * ddot;
  }
};

}  // namespace uicfit::wagon
