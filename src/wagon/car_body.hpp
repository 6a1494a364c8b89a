#pragma once
// CarBody: rigid body with longitudinal x, lateral y, vertical z, roll phi, pitch chi and yaw
// psi about its centre of mass (small angles):
//   M xddot = sum Fx,   M yddot = sum Fy,   M zddot = sum Fz - M g
//   I_roll phiddot = sum (y_i Fz_i - z_i Fy_i)
//   I_pitch chiddot = sum (z_i Fx_i - x_i Fz_i)
//   I_yaw psiddot = sum (x_i Fy_i - y_i Fx_i)
// for forces F_i on the body at points r_i = (x_i, y_i, z_i) from the centre of mass. A point
// r_i moves by (x - psi y_i + chi z_i, y + psi x_i - phi z_i, z + phi y_i - chi x_i).
#include <array>

#include "wagon/freight.hpp"

namespace uicfit::wagon {

enum BodyDof { kX = 0, kY, kZ, kRoll, kPitch, kYaw, kBodyDofs };

class CarBody {
 public:
  explicit CarBody(const Inertia& I) : I_(I) {}
  const Inertia& inertia() const { return I_; }

  // Displacement and velocity of body point r (relative to the centre of mass). Templated on the
  // scalar (double, or a Jet for the linearisation).
  template <class T>
  static std::array<T, 3> point(const T* q, const std::array<double, 3>& r) {
    return {q[kX] - q[kYaw] * r[1] + q[kPitch] * r[2], q[kY] + q[kYaw] * r[0] - q[kRoll] * r[2],
            q[kZ] + q[kRoll] * r[1] - q[kPitch] * r[0]};
  }

  // Generalised accelerations from the sum of forces and moments (gravity added here).
  template <class T>
  void accelerations(const std::array<T, 3>& F, const std::array<T, 3>& M, double g, T* qdd) const {
    qdd[kX] = F[0] / I_.mass;
    qdd[kY] = F[1] / I_.mass;
    qdd[kZ] = F[2] / I_.mass - g;
    qdd[kRoll] = M[0] / I_.I_roll;
    qdd[kPitch] = M[1] / I_.I_pitch;
    qdd[kYaw] = M[2] / I_.I_yaw;
  }

  // Moment of force F applied at r.
  template <class T>
  static std::array<T, 3> moment(const std::array<double, 3>& r, const std::array<T, 3>& F) {
    return {r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2], r[0] * F[1] - r[1] * F[0]};
  }

 private:
  Inertia I_;
};

}  // namespace uicfit::wagon
