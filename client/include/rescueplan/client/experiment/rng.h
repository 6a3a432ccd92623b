// The experiments' random numbers: the core's SplitMix64 (rescueplan/core/rng.h) with integer and
// real draws written out here, because the standard distributions (std::uniform_int_distribution
// ...) may give different numbers on different standard libraries, and the committed scenario
// files and the suite must come out byte for byte the same everywhere.
//
// Thread-safety: a value; one per thread (or per scenario).
#pragma once

#include <cstdint>

#include "rescueplan/core/rng.h"

namespace rescueplan::client::experiment {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}

  // SplitMix64's next output.
  std::uint64_t Next() { return gen_.Next(); }

  // Uniform integer in [lo, hi] (inclusive), by rejection so there is no modulo bias. (Its
  // rejection rule differs from SplitMix64::Below's; the committed scenarios were drawn with it.)
  int UniformInt(int lo, int hi) {
    const std::uint64_t span = std::uint64_t(std::int64_t(hi) - lo) + 1;
    const std::uint64_t limit = ~std::uint64_t(0) - (~std::uint64_t(0) % span);
    std::uint64_t x = Next();
    while (x >= limit) x = Next();
    return int(std::int64_t(lo) + std::int64_t(x % span));
  }

  // Uniform real in [0, 1) from the top 53 bits.
  double Uniform01() { return gen_.Uniform(); }
  double UniformReal(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  bool Bernoulli(double p) { return Uniform01() < p; }

 private:
  SplitMix64 gen_;
};

// A seed for item `index` of a stream seeded with `seed`, independent of how many draws other
// items made (so scenario i of the suite is the same whatever thread or order makes it).
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t index) {
  Rng r(seed ^ (0xD1B54A32D192ED03ull * (index + 1)));
  r.Next();
  return r.Next();
}

}  // namespace rescueplan::client::experiment
