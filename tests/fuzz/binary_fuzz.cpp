// libFuzzer harness for the HDF5 and MAT readers (issue 28): any bytes behind a sidecar that
// names HDF5 or MAT channels give channels or uicfit::Error. Built twice (UICFIT_FUZZ_MAT picks
// the MAT reader); the libraries' own code is not instrumented, only uicfit's use of it.
#include "common/error.hpp"
#include "fuzz_file.hpp"
#include "io/binary_data.hpp"
#include "io/measurement.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#ifdef UICFIT_FUZZ_MAT
  const auto kind = uicfit::io::BinaryKind::mat;
  const std::string f = uicfit::fuzz::put("r.mat", data, size);
#else
  const auto kind = uicfit::io::BinaryKind::hdf5;
  const std::string f = uicfit::fuzz::put("r.h5", data, size);
#endif
  try {
    std::vector<std::string> names;
    for (const auto& c : uicfit::io::list_channels(f, kind))
      if (c.length > 0 && c.length < 10'000'000) names.push_back(c.name);
    (void)uicfit::io::read_channels(f, kind, names);
  } catch (const uicfit::Error&) {
  }
  return 0;
}
