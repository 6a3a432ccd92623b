// Sessions in Redis, one atomic Lua script per operation (see redis_session_store.h).
#include "rescueplan/server/store/redis_session_store.h"

#include <hiredis/hiredis.h>

#include <charconv>
#include <optional>

#include "rescueplan/server/store/redis_scripts.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/server/store/store_common.h"

namespace rescueplan::server {
namespace {

using Value = RedisSessionStore::Value;

timeval Millis(int ms) {
  timeval tv;
  tv.tv_sec = ms / 1000;
  tv.tv_usec = (ms % 1000) * 1000;
  return tv;
}

Value Copy(const redisReply* r) {
  Value v;
  switch (r->type) {
    case REDIS_REPLY_STRING: v.type = Value::Type::kString; break;
    case REDIS_REPLY_STATUS: v.type = Value::Type::kStatus; break;
    case REDIS_REPLY_ERROR: v.type = Value::Type::kError; break;
    case REDIS_REPLY_INTEGER: v.type = Value::Type::kInteger; break;
    case REDIS_REPLY_ARRAY: v.type = Value::Type::kArray; break;
    default: v.type = Value::Type::kNil; break;
  }
  if (r->str) v.str.assign(r->str, r->len);
  v.integer = r->integer;
  for (std::size_t i = 0; i < r->elements; ++i) v.elements.push_back(Copy(r->element[i]));
  return v;
}

std::uint64_t ToU64(const std::string& s) {
  std::uint64_t v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// Codes 1 and 2 of every script (see redis_scripts.h); 1 is also another tenant's session.
Status Gone(long long code, const std::string& id, bool during_call) {
  if (code == 2) return ExpiredSession(id);
  return during_call ? GoneDuringCall(id) : UnknownSession(id);
}

}  // namespace

RedisSessionStore::RedisSessionStore(Options options, const api::Limits& limits,
                                     MemoryBudget* budget)
    : DurableSessionStore(limits, budget),
      options_(std::move(options)),
      url_("redis://" + options_.host + ":" + std::to_string(options_.port) + "/" +
           std::to_string(options_.db)) {}

RedisSessionStore::~RedisSessionStore() {
  StopSweeper();
  for (redisContext* c : idle_) redisFree(c);
}

Status RedisSessionStore::Unavailable(const std::string& why) const {
  return Status::Unavailable("the session store " + url_ + " is unreachable: " + why +
                             "; nothing was changed, retry later");
}

Status RedisSessionStore::ReplyError(const std::string& message) const {
  // Redis is up but cannot serve: still loading its data, a read-only replica, out of memory.
  for (const char* busy : {"LOADING", "READONLY", "MASTERDOWN", "BUSY", "TRYAGAIN"})
    if (message.rfind(busy, 0) == 0) return Unavailable(message);
  if (message.rfind("OOM", 0) == 0)
    return Status::ResourceExhausted("the session store " + url_ + " is out of memory: " + message);
  return Status::Internal("the session store " + url_ + " answered with an error: " + message);
}

Result<redisContext*> RedisSessionStore::Connect() const {
  {
    std::lock_guard<std::mutex> lock(pool_mu_);
    if (!idle_.empty()) {
      redisContext* c = idle_.back();
      idle_.pop_back();
      return c;
    }
  }
  redisContext* c = redisConnectWithTimeout(options_.host.c_str(), options_.port,
                                            Millis(options_.connect_timeout_ms));
  if (!c) return Unavailable("cannot allocate a connection");
  if (c->err) {
    const std::string why = c->errstr;
    redisFree(c);
    return Unavailable(why);
  }
  redisSetTimeout(c, Millis(options_.command_timeout_ms));
  if (options_.db != 0) {
    const std::string db = std::to_string(options_.db);
    auto* r = static_cast<redisReply*>(redisCommand(c, "SELECT %s", db.c_str()));
    const bool ok = r && r->type == REDIS_REPLY_STATUS;
    const std::string why = r && r->str ? std::string(r->str, r->len) : std::string(c->errstr);
    if (r) freeReplyObject(r);
    if (!ok) {
      redisFree(c);
      return Status::Unavailable("the session store " + url_ + " refused SELECT: " + why);
    }
  }
  return c;
}

void RedisSessionStore::Release(redisContext* c, bool broken) const {
  std::vector<redisContext*> stale;
  {
    std::lock_guard<std::mutex> lock(pool_mu_);
    if (!broken && int(idle_.size()) < options_.max_idle_connections) {
      idle_.push_back(c);
      return;
    }
    // One broken connection means Redis went away: the idle ones are as dead.
    if (broken) stale.swap(idle_);
  }
  redisFree(c);
  for (redisContext* s : stale) redisFree(s);
}

Result<Value> RedisSessionStore::Command(const std::vector<std::string>& args) const {
  Result<redisContext*> c = Connect();
  if (!c.ok()) return c.status();
  std::vector<const char*> argv;
  std::vector<std::size_t> lens;
  for (const std::string& a : args) {
    argv.push_back(a.data());
    lens.push_back(a.size());
  }
  auto* reply =
      static_cast<redisReply*>(redisCommandArgv(*c, int(argv.size()), argv.data(), lens.data()));
  if (!reply) {
    const std::string why = (*c)->errstr;
    Release(*c, true);
    return Unavailable(why);
  }
  Value v = Copy(reply);
  freeReplyObject(reply);
  Release(*c, false);
  if (v.type == Value::Type::kError) return ReplyError(v.str);
  return v;
}

Result<Value> RedisSessionStore::Script(const char* body, std::vector<std::string> args) const {
  std::vector<std::string> all = {"EVAL", std::string(redis_lua::kPrelude) + body, "0",
                                  options_.key_prefix};
  for (std::string& a : args) all.push_back(std::move(a));
  Result<Value> v = Command(all);
  // An idle pooled connection that Redis dropped fails once; the retry uses a new one.
  if (!v.ok() && v.status().code() == StatusCode::kUnavailable) v = Command(all);
  if (v.ok() && (v->type != Value::Type::kArray || v->elements.empty()) &&
      v->type != Value::Type::kInteger)
    return Status::Internal("the session store " + url_ + " gave a malformed script reply");
  return v;
}

Result<SessionSnapshot> RedisSessionStore::Decode(const std::string& id, const Value& head,
                                                  const Value& gen, std::int64_t expires_ms,
                                                  const Value& maps, std::int64_t map_bytes,
                                                  const Value& belief, bool belief_sent) {
  SessionSnapshot s;
  if (Status st = DecodeSessionHead(head.str, &s); !st.ok())
    return Status::Internal("session " + api::Quoted(id) + ": " + st.message());
  if (s.generation != ToU64(gen.str))
    return Status::Internal("session " + api::Quoted(id) + ": the stored generation " + gen.str +
                            " differs from its record's " + std::to_string(s.generation));
  s.id = id;
  s.expires_unix_ms = expires_ms;
  if (!s.counts) return s;
  if (maps.type == Value::Type::kString) {
    Result<Reservation> charge =
        cache_.Charge(map_bytes, "the map set of session " + api::Quoted(id));
    if (!charge.ok()) return charge.status();
    Result<std::shared_ptr<const MapSet>> decoded = DecodeMapSet(maps.str, s.geometry);
    if (!decoded.ok())
      return Status::Internal("session " + api::Quoted(id) + ": " + decoded.status().message());
    s.maps = Attach(std::move(decoded).value(), std::move(charge).value());
    cache_.Put(id, s.generation, s.maps);
  } else {
    s.maps = cache_.Find(id, s.generation);  // Null when evicted meanwhile: the caller re-reads.
  }
  if (belief.type == Value::Type::kString && s.maps) {
    Result<std::shared_ptr<const api::BeliefState>> decoded =
        DecodeBeliefState(belief.str, s.maps, s.generation);
    if (!decoded.ok())
      return Status::Internal("session " + api::Quoted(id) + ": " + decoded.status().message());
    Result<Reservation> charge =
        cache_.Charge((*decoded)->MemoryBytes(), "the belief of session " + api::Quoted(id));
    if (!charge.ok()) return charge.status();
    s.belief = Attach(std::move(decoded).value(), std::move(charge).value());
    CacheBelief(id, s.belief_generation, s.belief);
  } else if (auto cached = CachedBelief(id); cached && cached->first == s.belief_generation) {
    s.belief = cached->second;
  } else if (belief_sent) {
    CacheBelief(id, s.belief_generation, nullptr);  // The script looked: there is none.
  }
  return s;
}

std::optional<std::pair<std::uint64_t, std::shared_ptr<const api::BeliefState>>>
RedisSessionStore::CachedBelief(const std::string& id) const {
  std::lock_guard<std::mutex> lock(belief_mu_);
  auto it = beliefs_.find(id);
  if (it == beliefs_.end()) return std::nullopt;
  return it->second;
}

void RedisSessionStore::EraseBelief(const std::string& id) {
  std::lock_guard<std::mutex> lock(belief_mu_);
  beliefs_.erase(id);
}

void RedisSessionStore::CacheBelief(const std::string& id, std::uint64_t belief_generation,
                                    std::shared_ptr<const api::BeliefState> state) {
  std::lock_guard<std::mutex> lock(belief_mu_);
  auto& slot = beliefs_[id];
  if (slot.first <= belief_generation) slot = {belief_generation, std::move(state)};
}

Result<SessionSnapshot> RedisSessionStore::Create(const std::string& tenant, std::string label,
                                                  SessionGeometry geometry, std::int64_t ttl_s,
                                                  double mismatch_factor) {
  SessionSnapshot s = NewSession(tenant, std::move(label), geometry, ttl_s, mismatch_factor);
  const EncodedSession record = EncodeSession(s);
  for (int attempt = 0; attempt < 4; ++attempt) {
    s.id = RandomSessionId();
    Result<Value> r =
        Script(redis_lua::kCreate, {tenant, s.id, record.head, std::to_string(Now()),
                                    std::to_string(ttl_s * 1000), std::to_string(max_sessions_)});
    if (!r.ok()) return r.status();
    const long long code = r->elements[0].integer;
    if (code == 6) continue;  // Id collision: draw again.
    if (code == 5) return SessionLimitReached(max_sessions_);
    s.expires_unix_ms = r->elements.at(1).integer;
    return s;
  }
  return Status::Internal("could not draw a fresh session id");
}

Result<SessionSnapshot> RedisSessionStore::Fetch(const std::string& tenant, const std::string& id,
                                                 bool touch) {
  // Naming the cached generation, the script sends the map set only when it moved. Should the
  // entry be evicted in between, the second attempt asks for the map set unconditionally.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const std::optional<std::uint64_t> cached =
        attempt == 0 ? cache_.GenerationOf(id) : std::nullopt;
    const auto belief = attempt == 0 ? CachedBelief(id) : std::nullopt;
    Result<Value> r =
        Script(redis_lua::kGet,
               {tenant, id, std::to_string(Now()), cached ? std::to_string(*cached) : std::string(),
                touch ? "1" : "0", belief ? std::to_string(belief->first) : std::string()});
    if (!r.ok()) return r.status();
    const std::vector<Value>& e = r->elements;
    if (e[0].integer != 0) return Gone(e[0].integer, id, false);
    if (e.size() < 8) return Status::Internal("the session store " + url_ + " gave a short reply");
    // The script sends the belief unless its generation is the cached one.
    const bool belief_sent = !belief || e[7].str != std::to_string(belief->first);
    Result<SessionSnapshot> s =
        Decode(id, e[1], e[2], e[3].integer, e[4], e[5].integer, e[6], belief_sent);
    if (!s.ok() || !s->counts || s->maps) return s;
  }
  return Status::Internal("session " + api::Quoted(id) + ": its map set could not be read");
}

Result<SessionSnapshot> RedisSessionStore::Get(const std::string& tenant, const std::string& id) {
  return Fetch(tenant, id, true);
}

Result<SessionSnapshot> RedisSessionStore::CommitOnce(const std::string& id,
                                                      const SessionSnapshot& current,
                                                      const api::SessionChange& change,
                                                      bool* moved) {
  const bool new_maps = change.maps != nullptr;
  SessionSnapshot next = NextSnapshot(current, change);
  const EncodedSession record = EncodeSession(next);
  const std::int64_t bytes = record.map_bytes + record.belief_bytes;
  // In memory once committed (the cache): charged now, so a refusal changes nothing.
  if (Status s = ChargeNewPart(&cache_, new_maps, id, record, &next); !s.ok()) return s;
  Result<Value> r =
      Script(redis_lua::kCommit,
             {current.tenant, id, std::to_string(Now()), std::to_string(current.generation),
              std::to_string(current.belief_generation), record.head, new_maps ? "maps" : "belief",
              new_maps ? record.maps : std::string(), record.belief, std::to_string(bytes),
              std::to_string(max_memory_bytes_)});
  if (!r.ok()) return r.status();
  const std::vector<Value>& e = r->elements;
  switch (e[0].integer) {
    case 0:
      next.expires_unix_ms = e.at(2).integer;
      if (new_maps) cache_.Put(id, next.generation, next.maps);
      CacheBelief(id, next.belief_generation, next.belief);
      return next;
    case 1:
    case 2:
      cache_.Erase(id);
      EraseBelief(id);
      return Gone(e[0].integer, id, true);
    case 3:
      *moved = true;
      return Status::FailedPrecondition("session " + api::Quoted(id) + " changed during the call");
    case 4: return MemoryLimitReached(bytes, e.at(1).integer, max_memory_bytes_);
    default:
      return Status::Internal("the session store " + url_ + " gave an unknown commit result");
  }
}

Status RedisSessionStore::Delete(const std::string& tenant, const std::string& id) {
  Result<Value> r = Script(redis_lua::kDelete, {tenant, id, std::to_string(Now())});
  if (!r.ok()) return r.status();
  const long long code = r->elements[0].integer;
  if (code != 1) {  // Not another tenant's: it is gone.
    cache_.Erase(id);
    EraseBelief(id);
  }
  return code == 0 ? Status::Ok() : Gone(code, id, false);
}

Result<std::vector<SessionSnapshot>> RedisSessionStore::List(const std::string& tenant,
                                                             const std::string& after, int limit,
                                                             std::string* next) {
  next->clear();
  Result<Value> r =
      Script(redis_lua::kList, {tenant, after, std::to_string(limit), std::to_string(Now())});
  if (!r.ok()) return r.status();
  const std::vector<Value>& e = r->elements;
  std::vector<SessionSnapshot> out;
  for (std::size_t i = 1; i + 4 < e.size(); i += 5) {
    const std::string& id = e[i].str;
    Result<SessionSnapshot> s =
        Decode(id, e[i + 1], e[i + 2], e[i + 3].integer, Value(), 0, Value(), false);
    const auto belief = CachedBelief(id);
    const bool belief_cached = belief && std::to_string(belief->first) == e[i + 4].str;
    if (s.ok() && s->counts && (!s->maps || !belief_cached)) {
      s = Fetch(tenant, id, false);  // The map set is not cached: read head and maps together.
      if (!s.ok() && s.status().code() == StatusCode::kNotFound) continue;  // Gone meanwhile.
    }
    if (!s.ok()) return s.status();
    out.push_back(std::move(s).value());
  }
  if (!e.empty() && e[0].integer == 1 && !out.empty()) *next = out.back().id;
  return out;
}

int RedisSessionStore::SweepExpired() {
  Result<Value> r = Script(redis_lua::kSweep, {std::to_string(Now())});
  return r.ok() ? int(r->integer) : 0;
}

Status RedisSessionStore::Ping() {
  Result<Value> r = Command({"PING"});
  if (!r.ok()) r = Command({"PING"});  // A stale pooled connection fails once.
  return r.status();
}

int RedisSessionStore::session_count() const {
  Result<Value> r = Script(redis_lua::kStats, {std::to_string(Now())});
  return r.ok() ? int(r->elements[0].integer) : -1;
}

std::int64_t RedisSessionStore::memory_bytes() const {
  Result<Value> r = Script(redis_lua::kStats, {std::to_string(Now())});
  return r.ok() && r->elements.size() > 1 ? r->elements[1].integer : -1;
}

}  // namespace rescueplan::server
