// Small values the session-store tests share: store limits, and map sets of free hypotheses for
// the tests that only count and swap whole map sets.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "rescueplan/api/limits.h"
#include "rescueplan/core/map_set.h"

namespace rescueplan::server::testing {

inline api::Limits StoreLimits(int sessions, std::int64_t bytes) {
  api::Limits l;
  l.max_sessions = sessions;
  l.max_memory_bytes = bytes;
  return l;
}

// `hypotheses` free 4 x 4 hypotheses "h0", "h1", ... of equal weight.
inline std::shared_ptr<const MapSet> FreeMaps(int hypotheses) {
  MapSetInput in;
  in.rows = in.cols = 4;
  for (int i = 0; i < hypotheses; ++i)
    in.hypotheses.push_back({"h" + std::to_string(i), 1.0 / hypotheses, Grid(4, 4)});
  Result<MapSet> m = MapSet::Create(in);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const MapSet>(std::move(m).value());
}

}  // namespace rescueplan::server::testing
