// libFuzzer harness for the cell grammar (issue 46): time stamps, numbers in every decimal and
// thousands convention, gap markers and preamble rates, on any bytes: a value or none, never a
// crash; and a stamp that parses gives a finite time of day.
#include <cmath>
#include <cstdlib>
#include <string>

#include "io/grid.hpp"
#include "io/timestamp.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s(reinterpret_cast<const char*>(data), size);
  if (const auto st = uicfit::io::parse_stamp(s); st && !std::isfinite(st->tod)) std::abort();
  for (char dec : {'.', ','})
    for (char th : {'\0', '.', ',', ' ', '\''}) {
      const auto v = uicfit::io::parse_number(s, uicfit::io::NumberFormat{dec, th});
      if (v && !std::isfinite(*v)) std::abort();
    }
  (void)uicfit::io::is_gap_marker(s);
  (void)uicfit::io::rate_in_preamble({s});
  return 0;
}
