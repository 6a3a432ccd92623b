// RedisSessionStore: sessions in Redis (`--store redis://HOST:PORT[/DB]`), shared by every
// replica pointed at the same Redis: upload through one replica, plan through another, delete
// through a third. The layout and the atomic checks are the Lua scripts of redis_scripts.h; the
// records are session_codec.h's (map sets bit-packed).
//
// - Every change is one script, atomic in Redis: the generation check and the commit cannot
//   interleave with another replica's commit. When another replica moved the generation, Update
//   (DurableSessionStore's) rebuilds on the newer state (up to kUpdateAttempts times), so neither
//   update is lost.
// - TTLs are Redis expiries (PEXPIRE), renewed on every touch; the absolute expiry is also kept
//   and checked against the caller's clock, so both agree and tests can drive time.
// - Each replica caches decoded map sets by (id, generation): a Get fetches the small head and the
//   generation, and the map set only when the generation moved since the cached one.
// - Redis unreachable: the call fails with kUnavailable and nothing changed (a script either ran
//   whole or not at all); connections are re-made on the next call, and Ping reports the state for
//   the health service.
// - Redis stalled (stopped, overloaded, a network that drops packets): every connect, send and
//   reply waits at most Options::command_timeout_ms (--store-timeout-ms), then the call fails with
//   kUnavailable naming the store and the flag, without a retry. A stalled Redis that wakes up
//   later still holds the commands it had not read, so every script that changes a session
//   carries a deadline in Redis' clock (TIME; the offset to this host's clock is measured on
//   each new connection): begun past it, the script changes nothing. So a change whose caller
//   was told it failed is not made later (one Redis had already begun when the wait timed out
//   may have been). The deadline is the timeout plus the time the command's bytes need at
//   kSlowLinkBytesPerSecond, so a large upload on a slow link is not refused.
//
// - Replicas share WatchSession events through the pub/sub channel `<prefix>events@<db>`:
//   Broadcast PUBLISHes an event tagged with this store's random origin id, and once
//   SetBroadcastListener ran, a thread of the store holds a SUBSCRIBE connection and hands every
//   other origin's event to the listener, reconnecting (every 500 ms) when it breaks and then
//   calling on_lost (pub/sub keeps nothing for a subscriber that was away).
//
// Thread-safety: as SessionStore. A small pool of connections (one per concurrent call, idle ones
// kept); Update calls of one session within this process take turns (WriterLocks).
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <mutex>
#include <string>
#include <vector>

#include "rescueplan/api/limits.h"
#include "rescueplan/server/store/session_codec.h"
#include "rescueplan/server/store/session_store.h"
#include "rescueplan/server/store/store_common.h"

struct redisContext;

namespace rescueplan::server {

class RedisSessionStore final : public DurableSessionStore {
 public:
  // The slowest link a command's bytes are given time for beyond the timeout (5 MB/s: a map set
  // of 32 MiB gets 6.7 s more).
  static constexpr std::int64_t kSlowLinkBytesPerSecond = 5'000'000;

  struct Options {
    std::string host = "127.0.0.1";
    int port = 6379;
    int db = 0;
    std::string key_prefix = "rp:";
    // Bounds of one connection attempt and of each send and reply wait (--store-timeout-ms).
    int connect_timeout_ms = 1000;
    int command_timeout_ms = 1000;
    int max_idle_connections = 8;
    // What one tenant's sessions may hold across all replicas (0: no quota).
    TenantQuota quota;
    // Wall-clock Unix milliseconds; tests drive it. Default: the system clock.
    std::function<std::int64_t()> now;
  };

  // Connects lazily: a store made while Redis is down works once Redis is up. Decoded and
  // committed map sets are charged to `budget` (null: one of its own of
  // limits.max_memory_bytes), as the memory store's are.
  RedisSessionStore(Options options, const api::Limits& limits, MemoryBudget* budget = nullptr);
  ~RedisSessionStore() override;
  RedisSessionStore(const RedisSessionStore&) = delete;
  RedisSessionStore& operator=(const RedisSessionStore&) = delete;

  Result<SessionSnapshot> Create(const std::string& tenant, std::string label,
                                 SessionGeometry geometry, std::int64_t ttl_s,
                                 double mismatch_factor = kDefaultMismatchFactor) override;
  Result<SessionSnapshot> Get(const std::string& tenant, const std::string& id) override;
  Status Delete(const std::string& tenant, const std::string& id) override;
  Result<std::vector<SessionSnapshot>> List(const std::string& tenant, const std::string& after,
                                            int limit, std::string* next) override;
  int SweepExpired() override;
  Status Ping() override;
  int session_count() const override;
  std::int64_t memory_bytes() const override;
  bool BroadcastsEvents() const override { return true; }
  void Broadcast(const std::string& id, const std::string& event) override;
  void SetBroadcastListener(
      std::function<void(const std::string& id, const std::string& event)> on_event,
      std::function<void()> on_lost) override;

  // "redis://HOST:PORT/DB", for messages.
  const std::string& url() const { return url_; }

  // A reply, copied out of hiredis' (so no hiredis type leaks into callers).
  struct Value {
    enum class Type { kNil, kString, kInteger, kArray, kStatus, kError };
    Type type = Type::kNil;
    std::string str;
    long long integer = 0;
    std::vector<Value> elements;
  };

 private:
  // One command on a pooled connection; kUnavailable when Redis cannot be reached or does not
  // answer in time (the connection is dropped and made again next time), an error reply mapped
  // by ReplyError. An idle pooled connection that Redis had closed is retried once on a new one;
  // a timeout is not retried.
  Result<Value> Command(const std::vector<std::string>& args) const;
  Result<Value> Script(const char* body, std::vector<std::string> args) const;
  // `v`, or kInternal when it is not the shape every script answers (an array with a code, or an
  // integer).
  Result<Value> CheckedScriptReply(Result<Value> v) const;
  // An idle pooled connection (*reused) when `idle_ok` and there is one, else a new one.
  Result<redisContext*> Connect(bool idle_ok, bool* reused) const;
  // Back to the pool, or closed when `broken` (with a TCP reset: see the file comment; the idle
  // connections are closed too).
  void Release(redisContext* c, bool broken) const;
  Status ReplyError(const std::string& message) const;
  Status Unavailable(const std::string& why) const;
  // kUnavailable: Redis did not answer within command_timeout_ms.
  Status TimedOut() const;
  // A script that changes a session, `args` with its deadline appended (see the file comment;
  // `payload_bytes`: the size of the records it carries). When Redis answers that it began the
  // script too late (code 9, nothing changed), the clock offset is measured again and the script
  // runs once more; a second such answer is kUnavailable.
  Result<Value> WriteScript(const char* body, std::vector<std::string> args,
                            std::size_t payload_bytes) const;
  // The deadline of a script sent now ('' while the clock offset is unknown).
  std::string Deadline(std::size_t payload_bytes) const;
  // Measures Redis' clock against this host's around a TIME command on `c`; false (the offset
  // kept as it was) when TIME fails. *timed_out when its reply wait timed out.
  bool MeasureClock(redisContext* c, bool* timed_out) const;

  std::int64_t Now() const { return options_.now ? options_.now() : WallClockUnixMs(); }
  // A snapshot from a Get/List script's head, generation, expiry and (maybe) maps.
  // `map_bytes`: what the map set is charged when it has to be decoded.
  // `belief`: the belief record when the script sent it (else the cached belief of the head's
  // belief generation is used, or none).
  Result<SessionSnapshot> Decode(const std::string& id, const Value& head, const Value& gen,
                                 std::int64_t expires_ms, const Value& maps, std::int64_t map_bytes,
                                 const Value& belief, bool belief_sent);
  // One commit script; *moved when another replica moved a generation first.
  Result<SessionSnapshot> CommitOnce(const std::string& id, const SessionSnapshot& current,
                                     const api::SessionChange& change, bool* moved) override;
  // The decoded belief cached for `id`: its belief generation and the state (null: no belief).
  std::optional<std::pair<std::uint64_t, std::shared_ptr<const api::BeliefState>>> CachedBelief(
      const std::string& id) const;
  void CacheBelief(const std::string& id, std::uint64_t belief_generation,
                   std::shared_ptr<const api::BeliefState> state);
  void EraseBelief(const std::string& id);
  Result<SessionSnapshot> Fetch(const std::string& tenant, const std::string& id, bool touch);
  // The pub/sub channel of the replicas' events.
  std::string EventsChannel() const;
  // The listener thread: SUBSCRIBE, deliver, reconnect; returns once stop_fd_ is signalled.
  void Listen();
  // One subscription's life on `c`: returns when it breaks (false) or on stop (true). With
  // `after_break`, on_lost runs once the subscription is up.
  bool ListenOnce(redisContext* c, bool after_break);
  void StopListener();

  const Options options_;
  const std::string url_;
  // Redis' TIME minus this host's system clock, microseconds (valid once clock_known_).
  mutable std::atomic<std::int64_t> clock_offset_us_{0};
  mutable std::atomic<bool> clock_known_{false};
  mutable std::mutex pool_mu_;
  mutable std::vector<redisContext*> idle_;
  // Tags this store's broadcasts, so its own listener skips them (32 hex digits).
  const std::string origin_ = RandomSessionId();
  std::function<void(const std::string&, const std::string&)> on_event_;
  std::function<void()> on_lost_;
  int stop_fd_ = -1;  // eventfd: wakes the listener to stop.
  std::thread listener_;
  mutable std::mutex belief_mu_;  // Guards beliefs_.
  std::map<std::string, std::pair<std::uint64_t, std::shared_ptr<const api::BeliefState>>> beliefs_;
};

}  // namespace rescueplan::server
