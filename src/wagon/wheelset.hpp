#pragma once
// Wheelset: lateral y and yaw psi as states. At standstill the wheelsets are held on the track
// (their coordinates stay zero); running, WheelRailContact supplies the contact forces.
//   m yddot = sum Fy (suspension and stops on the wheelset) + contact
//   I_yaw psiddot = sum (x_b Fy_b - y_b Fx_b about the wheelset centre) + contact
namespace uicfit::wagon {

enum WheelsetDof { kWy = 0, kWyaw, kWheelsetDofs };

struct Wheelset {
  double x;        // m, longitudinal position relative to the car body centre of mass
  double mass;     // kg
  double I_yaw;    // kg m^2

  // Lateral and longitudinal displacement of the axle box at lateral offset y_box.
  template <class T>
  static T box_lateral(const T* w) { return w[kWy]; }
  template <class T>
  static T box_longitudinal(const T* w, double y_box) { return -w[kWyaw] * y_box; }
};

}  // namespace uicfit::wagon
