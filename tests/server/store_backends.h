// The session-store backends as the contract tests make them, with a clock the tests drive, and
// small map sets to store. Each backend makes a store on fresh, private state (a new SQLite file,
// a new Redis key prefix on a redis-server of this test process) and can make it again on the
// same state (Reopen: a restart for SQLite, another replica for Redis). StoreLimits is
// store_values.h's.
//
// Thread-safety: the clock is atomic; the rest is used from one test thread.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

#include "rescueplan/server/store/memory_session_store.h"
#include "redis_process.h"
#include "rescueplan/server/store/redis_session_store.h"
#include "rescueplan/server/store/sqlite_session_store.h"
#include "store_values.h"

namespace rescueplan::server::testing {

// Wall-clock milliseconds the tests move by hand.
struct TestClock {
  std::atomic<std::int64_t> unix_ms{1'700'000'000'000};
  void Advance(std::chrono::milliseconds d) { unix_ms += d.count(); }
};

// `n` hypotheses on a 4 x 5 grid; hypothesis i blocks cell (i % 4, (i + salt) % 5) and the
// fixed cell (3, 4), so map sets of different n or salt differ.
inline std::shared_ptr<const MapSet> SmallMaps(int n, int salt = 0) {
  MapSetInput in;
  in.rows = 4;
  in.cols = 5;
  in.resolution = 0.5;
  in.origin_x = 1.5;
  in.origin_y = -2.0;
  for (int i = 0; i < n; ++i) {
    Grid g(4, 5);
    g.SetBlocked(i % 4, (i + salt) % 5, true);
    g.SetBlocked(3, 4, true);
    in.hypotheses.push_back({"h" + std::to_string(i), 1.0 / n, g});
  }
  in.normalise_weights = true;
  Result<MapSet> m = MapSet::Create(in);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const MapSet>(std::move(m).value());
}

inline SessionGeometry SmallGeometry() { return {4, 5, 0.5, 1.5, -2.0}; }

// Same hypotheses (names, weights, cells) and geometry.
inline void ExpectSameMaps(const MapSet& a, const MapSet& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  EXPECT_EQ(a.resolution(), b.resolution());
  EXPECT_EQ(a.origin_x(), b.origin_x());
  EXPECT_EQ(a.origin_y(), b.origin_y());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.hypothesis(i).name, b.hypothesis(i).name);
    EXPECT_EQ(a.weight(i), b.weight(i));
    EXPECT_EQ(a.grid(i).data(), b.grid(i).data()) << "hypothesis " << i;
  }
}

struct MemoryBackend {
  static constexpr bool kDurable = false;
  std::unique_ptr<SessionStore> Make(const api::Limits& limits, TestClock* clock,
                                     MemoryBudget* budget = nullptr, TenantQuota quota = {}) {
    return std::make_unique<MemorySessionStore>(
        limits,
        [clock] {
          return MemorySessionStore::Clock::time_point{} +
                 std::chrono::milliseconds(clock->unix_ms.load());
        },
        budget, quota);
  }
};

struct SqliteBackend {
  static constexpr bool kDurable = true;
  SqliteBackend() {
    char dir[] = "/tmp/rescueplan-sqlite-XXXXXX";
    if (mkdtemp(dir)) dir_ = dir;
  }
  ~SqliteBackend() {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  std::string path() const { return dir_ + "/sessions.db"; }
  std::unique_ptr<SessionStore> Make(const api::Limits& limits, TestClock* clock,
                                     MemoryBudget* budget = nullptr, TenantQuota quota = {}) {
    SqliteStoreOptions options;
    options.quota = quota;
    options.reserve_bytes = 1 << 20;  // Small: the tests make many stores.
    auto store = SqliteSessionStore::Open(
        path(), limits, [clock] { return clock->unix_ms.load(); }, budget, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    if (!store.ok()) return nullptr;
    return std::move(store).value();
  }
  std::string dir_;
};

// One redis-server per test process, started on first use; each backend object gets its own key
// prefix, so tests never see each other's sessions.
class RedisBackend {
 public:
  static constexpr bool kDurable = true;
  RedisBackend() : prefix_("t" + std::to_string(++counter_) + ":") {}
  static rescueplan::testing::RedisProcess* Server() {
    static std::unique_ptr<rescueplan::testing::RedisProcess> server = [] {
      auto p = std::make_unique<rescueplan::testing::RedisProcess>();
      std::string error;
      if (!p->Start(&error)) {
        ADD_FAILURE() << "cannot start redis-server: " << error;
        return std::unique_ptr<rescueplan::testing::RedisProcess>();
      }
      return p;
    }();
    return server.get();
  }
  RedisSessionStore::Options Options(TestClock* clock) const {
    RedisSessionStore::Options o;
    o.port = Server() ? Server()->port() : 1;
    o.key_prefix = prefix_;
    o.command_timeout_ms = 5000;
    if (clock) o.now = [clock] { return clock->unix_ms.load(); };
    return o;
  }
  std::unique_ptr<SessionStore> Make(const api::Limits& limits, TestClock* clock,
                                     MemoryBudget* budget = nullptr, TenantQuota quota = {}) {
    RedisSessionStore::Options options = Options(clock);
    options.quota = quota;
    return std::make_unique<RedisSessionStore>(options, limits, budget);
  }

 private:
  static inline std::atomic<int> counter_{0};
  std::string prefix_;
};

}  // namespace rescueplan::server::testing
