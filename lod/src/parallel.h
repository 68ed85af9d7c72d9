// Internal: a small parallel loop over indices, for work whose items are independent and whose
// results are stored per index (so the outcome does not depend on the thread count).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace tetlod::lod::detail {

/// Calls f(i) for every i in [0, n), on up to `max_threads` threads (at most the hardware's;
/// 0: the hardware's), each taking the next index in turn. f must not throw.
template <typename F>
void parallelFor(size_t n, unsigned max_threads, F&& f) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned wanted = max_threads == 0 ? hw : max_threads;
  const unsigned threads = unsigned(std::min<size_t>({size_t(wanted), size_t(hw), n}));
  if (threads <= 1) {
    for (size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) f(i);
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace tetlod::lod::detail
