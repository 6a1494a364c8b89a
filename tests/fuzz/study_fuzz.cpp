// libFuzzer harness for the study-file reader (issue 35): any text gets a Study or uicfit::Error,
// never a crash, a leak or a hang. The study file sits in a folder where `params` is the
// bundled parameter sets (the seeds' base = "params/hbbills311-empty.toml" resolves), so that
// inputs get past the base set to the [[input]] and [outputs] tables; a Study read is drawn
// from once (every declared input kind).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.hpp"
#include "study/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path file = [] {
    char tmpl[] = "/tmp/uicfit-fuzzs-XXXXXX";
    const std::filesystem::path dir = mkdtemp(tmpl);
    std::error_code ec;
    std::filesystem::create_directory_symlink(std::filesystem::current_path() / "params", dir / "params", ec);
    return dir / "s.toml";
  }();
  std::ofstream(file, std::ios::binary | std::ios::trunc) << std::string(reinterpret_cast<const char*>(data), size);
  try {
    const uicfit::study::Study s = uicfit::study::read_study(file);
    (void)uicfit::study::draw_inputs(s, 0);
  } catch (const uicfit::Error&) {
  }
  return 0;
}
