#include "wagon/freight.hpp"

#include "common/error.hpp"

namespace uicfit::wagon {

Inertia loaded_inertia(const WagonParams& p, double M, double rho) {
  Inertia I{p.body_mass, {p.com_x, p.com_y, p.com_z}, p.I_roll, p.I_pitch, p.I_yaw, 0.0};
  if (M == 0) return I;
  if (!(M > 0) || !(rho > 0)) throw Error("freight mass and density must be > 0");
  const double h = M / (rho * p.floor_length * p.floor_width);
  // The seed's packed freight (183.3 kg/m^3) fills the wagon to d4 up to the rounding of the
  // density, so a millimetre is allowed.
  if (h > p.max_height + 1e-3)
    throw Error("freight of " + std::to_string(M) + " kg at " + std::to_string(rho) + " kg/m^3 stands " +
                std::to_string(h) + " m high: more than the largest height d4 = " + std::to_string(p.max_height) + " m");
  const double M0 = p.body_mass, z0 = p.com_z, zf = 0.5 * h + p.floor_height;
  const double zc = (z0 * M0 + zf * M) / (M0 + M);
  I.mass = M0 + M;
  I.com[2] = zc;
  I.freight_height = h;
  const double shift = M0 * (z0 - zc) * (z0 - zc) + M * (zf - zc) * (zf - zc);
  I.I_roll = p.I_roll + shift + M * (p.floor_width * p.floor_width + h * h) / 12;
  I.I_pitch = p.I_pitch + shift + M * (p.floor_length * p.floor_length + h * h) / 12;
  I.I_yaw = p.I_yaw + M * (p.floor_length * p.floor_length + p.floor_width * p.floor_width) / 12;
  return I;
}

}  // namespace uicfit::wagon
