#pragma once
// The page of a test plan (uicfit design --out): the expected link and rig, each candidate's
// predicted standard errors, the recommended plan, and two figures: the predicted relative
// standard error of every parameter against the pull-out (decays) and against the sine amplitude
// (forced tests), the candidates as points, the plan's tests marked, T0 / k1 as a line.
#include <filesystem>

#include "design/design.hpp"

namespace uicfit::report {

// Writes DIR/index.html, its figures and summary.json (page_title, for a reports index); returns
// the page path.
std::filesystem::path write_design_report(const design::Design& d, const std::filesystem::path& dir);

}  // namespace uicfit::report
