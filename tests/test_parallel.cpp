#include <doctest/doctest.h>

#include <atomic>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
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

namespace {

// A spawner whose k-th call fails as std::thread does when the system is out of threads
// (k = 0: never); it counts its calls.
struct FailingSpawn {
  int fail_at;
  int* calls;
  template <class Body>
  std::thread operator()(Body&& body) const {
    if (++*calls == fail_at) throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again));
    return std::thread(std::forward<Body>(body));
  }
};

}  // namespace

TEST_CASE("parallel_for runs the slots whose thread could not be created on the calling thread") {
  const std::size_t n = 23;
  std::vector<long> serial(n);
  for (std::size_t i = 0; i < n; ++i) serial[i] = static_cast<long>(i * i) - 7;
  for (const int threads : {2, 3, 8}) {
    for (int fail_at = 0; fail_at <= threads; ++fail_at) {
      CAPTURE(threads);
      CAPTURE(fail_at);
      std::vector<std::atomic<int>> calls(n);
      for (auto& c : calls) c = 0;
      std::vector<long> result(n);
      std::vector<std::thread::id> ran_on(n);
      int spawns = 0;
      lcec::detail::parallel_for(
          n, threads,
          [&](std::size_t i) {
            ++calls[i];
            result[i] = static_cast<long>(i * i) - 7;
            ran_on[i] = std::this_thread::get_id();
          },
          FailingSpawn{fail_at, &spawns});
      for (std::size_t i = 0; i < n; ++i) CHECK(calls[i] == 1);
      CHECK(result == serial);
      // After the first failure no more spawns are tried: slots fail_at - 1 and up run here.
      CHECK(spawns == (fail_at == 0 ? threads : fail_at));
      const std::size_t first_here = fail_at == 0 ? n : static_cast<std::size_t>(fail_at - 1);
      for (std::size_t i = 0; i < n; ++i) {
        const bool here = i % static_cast<std::size_t>(threads) >= first_here;
        CHECK((ran_on[i] == std::this_thread::get_id()) == here);
      }
    }
  }
}

TEST_CASE("parallel_for survives a spawn running out of memory") {
  std::vector<std::atomic<int>> calls(10);
  for (auto& c : calls) c = 0;
  int spawns = 0;
  const auto spawn = [&spawns](auto&& body) {
    if (++spawns == 2) throw std::bad_alloc();
    return std::thread(std::forward<decltype(body)>(body));
  };
  lcec::detail::parallel_for(calls.size(), 4, [&](std::size_t i) { ++calls[i]; }, spawn);
  for (const auto& c : calls) CHECK(c == 1);
}

TEST_CASE("parallel_for rethrows the lowest failing index's exception when spawns fail") {
  const auto work = [](std::size_t i) {
    if (i == 7 || i == 12 || i == 30) throw std::runtime_error("index " + std::to_string(i));
  };
  for (const int threads : {2, 3, 4, 16}) {
    for (int fail_at = 1; fail_at <= threads; ++fail_at) {
      CAPTURE(threads);
      CAPTURE(fail_at);
      int spawns = 0;
      std::string message;
      try {
        lcec::detail::parallel_for(40, threads, work, FailingSpawn{fail_at, &spawns});
      } catch (const std::runtime_error& e) {
        message = e.what();
      }
      CHECK(message == "index 7");
    }
  }
}
