// Unit tests of the server's parts without gRPC calls: the session store (with a driven clock),
// the configuration (flags and environment variables) and the worker pool. The conversions are
// rescueplan_api's and are tested in tests/api.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <future>
#include <stdexcept>

#include "rescueplan/server/config.h"
#include "rescueplan/server/store/memory_session_store.h"
#include "rescueplan/server/rpc/worker_pool.h"
#include "store_values.h"

namespace rescueplan::server {
namespace {

using ::testing::HasSubstr;

using testing::FreeMaps;
using testing::StoreLimits;

// An Update that stores `maps` whatever the session holds.
SessionStore::BuildFn Store(std::shared_ptr<const MapSet> maps) {
  return [maps](const SessionSnapshot&) -> Result<api::SessionChange> {
    return api::SessionChange::ReplaceMaps(maps);
  };
}

TEST(SessionStoreTest, IdleTtlExpiresAndAccessRenewsIt) {
  MemorySessionStore::Clock::time_point now{};
  MemorySessionStore store(StoreLimits(10, 1 << 20), [&] { return now; });
  auto a = store.Create("", "a", {4, 4}, 10);
  ASSERT_TRUE(a.ok());
  now += std::chrono::seconds(9);
  EXPECT_TRUE(store.Get("", a->id).ok());  // Renews: idle time starts again.
  now += std::chrono::seconds(9);
  EXPECT_TRUE(store.Get("", a->id).ok());
  now += std::chrono::seconds(10);
  auto gone = store.Get("", a->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(gone.status().message(), HasSubstr("expired"));
  EXPECT_EQ(store.session_count(), 0);
}

TEST(SessionStoreTest, SweepRemovesOnlyExpiredSessionsAndFreesMemory) {
  MemorySessionStore::Clock::time_point now{};
  MemorySessionStore store(StoreLimits(10, 1 << 20), [&] { return now; });
  auto a = store.Create("", "a", {4, 4}, 5);
  auto b = store.Create("", "b", {4, 4}, 50);
  ASSERT_TRUE(store.Update("", a->id, Store(FreeMaps(2))).ok());
  ASSERT_TRUE(store.Update("", b->id, Store(FreeMaps(3))).ok());
  const std::int64_t bytes_b = std::int64_t(FreeMaps(3)->MemoryBytes());
  now += std::chrono::seconds(6);
  EXPECT_EQ(store.SweepExpired(), 1);
  EXPECT_EQ(store.session_count(), 1);
  EXPECT_EQ(store.memory_bytes(), bytes_b);
  EXPECT_TRUE(store.Get("", b->id).ok());
}

TEST(SessionStoreTest, UpdateSeesTheLatestStateAndChecksMemory) {
  MemorySessionStore store(StoreLimits(10, std::int64_t(FreeMaps(2)->MemoryBytes())));
  auto a = store.Create("", "a", {4, 4}, 60);
  auto c1 = store.Update("", a->id, Store(FreeMaps(2)));
  ASSERT_TRUE(c1.ok());
  EXPECT_EQ(c1->generation, 1u);
  // The counts are computed once, at the update: 4 x 4 free grids.
  ASSERT_NE(c1->counts, nullptr);
  EXPECT_EQ(c1->counts->blocked_cells, (std::vector<std::int64_t>{0, 0}));
  // The next writer sees generation 1 and the map set just stored.
  std::uint64_t seen = 99;
  int seen_maps = 0;
  auto c2 = store.Update("", a->id, [&](const SessionSnapshot& cur) -> Result<api::SessionChange> {
    seen = cur.generation;
    seen_maps = cur.maps ? cur.maps->size() : 0;
    return Status::InvalidArgument("the build failed");
  });
  EXPECT_EQ(seen, 1u);
  EXPECT_EQ(seen_maps, 2);
  EXPECT_EQ(c2.status().code(), StatusCode::kInvalidArgument);  // The build's error, unchanged.
  // Three hypotheses need more bytes than the limit: refused, the old map set stays.
  auto big = store.Update("", a->id, Store(FreeMaps(3)));
  EXPECT_EQ(big.status().code(), StatusCode::kResourceExhausted);
  auto still = store.Get("", a->id);
  EXPECT_EQ(still->generation, 1u);
  EXPECT_EQ(still->maps->size(), 2);
  EXPECT_EQ(store.Update("", "nope", Store(FreeMaps(1))).status().code(), StatusCode::kNotFound);
}

TEST(SessionStoreTest, SessionDeletedDuringAnUpdateIsNotFoundAndFreesNothingTwice) {
  MemorySessionStore store(StoreLimits(10, 1 << 20));
  auto a = store.Create("", "a", {4, 4}, 60);
  auto done = store.Update("", a->id, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
    EXPECT_TRUE(store.Delete("", a->id).ok());
    return api::SessionChange::ReplaceMaps(FreeMaps(1));
  });
  EXPECT_EQ(done.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(done.status().message(), HasSubstr("deleted or expired during the call"));
  EXPECT_EQ(store.session_count(), 0);
  EXPECT_EQ(store.memory_bytes(), 0);
}

TEST(SessionStoreTest, SessionCountIsBounded) {
  MemorySessionStore store(StoreLimits(2, 1 << 20));
  ASSERT_TRUE(store.Create("", "a", {4, 4}, 60).ok());
  ASSERT_TRUE(store.Create("", "b", {4, 4}, 60).ok());
  EXPECT_EQ(store.Create("", "c", {4, 4}, 60).status().code(), StatusCode::kResourceExhausted);
}

TEST(ConfigTest, FlagsAndEnvironmentVariables) {
  ::setenv("RESCUEPLAN_MAX_SESSIONS", "7", 1);
  ::setenv("RESCUEPLAN_LISTEN", "127.0.0.1:6000", 1);
  const char* argv[] = {"rescueplan-server", "--listen", "127.0.0.1:7000", "--log-level", "debug"};
  ServerConfig c;
  bool exit_now = true;
  int code = 1;
  Status st = ParseConfig(5, argv, &c, &exit_now, &code);
  ::unsetenv("RESCUEPLAN_MAX_SESSIONS");
  ::unsetenv("RESCUEPLAN_LISTEN");
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_FALSE(exit_now);
  EXPECT_EQ(c.listen, "127.0.0.1:7000");  // The flag wins over the environment.
  EXPECT_EQ(c.limits.max_sessions, 7);    // From the environment.
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.limits.max_hypotheses, 64);  // Default.
}

TEST(ConfigTest, BadValuesAreRejectedNamingTheFlag) {
  const char* argv[] = {"rescueplan-server", "--max-hypotheses", "65"};
  ServerConfig c;
  bool exit_now = false;
  int code = 0;
  Status st = ParseConfig(3, argv, &c, &exit_now, &code);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("--max-hypotheses"));
  ServerConfig d;
  d.log_level = "loud";
  EXPECT_THAT(ValidateConfig(d).message(), HasSubstr("--log-level"));
  ServerConfig e;
  e.limits.max_plan_ms = 10;
  EXPECT_THAT(ValidateConfig(e).message(), HasSubstr("--max-plan-ms"));
  // A cell index is a 32-bit int: --max-cells cannot promise more cells than it addresses.
  ServerConfig f;
  f.limits.max_cells = api::kMaxAddressableCells + 1;
  EXPECT_THAT(ValidateConfig(f).message(), HasSubstr("--max-cells"));
  EXPECT_THAT(ValidateConfig(f).message(), HasSubstr("32-bit"));
  f.limits.max_cells = api::kMaxAddressableCells;
  EXPECT_TRUE(ValidateConfig(f).ok());
}

TEST(WorkerPoolTest, RunsEveryAcceptedJobAndRefusesWhenFull) {
  std::atomic<int> ran{0};
  int accepted = 0;
  {
    WorkerPool pool(2, 4);
    for (int i = 0; i < 100; ++i)
      accepted += pool.TrySubmit([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        ran++;
      });
    pool.Stop();
    EXPECT_FALSE(pool.TrySubmit([] {}));
  }
  EXPECT_EQ(ran.load(), accepted);
  EXPECT_LT(accepted, 100);  // A queue of 4 cannot take 100 jobs submitted at once.
  EXPECT_GE(accepted, 4);
}

TEST(WorkerPoolTest, AJobThatThrowsDoesNotEndTheProcessOrItsWorker) {
  std::atomic<int> ran{0};
  {
    WorkerPool pool(1, 8);  // One worker: the job after the throwing ones runs on the same thread.
    ASSERT_TRUE(pool.TrySubmit([] { throw std::runtime_error("a bug in a job"); }));
    ASSERT_TRUE(pool.TrySubmit([] { throw 42; }));
    ASSERT_TRUE(pool.TrySubmit([&] { ran++; }));
    pool.Stop();
  }
  EXPECT_EQ(ran.load(), 1);
}

TEST(WorkerPoolTest, KnowsItsOwnWorkerThreads) {
  WorkerPool pool(1, 4), other(1, 4);
  EXPECT_FALSE(pool.OnWorkerThread());
  std::promise<std::pair<bool, bool>> seen;
  ASSERT_TRUE(pool.TrySubmit([&] {
    seen.set_value({pool.OnWorkerThread(), other.OnWorkerThread()});
  }));
  const std::pair<bool, bool> inside = seen.get_future().get();
  EXPECT_TRUE(inside.first);
  EXPECT_FALSE(inside.second) << "another pool's worker is not this pool's";
  pool.Stop();
  other.Stop();
}

}  // namespace
}  // namespace rescueplan::server
