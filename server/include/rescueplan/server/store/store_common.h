// Parts shared by the session stores: the NOT_FOUND answers (all three); for the durable ones
// (SQLite, Redis): random session ids, the per-session
// writer locks that make Update calls of one process take turns, the in-memory cache of decoded
// map sets keyed by (id, generation), and a periodic background thread (expiry sweeps, health
// probes).
//
// Thread-safety: every class here is safe to use from many threads at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "rescueplan/server/memory_budget.h"
#include "rescueplan/api/session.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/server/store/session_codec.h"

namespace rescueplan::server {

// 128 bits from std::random_device (the OS entropy source on Linux) as 32 hex digits: ids are
// capabilities, so they must not be guessable from other ids.
std::string RandomSessionId();

// The NOT_FOUND answers every store gives: the session's TTL ran out, or the id is unknown (or
// another tenant's: the same answer, so ids of other tenants cannot be probed).
Status ExpiredSession(const std::string& id);
Status UnknownSession(const std::string& id);

// The current wall-clock time in Unix milliseconds (what the durable stores keep expiries in).
std::int64_t WallClockUnixMs();

// The state `change` makes of `current`: a new map set (its counts computed here, generation + 1,
// the belief dropped) or a new belief and mismatch factor; the belief generation + 1 either way.
api::SessionSnapshot NextSnapshot(const api::SessionSnapshot& current,
                                  const api::SessionChange& change);

class MapSetCache;
// Charges what is new in `next` (its map set when `new_maps`, else its belief) to the cache's
// budget and attaches the charge to it. kResourceExhausted when it does not fit.
Status ChargeNewPart(MapSetCache* cache, bool new_maps, const std::string& id,
                     const EncodedSession& record, api::SessionSnapshot* next);

// One mutex per session id, alive while someone holds or waits for it.
class WriterLocks {
 public:
  std::shared_ptr<std::mutex> For(const std::string& id);

 private:
  std::mutex mu_;
  std::map<std::string, std::weak_ptr<std::mutex>> locks_;
};

// Decoded map sets by session id, each with the generation it belongs to. A plan keeps its own
// shared_ptr, so evicting or replacing an entry never disturbs it. Holds at most `limit_bytes`
// (MapSet::MemoryBytes); the least recently used entries go first.
//
// Every map set a durable store holds in memory is charged to the server's MemoryBudget first
// (Charge), the charge attached to the map set (memory_budget.h: Attach), so it stays counted
// while a plan still holds an evicted or replaced one.
class MapSetCache {
 public:
  // `budget` may be null: then the cache makes one of its own of `limit_bytes`.
  MapSetCache(std::int64_t limit_bytes, MemoryBudget* budget);

  // Reserves `bytes` for `what`; when the budget is short, evicts cached map sets (oldest first)
  // and tries again. kResourceExhausted (the budget's message) when even that is not enough.
  Result<Reservation> Charge(std::int64_t bytes, const std::string& what);

  // The map set of `id` at exactly `generation`, or null.
  std::shared_ptr<const MapSet> Find(const std::string& id, std::uint64_t generation);
  // The generation cached for `id`, if any.
  std::optional<std::uint64_t> GenerationOf(const std::string& id) const;
  // Stores `maps` as `id`'s map set at `generation` unless a newer generation is cached.
  void Put(const std::string& id, std::uint64_t generation, std::shared_ptr<const MapSet> maps);
  void Erase(const std::string& id);
  std::int64_t bytes() const;
  int size() const;

 private:
  struct Entry {
    std::uint64_t generation = 0;
    std::shared_ptr<const MapSet> maps;
    std::int64_t bytes = 0;
    std::uint64_t last_use = 0;
  };
  void EvictLocked();
  bool EvictOldest();  // False when nothing is left to evict.

  const std::int64_t limit_;
  std::unique_ptr<MemoryBudget> own_budget_;
  MemoryBudget* budget_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;
  std::int64_t bytes_ = 0;
  std::uint64_t clock_ = 0;
};

// Calls `fn` every `interval` on its own thread until Stop() or destruction.
class PeriodicThread {
 public:
  PeriodicThread() = default;
  ~PeriodicThread() { Stop(); }
  PeriodicThread(const PeriodicThread&) = delete;
  PeriodicThread& operator=(const PeriodicThread&) = delete;

  void Start(std::chrono::milliseconds interval, std::function<void()> fn);
  void Stop();  // Waits for a running `fn` to return. Idempotent.

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace rescueplan::server
