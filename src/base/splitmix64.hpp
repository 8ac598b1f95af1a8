// SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators"):
// the one generator behind bipedmc's random numbers -- the counter-based streams of the
// campaign designs (a hash of (seed, domain, indices)), the bootstrap of compare and of the
// Sobol' indices, the Morris trajectories and the chains of subset simulation.
#pragma once

#include <cstdint>

namespace bipedmc {

/// The Weyl increment of SplitMix64 (the golden ratio in 64 bits).
inline constexpr std::uint64_t kSplitMixGamma = 0x9E3779B97F4A7C15ULL;

/// One step of the Weyl sequence and its finalizer: z = x + gamma, then two xor-shift-multiply
/// rounds.  A bijection of the 64-bit integers with good avalanche, so also a hash.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += kSplitMixGamma;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// The top 53 bits of x as a double in [0, 1): exact, platform independent.
constexpr double unit_double(std::uint64_t x) {
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

/// A SplitMix64 stream: the k-th value is splitmix64(seed + (k - 1) gamma), as Vigna's
/// splitmix64.c (tests/test_compare.cpp checks its reference sequence).
class SplitMix64 {
public:
  explicit constexpr SplitMix64(std::uint64_t seed) : state_(seed) {}
  constexpr std::uint64_t next() {
    const std::uint64_t value = splitmix64(state_);
    state_ += kSplitMixGamma;
    return value;
  }
  /// Uniform on [0, 1).
  constexpr double uniform() { return unit_double(next()); }
  /// Uniform integer in [0, k), k small (the bias of the multiply is below 2^-50).
  constexpr int below(int k) { return static_cast<int>(uniform() * k); }

private:
  std::uint64_t state_;
};

} // namespace bipedmc
