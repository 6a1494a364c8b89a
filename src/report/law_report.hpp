#pragma once
// The load law's page: each link parameter against the vertical load, the records' own fits with
// their 95 % intervals, the law with its 95 % band, the likelihood-ratio test, mu and the
// pendulum length.
#include <filesystem>

#include "fit/load_law.hpp"

namespace uicfit::report {

// Writes DIR/<name>/index.html, its figure and summary.json (with page_title, for the index);
// returns the page path.
std::filesystem::path write_law_report(const fit::LoadLawResult& L, const std::filesystem::path& law_json,
                                       const std::filesystem::path& reports_dir);

}  // namespace uicfit::report
