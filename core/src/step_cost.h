// Exact costs of the single-map searches (algorithms.md §3), private to core/src: a cost is a count
// of straight steps a and diagonal steps b, worth a + b sqrt(2), and costs are ordered without
// rounding. Two interchangeable forms of that one order:
//
// - StepsLess(x, y) on StepCount pairs, by integer squares (GoalField).
// - StepKey(a, b) = a * kStraightKey + b * kDiagonalKey, a 64-bit integer whose order is exactly
//   the order of a + b sqrt(2) for every cost a search on a Grid can meet, and which adds
//   exactly: the key of a path is its parent's key plus the step's key. A*, DistanceField and
//   the open list compare these keys (one integer compare).
//
// Why StepKey is exact. kDiagonalKey / kStraightKey = T / S is a convergent of sqrt(2) (Pell
// numbers, T^2 - 2 S^2 = 1). For two costs whose counts differ by p straight and q diagonal
// steps, key difference = S (p + q sqrt(2)) + q (T - S sqrt(2)), and |T - S sqrt(2)| =
// 1 / (T + S sqrt(2)). If p and q have the same sign both terms agree. Otherwise
// |p + q sqrt(2)| = |p^2 - 2 q^2| / (|p| + |q| sqrt(2)) >= 1 / (|p| + |q| sqrt(2)) (p^2 - 2 q^2 is
// a non-zero integer unless p = q = 0), and the first term outweighs the second whenever
// S (T + S sqrt(2)) > |q| (|p| + |q| sqrt(2)); that holds for |q| < 2^31 (where the first term
// is below 1/2, |p| < |q| sqrt(2) + 1/2; where it is larger, the second term is below 1). A Grid
// has fewer than 2^31 cells, so every count of a tentative cost, and every difference, is below
// 2^31. Range: a key is about S times the cost, and a cost on a Grid is below
// sqrt(2) * 2^31 (a path) + 2^31 (a heuristic), so keys stay below 1.7e19 < 2^64.
// tests/core/step_cost_test.cpp checks the order against StepsLess on extreme pairs.
//
// Thread-safety: pure functions and constants.
#pragma once

#include <cstdint>

#include "rescueplan/core/grid.h"

namespace rescueplan::detail {

inline constexpr std::uint64_t kStraightKey = 3166815962u;  // Pell number P_26
inline constexpr std::uint64_t kDiagonalKey = 4478554083u;  // P_25 + P_26
static_assert(kDiagonalKey * kDiagonalKey - 2 * kStraightKey * kStraightKey == 1,
              "T/S must be a convergent of sqrt(2)");  // exact modulo 2^64, and small

inline constexpr std::uint64_t StepKey(std::uint64_t straight, std::uint64_t diagonal) {
  return straight * kStraightKey + diagonal * kDiagonalKey;
}

// The counts back from a key: K = a S + b T, so K = b T (mod S) and b = (K mod S) T^-1 (mod S)
// (b < 2^31 < S, so it is the residue itself), then a = (K - b T) / S exactly. Divisions by
// constants compile to multiplications; (K mod S) * T^-1 < S^2 < 2^64.
inline constexpr std::uint64_t kDiagonalKeyInverse = 1311738121u;  // T^-1 mod S
static_assert((kDiagonalKey % kStraightKey) * kDiagonalKeyInverse % kStraightKey == 1);
inline constexpr StepCount StepsOfKey(std::uint64_t key) {
  const std::uint64_t b = (key % kStraightKey) * kDiagonalKeyInverse % kStraightKey;
  return StepCount{std::uint32_t((key - b * kDiagonalKey) / kStraightKey), std::uint32_t(b)};
}

// A smaller convergent for a smaller search: the argument above needs only S > |q| (and keys
// below 2^64), so a search whose diagonal counts, and their differences, stay below
// `max_diagonal` can use the first Pell pair with S >= 2 * max_diagonal (twice, for margin),
// whose keys are smaller by kStraightKey / S (A* packs them, astar.cpp). Never larger than the
// default pair.
struct StepScale {
  std::uint64_t straight = kStraightKey, diagonal = kDiagonalKey;
};
inline StepScale ScaleFor(std::uint64_t max_diagonal) {
  std::uint64_t prev = 1, p = 2;  // Pell numbers P_1, P_2
  while (p < 2 * max_diagonal && p < kStraightKey) {
    const std::uint64_t next = 2 * p + prev;
    prev = p;
    p = next;
  }
  return StepScale{p, p + prev};
}

// The key of the octile (or Manhattan) distance of a row/column difference: algorithms.md §3's
// (max - min) straight and min diagonal steps, or |dr| + |dc| straight steps; in the default
// scale unless one is given.
template <bool kEight>
inline std::uint64_t MoveDistanceKey(int dr, int dc, const StepScale& sc = StepScale()) {
  const std::uint64_t ar = std::uint64_t(dr < 0 ? -std::int64_t(dr) : dr);
  const std::uint64_t ac = std::uint64_t(dc < 0 ? -std::int64_t(dc) : dc);
  if constexpr (!kEight) {
    return (ar + ac) * sc.straight;
  } else {
    const std::uint64_t lo = ar < ac ? ar : ac, hi = ar < ac ? ac : ar;
    return (hi - lo) * sc.straight + lo * sc.diagonal;
  }
}

inline bool StepsReached(StepCount s) { return s.straight != kUnreachedSteps; }

// Exact a + b sqrt(2) < c + d sqrt(2); an unreached count is +inf. Counts below 2^31, so the
// squares below stay under 2^63.
inline bool StepsLess(StepCount x, StepCount y) {
  if (!StepsReached(y)) return StepsReached(x);
  if (!StepsReached(x)) return false;
  const std::int64_t da = std::int64_t(x.straight) - std::int64_t(y.straight);
  const std::int64_t db = std::int64_t(y.diagonal) - std::int64_t(x.diagonal);
  // x < y  <=>  da < db * sqrt(2)
  if (db >= 0 && da < 0) return true;
  if (db <= 0 && da >= 0) return false;
  if (db > 0) return da * da < 2 * db * db;  // da >= 0
  return da * da > 2 * db * db;              // da < 0, db < 0
}

// The one rounding of an exact cost to a double (algorithms.md §3's octile formula evaluates the
// same way): a + b * kSqrt2, +inf when unreached.
inline double StepsValue(StepCount s) {
  return StepsReached(s) ? double(s.straight) + double(s.diagonal) * kSqrt2
                         : std::numeric_limits<double>::infinity();
}

}  // namespace rescueplan::detail
