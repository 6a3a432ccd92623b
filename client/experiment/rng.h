// The experiments' random numbers: SplitMix64 (Steele, Lea and Flood 2014) with integer and real
// draws written out here, because the standard distributions (std::uniform_int_distribution ...)
// may give different numbers on different standard libraries, and the committed scenario files
// and the suite must come out byte for byte the same everywhere.
//
// Thread-safety: a value; one per thread (or per scenario).
#pragma once

#include <cstdint>

namespace rescueplan::client::experiment {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}

  // SplitMix64's next output.
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Uniform integer in [lo, hi] (inclusive), by rejection so there is no modulo bias.
  int UniformInt(int lo, int hi) {
    const std::uint64_t span = std::uint64_t(std::int64_t(hi) - lo) + 1;
    const std::uint64_t limit = ~std::uint64_t(0) - (~std::uint64_t(0) % span);
    std::uint64_t x = Next();
    while (x >= limit) x = Next();
    return int(std::int64_t(lo) + std::int64_t(x % span));
  }

  // Uniform real in [0, 1) from the top 53 bits.
  double Uniform01() { return double(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double UniformReal(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  bool Bernoulli(double p) { return Uniform01() < p; }

 private:
  std::uint64_t state_;
};

// A seed for item `index` of a stream seeded with `seed`, independent of how many draws other
// items made (so scenario i of the suite is the same whatever thread or order makes it).
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t index) {
  Rng r(seed ^ (0xD1B54A32D192ED03ull * (index + 1)));
  r.Next();
  return r.Next();
}

}  // namespace rescueplan::client::experiment
