// Sessions in Redis, one atomic Lua script per operation (see redis_session_store.h).
#include "rescueplan/server/store/redis_session_store.h"

#include <hiredis/hiredis.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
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

// Whether the last I/O error of `c` (errno `err` right after it) was a send or reply timeout
// (SO_SNDTIMEO / SO_RCVTIMEO: EAGAIN on a blocking socket).
bool IsTimeout(const redisContext* c, int err) {
#ifdef REDIS_ERR_TIMEOUT
  if (c->err == REDIS_ERR_TIMEOUT) return true;
#endif
  return c->err == REDIS_ERR_IO && (err == EAGAIN || err == EWOULDBLOCK);
}

// EVAL of `body` (after the prelude) with the key prefix and `args` as ARGV.
std::vector<std::string> EvalArgs(const char* body, const std::string& prefix,
                                  std::vector<std::string> args) {
  std::vector<std::string> all = {"EVAL", std::string(redis_lua::kPrelude) + body, "0", prefix};
  all.reserve(all.size() + args.size() + 1);
  for (std::string& a : args) all.push_back(std::move(a));
  return all;
}

std::int64_t LocalMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Codes 1 and 2 of every script (see redis_scripts.h); 1 is also another tenant's session.
Status Gone(long long code, const std::string& id, bool during_call) {
  if (code == 2) return ExpiredSession(id);
  return during_call ? GoneDuringCall(id) : UnknownSession(id);
}

}  // namespace

RedisSessionStore::RedisSessionStore(Options options, const api::Limits& limits,
                                     MemoryBudget* budget)
    : DurableSessionStore(limits, budget, options.quota),
      options_(std::move(options)),
      url_("redis://" + options_.host + ":" + std::to_string(options_.port) + "/" +
           std::to_string(options_.db)) {}

RedisSessionStore::~RedisSessionStore() {
  StopListener();
  StopSweeper();
  for (redisContext* c : idle_) redisFree(c);
}

Status RedisSessionStore::Unavailable(const std::string& why) const {
  return Status::Unavailable("the session store " + url_ + " is unreachable: " + why +
                             "; nothing was changed, retry later");
}

Status RedisSessionStore::TimedOut() const {
  return Status::Unavailable("the session store " + url_ + " did not answer within " +
                             std::to_string(options_.command_timeout_ms) +
                             " ms (server flag --store-timeout-ms): it is stalled or overloaded; "
                             "the command was dropped, so nothing was changed unless Redis had "
                             "already begun it; retry later");
}

Status RedisSessionStore::ReplyError(const std::string& message) const {
  // Redis is up but cannot serve: still loading its data, a read-only replica, out of memory.
  for (const char* busy : {"LOADING", "READONLY", "MASTERDOWN", "BUSY", "TRYAGAIN"})
    if (message.rfind(busy, 0) == 0) return Unavailable(message);
  if (message.rfind("OOM", 0) == 0)
    return Status::ResourceExhausted("the session store " + url_ + " is out of memory: " + message);
  return Status::Internal("the session store " + url_ + " answered with an error: " + message);
}

Result<redisContext*> RedisSessionStore::Connect(bool idle_ok, bool* reused) const {
  *reused = false;
  if (idle_ok) {
    std::lock_guard<std::mutex> lock(pool_mu_);
    if (!idle_.empty()) {
      redisContext* c = idle_.back();
      idle_.pop_back();
      *reused = true;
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
  {
    bool timed_out = false;
    if (!MeasureClock(c, &timed_out) && timed_out) {
      Release(c, true);
      return TimedOut();
    }
  }
  if (options_.db != 0) {
    const std::string db = std::to_string(options_.db);
    auto* r = static_cast<redisReply*>(redisCommand(c, "SELECT %s", db.c_str()));
    const int err = errno;
    if (!r) {
      const bool timed_out = IsTimeout(c, err);
      const std::string why = c->errstr;
      Release(c, true);
      return timed_out ? TimedOut() : Unavailable(why);
    }
    const bool ok = r->type == REDIS_REPLY_STATUS;
    const std::string why = r->str ? std::string(r->str, r->len) : std::string();
    freeReplyObject(r);
    if (!ok) {
      redisFree(c);
      return Status::Unavailable("the session store " + url_ + " refused SELECT: " + why);
    }
  }
  return c;
}

bool RedisSessionStore::MeasureClock(redisContext* c, bool* timed_out) const {
  *timed_out = false;
  const std::int64_t before = LocalMicros();
  auto* r = static_cast<redisReply*>(redisCommand(c, "TIME"));
  const int err = errno;
  const std::int64_t after = LocalMicros();
  if (!r) {
    *timed_out = IsTimeout(c, err);
    return false;
  }
  bool ok = r->type == REDIS_REPLY_ARRAY && r->elements == 2 &&
            r->element[0]->type == REDIS_REPLY_STRING && r->element[1]->type == REDIS_REPLY_STRING;
  if (ok) {
    const std::int64_t redis_us =
        std::int64_t(ToU64(std::string(r->element[0]->str, r->element[0]->len))) * 1'000'000 +
        std::int64_t(ToU64(std::string(r->element[1]->str, r->element[1]->len)));
    clock_offset_us_ = redis_us - (before + after) / 2;
    clock_known_ = true;
  }
  freeReplyObject(r);
  return ok;
}

std::string RedisSessionStore::Deadline(std::size_t payload_bytes) const {
  if (!clock_known_) return std::string();
  const std::int64_t transfer_us =
      std::int64_t(payload_bytes) * 1'000'000 / kSlowLinkBytesPerSecond;
  return std::to_string(LocalMicros() + clock_offset_us_.load() +
                        std::int64_t(options_.command_timeout_ms) * 1000 + transfer_us);
}

Result<Value> RedisSessionStore::WriteScript(const char* body, std::vector<std::string> args,
                                             std::size_t payload_bytes) const {
  std::vector<std::string> all = EvalArgs(body, options_.key_prefix, std::move(args));
  all.emplace_back();
  for (int attempt = 0; attempt < 2; ++attempt) {
    all.back() = Deadline(payload_bytes);
    Result<Value> v = CheckedScriptReply(Command(all));
    if (!v.ok() || v->type != Value::Type::kArray || v->elements[0].integer != 9) return v;
    // Redis began it past its deadline and changed nothing: it answers again, so its clock may
    // have been stepped. Measure it again on a new connection and try once more.
    bool reused = false;
    Result<redisContext*> c = Connect(false, &reused);
    if (!c.ok()) return c.status();
    Release(*c, false);
  }
  return Status::Unavailable("the session store " + url_ +
                             " began the change later than --store-timeout-ms allows (stalled or "
                             "overloaded, or its clock jumped); nothing was changed, retry later");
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
  if (broken && c->fd >= 0) {
    // Close with a reset, not a FIN: the Redis host's kernel then drops what Redis has not read
    // yet, so a stalled Redis never runs a command this call already reported as failed.
    const linger reset{1, 0};
    setsockopt(c->fd, SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
  }
  redisFree(c);
  for (redisContext* s : stale) redisFree(s);
}

Result<Value> RedisSessionStore::Command(const std::vector<std::string>& args) const {
  std::vector<const char*> argv;
  std::vector<std::size_t> lens;
  for (const std::string& a : args) {
    argv.push_back(a.data());
    lens.push_back(a.size());
  }
  for (int attempt = 0;; ++attempt) {
    bool reused = false;
    Result<redisContext*> c = Connect(attempt == 0, &reused);
    if (!c.ok()) return c.status();
    auto* reply =
        static_cast<redisReply*>(redisCommandArgv(*c, int(argv.size()), argv.data(), lens.data()));
    const int err = errno;
    if (!reply) {
      const bool timed_out = IsTimeout(*c, err);
      const std::string why = (*c)->errstr;
      Release(*c, true);
      if (timed_out) return TimedOut();  // Never retried: the call's wait stays one timeout.
      // An idle pooled connection that Redis closed (a restart) fails at once; a new one may not.
      if (reused && attempt == 0) continue;
      return Unavailable(why);
    }
    Value v = Copy(reply);
    freeReplyObject(reply);
    Release(*c, false);
    if (v.type == Value::Type::kError) return ReplyError(v.str);
    return v;
  }
}

Result<Value> RedisSessionStore::Script(const char* body, std::vector<std::string> args) const {
  return CheckedScriptReply(Command(EvalArgs(body, options_.key_prefix, std::move(args))));
}

Result<Value> RedisSessionStore::CheckedScriptReply(Result<Value> v) const {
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
        WriteScript(redis_lua::kCreate,
                    {tenant, s.id, record.head, std::to_string(Now()), std::to_string(ttl_s * 1000),
                     std::to_string(max_sessions_), std::to_string(quota_.max_sessions)},
                    record.head.size());
    if (!r.ok()) return r.status();
    const long long code = r->elements[0].integer;
    if (code == 6) continue;  // Id collision: draw again.
    if (code == 5) return SessionLimitReached(max_sessions_);
    if (code == 7) return TenantSessionQuotaReached(tenant, int(r->elements.at(1).integer));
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
  Result<Value> r = WriteScript(
      redis_lua::kCommit,
      {current.tenant, id, std::to_string(Now()), std::to_string(current.generation),
       std::to_string(current.belief_generation), record.head, new_maps ? "maps" : "belief",
       new_maps ? record.maps : std::string(), record.belief, std::to_string(bytes),
       std::to_string(max_memory_bytes_), std::to_string(quota_.max_bytes)},
      record.head.size() + (new_maps ? record.maps.size() : 0) + record.belief.size());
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
    case 8:
      return TenantMemoryQuotaReached(current.tenant, bytes, e.at(1).integer, quota_.max_bytes);
    default:
      return Status::Internal("the session store " + url_ + " gave an unknown commit result");
  }
}

Status RedisSessionStore::Delete(const std::string& tenant, const std::string& id) {
  Result<Value> r = WriteScript(redis_lua::kDelete, {tenant, id, std::to_string(Now())}, 0);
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

Status RedisSessionStore::Ping() { return Command({"PING"}).status(); }

int RedisSessionStore::session_count() const {
  Result<Value> r = Script(redis_lua::kStats, {std::to_string(Now())});
  return r.ok() ? int(r->elements[0].integer) : -1;
}

std::int64_t RedisSessionStore::memory_bytes() const {
  Result<Value> r = Script(redis_lua::kStats, {std::to_string(Now())});
  return r.ok() && r->elements.size() > 1 ? r->elements[1].integer : -1;
}

// --- Events shared by the replicas -----------------------------------------------------------

std::string RedisSessionStore::EventsChannel() const {
  // Pub/sub channels are not per database: the database is part of the name.
  return options_.key_prefix + "events@" + std::to_string(options_.db);
}

void RedisSessionStore::Broadcast(const std::string& id, const std::string& event) {
  if (id.size() != origin_.size()) return;  // Session ids are 32 hex digits; the message's framing.
  // Its failure is the receivers' gap: their feed breaks too (an outage) or they miss this one
  // event of a store that did not answer in time.
  (void)Command({"PUBLISH", EventsChannel(), origin_ + id + event});
}

void RedisSessionStore::SetBroadcastListener(
    std::function<void(const std::string& id, const std::string& event)> on_event,
    std::function<void()> on_lost) {
  if (listener_.joinable()) return;
  on_event_ = std::move(on_event);
  on_lost_ = std::move(on_lost);
  stop_fd_ = eventfd(0, EFD_CLOEXEC);
  if (stop_fd_ < 0) return;
  listener_ = std::thread([this] { Listen(); });
}

void RedisSessionStore::StopListener() {
  if (!listener_.joinable()) return;
  const std::uint64_t one = 1;
  if (write(stop_fd_, &one, sizeof one) != sizeof one) {
    // An eventfd write of 8 bytes cannot fail short; nothing else to do.
  }
  listener_.join();
  close(stop_fd_);
  stop_fd_ = -1;
}

bool RedisSessionStore::ListenOnce(redisContext* c, bool after_break) {
  redisSetTimeout(c, Millis(options_.command_timeout_ms));
  redisEnableKeepAlive(c);
  const std::string channel = EventsChannel();
  auto* r = static_cast<redisReply*>(
      redisCommand(c, "SUBSCRIBE %b", channel.data(), std::size_t(channel.size())));
  const bool subscribed = r && r->type == REDIS_REPLY_ARRAY;
  if (r) freeReplyObject(r);
  if (!subscribed) return false;
  // Watchers that joined while the feed was down may have missed events too.
  if (after_break && on_lost_) on_lost_();
  for (;;) {
    pollfd fds[2] = {{c->fd, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (fds[1].revents != 0) return true;
    if (redisBufferRead(c) != REDIS_OK) return false;  // The connection broke.
    for (;;) {
      void* raw = nullptr;
      if (redisGetReplyFromReader(c, &raw) != REDIS_OK) return false;
      if (raw == nullptr) break;
      auto* m = static_cast<redisReply*>(raw);
      // ["message", channel, origin + id + event]
      if (m->type == REDIS_REPLY_ARRAY && m->elements == 3 &&
          m->element[2]->type == REDIS_REPLY_STRING) {
        const std::string payload(m->element[2]->str, m->element[2]->len);
        const std::size_t tag = origin_.size();
        if (payload.size() >= 2 * tag && payload.compare(0, tag, origin_) != 0)
          on_event_(payload.substr(tag, tag), payload.substr(2 * tag));
      }
      freeReplyObject(m);
    }
  }
}

void RedisSessionStore::Listen() {
  bool after_break = false;  // The feed was down: events may have been missed meanwhile.
  for (;;) {
    redisContext* c = redisConnectWithTimeout(options_.host.c_str(), options_.port,
                                              Millis(options_.connect_timeout_ms));
    bool was_up = false;
    if (c && !c->err) {
      was_up = true;
      if (ListenOnce(c, after_break)) {
        redisFree(c);
        return;
      }
    }
    if (c) redisFree(c);
    // Tell at once when a working feed broke (and again once it is back, above).
    if (was_up && on_lost_) on_lost_();
    after_break = true;
    pollfd stop = {stop_fd_, POLLIN, 0};
    if (poll(&stop, 1, 500) > 0) return;
  }
}

}  // namespace rescueplan::server
