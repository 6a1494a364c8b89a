#pragma once
// Several tests in one continuous recording: a rig released three times, or driven in blocks at
// several amplitudes with pauses between. A record is cut into runs of stillness and motion
// (blocks of 0.1 s whose range stays within 8 noise sigma are still). A decay's test is a still
// hold followed by an oscillation (three or more turning points beyond 10 sigma, the first swing
// beyond 30 sigma); it ends where the rig starts pulling out for the next one (the monotone run
// into the next hold), or at the end. A forced test is a run of motion between pauses of 0.5 s
// or more. The fit refuses a record with several (fit/problem.cpp); `uicfit split` and a
// sidecar's [[windows]] take them one by one.
#include <vector>

#include "io/measurement.hpp"

namespace uicfit::fit {

struct FoundTest {
  Window window;        // on the record's time axis, named STEM@START
  double release = 0;   // s, the end of the hold (decays)
  double hold_level = 0;  // m (decays)
};
std::vector<FoundTest> find_tests(const Measurement& m);

// "3 releases at 1.00, 12.30 and 23.60 s" (decays) or "2 excitation blocks at ...".
std::string describe_tests(const Measurement& m, const std::vector<FoundTest>& found);

// Throws Error when m holds more than one test, naming them and the two ways to take them apart.
void refuse_several_tests(const Measurement& m);

}  // namespace uicfit::fit
