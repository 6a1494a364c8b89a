// libFuzzer harness for the parameter-file reader (wagon and rig schemas).
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <string>

#include "common/error.hpp"
#include "io/param_file.hpp"
#include "io/rig_params.hpp"
#include "wagon/parameters.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    char tmpl[] = "/tmp/uicfit-fuzzp-XXXXXX";
    return std::string(mkdtemp(tmpl)) + "/p.toml";
  }();
  std::ofstream(path, std::ios::binary) << std::string(reinterpret_cast<const char*>(data), size);
  for (const auto& schema : {uicfit::wagon::wagon_schema(), uicfit::rig_schema()}) {
    try {
      const auto f = uicfit::io::read_param_file(path, schema);
      (void)uicfit::io::format_param_file(f, schema);
    } catch (const uicfit::Error&) {
    }
  }
  return 0;
}
