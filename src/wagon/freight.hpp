#pragma once
// Freight loading (seed ch. 7): freight of mass M and density rho spread evenly over the floor
// d8 x d9 fills it to h = M / (rho d8 d9) < d4. The centre of mass moves to
//   z_c = (z0 M0 + (h/2 + d3) M) / (M0 + M)      (x, y unchanged: the freight is centred)
// and the inertias about the new centre follow from Steiner's theorem, the freight a uniform
// block d8 x d9 x h:
//   I_roll = I_roll0 + M0 (z0 - z_c)^2 + M (d9^2 + h^2)/12 + M (z_f - z_c)^2
//   I_pitch = I_pitch0 + M0 (z0 - z_c)^2 + M (d8^2 + h^2)/12 + M (z_f - z_c)^2
//   I_yaw  = I_yaw0 + M (d8^2 + d9^2)/12
#include <array>

#include "wagon/parameters.hpp"

namespace uicfit::wagon {

struct Inertia {
  double mass;                 // kg
  std::array<double, 3> com;   // m (x from the front, y from the left, z above the underframe)
  double I_roll, I_pitch, I_yaw;  // kg m^2 about the centre of mass
  double freight_height;       // m
};

// Throws Error when the freight does not fit under d4 (1 mm tolerance for rounded densities).
Inertia loaded_inertia(const WagonParams& p, double freight_mass, double freight_density);

}  // namespace uicfit::wagon
