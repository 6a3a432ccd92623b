// The session store that --store (RESCUEPLAN_STORE) names: "memory" (the default), "sqlite:PATH"
// or "redis://HOST:PORT[/DB]".
//
// Thread-safety: pure functions; the store made is as thread-safe as SessionStore says.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "rescueplan/server/memory_budget.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/core/status.h"
#include "rescueplan/server/store/session_store.h"
#include "rescueplan/server/store/sqlite_session_store.h"
#include "rescueplan/server/store/store_common.h"

namespace rescueplan::server {

struct StoreSpec {
  enum class Kind { kMemory, kSqlite, kRedis };
  Kind kind = Kind::kMemory;
  std::string path;  // kSqlite: the database file.
  std::string host;  // kRedis.
  int port = 6379;   // kRedis.
  int db = 0;        // kRedis: the logical database (SELECT).
};

// kInvalidArgument naming --store and the accepted forms.
Result<StoreSpec> ParseStoreSpec(const std::string& spec);

// The store flags beside --store (docs/deploy.md, "Session stores").
struct StoreSettings {
  // What one tenant's sessions may hold (--max-sessions-per-tenant,
  // --max-memory-bytes-per-tenant, as resolved by the server: 0 no quota).
  TenantQuota quota;
  // Redis: the bound of each connect, send and reply wait (--store-timeout-ms).
  int timeout_ms = 1000;
  // SQLite: bytes of the reserve file kept for deletes on a full disk (--sqlite-reserve-bytes).
  std::int64_t sqlite_reserve_bytes = SqliteStoreOptions().reserve_bytes;
};

// Opens the store with its expiry sweep running every `sweep_interval`, charging the map sets it
// holds in memory to `budget` (the server's; null: the store's own of limits.max_memory_bytes).
// kUnavailable when a SQLite file cannot be opened; a Redis store is made even while Redis is
// down (its calls and Ping return kUnavailable until it is back).
Result<std::unique_ptr<SessionStore>> MakeSessionStore(const StoreSpec& spec,
                                                       const api::Limits& limits,
                                                       std::chrono::milliseconds sweep_interval,
                                                       MemoryBudget* budget = nullptr,
                                                       const StoreSettings& settings = {});

}  // namespace rescueplan::server
