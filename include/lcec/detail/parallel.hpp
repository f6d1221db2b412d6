#pragma once
/// \file
/// The one threading primitive of lcec: an index loop over `std::thread`s.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace lcec::detail {

/// Runs `work(i)` for i in [0, n) on up to `num_threads` threads (0: hardware concurrency).
/// Each index is handled by exactly one call, so writing to slot i needs no locking. Indices
/// are dealt round-robin, so results never depend on scheduling. When calls throw, the
/// remaining indices of that thread are skipped and the exception of the lowest failing index
/// is rethrown after every thread has joined (the same one at any thread count).
template <class Work>
void parallel_for(std::size_t n, int num_threads, const Work& work) {
  std::size_t threads = num_threads > 0 ? static_cast<std::size_t>(num_threads) : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) work(i);
    return;
  }
  std::vector<std::exception_ptr> failure(threads);
  std::vector<std::size_t> failed_at(threads, n);
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (std::size_t t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (std::size_t i = t; i < n; i += threads) {
        try {
          work(i);
        } catch (...) {
          failure[t] = std::current_exception();
          failed_at[t] = i;
          return;
        }
      }
    });
  }
  for (auto& thread : pool) thread.join();
  // The lowest failing index always ran (its thread stops only at an earlier failure of its
  // own, and there is none), so this is the exception the serial loop throws.
  std::size_t first = threads;
  for (std::size_t t = 0; t < threads; ++t) {
    if (failure[t] && (first == threads || failed_at[t] < failed_at[first])) first = t;
  }
  if (first < threads) std::rethrow_exception(failure[first]);
}

}  // namespace lcec::detail
