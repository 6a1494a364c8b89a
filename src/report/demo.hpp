#pragma once
#include <filesystem>

#include "friction/rig_exact.hpp"

namespace uicfit::report {
// The seed's chapter 8 demonstration: figures 8.2 (time history), 8.3 (full loop), 8.4 (zoom on
// the final, off-centre oscillation) and 8.5 (3-D trace) for one decay, with a page.
std::filesystem::path write_dry_friction_demo(const RigDecaySetup<double>& setup, double duration, double rate,
                                              const std::filesystem::path& dir);
}  // namespace uicfit::report
