#pragma once
// The fleet page (issue 47): the registry's wagons by axle box, the current k and T0 of each
// link with its standard error, links outside their limits and links that moved since their
// previous fit marked, and each link's T0 trend as a figure.
#include <filesystem>
#include <optional>

#include "registry/registry.hpp"
#include "report/gnuplot.hpp"

namespace uicfit::report {

// One link's `param` over its fits (rows in date order): 95 % error bars on the fits that are ok,
// the others as open circles, dates on the x axis with a margin of a tenth of the span (at least
// a month). `uicfit registry trend` and the fleet page draw it.
Figure trend_figure(const std::vector<registry::Row>& rows, const std::string& param, const std::string& name, const std::string& title);

// Writes REPORTS/fleet/index.html, its figures and summary.json, and refreshes REPORTS/index.html.
std::filesystem::path write_fleet_report(const registry::Registry& R, const std::vector<registry::Limit>& limits,
                                         const std::string& db_name, const std::filesystem::path& reports_dir);

}  // namespace uicfit::report
