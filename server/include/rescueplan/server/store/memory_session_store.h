// MemorySessionStore: the SessionStore kept in this process's memory. Sessions expire after ttl
// seconds without a call touching them: lazily on access and by a periodic sweep (StartSweeper);
// an expiry listener hears of each. Every stored map set and belief is charged to the server's
// MemoryBudget (MapSet::MemoryBytes, BeliefState::MemoryBytes) at commit, and the charge is
// attached to the object itself: a map set replaced or deleted while a plan still holds it stays
// counted until the plan lets go. A replacing commit therefore needs room for the old and the new
// map set at once (both are in memory until the swap). The number of sessions is bounded too, and
// so are one tenant's sessions and their bytes (TenantQuota).
//
// Thread-safety: as SessionStore. One mutex guards the map; it is never held while a map set is
// built, counted or planned on. Each session has its own writer mutex, held by Update around
// `build`.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <mutex>

#include "rescueplan/server/memory_budget.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/server/store/session_store.h"
#include "rescueplan/server/store/store_common.h"

namespace rescueplan::server {

class MemorySessionStore final : public SessionStore {
 public:
  using Clock = std::chrono::steady_clock;
  // Enforces limits.max_sessions and the per-tenant `quota`, and charges map sets to `budget`
  // (the server's; when null, a budget of its own of limits.max_memory_bytes). `now` lets tests
  // drive time; by default the steady clock.
  explicit MemorySessionStore(const api::Limits& limits,
                              std::function<Clock::time_point()> now = nullptr,
                              MemoryBudget* budget = nullptr, TenantQuota quota = {});
  ~MemorySessionStore() override;  // Stops the sweeper.
  MemorySessionStore(const MemorySessionStore&) = delete;
  MemorySessionStore& operator=(const MemorySessionStore&) = delete;

  Result<SessionSnapshot> Create(const std::string& tenant, std::string label,
                                 SessionGeometry geometry, std::int64_t ttl_s,
                                 double mismatch_factor = kDefaultMismatchFactor) override;
  Result<SessionSnapshot> Get(const std::string& tenant, const std::string& id) override;
  Result<SessionSnapshot> Update(const std::string& tenant, const std::string& id,
                                 const BuildFn& build) override;
  Status Delete(const std::string& tenant, const std::string& id) override;
  Result<std::vector<SessionSnapshot>> List(const std::string& tenant, const std::string& after,
                                            int limit, std::string* next) override;
  int SweepExpired() override;
  Status Ping() override { return Status::Ok(); }
  int session_count() const override;
  std::int64_t memory_bytes() const override;

  // Starts a thread calling SweepExpired every `interval` until destruction.
  void StartSweeper(std::chrono::milliseconds interval);

  // Called with the id of every session this store erased because it expired (by the sweep or
  // lazily), after the store's lock is released. May be set while the sweeper runs.
  void SetExpiryListener(std::function<void(const std::string&)> listener) override;

 private:
  struct Entry {
    std::string tenant;
    std::string label;
    SessionGeometry geometry;
    std::shared_ptr<const MapSet> maps;
    std::shared_ptr<const api::CellCounts> counts;
    std::int64_t bytes = 0;
    std::uint64_t generation = 0;
    std::shared_ptr<const api::BeliefState> belief;
    double mismatch_factor = kDefaultMismatchFactor;
    std::uint64_t belief_generation = 0;
    std::int64_t ttl_s = 0;
    std::int64_t created_unix_ms = 0;
    Clock::time_point last_access;
    std::shared_ptr<std::mutex> writer;  // Serialises Update calls on this session.
  };

  // The writer mutex of a live session (kNotFound otherwise).
  Result<std::shared_ptr<std::mutex>> WriterOf(const std::string& tenant, const std::string& id);
  // Stores `change` if the generations are still `current`'s (see Update).
  Result<SessionSnapshot> Commit(const std::string& tenant, const SessionSnapshot& current,
                                 api::SessionChange& change,
                                 std::shared_ptr<const api::CellCounts> counts);
  Clock::time_point Now() const;
  bool Expired(const Entry& e, Clock::time_point now) const;
  SessionSnapshot SnapshotLocked(const std::string& id, const Entry& e,
                                 Clock::time_point now) const;
  // Finds a live session of `tenant` (erasing it when expired); sessions_.end() when there is
  // none, *why says (another tenant's session reads exactly as an unknown id).
  std::map<std::string, Entry>::iterator FindLiveLocked(const std::string& tenant,
                                                        const std::string& id,
                                                        Clock::time_point now, Status* why);
  void EraseLocked(std::map<std::string, Entry>::iterator it);
  // Erases an expired session and remembers its id for the expiry listener.
  void ExpireLocked(std::map<std::string, Entry>::iterator it);
  // Tells the listener about the sessions ExpireLocked erased. Call without mu_.
  void NotifyExpired();
  // Calls NotifyExpired when it goes out of scope: declared before a lock of mu_, it runs after
  // the lock is released, on every return path.
  struct NotifyExpiredOnExit {
    MemorySessionStore* store;
    ~NotifyExpiredOnExit() { store->NotifyExpired(); }
  };
  int SweepLocked(Clock::time_point now);
  std::string NewIdLocked();

  // What one tenant's sessions hold (for the quota), kept at every create, commit and erase.
  struct TenantUsage {
    int sessions = 0;
    std::int64_t bytes = 0;
  };

  const int max_sessions_;
  const TenantQuota quota_;
  std::unique_ptr<MemoryBudget> own_budget_;  // Only when no budget was given.
  MemoryBudget* budget_;
  std::function<Clock::time_point()> now_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> sessions_;  // Ordered by id, for ListSessions paging.
  std::int64_t total_bytes_ = 0;
  std::map<std::string, TenantUsage> tenants_;  // Tenants with sessions only.
  std::vector<std::string> expired_;            // Guarded by mu_: erased, listener not yet told.
  std::function<void(const std::string&)> on_expired_;

  PeriodicThread sweeper_;
};

}  // namespace rescueplan::server
