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

// docs/design.md's worked example: the rig allows 10 mm of travel, 8 s records; its targets.
inline std::vector<design::Candidate> worked_example_candidates() {
  std::vector<design::Candidate> c;
  for (const char* x : {"10@8", "6@8", "4@8", "3@8", "2@8", "1@8"}) c.push_back(design::Candidate::parse_decay(x));
  return c;
}
inline constexpr const char* kWorkedExampleTargets = "T0=1%,k1=5%,k=5%";

}  // namespace uicfit::test
