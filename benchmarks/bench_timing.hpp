#pragma once
// The benchmarks' one timer: the median of `runs` timed calls after one untimed warm-up.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace lcec::bench {

template <class F>
double median_ms(int runs, F&& f) {
  f();  // warm-up: first-touch allocations and cold caches are not what a stage costs
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(runs));
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(times.size() / 2), times.end());
  return times[times.size() / 2];
}

}  // namespace lcec::bench
