// ReplanCache: the fast-replanning cache of the mission loop. Per (session, map set generation,
// goal, move model) it keeps the per-hypothesis goal distance fields on the belief's effective
// grids (core BeliefFields), shared by Plan and Observe under a belief. An entry follows whatever
// belief it is asked for: it compares that belief's known overlay with the one it follows and
// repairs only the hypotheses whose effective grid changed, only around the changed cells
// (BeliefFields::Update), so an Observe that changes a few cells costs a few local repairs
// instead of N Dijkstras. Results are bit for bit those of fields computed from scratch (core
// guarantee), so cached and uncached plans are identical.
//
// Bounds: at most `max_entries` entries, and every entry's bytes are reserved from the server's
// MemoryBudget before it is built; when either bound is reached the least recently used entries
// go first. When even an empty cache cannot reserve an entry, Acquire returns a lease without
// fields and the plan computes its own (counted as refused).
//
// Thread-safety: every method is safe from any thread. A lease holds its entry's lock: plans
// with the same key take turns, plans with different keys run in parallel.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "rescueplan/server/memory_budget.h"
#include "rescueplan/core/belief.h"
#include "rescueplan/core/goal_fields.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan::server {

class ReplanCache {
 private:
  struct Entry;

 public:
  struct Stats {
    std::uint64_t hits = 0;       // Entry found (fields reused, maybe repaired).
    std::uint64_t misses = 0;     // Entry built.
    std::uint64_t repairs = 0;    // Hits whose belief differed (incremental repair ran).
    std::uint64_t evictions = 0;  // Entries dropped for room (LRU).
    std::uint64_t refused = 0;    // No room even after evicting everything.
  };

  // Fields that follow the belief given to Acquire, for as long as the lease lives.
  class Lease {
   public:
    Lease() = default;
    // Null when the cache is off or had no room: plan without fields.
    const BeliefFields* fields() const;
    // True when the fields existed before this call (possibly repaired), false when built now.
    bool cached() const { return cached_; }

   private:
    friend class ReplanCache;
    std::shared_ptr<Entry> entry_;
    std::unique_lock<std::mutex> lock_;
    bool cached_ = false;
  };

  // `max_entries` 0 turns the cache off (every lease is empty).
  ReplanCache(MemoryBudget* budget, int max_entries);
  ReplanCache(const ReplanCache&) = delete;
  ReplanCache& operator=(const ReplanCache&) = delete;

  // Fields for (session, map_generation, goal, move model) that follow `belief`, whose session
  // belief generation is `belief_generation` (an entry already at that generation skips the
  // overlay comparison). Errors: stop-check statuses while building or repairing (the entry is
  // dropped), BeliefFields errors.
  Result<Lease> Acquire(const std::string& session, std::uint64_t map_generation,
                        std::uint64_t belief_generation, const Belief& belief, Cell goal,
                        const SearchOptions& options, const StopCheck& stop);

  // Drops every entry of the session (new map set, delete, expiry).
  void DropSession(const std::string& session);

  int entries() const;
  std::int64_t bytes() const;  // Reserved by the live entries.
  Stats stats() const;

  // Bytes an entry for `maps` reserves: per hypothesis its effective grid and field (1 + 16
  // bytes per cell), plus the followed overlay (1 byte per cell), plus the effective map set the
  // fields keep for warm plans (BeliefFields::EffectiveMapSetBytes: N + 10 bytes per cell).
  static std::int64_t EntryBytes(const MapSet& maps);

 private:
  // (session, map generation, goal cell, connectivity, corner cutting).
  using Key = std::tuple<std::string, std::uint64_t, int, int, bool>;
  struct Entry {
    Key key;
    std::mutex mu;  // Held by a lease.
    bool valid = false;
    std::uint64_t belief_generation = 0;
    std::vector<std::int8_t> overlay;  // The known overlay the fields follow.
    BeliefFields fields;
    Reservation reservation;
    std::list<Key>::iterator lru;
  };

  Result<Reservation> MakeRoomLocked(std::int64_t bytes, const std::string& session);
  void EraseLocked(const Key& key);
  Status Follow(Entry& entry, std::uint64_t belief_generation, const Belief& belief,
                const StopCheck& stop, bool* repaired);

  MemoryBudget* const budget_;
  const int max_entries_;
  mutable std::mutex mu_;
  std::map<Key, std::shared_ptr<Entry>> entries_;
  std::list<Key> lru_;  // Most recently used first.
  Stats stats_;
};

}  // namespace rescueplan::server
