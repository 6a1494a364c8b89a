#pragma once
// Runs the real uicfit binary and captures its exit status and output.
#include <array>
#include <cstdio>
#include <string>

namespace uicfit::test {

struct Run {
  int status;
  std::string out;  // stdout and stderr together
};

// Any command line (stdout and stderr together).
inline Run uicfit_cmd(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  Run r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline Run uicfit(const std::string& args) { return uicfit_cmd(std::string(UICFIT_BINARY) + " " + args); }

}  // namespace uicfit::test
