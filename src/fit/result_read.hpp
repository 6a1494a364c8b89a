#pragma once
#include <filesystem>

#include "fit/result.hpp"

namespace uicfit::fit {
// Reads a fit JSON written by write_fit; errors name the file and the missing or bad key.
FitResult read_fit(const std::filesystem::path& path);
}  // namespace uicfit::fit
