#include "lcec/core/random.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>

TEST_CASE("Random is reproducible from its seed and differs between seeds") {
  lcec::Random a(5), b(5), c(6);
  int differing = 0;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next();
    CHECK(x == b.next());
    differing += x != c.next();
  }
  CHECK(differing == 100);
}

TEST_CASE("below(n) is uniform and in range") {
  lcec::Random random(1);
  std::array<int, 7> counts{};
  const int draws = 70000;
  for (int i = 0; i < draws; ++i) {
    const std::uint32_t k = random.below(7);
    REQUIRE(k < 7);
    ++counts[k];
  }
  // each bin expects 10000 with sd ~93; 5 sd
  for (int count : counts) CHECK(std::abs(count - 10000) < 470);
  CHECK(random.below(1) == 0);
}

TEST_CASE("uniform() covers [0, 1) with the right mean") {
  lcec::Random random(2);
  double sum = 0, lo = 1, hi = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = random.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  CHECK(sum / 100000 == doctest::Approx(0.5).epsilon(0.01));
  CHECK(lo < 1e-3);
  CHECK(hi > 1 - 1e-3);
  const double v = random.uniform(-3, 5);
  CHECK(v >= -3);
  CHECK(v < 5);
}

TEST_CASE("normal() has zero mean and unit variance") {
  lcec::Random random(3);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = random.normal();
    sum += x;
    sum2 += x * x;
  }
  CHECK(std::abs(sum / n) < 0.01);                // sd of the mean 0.0022
  CHECK(std::abs(sum2 / n - 1.0) < 0.02);         // sd of the variance ~0.0032
}

TEST_CASE("below(0) returns 0 and consumes one draw, as below(1) does") {
  lcec::Random a(9), b(9), c(9);
  CHECK(a.below(0) == 0);
  CHECK(b.below(1) == 0);
  c.next();
  const std::uint64_t after = c.next();
  CHECK(a.next() == after);
  CHECK(b.next() == after);
}

TEST_CASE("a fixed seed gives the same draws on every platform") {
  // Computed once (glibc 2.36, x86-64) and checked against a separate xoshiro256** for next().
  lcec::Random random(2026);
  CHECK(random.next() == 0x92e011592e98ae15ULL);
  CHECK(random.next() == 0x489f37946d6d18d8ULL);
  CHECK(random.next() == 0xd0009e279d9cdedaULL);
  CHECK(random.below(1) == 0);
  CHECK(random.below(6) == 4);
  CHECK(random.below(1000) == 788);
  CHECK(random.below(4294967295u) == 3580769357u);
  // Bit-exact: no tolerance. uniform(-3, 5) scales by 8 exactly, so an FMA cannot change it.
  CHECK(random.uniform() == 0x1.a86434718d02fp-1);
  CHECK(random.uniform() == 0x1.b8d6a5d598b74p-1);
  CHECK(random.uniform() == 0x1.e7292c6d49f44p-3);
  CHECK(random.uniform(-3, 5) == 0x1.2e92a65cebb89p+2);
  CHECK(random.uniform(-3, 5) == -0x1.c552dda08658p-2);
  // normal() goes through the maths library's log and cos: exact up to their last bits.
  for (const double expected : {-0.22515154486433292, -0.0056479277548173983, 0.27325809710465593, -1.3254598554693175}) {
    const double x = random.normal();
    CHECK(std::abs(x - expected) <= 1e-12 * std::abs(expected));
  }
}
