#pragma once
// Time as clocks write it: ISO 8601 date-times ("2026-11-03T09:41:17.250Z", "2026-11-03 09:41:17.250",
// with an offset "+01:00" or none), the German date "03.11.2026 09:41:17,250", and clock time alone
// ("09:41:17.250"); fractional seconds with '.' or ','. A recording's time is seconds from its first
// sample, so a stamp is read as seconds since a fixed origin (1970-01-01 for dated stamps, the day's
// midnight for clock time) and the first sample is subtracted afterwards.
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace uicfit::io {

// Kept as day and time of day so that a difference of two stamps keeps the stamps' microseconds
// (seconds since 1970 in one double would leave 0.2 us).
struct Stamp {
  long day = 0;     // days since 1970-01-01 (dated), else 0
  double tod = 0;   // s since that day's midnight, UTC (an offset applied)
  bool dated = false;
};

// nullopt when `text` is not a stamp (a plain number never is: a stamp has h:m:s).
std::optional<Stamp> parse_stamp(std::string_view text);

// Spreadsheet serial days (1899-12-30 = day 0, as Excel and LibreOffice count) in seconds.
inline constexpr double kSecondsPerDay = 86400.0;

// Seconds from the first sample. Clock times without a date that fall back by more than half a
// day crossed midnight and are carried into the next day; dated stamps are taken as they are.
// `day_rolls` receives the indices where midnight was crossed.
std::vector<double> seconds_from_first(std::span<const Stamp> stamps, std::vector<size_t>* day_rolls = nullptr);

}  // namespace uicfit::io
