// SessionStore: where the server keeps sessions, as an interface with three backends behind the
// same calls (chosen by --store, see MakeSessionStore in store_factory.h): MemorySessionStore
// (memory_session_store.h), SqliteSessionStore (sqlite_session_store.h, durable on one machine)
// and RedisSessionStore (redis_session_store.h, shared by replicas). The durable ones persist a
// session in the form of session_codec.h. A session has a fixed grid geometry and, once an upload
// or a generation succeeded, an immutable map set with its cell counts. Callers get snapshots
// (api:: SessionSnapshot): a plan runs on the std::shared_ptr<const MapSet> it copied out, so a
// later upload or delete never disturbs it.
//
// Every session belongs to the tenant that created it
// (server/include/rescueplan/server/security/auth.h). Every call but Create takes the caller's
// tenant: another tenant's session is kNotFound with exactly the message of an unknown id (the id
// is not confirmed), and List shows the caller's own sessions only.
//
// Errors use core Status codes (kNotFound for an unknown or expired id, kResourceExhausted for a
// limit, kUnavailable when a durable backend cannot be reached: then nothing changed); the service
// maps them to gRPC with api::ToGrpcStatus. Every backend passes the same contract test suite
// (tests/server/store_contract_test.cpp).
//
// Thread-safety: every method of every implementation is safe to call from many threads at once.
// Update may block (it waits for the session's other writer and runs `build`): call it from a
// worker, never from a gRPC callback thread. The other methods take only short locks in the
// memory store; in the durable ones they may block too (ReadsMayBlock).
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

  // A new empty session of `tenant` with a fresh 128-bit random id (32 hex digits).
  // kResourceExhausted when the session limit is reached.
  // `mismatch_factor`: the session's eps, in [0, 1) (validated by the caller).
  virtual Result<SessionSnapshot> Create(const std::string& tenant, std::string label,
                                         SessionGeometry geometry, std::int64_t ttl_s,
                                         double mismatch_factor = kDefaultMismatchFactor) = 0;

  // The session, touched (its idle TTL restarts). kNotFound when unknown, expired or another
  // tenant's.
  virtual Result<SessionSnapshot> Get(const std::string& tenant, const std::string& id) = 0;

  // THE way to change a session (its map set and its belief). Writers of one session take turns
  // (a per-session writer lock), so `build` sees the latest state and an append always extends
  // the latest map set. `build` runs on the calling thread; its error is returned and nothing
  // changes. A new map set is stored with its cell counts (computed here, once) and the
  // generation goes up by one (the belief is dropped, its generation +1); a new belief moves the
  // belief generation by one. Either happens if the session still exists (kNotFound otherwise),
  // the memory limit allows it (kResourceExhausted, nothing changes) and no other writer moved
  // the generations. Within one process writers never race; when another replica moved a
  // generation (Redis), Update runs `build` again on the newer state (a few times, then
  // kFailedPrecondition), so no replica's update is lost. A `build` that cannot run twice (it
  // consumed its input) returns kFailedPrecondition when called again. The
  // change's on_commit runs after the commit, still in the writer's turn. An empty change
  // returns the current snapshot.
  virtual Result<SessionSnapshot> Update(const std::string& tenant, const std::string& id,
                                         const BuildFn& build) = 0;

  // kNotFound when unknown, expired or another tenant's.
  virtual Status Delete(const std::string& tenant, const std::string& id) = 0;

  // Up to `limit` live sessions of `tenant` with id > `after`, in id order (not touched). *next
  // is the last id returned when more follow, else empty.
  virtual Result<std::vector<SessionSnapshot>> List(const std::string& tenant,
                                                    const std::string& after, int limit,
                                                    std::string* next) = 0;

  // Deletes every expired session; returns how many (0 when the backend is unreachable).
  virtual int SweepExpired() = 0;

  // Called with the id of every session the store erased because it expired, after its locks are
  // released (the service ends the session's watches and drops its cached fields). The memory
  // store reports every expiry; the durable stores report none (their sessions also expire in
  // the file or in Redis, unseen by this process): a watch on such a session ends when the
  // server next finds it gone, or at shutdown. Safe to call while the store is in use.
  virtual void SetExpiryListener(std::function<void(const std::string&)> listener) {
    (void)listener;
  }

  // Replicas sharing one store (Redis) share their WatchSession events through it. Broadcast
  // hands `event` (a serialized rescueplan.v1.SessionEvent) of session `id` to every other
  // process on the same store; it may block for one store round trip (bounded like every store
  // command) and never fails the caller (an event that cannot be sent is dropped, and the
  // receivers learn of the gap through `on_lost`). The stores of one process do nothing.
  // True when Broadcast reaches other processes (so events are worth serializing for it).
  virtual bool BroadcastsEvents() const { return false; }
  virtual void Broadcast(const std::string& id, const std::string& event) {
    (void)id;
    (void)event;
  }
  // Receives the events other processes Broadcast (never this store's own), on a thread of the
  // store's, in the order the store delivered them; `on_lost` is called when the feed broke and
  // came back (events may have been missed meanwhile). Set it once, before serving.
  virtual void SetBroadcastListener(
      std::function<void(const std::string& id, const std::string& event)> on_event,
      std::function<void()> on_lost) {
    (void)on_event;
    (void)on_lost;
  }

  // True when Get, List, Create or Delete may block: network or disk I/O, or a whole map set
  // decoded on a cache miss (the durable stores). The service then calls them on a worker, never
  // on a gRPC callback thread.
  virtual bool ReadsMayBlock() const { return false; }

  // OK when the backend answers (the health probe); kUnavailable with the reason otherwise.
  virtual Status Ping() = 0;

  // Live sessions, and the sum of MapSet::MemoryBytes over their map sets (-1 when a durable
  // backend cannot be reached). Tests and logs only.
  virtual int session_count() const = 0;
  // Sum of MapSet::MemoryBytes and BeliefState::MemoryBytes over sessions.
  virtual std::int64_t memory_bytes() const = 0;
};

}  // namespace rescueplan::server
