// libFuzzer harness for the splitter (issue 46): any samples as a recording (decay or forced),
// found tests whose windows lie inside the record, in order, each cut out as a record or refused
// with uicfit::Error; never a crash or a hang.
#include <cstdlib>
#include <cstring>

#include "common/error.hpp"
#include "fit/tests_in_record.hpp"
#include "io/measurement.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  uicfit::Measurement m;
  m.name = "fuzz";
  m.kind = data[0] % 2 ? uicfit::TestKind::forced : uicfit::TestKind::decay;
  m.sample_rate = 10.0 + data[1];
  for (size_t i = 2; i + 2 <= size; i += 2) {
    int16_t v;
    std::memcpy(&v, data + i, 2);
    m.t.push_back(static_cast<double>(m.t.size()) / m.sample_rate);
    m.x.push_back(v * 1e-5);
  }
  m.force.assign(m.x.size(), 0.0);
  try {
    const auto found = uicfit::fit::find_tests(m);
    double last = -1e300;
    for (const auto& f : found) {
      if (f.window.start < m.t.front() || f.window.end > m.t.back() || f.window.start < last || f.window.end < f.window.start) std::abort();
      last = f.window.start;
      (void)uicfit::cut_window(m, f.window);
    }
  } catch (const uicfit::Error&) {
  }
  return 0;
}
