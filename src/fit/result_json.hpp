#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>

#include "fit/result.hpp"

namespace uicfit::fit {
// The fit JSON schema (keys fixed, more allowed); SI values; NaN written as null.
nlohmann::json to_json(const FitResult& r);
// Writes DIR/<name>.json and DIR/<name>.toml (parameter-file format), atomically.
void write_fit(const FitResult& r, const std::filesystem::path& dir);
std::string one_line_summary(const FitResult& r);
}  // namespace uicfit::fit
