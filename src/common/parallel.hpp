#pragma once
// fn(i) for every i in [0, n) on `threads` workers (0: all cores, never more than n), the calling
// thread being one of them; items are claimed one at a time, so uneven items balance. The first
// exception thrown by fn stops further claims and is rethrown once every worker has returned.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace uicfit {

inline int worker_count(int requested, std::size_t items) {
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, std::min<int>(requested > 0 ? requested : hw, static_cast<int>(std::max<std::size_t>(items, 1))));
}

template <class F>
void parallel_for(std::size_t n, int threads, F&& fn) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex m;
  auto worker = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard lock(m);
        if (!failure) failure = std::current_exception();
        next = n;
      }
    }
  };
  {
    std::vector<std::jthread> pool;
    for (int w = 1; w < worker_count(threads, n); ++w) pool.emplace_back(worker);
    worker();
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace uicfit
