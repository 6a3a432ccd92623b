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

// Opens the store with its expiry sweep running every `sweep_interval`, charging the map sets it
// holds in memory to `budget` (the server's; null: the store's own of limits.max_memory_bytes).
// kUnavailable when a SQLite file cannot be opened; a Redis store is made even while Redis is
// down (its calls and Ping return kUnavailable until it is back).
Result<std::unique_ptr<SessionStore>> MakeSessionStore(const StoreSpec& spec,
                                                       const api::Limits& limits,
                                                       std::chrono::milliseconds sweep_interval,
                                                       MemoryBudget* budget = nullptr);

}  // namespace rescueplan::server
