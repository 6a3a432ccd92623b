// Session values shared by the API and every session store: the fixed geometry, the cell counts
// computed once when a map set is committed, and the snapshot a store hands out. A snapshot is a
// consistent copy: its map set is immutable and shared, so a plan running on it is never disturbed
// by a later upload or delete.
//
// Thread-safety: plain values; CountCells is a pure function.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/core/map_set.h"

namespace rescueplan::api {

// Grid geometry of a session, fixed at creation.
struct SessionGeometry {
  int rows = 0;
  int cols = 0;
  double resolution = 1.0;  // Metres per cell side.
  double origin_x = 0.0;    // World x of the grid's lower-left corner, metres.
  double origin_y = 0.0;    // World y of the grid's lower-left corner, metres.
};

// Per-map-set counts reported by GetSession / ListSessions, computed once at commit (O(cells))
// so that reporting a session costs O(hypotheses).
struct CellCounts {
  std::int64_t fixed_cells = 0;   // Blocked in every hypothesis.
  std::int64_t random_cells = 0;  // Blocked in some hypotheses only.
  std::vector<std::int64_t> blocked_cells;  // Per hypothesis, in index order.
};
CellCounts CountCells(const MapSet& maps);

// A consistent copy of one session's state at one moment.
struct SessionSnapshot {
  std::string id;
  // The tenant that created the session (server/auth.h); "" when the server runs without a
  // tokens file (one anonymous tenant). Only that tenant ever sees the session.
  std::string tenant;
  std::string label;
  SessionGeometry geometry;
  std::shared_ptr<const MapSet> maps;         // Null until the first successful commit.
  std::shared_ptr<const CellCounts> counts;   // Set exactly when maps is.
  std::uint64_t generation = 0;               // 0 when empty; +1 per successful commit.
  std::int64_t ttl_s = 0;
  std::int64_t created_unix_ms = 0;
  std::int64_t expires_unix_ms = 0;
};

}  // namespace rescueplan::api
