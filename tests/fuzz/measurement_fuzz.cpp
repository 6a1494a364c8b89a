// libFuzzer harness for the measurement reader. An input is "TOML\n----\nCSV" (a sidecar and its
// data); without the separator the whole input is the CSV beside a fixed valid sidecar. The
// reader must answer every input with a value or uicfit::Error, never a crash, a leak or a hang.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "common/error.hpp"
#include "io/measurement.hpp"

namespace {
const std::string& dir() {
  static const std::string d = [] {
    char tmpl[] = "/tmp/uicfit-fuzz-XXXXXX";
    return std::string(mkdtemp(tmpl));
  }();
  return d;
}
void put(const std::string& path, const std::string& s) { std::ofstream(path, std::ios::binary) << s; }
const char* kSidecar =
    "[test]\nname = \"f\"\nkind = \"decay\"\ndirection = \"lateral\"\n[rig]\nmass = 3391.0\n[channels]\ntime = \"t\"\n"
    "displacement = \"x\"\n[units]\ntime = \"s\"\ndisplacement = \"mm\"\n";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const auto sep = in.find("\n----\n");
  put(dir() + "/f.toml", sep == std::string::npos ? kSidecar : in.substr(0, sep));
  put(dir() + "/f.csv", sep == std::string::npos ? in : in.substr(sep + 6));
  try {
    (void)uicfit::read_measurement(dir() + "/f.csv");
  } catch (const uicfit::Error&) {
  }
  return 0;
}
