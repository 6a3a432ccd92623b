// Parts shared by the session stores: random session ids, a new session's fields, the answers
// every store gives (NOT_FOUND, the session and memory limits, a session changed or gone during
// a call), and a periodic background thread (expiry sweeps, health probes). For the durable ones
// (SQLite, Redis): their common base DurableSessionStore (Update's writer turn and retries, the
// sweeper), the per-session writer locks that make Update calls of one process take turns, and
// the in-memory cache of decoded map sets keyed by (id, generation).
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
#include "rescueplan/server/store/session_store.h"

namespace rescueplan::server {

// 128 bits from std::random_device (the OS entropy source on Linux) as 32 hex digits: ids are
// capabilities, so they must not be guessable from other ids.
std::string RandomSessionId();

// The NOT_FOUND answers every store gives: the session's TTL ran out, or the id is unknown (or
// another tenant's: the same answer, so ids of other tenants cannot be probed).
Status ExpiredSession(const std::string& id);
Status UnknownSession(const std::string& id);
// NOT_FOUND: the session went (deleted or expired) between the call's read and its commit.
Status GoneDuringCall(const std::string& id);
// FAILED_PRECONDITION: another writer moved the session's generation from `seen` to `now`
// between the call's read and its commit.
Status ChangedDuringCall(const std::string& id, std::uint64_t seen, std::uint64_t now);
// RESOURCE_EXHAUSTED: `max_sessions` sessions exist (--max-sessions).
Status SessionLimitReached(int max_sessions);
// RESOURCE_EXHAUSTED: a session's new state of `bytes` does not fit beside the `others` bytes
// the other sessions hold (--max-memory-bytes, `max_bytes`).
Status MemoryLimitReached(std::int64_t bytes, std::int64_t others, std::int64_t max_bytes);

// What one tenant's sessions may hold together (--max-sessions-per-tenant,
// --max-memory-bytes-per-tenant), beside the server's limits; 0 means no quota of that kind.
// Bytes are what the store counts per session (MapSet::MemoryBytes of its map set plus its
// belief's), the same bytes the server-wide --max-memory-bytes counts.
struct TenantQuota {
  int max_sessions = 0;
  std::int64_t max_bytes = 0;
};
// RESOURCE_EXHAUSTED: `tenant` has `count` live sessions, its quota (--max-sessions-per-tenant).
Status TenantSessionQuotaReached(const std::string& tenant, int count);
// RESOURCE_EXHAUSTED: the session's new state of `bytes` does not fit beside the `others` bytes
// the tenant's other sessions hold (--max-memory-bytes-per-tenant, `max_bytes`).
Status TenantMemoryQuotaReached(const std::string& tenant, std::int64_t bytes, std::int64_t others,
                                std::int64_t max_bytes);

// A new session of `tenant` as Create makes it, before it has an id and an expiry: no map set
// (generation 0), created now.
api::SessionSnapshot NewSession(const std::string& tenant, std::string label,
                                const api::SessionGeometry& geometry, std::int64_t ttl_s,
                                double mismatch_factor);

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

// The base of the durable stores (SQLite, Redis): their Update (the writer turn, `build`, the
// commit, on_commit; built again when another replica moved a generation first), their
// expiry sweeper, the map set cache and the limits they enforce. Reads may block (I/O).
class DurableSessionStore : public SessionStore {
 public:
  // How many times Update builds and commits before it gives up on a session that other
  // replicas keep changing (kFailedPrecondition).
  static constexpr int kUpdateAttempts = 8;

  Result<SessionSnapshot> Update(const std::string& tenant, const std::string& id,
                                 const BuildFn& build) final;
  bool ReadsMayBlock() const final { return true; }
  // Starts a thread calling SweepExpired every `interval` until StopSweeper.
  void StartSweeper(std::chrono::milliseconds interval);
  // Decoded map sets held by the cache (tests).
  const MapSetCache& cache() const { return cache_; }

 protected:
  // Enforces limits.max_sessions, limits.max_memory_bytes and the per-tenant `quota`; decoded
  // and committed map sets are charged to `budget` (null: one of the cache's own of
  // limits.max_memory_bytes).
  DurableSessionStore(const api::Limits& limits, MemoryBudget* budget, TenantQuota quota);
  // Every derived destructor calls it first: the sweep runs the derived SweepExpired.
  void StopSweeper() { sweeper_.Stop(); }

  // One commit of `change` on `current`, the state `build` saw; *moved when another replica
  // moved a generation first (Update then builds again on the newer state).
  virtual Result<SessionSnapshot> CommitOnce(const std::string& id, const SessionSnapshot& current,
                                             const api::SessionChange& change, bool* moved) = 0;

  const int max_sessions_;
  const std::int64_t max_memory_bytes_;
  const TenantQuota quota_;
  MapSetCache cache_;

 private:
  WriterLocks writers_;
  PeriodicThread sweeper_;
};

}  // namespace rescueplan::server
