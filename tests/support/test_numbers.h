// Numbers the tests share: +infinity (no path, an unreachable cell) and the tolerance to which a
// computed length must match. Header-only, without gtest: the benchmarks may include it too.
#pragma once

#include <limits>

namespace rescueplan::testing {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kTol = 1e-9;

}  // namespace rescueplan::testing
