// libFuzzer harness for JSON rows (issue 46): any text as a JSON recording gives a grid and a
// layout, or uicfit::Error; and through the sidecar writer and the reader, a record or an Error.
#include "common/error.hpp"
#include "fuzz_file.hpp"
#include "io/grid.hpp"
#include "io/measurement.hpp"
#include "io/sheet_files.hpp"
#include "io/sidecar.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = uicfit::fuzz::put("r.json", data, size);
  try {
    const auto g = uicfit::io::read_json_rows(path, std::nullopt);
    (void)uicfit::io::sniff_layout(g, uicfit::io::NumberFormat{}, path);
    uicfit::io::SidecarRequest q{"forced", "lateral", 3391.0};
    q.time_channel = "1", q.displacement_channel = "2", q.force_channel = "3", q.displacement_unit = "in", q.force_unit = "kip";
    const auto d = uicfit::io::draft_sidecar(path, q);
    std::ofstream(path.substr(0, path.size() - 5) + ".toml", std::ios::trunc) << d.toml;
    (void)uicfit::read_measurement(path);
  } catch (const uicfit::Error&) {
  }
  return 0;
}
