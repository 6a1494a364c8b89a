#pragma once
// Parameter-file schema of a rig setup: [rig] mass and release, [link] the element.
#include "common/param_spec.hpp"
#include "friction/element.hpp"
#include "friction/uic_link.hpp"
#include "io/param_file.hpp"

namespace uicfit {

inline constexpr ParamSpec kRigSpecs[] = {
    {"mass", "kg", "moving mass of the rig", 3391.0, 0.0, 1e6, true},
    {"x0", "m", "release displacement of a decay test (element coordinates)", 0.05, -1.0, 1.0},
    {"duration", "s", "simulated duration", 10.0, 0.0, 1e5, true},
    {"rate", "Hz", "output sample rate", 200.0, 0.0, 1e7, true},
};

inline constexpr ChoiceSpec kRigLinkChoices[] = {kElementChoice};

// The link sections take every element's keys (a fit of sliders:2 writes k1_2, T0_2); the rig
// commands read coulomb's.
inline io::ParamSchema rig_schema() {
  io::ParamSchema s;
  s.sections = {{"rig", "rig setup", kRigSpecs, false},
                {"link", "UIC link element", element_family_specs(), false, kRigLinkChoices},
                {"link.lateral", "UIC link element, lateral", element_family_specs(), false, kRigLinkChoices},
                {"link.longitudinal", "UIC link element, longitudinal", element_family_specs(), false, kRigLinkChoices}};
  s.meta_keys = {"description", "source", "created", "uicfit_version", "git_commit"};
  return s;
}

inline LinkParams<double> link_from(const io::ParamFile& f, const io::ParamSchema& s,
                                    const std::string& section) {
  return {f.get_or_default(s, section, "k"), f.get_or_default(s, section, "k1"),
          f.get_or_default(s, section, "T0"), f.get_or_default(s, section, "c")};
}

}  // namespace uicfit
