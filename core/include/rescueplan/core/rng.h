// SplitMix64 (Steele, Lea, Flood 2014): the project's one random generator. Its output is fixed
// by its definition (state += 0x9e3779b97f4a7c15, then the xor-shift-multiply finaliser with
// 0xbf58476d1ce4e5b9 and 0x94d049bb133111eb), so the same seed gives the same numbers on every
// platform and standard library; no std:: distribution is used on top of it for the same reason.
// The hypothesis generator (hypotheses.h documents its draws) and the client's experiments draw
// from it; committed scenario files depend on these exact sequences.
//
// Thread-safety: a value; use one per thread (or per independent stream).
#pragma once

#include <cstdint>

namespace rescueplan {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  // The next 64-bit output.
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  // u in [0, 1): the top 53 bits of one output times 2^-53 (exact in a double).
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }

  // Unbiased integer in [0, bound), bound >= 1: outputs below 2^64 mod bound are rejected, then
  // the accepted output is taken modulo bound.
  std::uint64_t Below(std::uint64_t bound) {
    const std::uint64_t threshold = (0 - bound) % bound;
    for (;;) {
      const std::uint64_t x = Next();
      if (x >= threshold) return x % bound;
    }
  }

 private:
  std::uint64_t state_;
};

}  // namespace rescueplan
