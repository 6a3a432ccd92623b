// Ids, answers and new sessions of every store; writer locks, the map set cache, the periodic
// thread and the Update of the durable stores.
#include "rescueplan/server/store/store_common.h"

#include <cstdio>

#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {

Status ExpiredSession(const std::string& id) {
  return Status::NotFound("session " + api::Quoted(id) + " expired (idle longer than its TTL)");
}

Status UnknownSession(const std::string& id) {
  return Status::NotFound("unknown session " + api::Quoted(id));
}

Status GoneDuringCall(const std::string& id) {
  return Status::NotFound("unknown session " + api::Quoted(id) +
                          " (deleted or expired during the call)");
}

Status ChangedDuringCall(const std::string& id, std::uint64_t seen, std::uint64_t now) {
  return Status::FailedPrecondition("session " + api::Quoted(id) +
                                    " changed during the call (generation " + std::to_string(seen) +
                                    " -> " + std::to_string(now) + "); retry");
}

Status SessionLimitReached(int max_sessions) {
  return Status::ResourceExhausted("session limit reached: " + std::to_string(max_sessions) +
                                   " sessions exist (server flag --max-sessions); delete one");
}

Status MemoryLimitReached(std::int64_t bytes, std::int64_t others, std::int64_t max_bytes) {
  return Status::ResourceExhausted(
      "session memory limit: the session's new state needs " + std::to_string(bytes) + " bytes, " +
      std::to_string(others) + " of " + std::to_string(max_bytes) +
      " bytes are held by other sessions (server flag --max-memory-bytes)");
}

namespace {
// "tenant 'ops'" or, for the anonymous tenant of a server without tokens, "the anonymous tenant".
std::string TenantName(const std::string& tenant) {
  return tenant.empty() ? "the anonymous tenant" : "tenant " + api::Quoted(tenant);
}
}  // namespace

Status TenantSessionQuotaReached(const std::string& tenant, int count) {
  return Status::ResourceExhausted("session quota reached: " + TenantName(tenant) + " has " +
                                   std::to_string(count) +
                                   " sessions (server flag --max-sessions-per-tenant); delete one");
}

Status TenantMemoryQuotaReached(const std::string& tenant, std::int64_t bytes, std::int64_t others,
                                std::int64_t max_bytes) {
  return Status::ResourceExhausted(
      "session memory quota: the session's new state needs " + std::to_string(bytes) + " bytes, " +
      std::to_string(others) + " of the " + std::to_string(max_bytes) + " bytes of " +
      TenantName(tenant) +
      " are held by its other sessions (server flag --max-memory-bytes-per-tenant); delete or "
      "shrink one of them");
}

api::SessionSnapshot NewSession(const std::string& tenant, std::string label,
                                const api::SessionGeometry& geometry, std::int64_t ttl_s,
                                double mismatch_factor) {
  api::SessionSnapshot s;
  s.tenant = tenant;
  s.mismatch_factor = mismatch_factor;
  s.label = std::move(label);
  s.geometry = geometry;
  s.ttl_s = ttl_s;
  s.created_unix_ms = WallClockUnixMs();
  return s;
}

std::string RandomSessionId() {
  static std::mutex mu;  // std::random_device is not guaranteed to be thread-safe.
  static std::random_device random;
  unsigned words[4];
  {
    std::lock_guard<std::mutex> lock(mu);
    for (unsigned& w : words) w = static_cast<unsigned>(random()) & 0xffffffffu;
  }
  char buf[33];
  std::snprintf(buf, sizeof buf, "%08x%08x%08x%08x", words[0], words[1], words[2], words[3]);
  return std::string(buf, 32);
}

std::int64_t WallClockUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::shared_ptr<std::mutex> WriterLocks::For(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  // Drop the locks nobody holds any more, so the map stays as small as the writers at work.
  for (auto it = locks_.begin(); it != locks_.end();)
    it = it->second.expired() ? locks_.erase(it) : std::next(it);
  std::shared_ptr<std::mutex> m = locks_[id].lock();
  if (!m) {
    m = std::make_shared<std::mutex>();
    locks_[id] = m;
  }
  return m;
}

MapSetCache::MapSetCache(std::int64_t limit_bytes, MemoryBudget* budget)
    : limit_(limit_bytes),
      own_budget_(budget ? nullptr : std::make_unique<MemoryBudget>(limit_bytes)),
      budget_(budget ? budget : own_budget_.get()) {}

Result<Reservation> MapSetCache::Charge(std::int64_t bytes, const std::string& what) {
  for (;;) {
    Result<Reservation> r = budget_->Reserve(bytes, what);
    if (r.ok() || !EvictOldest()) return r;
  }
}

bool MapSetCache::EvictOldest() {
  std::shared_ptr<const MapSet> dropped;  // Released (and uncharged) outside the lock.
  std::lock_guard<std::mutex> lock(mu_);
  if (entries_.empty()) return false;
  auto oldest = entries_.begin();
  for (auto it = entries_.begin(); it != entries_.end(); ++it)
    if (it->second.last_use < oldest->second.last_use) oldest = it;
  bytes_ -= oldest->second.bytes;
  dropped = std::move(oldest->second.maps);
  entries_.erase(oldest);
  return true;
}

std::shared_ptr<const MapSet> MapSetCache::Find(const std::string& id, std::uint64_t generation) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.generation != generation) return nullptr;
  it->second.last_use = ++clock_;
  return it->second.maps;
}

std::optional<std::uint64_t> MapSetCache::GenerationOf(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::nullopt;
  return it->second.generation;
}

void MapSetCache::Put(const std::string& id, std::uint64_t generation,
                      std::shared_ptr<const MapSet> maps) {
  if (!maps) return Erase(id);
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entries_[id];
  if (e.maps && e.generation > generation) return;  // A newer commit got here first.
  bytes_ -= e.bytes;
  e.generation = generation;
  e.bytes = std::int64_t(maps->MemoryBytes());
  e.maps = std::move(maps);
  e.last_use = ++clock_;
  bytes_ += e.bytes;
  EvictLocked();
}

void MapSetCache::EvictLocked() {
  while (bytes_ > limit_ && entries_.size() > 1) {
    auto oldest = entries_.begin();
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->second.last_use < oldest->second.last_use) oldest = it;
    bytes_ -= oldest->second.bytes;
    entries_.erase(oldest);
  }
}

void MapSetCache::Erase(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  bytes_ -= it->second.bytes;
  entries_.erase(it);
}

std::int64_t MapSetCache::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return bytes_;
}

int MapSetCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return int(entries_.size());
}

void PeriodicThread::Start(std::chrono::milliseconds interval, std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mu_);
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this, interval, fn = std::move(fn)] {
    std::unique_lock<std::mutex> held(mu_);
    while (!cv_.wait_for(held, interval, [this] { return stop_; })) {
      held.unlock();
      fn();
      held.lock();
    }
  });
}

void PeriodicThread::Stop() {
  std::thread t;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    t = std::move(thread_);
  }
  cv_.notify_all();
  if (t.joinable()) t.join();
}

api::SessionSnapshot NextSnapshot(const api::SessionSnapshot& current,
                                  const api::SessionChange& change) {
  api::SessionSnapshot next = current;
  if (change.maps) {
    next.maps = change.maps;
    next.counts = std::make_shared<const api::CellCounts>(api::CountCells(*next.maps));
    next.generation = current.generation + 1;
    next.belief = nullptr;
  } else {
    next.belief = change.belief;
    next.mismatch_factor = change.mismatch_factor;
  }
  next.belief_generation = current.belief_generation + 1;
  return next;
}

Status ChargeNewPart(MapSetCache* cache, bool new_maps, const std::string& id,
                     const EncodedSession& record, api::SessionSnapshot* next) {
  if (new_maps) {
    Result<Reservation> charge =
        cache->Charge(record.map_bytes, "the new map set of session " + api::Quoted(id));
    if (!charge.ok()) return charge.status();
    next->maps = Attach(std::move(next->maps), std::move(charge).value());
  } else if (next->belief) {
    Result<Reservation> charge =
        cache->Charge(record.belief_bytes, "the new belief of session " + api::Quoted(id));
    if (!charge.ok()) return charge.status();
    next->belief = Attach(std::move(next->belief), std::move(charge).value());
  }
  return Status::Ok();
}

DurableSessionStore::DurableSessionStore(const api::Limits& limits, MemoryBudget* budget,
                                         TenantQuota quota)
    : max_sessions_(limits.max_sessions),
      max_memory_bytes_(limits.max_memory_bytes),
      quota_(quota),
      cache_(limits.max_memory_bytes, budget) {}

Result<SessionSnapshot> DurableSessionStore::Update(const std::string& tenant,
                                                    const std::string& id, const BuildFn& build) {
  std::shared_ptr<std::mutex> writer = writers_.For(id);
  std::lock_guard<std::mutex> turn(*writer);
  for (int attempt = 0; attempt < kUpdateAttempts; ++attempt) {
    Result<SessionSnapshot> current = Get(tenant, id);
    if (!current.ok()) return current.status();
    Result<api::SessionChange> change = build(*current);
    if (!change.ok()) return change.status();
    if (!change->maps && !change->change_belief) return current;
    bool moved = false;
    Result<SessionSnapshot> done = CommitOnce(id, *current, *change, &moved);
    if (done.ok() && change->on_commit) change->on_commit(*done);  // Still in the writer's turn.
    if (!moved) return done;
  }
  return Status::FailedPrecondition(
      "session " + api::Quoted(id) + " was changed by other replicas " +
      std::to_string(kUpdateAttempts) + " times during this update; retry");
}

void DurableSessionStore::StartSweeper(std::chrono::milliseconds interval) {
  sweeper_.Start(interval, [this] { SweepExpired(); });
}

}  // namespace rescueplan::server
