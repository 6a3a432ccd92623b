// SessionStore: the server's in-memory sessions. A session has a fixed grid geometry and, once an
// upload or a generation succeeded, an immutable map set. Callers get snapshots: a plan runs on a
// std::shared_ptr<const MapSet> it copied out, so a later upload or a delete never disturbs it.
//
// Sessions expire after ttl seconds without a call touching them: lazily on access and by a
// periodic sweep (StartSweeper). The bytes of all map sets together are bounded (MapSet::
// MemoryBytes); so is the number of sessions. Errors use core Status codes (kNotFound for an
// unknown or expired id, kResourceExhausted for a limit); the service maps them to gRPC.
//
// Thread-safety: every method is safe to call from many threads at once (one mutex guards the
// map; it is never held while a map set is built or a plan runs). Writers of one session (uploads,
// generation) serialise on the session's writer mutex, so an append always extends the latest
// map set.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan::server {

// Grid geometry of a session, fixed at creation.
struct SessionGeometry {
  int rows = 0;
  int cols = 0;
  double resolution = 1.0;  // Metres per cell side.
  double origin_x = 0.0;    // World x of the grid's lower-left corner, metres.
  double origin_y = 0.0;    // World y of the grid's lower-left corner, metres.
};

// A consistent copy of one session's state at one moment.
struct SessionSnapshot {
  std::string id;
  std::string label;
  SessionGeometry geometry;
  std::shared_ptr<const MapSet> maps;  // Null until the first successful upload / generation.
  std::uint64_t generation = 0;        // 0 when empty; +1 per successful commit.
  std::int64_t ttl_s = 0;
  std::int64_t created_unix_ms = 0;
  std::int64_t expires_unix_ms = 0;
  std::shared_ptr<std::mutex> writer;  // Serialises the session's writers (see class comment).
};

struct SessionLimits {
  int max_sessions = 1000;
  std::int64_t max_memory_bytes = std::int64_t(1) << 30;
};

class SessionStore {
 public:
  using Clock = std::chrono::steady_clock;
  // `now` lets tests drive time; by default the steady clock.
  explicit SessionStore(SessionLimits limits, std::function<Clock::time_point()> now = nullptr);
  ~SessionStore();  // Stops the sweeper.
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  // A new empty session with a fresh 128-bit random id (32 hex digits).
  // kResourceExhausted when max_sessions live sessions exist.
  Result<SessionSnapshot> Create(std::string label, SessionGeometry geometry, std::int64_t ttl_s);

  // The session, touched (its idle TTL restarts). kNotFound when unknown or expired.
  Result<SessionSnapshot> Get(const std::string& id);

  // Stores `maps` as the session's map set if its generation is still `expected_generation`
  // (callers hold the writer mutex, so it is), bumping the generation. kNotFound when the session
  // was deleted or expired meanwhile; kResourceExhausted when the memory limit would be passed
  // (nothing changes then); kFailedPrecondition if the generation moved.
  Result<SessionSnapshot> Commit(const std::string& id, std::uint64_t expected_generation,
                                 std::shared_ptr<const MapSet> maps);

  // kNotFound when unknown or expired.
  Status Delete(const std::string& id);

  // Up to `limit` live sessions with id > `after`, in id order. *next is the last id returned when
  // more follow, else empty.
  std::vector<SessionSnapshot> List(const std::string& after, int limit, std::string* next);

  // Deletes every expired session; returns how many.
  int SweepExpired();

  // Starts a thread calling SweepExpired every `interval` until destruction.
  void StartSweeper(std::chrono::milliseconds interval);

  int session_count() const;
  std::int64_t memory_bytes() const;  // Sum of MapSet::MemoryBytes over live sessions.

 private:
  struct Entry {
    std::string label;
    SessionGeometry geometry;
    std::shared_ptr<const MapSet> maps;
    std::int64_t bytes = 0;
    std::uint64_t generation = 0;
    std::int64_t ttl_s = 0;
    std::int64_t created_unix_ms = 0;
    Clock::time_point last_access;
    std::shared_ptr<std::mutex> writer;
  };

  Clock::time_point Now() const;
  bool Expired(const Entry& e, Clock::time_point now) const;
  SessionSnapshot SnapshotLocked(const std::string& id, const Entry& e, Clock::time_point now) const;
  void EraseLocked(std::map<std::string, Entry>::iterator it);
  int SweepLocked(Clock::time_point now);
  std::string NewIdLocked();

  const SessionLimits limits_;
  std::function<Clock::time_point()> now_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> sessions_;  // Ordered by id, for ListSessions paging.
  std::int64_t total_bytes_ = 0;
  std::random_device random_;  // Guarded by mu_ (not guaranteed thread-safe).

  std::mutex sweep_mu_;
  std::condition_variable sweep_cv_;
  bool stop_sweeper_ = false;
  std::thread sweeper_;
};

}  // namespace rescueplan::server
