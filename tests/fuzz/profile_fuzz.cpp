// libFuzzer harness for the profile readers (MiniProf, SIMPACK, CSV): a profile or uicfit::Error.
#include "common/error.hpp"
#include "contact/profile_files.hpp"
#include "fuzz_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string f = uicfit::fuzz::put(size % 2 ? "p.whl" : "p.prr", data, size);
  for (auto role : {uicfit::contact::ProfileRole::wheel, uicfit::contact::ProfileRole::rail}) {
    try {
      (void)uicfit::contact::read_profile_file(f, role);
    } catch (const uicfit::Error&) {
    }
  }
  return 0;
}
