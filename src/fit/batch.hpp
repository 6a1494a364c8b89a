#pragma once
// A batch of separate fits (one per recording) on several threads: the recordings are handed out
// longest first (by sample count) to `threads` workers, each fit running its multi-start on
// its own thread, so that a batch of many records uses the cores fully (the multi-start of one
// fit runs its physics start alone first and abandons dominated starts, which leaves little to
// share out within a fit). Results are released in input order.
#include <functional>
#include <string>
#include <vector>

#include "fit/fit.hpp"

namespace uicfit::fit {

// One recording's outcome: its fit, or the error that stopped it.
struct BatchItem {
  size_t index = 0;
  const FitResult* result = nullptr;  // null when the fit threw
  std::string error;
};

// opt.threads: workers for the batch (0: all cores); each fit gets one thread. `done` is called
// once per recording in input order (never concurrently), as soon as it and all before it are
// finished: outputs can be written as the batch goes.
void fit_batch(const std::vector<Measurement>& records, const FitOptions& opt, const std::function<void(const BatchItem&)>& done);

}  // namespace uicfit::fit
