// --store parsing and the backend it names.
#include "rescueplan/server/store/store_factory.h"

#include <charconv>

#include "rescueplan/server/store/memory_session_store.h"
#include "rescueplan/server/store/redis_session_store.h"
#include "rescueplan/server/store/sqlite_session_store.h"

namespace rescueplan::server {
namespace {

Status Bad(const std::string& spec, const std::string& why) {
  return Status::InvalidArgument(
      "--store must be memory, sqlite:PATH or redis://HOST:PORT[/DB]; '" + spec + "' " + why);
}

bool ParseInt(const std::string& s, int lo, int hi, int* out) {
  int v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v < lo || v > hi) return false;
  *out = v;
  return true;
}

Result<StoreSpec> ParseRedis(const std::string& spec) {
  StoreSpec out;
  out.kind = StoreSpec::Kind::kRedis;
  std::string rest = spec.substr(std::string("redis://").size());
  const std::size_t slash = rest.find('/');
  if (slash != std::string::npos) {
    if (!ParseInt(rest.substr(slash + 1), 0, 1'000'000, &out.db))
      return Bad(spec, "has a bad database number after '/' (an integer >= 0)");
    rest.resize(slash);
  }
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return Bad(spec, "needs HOST:PORT after redis://");
  out.host = rest.substr(0, colon);
  if (!ParseInt(rest.substr(colon + 1), 1, 65535, &out.port))
    return Bad(spec, "has a bad port (1..65535)");
  return out;
}

}  // namespace

Result<StoreSpec> ParseStoreSpec(const std::string& spec) {
  StoreSpec out;
  if (spec == "memory") return out;
  if (spec.rfind("sqlite:", 0) == 0) {
    out.kind = StoreSpec::Kind::kSqlite;
    out.path = spec.substr(7);
    if (out.path.empty()) return Bad(spec, "has no file path after sqlite:");
    return out;
  }
  if (spec.rfind("redis://", 0) == 0) return ParseRedis(spec);
  return Bad(spec, "is none of these");
}

Result<std::unique_ptr<SessionStore>> MakeSessionStore(const StoreSpec& spec,
                                                       const api::Limits& limits,
                                                       std::chrono::milliseconds sweep_interval,
                                                       MemoryBudget* budget,
                                                       const StoreSettings& settings) {
  switch (spec.kind) {
    case StoreSpec::Kind::kMemory: {
      auto store = std::make_unique<MemorySessionStore>(limits, nullptr, budget, settings.quota);
      store->StartSweeper(sweep_interval);
      return std::unique_ptr<SessionStore>(std::move(store));
    }
    case StoreSpec::Kind::kSqlite: {
      SqliteStoreOptions options;
      options.quota = settings.quota;
      options.reserve_bytes = settings.sqlite_reserve_bytes;
      Result<std::unique_ptr<SqliteSessionStore>> store =
          SqliteSessionStore::Open(spec.path, limits, nullptr, budget, options);
      if (!store.ok()) return store.status();
      (*store)->StartSweeper(sweep_interval);
      return std::unique_ptr<SessionStore>(std::move(store).value());
    }
    case StoreSpec::Kind::kRedis: {
      RedisSessionStore::Options options;
      options.host = spec.host;
      options.port = spec.port;
      options.db = spec.db;
      options.connect_timeout_ms = settings.timeout_ms;
      options.command_timeout_ms = settings.timeout_ms;
      options.quota = settings.quota;
      auto store = std::make_unique<RedisSessionStore>(options, limits, budget);
      store->StartSweeper(sweep_interval);
      return std::unique_ptr<SessionStore>(std::move(store));
    }
  }
  return Status::Internal("unknown store kind");
}

}  // namespace rescueplan::server
