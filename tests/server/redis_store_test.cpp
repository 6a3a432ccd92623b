// What only the Redis store has, beyond the contract: two stores on one Redis are two replicas
// of one service (a commit through one is seen by the other, concurrent appends through both are
// never lost), Redis' own expiry drops an untouched session (a real 1 s TTL: the one wait here,
// bounded), and a Redis outage is kUnavailable with nothing changed, then full service again.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "store_backends.h"

namespace rescueplan::server::testing {
namespace {

// The tenant of every call but the isolation test's (the anonymous one of a server without
// tokens).
const std::string kT;

using ::testing::HasSubstr;

SessionStore::BuildFn AddOne() {
  return [](const SessionSnapshot& cur) -> Result<api::SessionChange> {
    return api::SessionChange::ReplaceMaps(SmallMaps(cur.maps ? cur.maps->size() + 1 : 1));
  };
}

TEST(RedisStoreTest, AReplicaSeesTheOthersCommitAndRereadsOnlyWhenTheGenerationMoved) {
  RedisBackend backend;
  TestClock clock;
  const api::Limits limits = StoreLimits(10, 1 << 20);
  RedisSessionStore a(backend.Options(&clock), limits);
  RedisSessionStore b(backend.Options(&clock), limits);
  auto s = a.Create(kT, "shared", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_TRUE(b.Update(kT, s->id, AddOne()).ok());
  auto seen = a.Get(kT, s->id);
  ASSERT_TRUE(seen.ok());
  EXPECT_EQ(seen->generation, 1u);
  EXPECT_EQ(seen->maps->size(), 1);
  auto again = a.Get(kT, s->id);
  EXPECT_EQ(again->maps.get(), seen->maps.get());  // Same generation: the cached copy.
  ASSERT_TRUE(b.Update(kT, s->id, AddOne()).ok());
  auto moved = a.Get(kT, s->id);
  EXPECT_EQ(moved->generation, 2u);
  EXPECT_EQ(moved->maps->size(), 2);
  EXPECT_EQ(a.cache().size(), 1);
  ASSERT_TRUE(b.Delete(kT, s->id).ok());
  EXPECT_EQ(a.Get(kT, s->id).status().code(), StatusCode::kNotFound);
}

TEST(RedisStoreTest, ConcurrentAppendsThroughTwoReplicasAreNeverLost) {
  RedisBackend backend;
  TestClock clock;
  const api::Limits limits = StoreLimits(10, 1 << 20);
  RedisSessionStore a(backend.Options(&clock), limits);
  RedisSessionStore b(backend.Options(&clock), limits);
  auto s = a.Create(kT, "contended", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok());
  constexpr int kThreads = 4, kEach = 10;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    RedisSessionStore* store = t % 2 == 0 ? &a : &b;  // Two writers per replica.
    threads.emplace_back([&, store] {
      for (int i = 0; i < kEach; ++i)
        if (!store->Update(kT, s->id, AddOne()).ok()) ++failures;
    });
  }
  for (auto& t : threads) t.join();
  // Each replica lets one of its writers at a time through; across replicas the generation check
  // in Redis makes the loser rebuild. A writer may give up after kUpdateAttempts lost races: then
  // it says so, and nothing it did is stored.
  auto end = b.Get(kT, s->id);
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->generation, std::uint64_t(kThreads * kEach - failures.load()));
  EXPECT_EQ(end->maps->size(), kThreads * kEach - failures.load());
  EXPECT_LE(failures.load(), 2);
}

TEST(RedisStoreTest, RedisExpiresAnUntouchedSessionByItself) {
  RedisBackend backend;
  TestClock frozen;  // Never advanced: the store's own expiry check never fires, only Redis'.
  frozen.unix_ms = WallClockUnixMs();
  const api::Limits limits = StoreLimits(10, 1 << 20);
  RedisSessionStore store(backend.Options(&frozen), limits);
  auto s = store.Create(kT, "brief", SmallGeometry(), 1);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(store.Update(kT, s->id, AddOne()).ok());
  EXPECT_GT(store.memory_bytes(), 0);
  Result<SessionSnapshot> gone = Status::Ok();
  for (int i = 0; i < 40; ++i) {  // Up to 2 s for a 1 s TTL.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::string next;
    auto page = store.List(kT, "", 10, &next);  // Does not touch.
    ASSERT_TRUE(page.ok());
    if (page->empty()) break;
  }
  gone = store.Get(kT, s->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);  // "unknown": the List pruned it.
  EXPECT_EQ(store.session_count(), 0);
  EXPECT_EQ(store.memory_bytes(), 0);  // The total forgot the expired map set.
}

TEST(RedisStoreTest, AnOutageIsUnavailableWithNothingChangedThenServiceResumes) {
  rescueplan::testing::RedisProcess redis;
  std::string error;
  ASSERT_TRUE(redis.Start(&error)) << error;
  RedisSessionStore::Options options;
  options.port = redis.port();
  options.connect_timeout_ms = 500;
  RedisSessionStore store(options, StoreLimits(10, 1 << 20));
  auto s = store.Create(kT, "before", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(store.Ping().ok());
  redis.Stop();
  EXPECT_EQ(store.Ping().code(), StatusCode::kUnavailable);
  auto create = store.Create(kT, "during", SmallGeometry(), 60);
  EXPECT_EQ(create.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(create.status().message(), HasSubstr("unreachable"));
  EXPECT_THAT(create.status().message(),
              HasSubstr("redis://127.0.0.1:" + std::to_string(redis.port())));
  EXPECT_EQ(store.Get(kT, s->id).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.Update(kT, s->id, AddOne()).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.Delete(kT, s->id).code(), StatusCode::kUnavailable);
  std::string next;
  EXPECT_EQ(store.List(kT, "", 10, &next).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.SweepExpired(), 0);
  EXPECT_EQ(store.session_count(), -1);
  ASSERT_TRUE(redis.Restart(&error)) << error;  // Empty: no persistence in tests.
  EXPECT_TRUE(store.Ping().ok());
  EXPECT_EQ(store.Get(kT, s->id).status().code(), StatusCode::kNotFound);
  auto after = store.Create(kT, "after", SmallGeometry(), 60);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_TRUE(store.Update(kT, after->id, AddOne()).ok());
}

TEST(RedisStoreTest, TheSessionLimitHoldsAcrossReplicas) {
  RedisBackend backend;
  TestClock clock;
  const api::Limits limits = StoreLimits(3, 1 << 20);
  RedisSessionStore a(backend.Options(&clock), limits);
  RedisSessionStore b(backend.Options(&clock), limits);
  ASSERT_TRUE(a.Create(kT, "1", SmallGeometry(), 60).ok());
  ASSERT_TRUE(b.Create(kT, "2", SmallGeometry(), 60).ok());
  ASSERT_TRUE(a.Create(kT, "3", SmallGeometry(), 60).ok());
  EXPECT_EQ(b.Create(kT, "4", SmallGeometry(), 60).status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(b.session_count(), 3);
}

}  // namespace
}  // namespace rescueplan::server::testing
