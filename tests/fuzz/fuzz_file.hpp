#pragma once
// The harnesses hand the reader a file: one scratch folder per process, the input written to NAME.
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <string>

namespace uicfit::fuzz {
inline std::string put(const std::string& name, const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    char tmpl[] = "/tmp/uicfit-fuzz-XXXXXX";
    return std::string(mkdtemp(tmpl));
  }();
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << std::string(reinterpret_cast<const char*>(data), size);
  return path;
}
}  // namespace uicfit::fuzz
