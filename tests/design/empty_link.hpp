#pragma once
// The bundled empty lateral link (fits/lat-empty-decay-joint.json) on its rig, as the design tests plan for it.
#include "design/design.hpp"

namespace uicfit::test {

inline design::Setup empty_link() {
  design::Setup s;
  s.element = Element::parse("coulomb");
  s.link = {207951.0, 1550050.0, 2049.6, 850.14};
  s.link_source = "the bundled empty lateral link";
  s.mass = 3391;
  s.noise_x = 0.068e-3;
  s.noise_F = 30;
  s.rate = 200;
  s.hold = 0.5;
  return s;
}

}  // namespace uicfit::test
