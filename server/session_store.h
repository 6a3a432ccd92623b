// SessionStore: where the server keeps sessions, as an interface so that other backends (SQLite,
// Redis) can sit behind the same calls; MemorySessionStore (memory_session_store.h) is the
// in-memory one. A session has a fixed grid geometry and, once an upload or a generation
// succeeded, an immutable map set with its cell counts. Callers get snapshots (api::
// SessionSnapshot): a plan runs on the std::shared_ptr<const MapSet> it copied out, so a later
// upload or delete never disturbs it.
//
// Errors use core Status codes (kNotFound for an unknown or expired id, kResourceExhausted for a
// limit); the service maps them to gRPC with api::ToGrpcStatus.
//
// Thread-safety: every method of every implementation is safe to call from many threads at once.
// Update may block (it waits for the session's other writer and runs `build`): call it from a
// worker, never from a gRPC callback thread. The other methods only take short locks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/api/session.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan::server {

using api::SessionGeometry;
using api::SessionSnapshot;

class SessionStore {
 public:
  // Builds a session's next state from its current one: a new map set (an upload, a generation)
  // or a new belief (Observe, ResetBelief); see api::SessionChange.
  using BuildFn = std::function<Result<api::SessionChange>(const SessionSnapshot&)>;

  virtual ~SessionStore() = default;

  // A new empty session with a fresh 128-bit random id (32 hex digits).
  // kResourceExhausted when the session limit is reached.
  // `mismatch_factor`: the session's eps, in [0, 1) (validated by the caller).
  virtual Result<SessionSnapshot> Create(std::string label, SessionGeometry geometry,
                                         std::int64_t ttl_s,
                                         double mismatch_factor = kDefaultMismatchFactor) = 0;

  // The session, touched (its idle TTL restarts). kNotFound when unknown or expired.
  virtual Result<SessionSnapshot> Get(const std::string& id) = 0;

  // THE way to change a session (its map set and its belief). Writers of one session take turns
  // (a per-session writer lock), so `build` sees the latest state and an append always extends
  // the latest map set. `build` runs on the calling thread; its error is returned and nothing
  // changes. A new map set is stored with its cell counts (computed here, once) and the
  // generation goes up by one (the belief is dropped, its generation +1); a new belief moves the
  // belief generation by one. Either happens if the session still exists (kNotFound otherwise),
  // the memory limit allows it (kResourceExhausted, nothing changes) and no other writer moved
  // the generations (kFailedPrecondition; cannot happen while every writer uses Update). The
  // change's on_commit runs after the commit, still in the writer's turn. An empty change
  // returns the current snapshot.
  virtual Result<SessionSnapshot> Update(const std::string& id, const BuildFn& build) = 0;

  // kNotFound when unknown or expired.
  virtual Status Delete(const std::string& id) = 0;

  // Up to `limit` live sessions with id > `after`, in id order. *next is the last id returned
  // when more follow, else empty.
  virtual std::vector<SessionSnapshot> List(const std::string& after, int limit,
                                            std::string* next) = 0;

  // Deletes every expired session; returns how many.
  virtual int SweepExpired() = 0;

  virtual int session_count() const = 0;
  // Sum of MapSet::MemoryBytes and BeliefState::MemoryBytes over sessions.
  virtual std::int64_t memory_bytes() const = 0;
};

}  // namespace rescueplan::server
