#pragma once
/// \file
/// Reproducible random numbers. Every random choice in lcec draws from a `Random` seeded
/// from the options (default 0). The standard distributions are avoided on purpose: their
/// output differs between standard libraries. Here:
///  - next(), below() and uniform() are integer arithmetic and exact scaling: bit-identical
///    on every platform and compiler.
///  - uniform(lo, hi) rounds a multiply and an add, bit-identical as well unless the compiler
///    fuses them into one FMA (GCC does by default on targets with FMA: AArch64, x86-64 with
///    -mfma or -march=haswell; -ffp-contract=off stops it) or rounds through x87 extended
///    precision. Ranges whose width is a power of two, as in uniform(-3, 5), multiply exactly
///    and are immune.
///  - normal() is exact but for std::log and std::cos, which the standard leaves to the maths
///    library. glibc 2.36 on x86-64 returns the correctly rounded value for all but 0.08%
///    (log) and 0.14% (cos) of normal()'s arguments and is within 0.52 ulp for all (checked
///    against quad precision over 3 x 10^6 draws), so another library may change a normal()
///    value in its last bits; how many draws it takes (two uniforms) never changes, so later
///    draws are unaffected.

#include <cmath>
#include <cstdint>
#include <limits>

namespace lcec {

/// SplitMix64-seeded xoshiro256** generator with portable uniform helpers.
class Random {
 public:
  explicit Random(std::uint64_t seed = 0) noexcept {
    std::uint64_t x = seed;
    for (auto& word : state_) word = splitmix64(x);
  }

  /// Next 64 random bits.
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform integer in [0, n) for n >= 1, without modulo bias (Lemire's multiply-shift with
  /// rejection). below(0) returns 0 and consumes one draw, as below(1) does: the product is 0,
  /// so the rejection branch and its division are never reached.
  std::uint32_t below(std::uint32_t n) noexcept {
    std::uint64_t product = (next() >> 32) * n;
    auto low = static_cast<std::uint32_t>(product);
    if (low < n) {
      const std::uint32_t threshold = static_cast<std::uint32_t>(-n) % n;
      while (low < threshold) {
        product = (next() >> 32) * n;
        low = static_cast<std::uint32_t>(product);
      }
    }
    return static_cast<std::uint32_t>(product >> 32);
  }

  /// Uniform double in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  /// Uniform double in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Standard normal deviate (Box–Muller; one of the pair is discarded to stay stateless).
  double normal() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) noexcept {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  std::uint64_t state_[4]{};
};

}  // namespace lcec
