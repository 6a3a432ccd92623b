// In-memory sessions with idle TTL, bounded count and bounded map-set memory.
#include "rescueplan/server/store/memory_session_store.h"

#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {

MemorySessionStore::MemorySessionStore(const api::Limits& limits,
                                       std::function<Clock::time_point()> now, MemoryBudget* budget,
                                       TenantQuota quota)
    : max_sessions_(limits.max_sessions),
      quota_(quota),
      own_budget_(budget ? nullptr : std::make_unique<MemoryBudget>(limits.max_memory_bytes)),
      budget_(budget ? budget : own_budget_.get()),
      now_(std::move(now)) {}

MemorySessionStore::~MemorySessionStore() { sweeper_.Stop(); }

MemorySessionStore::Clock::time_point MemorySessionStore::Now() const {
  return now_ ? now_() : Clock::now();
}

bool MemorySessionStore::Expired(const Entry& e, Clock::time_point now) const {
  return now - e.last_access >= std::chrono::seconds(e.ttl_s);
}

SessionSnapshot MemorySessionStore::SnapshotLocked(const std::string& id, const Entry& e,
                                                   Clock::time_point now) const {
  SessionSnapshot s;
  s.id = id;
  s.tenant = e.tenant;
  s.label = e.label;
  s.geometry = e.geometry;
  s.maps = e.maps;
  s.counts = e.counts;
  s.generation = e.generation;
  s.belief = e.belief;
  s.mismatch_factor = e.mismatch_factor;
  s.belief_generation = e.belief_generation;
  s.ttl_s = e.ttl_s;
  s.created_unix_ms = e.created_unix_ms;
  // Wall-clock expiry: now (system) plus the steady-clock time left.
  const auto left = (e.last_access + std::chrono::seconds(e.ttl_s)) - now;
  s.expires_unix_ms =
      WallClockUnixMs() + std::chrono::duration_cast<std::chrono::milliseconds>(left).count();
  return s;
}

std::map<std::string, MemorySessionStore::Entry>::iterator MemorySessionStore::FindLiveLocked(
    const std::string& tenant, const std::string& id, Clock::time_point now, Status* why) {
  auto it = sessions_.find(id);
  if (it == sessions_.end() || it->second.tenant != tenant) {
    *why = UnknownSession(id);
    return sessions_.end();
  }
  if (Expired(it->second, now)) {
    ExpireLocked(it);
    *why = ExpiredSession(id);
    return sessions_.end();
  }
  return it;
}

void MemorySessionStore::EraseLocked(std::map<std::string, Entry>::iterator it) {
  total_bytes_ -= it->second.bytes;
  auto usage = tenants_.find(it->second.tenant);
  if (usage != tenants_.end()) {
    usage->second.bytes -= it->second.bytes;
    if (--usage->second.sessions <= 0) tenants_.erase(usage);
  }
  sessions_.erase(it);
}

void MemorySessionStore::ExpireLocked(std::map<std::string, Entry>::iterator it) {
  if (on_expired_) expired_.push_back(it->first);
  EraseLocked(it);
}

void MemorySessionStore::SetExpiryListener(std::function<void(const std::string&)> listener) {
  std::lock_guard<std::mutex> lock(mu_);
  on_expired_ = std::move(listener);
}

void MemorySessionStore::NotifyExpired() {
  std::function<void(const std::string&)> listener;
  std::vector<std::string> ids;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!on_expired_ || expired_.empty()) return;
    listener = on_expired_;
    ids.swap(expired_);
  }
  for (const std::string& id : ids) listener(id);
}

int MemorySessionStore::SweepLocked(Clock::time_point now) {
  int n = 0;
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (Expired(it->second, now)) {
      auto dead = it++;
      ExpireLocked(dead);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

std::string MemorySessionStore::NewIdLocked() {
  for (;;) {
    std::string id = RandomSessionId();
    if (!sessions_.count(id)) return id;
  }
}

Result<SessionSnapshot> MemorySessionStore::Create(const std::string& tenant, std::string label,
                                                   SessionGeometry geometry, std::int64_t ttl_s,
                                                   double mismatch_factor) {
  NotifyExpiredOnExit notify{this};
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  auto tenant_sessions = [&] {
    auto usage = tenants_.find(tenant);
    return usage == tenants_.end() ? 0 : usage->second.sessions;
  };
  if (quota_.max_sessions > 0 && tenant_sessions() >= quota_.max_sessions) SweepLocked(now);
  if (quota_.max_sessions > 0 && tenant_sessions() >= quota_.max_sessions)
    return TenantSessionQuotaReached(tenant, tenant_sessions());
  if (int(sessions_.size()) >= max_sessions_) SweepLocked(now);
  if (int(sessions_.size()) >= max_sessions_) return SessionLimitReached(max_sessions_);
  const std::string id = NewIdLocked();
  tenants_[tenant].sessions += 1;
  Entry e;
  e.tenant = tenant;
  e.label = std::move(label);
  e.geometry = geometry;
  e.ttl_s = ttl_s;
  e.mismatch_factor = mismatch_factor;
  e.created_unix_ms = WallClockUnixMs();
  e.last_access = now;
  e.writer = std::make_shared<std::mutex>();
  auto [it, inserted] = sessions_.emplace(id, std::move(e));
  (void)inserted;
  return SnapshotLocked(id, it->second, now);
}

Result<SessionSnapshot> MemorySessionStore::Get(const std::string& tenant, const std::string& id) {
  Status why;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto now = Now();
    auto it = FindLiveLocked(tenant, id, now, &why);
    if (it != sessions_.end()) {
      it->second.last_access = now;
      return SnapshotLocked(id, it->second, now);
    }
  }
  NotifyExpired();
  return why;
}

Result<std::shared_ptr<std::mutex>> MemorySessionStore::WriterOf(const std::string& tenant,
                                                                 const std::string& id) {
  Status why;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = FindLiveLocked(tenant, id, Now(), &why);
    if (it != sessions_.end()) return it->second.writer;
  }
  NotifyExpired();
  return why;
}

Result<SessionSnapshot> MemorySessionStore::Update(const std::string& tenant, const std::string& id,
                                                   const BuildFn& build) {
  Result<std::shared_ptr<std::mutex>> writer = WriterOf(tenant, id);
  if (!writer.ok()) return writer.status();
  // Writers of one session take turns, so the generation cannot move between the read below and
  // the commit, and `build` always sees the latest map set.
  std::lock_guard<std::mutex> turn(**writer);
  Result<SessionSnapshot> current = Get(tenant, id);
  if (!current.ok()) return current.status();
  Result<api::SessionChange> change = build(*current);
  if (!change.ok()) return change.status();
  if (!change->maps && !change->change_belief) return current;
  std::shared_ptr<const api::CellCounts> counts;
  if (change->maps)
    counts = std::make_shared<const api::CellCounts>(api::CountCells(*change->maps));
  Result<SessionSnapshot> done = Commit(tenant, *current, *change, std::move(counts));
  NotifyExpired();
  if (done.ok() && change->on_commit) change->on_commit(*done);
  return done;
}

Result<SessionSnapshot> MemorySessionStore::Commit(const std::string& tenant,
                                                   const SessionSnapshot& current,
                                                   api::SessionChange& change,
                                                   std::shared_ptr<const api::CellCounts> counts) {
  const std::string& id = current.id;
  // The belief is dropped with a new map set.
  const bool new_maps = change.maps != nullptr;
  std::shared_ptr<const MapSet> maps = new_maps ? change.maps : current.maps;
  std::shared_ptr<const api::BeliefState> belief = new_maps ? nullptr : change.belief;
  const std::int64_t bytes =
      (maps ? std::int64_t(maps->MemoryBytes()) : 0) + (belief ? belief->MemoryBytes() : 0);
  const std::int64_t new_bytes =
      (new_maps ? std::int64_t(maps->MemoryBytes()) : 0) + (belief ? belief->MemoryBytes() : 0);
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  auto it = sessions_.find(id);
  if (it == sessions_.end() || it->second.tenant != tenant) return GoneDuringCall(id);
  if (Expired(it->second, now)) {
    ExpireLocked(it);
    return ExpiredSession(id);
  }
  Entry& e = it->second;
  if (e.generation != current.generation || e.belief_generation != current.belief_generation)
    return ChangedDuringCall(id, current.generation, e.generation);
  TenantUsage& usage = tenants_[tenant];
  if (quota_.max_bytes > 0 && usage.bytes - e.bytes + bytes > quota_.max_bytes)
    return TenantMemoryQuotaReached(tenant, bytes, usage.bytes - e.bytes, quota_.max_bytes);
  // Only the new part is charged: a new map set (the belief goes with the old one), or a new
  // belief on the map set already counted. The charge is attached to that new object, so a
  // replaced map set or belief stays counted until its last holder (this entry, or a running
  // plan) lets go.
  Result<Reservation> charge =
      budget_->Reserve(new_bytes, "the new state of session " + api::Quoted(id));
  if (!charge.ok()) return charge.status();
  total_bytes_ += bytes - e.bytes;
  usage.bytes += bytes - e.bytes;
  if (new_maps) {
    maps = Attach(std::move(maps), std::move(charge).value());
  } else if (belief) {
    belief = Attach(std::move(belief), std::move(charge).value());
  }
  e.bytes = bytes;
  if (new_maps) {
    e.maps = std::move(maps);
    e.counts = std::move(counts);
    e.generation += 1;
  } else {
    e.mismatch_factor = change.mismatch_factor;
  }
  e.belief = std::move(belief);
  e.belief_generation += 1;
  e.last_access = now;
  return SnapshotLocked(id, e, now);
}

Status MemorySessionStore::Delete(const std::string& tenant, const std::string& id) {
  bool expired = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = sessions_.find(id);
    if (it == sessions_.end() || it->second.tenant != tenant) return UnknownSession(id);
    expired = Expired(it->second, Now());
    if (expired) ExpireLocked(it);
    else EraseLocked(it);
  }
  if (!expired) return Status::Ok();
  NotifyExpired();
  return ExpiredSession(id);
}

Result<std::vector<SessionSnapshot>> MemorySessionStore::List(const std::string& tenant,
                                                              const std::string& after, int limit,
                                                              std::string* next) {
  NotifyExpiredOnExit notify{this};
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  SweepLocked(now);
  std::vector<SessionSnapshot> out;
  next->clear();
  auto it = after.empty() ? sessions_.begin() : sessions_.upper_bound(after);
  for (; it != sessions_.end(); ++it) {
    if (it->second.tenant != tenant) continue;
    if (int(out.size()) == limit) {  // One more of the tenant's follows: there is a next page.
      *next = out.back().id;
      break;
    }
    out.push_back(SnapshotLocked(it->first, it->second, now));
  }
  return out;
}

int MemorySessionStore::SweepExpired() {
  int n = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    n = SweepLocked(Now());
  }
  NotifyExpired();
  return n;
}

void MemorySessionStore::StartSweeper(std::chrono::milliseconds interval) {
  sweeper_.Start(interval, [this] { SweepExpired(); });
}

int MemorySessionStore::session_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return int(sessions_.size());
}

std::int64_t MemorySessionStore::memory_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_bytes_;
}

}  // namespace rescueplan::server
