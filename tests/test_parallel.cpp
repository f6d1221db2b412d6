#include <doctest/doctest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "lcec/detail/parallel.hpp"

TEST_CASE("parallel_for runs every index exactly once at any thread count") {
  for (const int threads : {0, 1, 2, 3, 8}) {
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{5}, std::size_t{100}}) {
      std::vector<std::atomic<int>> calls(n);
      for (auto& c : calls) c = 0;
      lcec::detail::parallel_for(n, threads, [&](std::size_t i) { ++calls[i]; });
      for (std::size_t i = 0; i < n; ++i) CHECK(calls[i] == 1);
    }
  }
}

TEST_CASE("parallel_for rethrows the exception of the lowest failing index, as the serial loop does") {
  // Indices 7, 12 and 30 fail; 7 is the one a serial loop meets first.
  const auto work = [](std::size_t i) {
    if (i == 7 || i == 12 || i == 30) throw std::runtime_error("index " + std::to_string(i));
  };
  for (const int threads : {1, 2, 3, 4, 16}) {
    std::string message;
    try {
      lcec::detail::parallel_for(40, threads, work);
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    CHECK(message == "index 7");
  }
}
