// In-memory sessions with idle TTL, bounded count and bounded map-set memory.
#include "session_store.h"

#include <cstdio>

namespace rescueplan::server {
namespace {

std::int64_t UnixMs(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
}

}  // namespace

SessionStore::SessionStore(SessionLimits limits, std::function<Clock::time_point()> now)
    : limits_(limits), now_(std::move(now)) {}

SessionStore::~SessionStore() {
  {
    std::lock_guard<std::mutex> lock(sweep_mu_);
    stop_sweeper_ = true;
  }
  sweep_cv_.notify_all();
  if (sweeper_.joinable()) sweeper_.join();
}

SessionStore::Clock::time_point SessionStore::Now() const { return now_ ? now_() : Clock::now(); }

bool SessionStore::Expired(const Entry& e, Clock::time_point now) const {
  return now - e.last_access >= std::chrono::seconds(e.ttl_s);
}

SessionSnapshot SessionStore::SnapshotLocked(const std::string& id, const Entry& e,
                                             Clock::time_point now) const {
  SessionSnapshot s;
  s.id = id;
  s.label = e.label;
  s.geometry = e.geometry;
  s.maps = e.maps;
  s.generation = e.generation;
  s.ttl_s = e.ttl_s;
  s.created_unix_ms = e.created_unix_ms;
  // Wall-clock expiry: now (system) plus the steady-clock time left.
  const auto left = (e.last_access + std::chrono::seconds(e.ttl_s)) - now;
  s.expires_unix_ms = UnixMs(std::chrono::system_clock::now()) +
                      std::chrono::duration_cast<std::chrono::milliseconds>(left).count();
  s.writer = e.writer;
  return s;
}

void SessionStore::EraseLocked(std::map<std::string, Entry>::iterator it) {
  total_bytes_ -= it->second.bytes;
  sessions_.erase(it);
}

int SessionStore::SweepLocked(Clock::time_point now) {
  int n = 0;
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (Expired(it->second, now)) {
      auto dead = it++;
      EraseLocked(dead);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

std::string SessionStore::NewIdLocked() {
  // 128 bits from std::random_device (the OS entropy source on Linux), as 32 hex digits: ids are
  // capabilities, so they must not be guessable from other ids.
  for (;;) {
    char buf[33];
    unsigned words[4];
    for (unsigned& w : words) w = static_cast<unsigned>(random_()) & 0xffffffffu;
    std::snprintf(buf, sizeof buf, "%08x%08x%08x%08x", words[0], words[1], words[2], words[3]);
    std::string id(buf, 32);
    if (!sessions_.count(id)) return id;
  }
}

Result<SessionSnapshot> SessionStore::Create(std::string label, SessionGeometry geometry,
                                             std::int64_t ttl_s) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  if (int(sessions_.size()) >= limits_.max_sessions) SweepLocked(now);
  if (int(sessions_.size()) >= limits_.max_sessions)
    return Status::ResourceExhausted("session limit reached: " +
                                     std::to_string(limits_.max_sessions) +
                                     " sessions exist (server flag --max-sessions); delete one");
  const std::string id = NewIdLocked();
  Entry e;
  e.label = std::move(label);
  e.geometry = geometry;
  e.ttl_s = ttl_s;
  e.created_unix_ms = UnixMs(std::chrono::system_clock::now());
  e.last_access = now;
  e.writer = std::make_shared<std::mutex>();
  auto [it, inserted] = sessions_.emplace(id, std::move(e));
  (void)inserted;
  return SnapshotLocked(id, it->second, now);
}

Result<SessionSnapshot> SessionStore::Get(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  auto it = sessions_.find(id);
  if (it == sessions_.end()) return Status::NotFound("unknown session '" + id + "'");
  if (Expired(it->second, now)) {
    EraseLocked(it);
    return Status::NotFound("session '" + id + "' expired (idle longer than its TTL)");
  }
  it->second.last_access = now;
  return SnapshotLocked(id, it->second, now);
}

Result<SessionSnapshot> SessionStore::Commit(const std::string& id,
                                             std::uint64_t expected_generation,
                                             std::shared_ptr<const MapSet> maps) {
  const std::int64_t bytes = maps ? std::int64_t(maps->MemoryBytes()) : 0;
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  auto it = sessions_.find(id);
  if (it == sessions_.end())
    return Status::NotFound("unknown session '" + id + "' (deleted or expired during the call)");
  if (Expired(it->second, now)) {
    EraseLocked(it);
    return Status::NotFound("session '" + id + "' expired (idle longer than its TTL)");
  }
  Entry& e = it->second;
  if (e.generation != expected_generation)
    return Status::FailedPrecondition("session '" + id + "' changed during the call (generation " +
                                      std::to_string(expected_generation) + " -> " +
                                      std::to_string(e.generation) + "); retry");
  const std::int64_t new_total = total_bytes_ - e.bytes + bytes;
  if (new_total > limits_.max_memory_bytes)
    return Status::ResourceExhausted(
        "session memory limit: the new map set needs " + std::to_string(bytes) + " bytes, " +
        std::to_string(total_bytes_ - e.bytes) + " of " +
        std::to_string(limits_.max_memory_bytes) +
        " bytes are held by other map sets (server flag --max-memory-bytes)");
  total_bytes_ = new_total;
  e.maps = std::move(maps);
  e.bytes = bytes;
  e.generation += 1;
  e.last_access = now;
  return SnapshotLocked(id, e, now);
}

Status SessionStore::Delete(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = sessions_.find(id);
  if (it == sessions_.end()) return Status::NotFound("unknown session '" + id + "'");
  const bool expired = Expired(it->second, Now());
  EraseLocked(it);
  if (expired) return Status::NotFound("session '" + id + "' expired (idle longer than its TTL)");
  return Status::Ok();
}

std::vector<SessionSnapshot> SessionStore::List(const std::string& after, int limit,
                                                std::string* next) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = Now();
  SweepLocked(now);
  std::vector<SessionSnapshot> out;
  next->clear();
  auto it = after.empty() ? sessions_.begin() : sessions_.upper_bound(after);
  for (; it != sessions_.end() && int(out.size()) < limit; ++it)
    out.push_back(SnapshotLocked(it->first, it->second, now));
  if (it != sessions_.end() && !out.empty()) *next = out.back().id;
  return out;
}

int SessionStore::SweepExpired() {
  std::lock_guard<std::mutex> lock(mu_);
  return SweepLocked(Now());
}

void SessionStore::StartSweeper(std::chrono::milliseconds interval) {
  if (sweeper_.joinable()) return;
  sweeper_ = std::thread([this, interval] {
    std::unique_lock<std::mutex> lock(sweep_mu_);
    while (!sweep_cv_.wait_for(lock, interval, [this] { return stop_sweeper_; })) {
      lock.unlock();
      SweepExpired();
      lock.lock();
    }
  });
}

int SessionStore::session_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return int(sessions_.size());
}

std::int64_t SessionStore::memory_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_bytes_;
}

}  // namespace rescueplan::server
