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
//
// Thread-safety: as SessionStore. A small pool of connections (one per concurrent call, idle ones
// kept); Update calls of one session within this process take turns (WriterLocks).
#pragma once

#include <cstdint>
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
  struct Options {
    std::string host = "127.0.0.1";
    int port = 6379;
    int db = 0;
    std::string key_prefix = "rp:";
    int connect_timeout_ms = 1000;
    int command_timeout_ms = 10'000;
    int max_idle_connections = 8;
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
  // One command on a pooled connection; kUnavailable when Redis cannot be reached (the
  // connection is dropped and made again next time), an error reply mapped by ReplyError.
  Result<Value> Command(const std::vector<std::string>& args) const;
  Result<Value> Script(const char* body, std::vector<std::string> args) const;
  Result<redisContext*> Connect() const;
  void Release(redisContext* c, bool broken) const;
  Status ReplyError(const std::string& message) const;
  Status Unavailable(const std::string& why) const;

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

  const Options options_;
  const std::string url_;
  mutable std::mutex pool_mu_;
  mutable std::vector<redisContext*> idle_;
  mutable std::mutex belief_mu_;  // Guards beliefs_.
  std::map<std::string, std::pair<std::uint64_t, std::shared_ptr<const api::BeliefState>>> beliefs_;
};

}  // namespace rescueplan::server
