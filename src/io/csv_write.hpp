#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "friction/rig.hpp"

namespace uicfit::io {
// Columns t,x,v,F,f,phase (SI), written atomically.
std::string format_rig_trace(const RigTrace& tr);
void write_rig_trace(const std::filesystem::path& path, const RigTrace& tr);
}  // namespace uicfit::io
