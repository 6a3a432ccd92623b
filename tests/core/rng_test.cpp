// Tests of the core's SplitMix64 (rng.h): the published reference outputs, the documented
// uniform mapping, and Below's range and rejection rule.
#include "rescueplan/core/rng.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <set>

namespace rescueplan {
namespace {

TEST(SplitMix64Test, MatchesReferenceOutputs) {
  // SplitMix64 seeded with 0 (Vigna's splitmix64.c) and with 1234567 (the generator's anchor).
  SplitMix64 zero(0);
  EXPECT_EQ(zero.Next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(zero.Next(), 0x6E789E6AA1B965F4ull);
  SplitMix64 anchor(1234567);
  EXPECT_EQ(anchor.Next(), 6457827717110365317ull);
}

TEST(SplitMix64Test, UniformIsTheTop53BitsOfOneOutput) {
  SplitMix64 a(99), b(99);
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = b.Next();
    const double u = a.Uniform();
    EXPECT_EQ(u, double(x >> 11) / 9007199254740992.0);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(SplitMix64Test, BelowStaysInRangeCoversItAndRejectsTheBiasedLowOutputs) {
  SplitMix64 r(42);
  std::set<std::uint64_t> seen;
  for (int i = 0; i < 2000; ++i) {
    const std::uint64_t v = r.Below(7);
    ASSERT_LT(v, 7u);
    seen.insert(v);
  }
  EXPECT_EQ(seen.size(), 7u);
  EXPECT_EQ(SplitMix64(5).Below(1), 0u);
  // Below(bound) is the first output >= 2^64 mod bound, modulo bound: replayed on a copy.
  const std::uint64_t bound = (std::uint64_t(1) << 63) + 1;  // rejects about half the outputs
  const std::uint64_t threshold = (0 - bound) % bound;
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    SplitMix64 gen(seed), replay(seed);
    std::uint64_t x = replay.Next();
    while (x < threshold) x = replay.Next();
    EXPECT_EQ(gen.Below(bound), x % bound) << "seed " << seed;
    EXPECT_EQ(gen.Next(), replay.Next()) << "seed " << seed << ": draws consumed differ";
  }
}

}  // namespace
}  // namespace rescueplan
