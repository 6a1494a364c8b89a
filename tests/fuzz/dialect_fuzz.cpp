// libFuzzer harness for dialect detection and the sidecar writer's sniffing (issue 28): any text
// gets a sidecar draft or uicfit::Error, never a crash, a leak or a hang; a draft it writes must
// read back (the reader honours every dialect the sniffer records) or fail with uicfit::Error.
#include "common/error.hpp"
#include "fuzz_file.hpp"
#include "io/measurement.hpp"
#include "io/sidecar.hpp"
#include "io/text_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string csv = uicfit::fuzz::put("r.csv", data, size);
  uicfit::io::SidecarRequest q;
  q.kind = size % 2 ? "forced" : "decay";
  q.direction = "lateral";
  q.mass = 3391.0;
  try {
    const auto d = uicfit::io::draft_sidecar(csv, q);
    std::ofstream(csv.substr(0, csv.size() - 4) + ".toml", std::ios::trunc) << d.toml;
    (void)uicfit::read_measurement(csv);
  } catch (const uicfit::Error&) {
  }
  return 0;
}
