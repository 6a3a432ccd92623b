// Session values shared by the API and every session store: the fixed geometry, the cell counts
// computed once when a map set is committed, the belief of a mission (algorithms.md §10), the
// snapshot a store hands out and the change a store's Update commits. A snapshot is a consistent
// copy: its map set and belief are immutable and shared, so a plan running on them is never
// disturbed by a later upload, observation or delete.
//
// Thread-safety: plain values; CountCells is a pure function.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/core/belief.h"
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
  std::int64_t fixed_cells = 0;             // Blocked in every hypothesis.
  std::int64_t random_cells = 0;            // Blocked in some hypotheses only.
  std::vector<std::int64_t> blocked_cells;  // Per hypothesis, in index order.
};
CellCounts CountCells(const MapSet& maps);

// A session's belief (docs/decisions.md, "Mission loop"): the known overlay and the posterior over
// the session's map set of generation `map_generation`. Stored immutable; Observe builds the next
// one from a copy.
struct BeliefState {
  Belief belief;
  std::uint64_t map_generation = 0;
  std::int64_t known_blocked = 0;  // Known cells observed blocked (known_cells() - free).
  // Bytes the belief holds (its overlay and counts), counted with the session's memory.
  std::int64_t MemoryBytes() const;
};

// A consistent copy of one session's state at one moment.
struct SessionSnapshot {
  std::string id;
  // The tenant that created the session (server/include/rescueplan/server/security/auth.h); "" when
  // the server runs without a tokens file (one anonymous tenant). Only that tenant ever sees the
  // session.
  std::string tenant;
  std::string label;
  SessionGeometry geometry;
  std::shared_ptr<const MapSet> maps;        // Null until the first successful commit.
  std::shared_ptr<const CellCounts> counts;  // Set exactly when maps is.
  std::uint64_t generation = 0;              // 0 when empty; +1 per successful commit.
  std::int64_t ttl_s = 0;
  std::int64_t created_unix_ms = 0;
  std::int64_t expires_unix_ms = 0;
  // The active belief: null until an Observe succeeded, and again after ResetBelief or a new map
  // set (upload, generation). Plans on a session with a belief use it unless asked not to.
  std::shared_ptr<const BeliefState> belief;
  // The session's mismatch factor eps in [0, 1).
  double mismatch_factor = kDefaultMismatchFactor;
  // Version of the belief: +1 on every belief change (Observe that changed a known cell or eps,
  // ResetBelief, a new map set). 0 for a session that never had a map set.
  std::uint64_t belief_generation = 0;
};

// What a store's Update commits (SessionStore::BuildFn returns it). Nothing set: nothing changes
// (no generation moves).
struct SessionChange {
  // When set, the new map set: the map set generation goes up by one, the belief is dropped and
  // the belief generation goes up by one.
  std::shared_ptr<const MapSet> maps;
  // When true (and `maps` is null), the belief becomes `belief` (null: no belief) with
  // `mismatch_factor`, and the belief generation goes up by one.
  bool change_belief = false;
  std::shared_ptr<const BeliefState> belief;
  double mismatch_factor = kDefaultMismatchFactor;
  // Called with the committed snapshot while the session's writer turn is still held, so
  // notifications (WatchSession) leave in commit order. Must not call the store.
  std::function<void(const SessionSnapshot&)> on_commit;

  static SessionChange ReplaceMaps(std::shared_ptr<const MapSet> maps) {
    SessionChange c;
    c.maps = std::move(maps);
    return c;
  }
};

}  // namespace rescueplan::api
