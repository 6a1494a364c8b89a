// libFuzzer harness for the spreadsheet reader (issue 46): any bytes as an .xlsx (a zip of XML
// parts) give a grid or uicfit::Error, never a crash, a leak or a hang; a grid it gives is sniffed
// for a layout, which also ends in a layout or uicfit::Error.
#include "common/error.hpp"
#include "fuzz_file.hpp"
#include "io/grid.hpp"
#include "io/sheet_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = uicfit::fuzz::put("r.xlsx", data, size);
  try {
    const auto g = uicfit::io::read_xlsx(path, std::nullopt);
    (void)uicfit::io::sniff_layout(g, uicfit::io::NumberFormat{}, path);
  } catch (const uicfit::Error&) {
  }
  return 0;
}
