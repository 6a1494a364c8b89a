#include "fit/batch.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <numeric>
#include <optional>
#include <thread>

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
  std::atomic<size_t> next{0};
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
  std::exception_ptr failure;  // from `done` (e.g. an output that cannot be written): stops the batch
  auto worker = [&] {
    for (size_t k; (k = next.fetch_add(1)) < n;) {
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
      if (failure) continue;
      try {
        release();
      } catch (...) {
        failure = std::current_exception();
        next = n;
      }
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const size_t nthreads = std::min<size_t>(opt.threads > 0 ? static_cast<size_t>(opt.threads) : hw, std::max<size_t>(n, 1));
  {
    std::vector<std::jthread> pool;
    for (size_t w = 1; w < nthreads; ++w) pool.emplace_back(worker);
    worker();
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace uicfit::fit
