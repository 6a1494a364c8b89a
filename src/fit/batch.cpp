#include "fit/batch.hpp"

#include <algorithm>
#include <mutex>
#include <numeric>
#include <optional>

#include "common/parallel.hpp"

namespace uicfit::fit {

void fit_batch(const std::vector<Measurement>& records, const FitOptions& opt, const std::function<void(const BatchItem&)>& done) {
  const size_t n = records.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  // Longest first: the last fits handed out are the short ones, so the workers end together.
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return records[a].t.size() > records[b].t.size(); });
  std::vector<std::optional<FitResult>> results(n);
  std::vector<std::string> errors(n);
  std::vector<bool> finished(n, false);
  std::mutex m;
  size_t released = 0;
  bool stopped = false;  // `done` threw (e.g. an output that cannot be written): nothing more is released
  FitOptions one = opt;
  one.threads = 1;
  auto release = [&] {  // under m: every finished result at the head of the input order
    while (released < n && finished[released]) {
      BatchItem item{released, results[released] ? &*results[released] : nullptr, errors[released]};
      done(item);
      results[released].reset();
      ++released;
    }
  };
  parallel_for(n, opt.threads, [&](size_t k) {
    const size_t i = order[k];
    std::optional<FitResult> r;
    std::string err;
    try {
      r = fit_tests({records[i]}, one);
    } catch (const std::exception& e) {
      err = e.what();
    }
    std::lock_guard lock(m);
    results[i] = std::move(r), errors[i] = std::move(err), finished[i] = true;
    if (stopped) return;
    try {
      release();
    } catch (...) {
      stopped = true;
      throw;  // parallel_for stops handing out records and rethrows it
    }
  });
}

}  // namespace uicfit::fit
