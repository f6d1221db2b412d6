#pragma once
/// \file
/// The one threading primitive of lcec: an index loop over `std::thread`s.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <utility>
#include <vector>

namespace lcec::detail {

/// Starts a `std::thread` running `body`: the spawner of the public `parallel_for`.
struct SpawnThread {
  template <class Body>
  std::thread operator()(Body&& body) const {
    return std::thread(std::forward<Body>(body));
  }
};

/// `parallel_for` with the thread creation injected: `spawn(body)` must return a joinable
/// `std::thread` running `body`, or throw without having run it. Exists so that tests can make
/// the spawn fail; lcec itself calls the overload below.
template <class Work, class Spawn>
void parallel_for(std::size_t n, int num_threads, const Work& work, Spawn&& spawn) {
  std::size_t threads = num_threads > 0 ? static_cast<std::size_t>(num_threads) : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) work(i);
    return;
  }
  std::vector<std::exception_ptr> failure(threads);
  std::vector<std::size_t> failed_at(threads, n);
  // Slot t handles t, t + threads, ... whichever thread runs it, so a slot that could not get a
  // thread of its own changes only where it runs, never what it computes or throws.
  const auto run_slot = [&](std::size_t t) {
    for (std::size_t i = t; i < n; i += threads) {
      try {
        work(i);
      } catch (...) {
        failure[t] = std::current_exception();
        failed_at[t] = i;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads);
  try {
    while (pool.size() < threads) {
      const std::size_t t = pool.size();
      pool.push_back(spawn([&run_slot, t] { run_slot(t); }));
    }
  } catch (...) {
    // Out of threads or memory (std::system_error, std::bad_alloc): the slots not yet started
    // run here below. Leaving instead would destroy joinable threads, i.e. std::terminate.
  }
  for (std::size_t t = pool.size(); t < threads; ++t) run_slot(t);
  for (auto& thread : pool) thread.join();
  // The lowest failing index always ran (its slot stops only at an earlier failure of its own,
  // and there is none), so this is the exception the serial loop throws.
  std::size_t first = threads;
  for (std::size_t t = 0; t < threads; ++t) {
    if (failure[t] && (first == threads || failed_at[t] < failed_at[first])) first = t;
  }
  if (first < threads) std::rethrow_exception(failure[first]);
}

/// Runs `work(i)` for i in [0, n) on up to `num_threads` threads (0: hardware concurrency).
/// Each index is handled by exactly one call, so writing to slot i needs no locking. Indices
/// are dealt round-robin, so results never depend on scheduling. When calls throw, the
/// remaining indices of that thread are skipped and the exception of the lowest failing index
/// is rethrown after every thread has joined (the same one at any thread count). When a thread
/// cannot be created, its indices run on the calling thread instead, with the same results.
///
/// Threads are started per call, not pooled: a call at 2 threads costs about 45 µs (up to
/// 150 µs on a busy machine; measured with 2 to 8 trivial items, 2-core x86-64, glibc 2.36),
/// against milliseconds for each of the stages lcec runs through it.
template <class Work>
void parallel_for(std::size_t n, int num_threads, const Work& work) {
  parallel_for(n, num_threads, work, SpawnThread{});
}

}  // namespace lcec::detail
