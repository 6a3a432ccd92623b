// The session-store contract: one typed test suite that every backend (memory, SQLite, Redis)
// passes. Time is driven by a test clock (no sleeps); Redis runs on a private redis-server on a
// free loopback port (store_backends.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "store_backends.h"

namespace rescueplan::server::testing {
namespace {

// The tenant of every call but the isolation test's (the anonymous one of a server without
// tokens).
const std::string kT;

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

SessionStore::BuildFn Store(std::shared_ptr<const MapSet> maps) {
  return [maps](const SessionSnapshot&) -> Result<api::SessionChange> {
    return api::SessionChange::ReplaceMaps(maps);
  };
}

template <class Backend>
class StoreContractTest : public ::testing::Test {
 protected:
  // Each store charges a budget of its own limit that outlives it, as the server's does (map sets
  // a test still holds keep their charge after the store is gone).
  std::unique_ptr<SessionStore> Make(int sessions = 10, std::int64_t bytes = 1 << 20,
                                     TenantQuota quota = {}) {
    limits_ = StoreLimits(sessions, bytes);
    budgets_.push_back(std::make_unique<MemoryBudget>(bytes));
    return backend_.Make(limits_, &clock_, budgets_.back().get(), quota);
  }
  // The same backing state through a new store (SQLite: the old one must be closed first).
  std::unique_ptr<SessionStore> Reopen(std::unique_ptr<SessionStore>* old) {
    old->reset();
    return backend_.Make(limits_, &clock_, budgets_.back().get());
  }

  std::vector<std::unique_ptr<MemoryBudget>> budgets_;  // First: destroyed last.
  Backend backend_;
  TestClock clock_;
  api::Limits limits_;
};

using Backends = ::testing::Types<MemoryBackend, SqliteBackend, RedisBackend>;
class BackendNames {
 public:
  template <typename T>
  static std::string GetName(int) {
    if (std::is_same_v<T, MemoryBackend>) return "Memory";
    if (std::is_same_v<T, SqliteBackend>) return "Sqlite";
    return "Redis";
  }
};
TYPED_TEST_SUITE(StoreContractTest, Backends, BackendNames);

TYPED_TEST(StoreContractTest, CreateGivesAFreshRandomIdAndKeepsTheGeometry) {
  auto store = this->Make();
  ASSERT_NE(store, nullptr);
  auto a = store->Create(kT, "alpha", SmallGeometry(), 30);
  auto b = store->Create(kT, "beta", SmallGeometry(), 30);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_THAT(a->id, MatchesRegex("[0-9a-f]{32}"));
  EXPECT_NE(a->id, b->id);
  EXPECT_EQ(a->generation, 0u);
  EXPECT_EQ(a->maps, nullptr);
  auto got = store->Get(kT, a->id);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->label, "alpha");
  EXPECT_EQ(got->geometry.rows, 4);
  EXPECT_EQ(got->geometry.cols, 5);
  EXPECT_EQ(got->geometry.resolution, 0.5);
  EXPECT_EQ(got->geometry.origin_x, 1.5);
  EXPECT_EQ(got->geometry.origin_y, -2.0);
  EXPECT_EQ(got->ttl_s, 30);
  EXPECT_EQ(got->created_unix_ms, a->created_unix_ms);
  EXPECT_EQ(got->maps, nullptr);
  EXPECT_EQ(got->counts, nullptr);
  EXPECT_EQ(store->session_count(), 2);
  EXPECT_EQ(store->Get(kT, "0123456789abcdef0123456789abcdef").status().code(),
            StatusCode::kNotFound);
  EXPECT_TRUE(store->Ping().ok());
}

TYPED_TEST(StoreContractTest, UpdateCommitsAMapSetAndMovesTheGenerationByOne) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 60);
  ASSERT_TRUE(a.ok());
  auto c1 = store->Update(kT, a->id, Store(SmallMaps(2)));
  ASSERT_TRUE(c1.ok()) << c1.status().ToString();
  EXPECT_EQ(c1->generation, 1u);
  ASSERT_NE(c1->counts, nullptr);
  EXPECT_EQ(c1->counts->fixed_cells, 1);   // (3, 4) in both.
  EXPECT_EQ(c1->counts->random_cells, 2);  // (0, 0) and (1, 1).
  EXPECT_EQ(c1->counts->blocked_cells, (std::vector<std::int64_t>{2, 2}));
  auto got = store->Get(kT, a->id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->generation, 1u);
  ASSERT_NE(got->maps, nullptr);
  ExpectSameMaps(*got->maps, *SmallMaps(2));
  EXPECT_EQ(got->counts->blocked_cells, c1->counts->blocked_cells);
  // The next writer sees generation 1 and its map set; its error changes nothing.
  std::uint64_t seen = 99;
  int seen_maps = 0;
  auto failed =
      store->Update(kT, a->id, [&](const SessionSnapshot& cur) -> Result<api::SessionChange> {
        seen = cur.generation;
        seen_maps = cur.maps ? cur.maps->size() : 0;
        return Status::InvalidArgument("the build failed");
      });
  EXPECT_EQ(seen, 1u);
  EXPECT_EQ(seen_maps, 2);
  EXPECT_EQ(failed.status().code(), StatusCode::kInvalidArgument);
  auto c2 = store->Update(kT, a->id, Store(SmallMaps(3, 1)));
  ASSERT_TRUE(c2.ok());
  EXPECT_EQ(c2->generation, 2u);
  ExpectSameMaps(*store->Get(kT, a->id)->maps, *SmallMaps(3, 1));
  EXPECT_EQ(
      store->Update(kT, "ffffffffffffffffffffffffffffffff", Store(SmallMaps(1))).status().code(),
      StatusCode::kNotFound);
}

TYPED_TEST(StoreContractTest, MemoryLimitRefusesAMapSetAndKeepsTheOldOne) {
  auto store = this->Make(10, std::int64_t(SmallMaps(2)->MemoryBytes()));
  auto a = store->Create(kT, "a", SmallGeometry(), 60);
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(2))).ok());
  EXPECT_EQ(store->memory_bytes(), std::int64_t(SmallMaps(2)->MemoryBytes()));
  auto big = store->Update(kT, a->id, Store(SmallMaps(3)));
  EXPECT_EQ(big.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(big.status().message(), HasSubstr("--max-memory-bytes"));
  {
    auto still = store->Get(kT, a->id);
    EXPECT_EQ(still->generation, 1u);
    EXPECT_EQ(still->maps->size(), 2);
  }  // A snapshot keeps its map set counted: let go of it.
  // A second session cannot take what the first holds.
  auto b = store->Create(kT, "b", SmallGeometry(), 60);
  EXPECT_EQ(store->Update(kT, b->id, Store(SmallMaps(1))).status().code(),
            StatusCode::kResourceExhausted);
  // Once the first is deleted, its bytes are free again.
  ASSERT_TRUE(store->Delete(kT, a->id).ok());
  EXPECT_EQ(store->memory_bytes(), 0);
  EXPECT_TRUE(store->Update(kT, b->id, Store(SmallMaps(2))).ok());
}

TYPED_TEST(StoreContractTest, SessionCountIsBoundedAndExpiredSessionsMakeRoom) {
  auto store = this->Make(2);
  auto a = store->Create(kT, "a", SmallGeometry(), 5);
  ASSERT_TRUE(store->Create(kT, "b", SmallGeometry(), 60).ok());
  auto c = store->Create(kT, "c", SmallGeometry(), 60);
  EXPECT_EQ(c.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(c.status().message(), HasSubstr("--max-sessions"));
  this->clock_.Advance(std::chrono::seconds(6));  // "a" expired: its place is free.
  EXPECT_TRUE(store->Create(kT, "c", SmallGeometry(), 60).ok());
  EXPECT_EQ(store->Get(kT, a->id).status().code(), StatusCode::kNotFound);
}

TYPED_TEST(StoreContractTest, ATenantsSessionQuotaLeavesRoomForTheOthers) {
  auto store = this->Make(10, 1 << 20, TenantQuota{3, 0});
  ASSERT_NE(store, nullptr);
  auto brief = store->Create("alpha", "a1", SmallGeometry(), 5);
  ASSERT_TRUE(brief.ok()) << brief.status().ToString();
  auto kept = store->Create("alpha", "a2", SmallGeometry(), 60);
  ASSERT_TRUE(kept.ok());
  ASSERT_TRUE(store->Create("alpha", "a3", SmallGeometry(), 60).ok());
  auto over = store->Create("alpha", "a4", SmallGeometry(), 60);
  EXPECT_EQ(over.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(over.status().message(), HasSubstr("--max-sessions-per-tenant"));
  EXPECT_THAT(over.status().message(), HasSubstr("'alpha' has 3 sessions"));
  EXPECT_EQ(store->session_count(), 3);  // The refusal stored nothing.
  // Another tenant is not held back by alpha's sessions, and has a quota of its own.
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(store->Create("bravo", "b", SmallGeometry(), 60).ok()) << "bravo " << i;
  EXPECT_EQ(store->Create("bravo", "b4", SmallGeometry(), 60).status().code(),
            StatusCode::kResourceExhausted);
  // A deleted or expired session of alpha's frees its place in alpha's quota.
  ASSERT_TRUE(store->Delete("alpha", kept->id).ok());
  ASSERT_TRUE(store->Create("alpha", "a4", SmallGeometry(), 60).ok());
  EXPECT_EQ(store->Create("alpha", "a5", SmallGeometry(), 60).status().code(),
            StatusCode::kResourceExhausted);
  this->clock_.Advance(std::chrono::seconds(6));
  EXPECT_TRUE(store->Create("alpha", "a5", SmallGeometry(), 60).ok());
  EXPECT_EQ(store->Get("alpha", brief->id).status().code(), StatusCode::kNotFound);
}

TYPED_TEST(StoreContractTest, ATenantsMemoryQuotaRefusesAMapSetAndKeepsTheOldOne) {
  const std::int64_t one = std::int64_t(SmallMaps(1)->MemoryBytes());
  const std::int64_t two = std::int64_t(SmallMaps(2)->MemoryBytes());
  ASSERT_GT(two, one);
  auto store = this->Make(10, 1 << 20, TenantQuota{0, one + two});
  ASSERT_NE(store, nullptr);
  auto a = store->Create("alpha", "a", SmallGeometry(), 60);
  auto b = store->Create("alpha", "b", SmallGeometry(), 60);
  auto c = store->Create("bravo", "c", SmallGeometry(), 60);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_TRUE(store->Update("alpha", a->id, Store(SmallMaps(2))).ok());
  ASSERT_TRUE(store->Update("alpha", b->id, Store(SmallMaps(1))).ok());
  // alpha holds one + two bytes, its whole quota: b cannot grow...
  auto grow = store->Update("alpha", b->id, Store(SmallMaps(2)));
  EXPECT_EQ(grow.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(grow.status().message(), HasSubstr("--max-memory-bytes-per-tenant"));
  EXPECT_THAT(grow.status().message(), HasSubstr("'alpha'"));
  {
    auto still = store->Get("alpha", b->id);  // ... and keeps what it had.
    ASSERT_TRUE(still.ok());
    EXPECT_EQ(still->generation, 1u);
    EXPECT_EQ(still->maps->size(), 1);
  }
  // bravo's sessions count against bravo's quota only.
  EXPECT_TRUE(store->Update("bravo", c->id, Store(SmallMaps(2))).ok());
  // A smaller map set fits; a delete frees its bytes for the tenant's other sessions.
  EXPECT_TRUE(store->Update("alpha", a->id, Store(SmallMaps(1))).ok());
  EXPECT_TRUE(store->Update("alpha", b->id, Store(SmallMaps(2))).ok());
  EXPECT_EQ(store->Update("alpha", a->id, Store(SmallMaps(2))).status().code(),
            StatusCode::kResourceExhausted);
  ASSERT_TRUE(store->Delete("alpha", b->id).ok());
  EXPECT_TRUE(store->Update("alpha", a->id, Store(SmallMaps(2))).ok());
}

TYPED_TEST(StoreContractTest, IdleTtlExpiresAndEveryAccessRenewsIt) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 10);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(1))).ok());
  this->clock_.Advance(std::chrono::seconds(9));
  auto renewed = store->Get(kT, a->id);  // Renews: idle time starts again.
  ASSERT_TRUE(renewed.ok()) << renewed.status().ToString();
  if (TypeParam::kDurable) {
    EXPECT_EQ(renewed->expires_unix_ms, this->clock_.unix_ms + 10'000);
  }
  this->clock_.Advance(std::chrono::seconds(9));
  EXPECT_TRUE(store->Get(kT, a->id).ok());
  this->clock_.Advance(std::chrono::seconds(10));
  auto gone = store->Get(kT, a->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(gone.status().message(), HasSubstr("expired"));
  EXPECT_EQ(store->Update(kT, a->id, Store(SmallMaps(1))).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->session_count(), 0);
  EXPECT_EQ(store->memory_bytes(), 0);
}

TYPED_TEST(StoreContractTest, SweepRemovesOnlyExpiredSessionsAndFreesTheirMemory) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 5);
  auto b = store->Create(kT, "b", SmallGeometry(), 50);
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(2))).ok());
  ASSERT_TRUE(store->Update(kT, b->id, Store(SmallMaps(3))).ok());
  this->clock_.Advance(std::chrono::seconds(6));
  EXPECT_EQ(store->SweepExpired(), 1);
  EXPECT_EQ(store->session_count(), 1);
  EXPECT_EQ(store->memory_bytes(), std::int64_t(SmallMaps(3)->MemoryBytes()));
  EXPECT_TRUE(store->Get(kT, b->id).ok());
  EXPECT_EQ(store->SweepExpired(), 0);
}

TYPED_TEST(StoreContractTest, ListPagesThroughLiveSessionsInIdOrder) {
  auto store = this->Make(20);
  std::set<std::string> ids;
  for (int i = 0; i < 7; ++i) {
    auto s = store->Create(kT, "s" + std::to_string(i), SmallGeometry(), i == 6 ? 5 : 60);
    ASSERT_TRUE(s.ok());
    ids.insert(s->id);
    if (i == 0) {
      ASSERT_TRUE(store->Update(kT, s->id, Store(SmallMaps(2))).ok());
    }
  }
  std::string short_lived;
  for (const std::string& id : ids)
    if (store->Get(kT, id)->label == "s6") short_lived = id;
  this->clock_.Advance(std::chrono::seconds(6));  // s6 expired: never listed.
  ids.erase(short_lived);
  std::vector<std::string> seen;
  std::string token;
  int pages = 0;
  do {
    std::string next;
    auto page = store->List(kT, token, 4, &next);
    ASSERT_TRUE(page.ok()) << page.status().ToString();
    ASSERT_LE(int(page->size()), 4);
    for (const SessionSnapshot& s : *page) {
      seen.push_back(s.id);
      if (s.label == "s0") {
        ASSERT_NE(s.maps, nullptr);
        EXPECT_EQ(s.maps->size(), 2);
      }
    }
    token = next;
  } while (!token.empty() && ++pages < 10);
  EXPECT_EQ(seen, std::vector<std::string>(ids.begin(), ids.end()));  // Sorted, each once.
  std::string next = "x";
  auto after_last = store->List(kT, *ids.rbegin(), 4, &next);
  ASSERT_TRUE(after_last.ok());
  EXPECT_TRUE(after_last->empty());
  EXPECT_TRUE(next.empty());
}

TYPED_TEST(StoreContractTest, DeleteRemovesOnceAndAnUpdateRacingItFindsNothing) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 60);
  ASSERT_TRUE(store->Delete(kT, a->id).ok());
  EXPECT_EQ(store->Delete(kT, a->id).code(), StatusCode::kNotFound);
  EXPECT_EQ(store->Get(kT, a->id).status().code(), StatusCode::kNotFound);
  auto b = store->Create(kT, "b", SmallGeometry(), 60);
  auto done = store->Update(kT, b->id, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
    EXPECT_TRUE(store->Delete(kT, b->id).ok());
    return api::SessionChange::ReplaceMaps(SmallMaps(1));
  });
  EXPECT_EQ(done.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(done.status().message(), HasSubstr("deleted or expired during the call"));
  EXPECT_EQ(store->session_count(), 0);
  EXPECT_EQ(store->memory_bytes(), 0);
}

TYPED_TEST(StoreContractTest, AnotherTenantsSessionReadsAsUnknownAndIsNeverListed) {
  auto store = this->Make();
  auto mine = store->Create("alpha", "mine", SmallGeometry(), 5);
  auto theirs = store->Create("beta", "theirs", SmallGeometry(), 60);
  ASSERT_TRUE(mine.ok() && theirs.ok());
  EXPECT_EQ(mine->tenant, "alpha");
  ASSERT_TRUE(store->Update("alpha", mine->id, Store(SmallMaps(1))).ok());
  auto got = store->Get("alpha", mine->id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->tenant, "alpha");
  const std::string unknown = "unknown session";
  for (const std::string& other : {std::string("beta"), kT}) {
    SCOPED_TRACE("tenant '" + other + "'");
    auto seen = store->Get(other, mine->id);
    EXPECT_EQ(seen.status().code(), StatusCode::kNotFound);
    EXPECT_THAT(seen.status().message(), HasSubstr(unknown));
    EXPECT_EQ(store->Update(other, mine->id, Store(SmallMaps(2))).status().code(),
              StatusCode::kNotFound);
    EXPECT_EQ(store->Delete(other, mine->id).code(), StatusCode::kNotFound);
  }
  std::string next;
  auto listed = store->List("beta", "", 10, &next);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].id, theirs->id);
  // Expiry is not revealed to another tenant either.
  this->clock_.Advance(std::chrono::seconds(6));
  EXPECT_THAT(store->Get("beta", mine->id).status().message(), HasSubstr(unknown));
  EXPECT_THAT(store->Get("alpha", mine->id).status().message(), HasSubstr("expired"));
  auto own = store->List("alpha", "", 10, &next);
  ASSERT_TRUE(own.ok());
  EXPECT_TRUE(own->empty());
}

TYPED_TEST(StoreContractTest, ConcurrentAppendsAreNeverLost) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 60);
  ASSERT_TRUE(a.ok());
  constexpr int kThreads = 4, kEach = 12;  // 48 hypotheses, under the limit of 64.
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < kEach; ++i) {
        auto r =
            store->Update(kT, a->id, [](const SessionSnapshot& cur) -> Result<api::SessionChange> {
              return api::SessionChange::ReplaceMaps(
                  SmallMaps(cur.maps ? cur.maps->size() + 1 : 1));
            });
        if (!r.ok()) ++failures;
        if (!store->Get(kT, a->id).ok()) ++failures;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  auto end = store->Get(kT, a->id);
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->generation, std::uint64_t(kThreads * kEach));
  EXPECT_EQ(end->maps->size(), kThreads * kEach);
}

TYPED_TEST(StoreContractTest, ADurableStoreReopensWithEverySessionIntact) {
  if (!TypeParam::kDurable) GTEST_SKIP() << "the memory store keeps nothing across restarts";
  auto store = this->Make();
  auto a = store->Create(kT, "kept", SmallGeometry(), 60);
  auto empty = store->Create(kT, "empty", SmallGeometry(), 60);
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(2))).ok());
  auto before = store->Update(kT, a->id, Store(SmallMaps(3, 2)));
  ASSERT_TRUE(before.ok());
  this->clock_.Advance(std::chrono::seconds(20));  // Down for 20 s: the TTL runs on.
  store = this->Reopen(&store);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->session_count(), 2);
  EXPECT_EQ(store->memory_bytes(), std::int64_t(before->maps->MemoryBytes()));
  std::string next;
  auto listed = store->List(kT, "", 10, &next);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 2u);
  for (const SessionSnapshot& s : *listed) {
    if (s.id == a->id) {
      EXPECT_EQ(s.expires_unix_ms, before->expires_unix_ms);  // Not touched.
    }
    if (s.id == empty->id) {
      EXPECT_EQ(s.maps, nullptr);
    }
  }
  auto after = store->Get(kT, a->id);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(after->label, "kept");
  EXPECT_EQ(after->generation, 2u);
  EXPECT_EQ(after->created_unix_ms, before->created_unix_ms);
  ExpectSameMaps(*after->maps, *before->maps);
  EXPECT_EQ(after->counts->blocked_cells, before->counts->blocked_cells);
  // 60 s TTL, 20 s of it spent while down: it expires 40 s after the restart.
  this->clock_.Advance(std::chrono::seconds(41));
  EXPECT_EQ(store->Get(kT, empty->id).status().code(), StatusCode::kNotFound);
}

// A mission belief (Observe, ResetBelief) is a change of its own: it keeps the map set and its
// generation, moves the belief generation, and a durable store brings it back after a restart
// with the same overlay, posterior and mismatch factor. A new map set drops it.
TYPED_TEST(StoreContractTest, BeliefChangesKeepTheMapSetAndSurviveAReopen) {
  auto store = this->Make();
  auto a = store->Create(kT, "mission", SmallGeometry(), 60, 0.25);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->mismatch_factor, 0.25);
  auto filled = store->Update(kT, a->id, Store(SmallMaps(2)));
  ASSERT_TRUE(filled.ok());
  Result<Belief> belief = Belief::Create(filled->maps, 0.25);
  ASSERT_TRUE(belief.ok());
  Observation seen;
  seen.free_cells = {{0, 0}, {2, 2}};
  seen.blocked_cells = {{1, 1}};
  ASSERT_TRUE(belief->Observe(seen).ok());
  auto state = std::make_shared<api::BeliefState>();
  state->belief = *belief;
  state->map_generation = filled->generation;
  state->known_blocked = 1;
  auto observed =
      store->Update(kT, a->id, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
        api::SessionChange change;
        change.change_belief = true;
        change.belief = state;
        change.mismatch_factor = 0.25;
        return change;
      });
  ASSERT_TRUE(observed.ok()) << observed.status().ToString();
  EXPECT_EQ(observed->generation, filled->generation);  // The map set did not change.
  EXPECT_EQ(observed->belief_generation, filled->belief_generation + 1);
  ASSERT_NE(observed->belief, nullptr);
  if (TypeParam::kDurable) store = this->Reopen(&store);
  ASSERT_NE(store, nullptr);
  auto back = store->Get(kT, a->id);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->generation, observed->generation);
  EXPECT_EQ(back->belief_generation, observed->belief_generation);
  EXPECT_EQ(back->mismatch_factor, 0.25);
  ExpectSameMaps(*back->maps, *SmallMaps(2));
  ASSERT_NE(back->belief, nullptr);
  EXPECT_EQ(back->belief->belief.overlay(), belief->overlay());
  EXPECT_EQ(back->belief->belief.PosteriorWeights(), belief->PosteriorWeights());
  EXPECT_EQ(back->belief->known_blocked, 1);
  EXPECT_EQ(back->belief->map_generation, back->generation);
  // ResetBelief: no belief, one more belief generation; still so after a reopen.
  auto reset =
      store->Update(kT, a->id, [&](const SessionSnapshot& cur) -> Result<api::SessionChange> {
        api::SessionChange change;
        change.change_belief = true;
        change.mismatch_factor = cur.mismatch_factor;
        return change;
      });
  ASSERT_TRUE(reset.ok());
  EXPECT_EQ(reset->belief, nullptr);
  if (TypeParam::kDurable) store = this->Reopen(&store);
  auto cleared = store->Get(kT, a->id);
  ASSERT_TRUE(cleared.ok());
  EXPECT_EQ(cleared->belief, nullptr);
  EXPECT_EQ(cleared->belief_generation, observed->belief_generation + 1);
  // A belief again, then a new map set: the belief goes with the old map set.
  ASSERT_TRUE(store
                  ->Update(kT, a->id,
                           [&](const SessionSnapshot&) -> Result<api::SessionChange> {
                             api::SessionChange change;
                             change.change_belief = true;
                             change.belief = state;
                             change.mismatch_factor = 0.25;
                             return change;
                           })
                  .ok());
  auto replaced = store->Update(kT, a->id, Store(SmallMaps(3)));
  ASSERT_TRUE(replaced.ok());
  EXPECT_EQ(replaced->belief, nullptr);
  EXPECT_EQ(replaced->generation, filled->generation + 1);
  if (TypeParam::kDurable) store = this->Reopen(&store);
  EXPECT_EQ(store->Get(kT, a->id)->belief, nullptr);
}

TYPED_TEST(StoreContractTest, PlanSnapshotsShareOneDecodedMapSetPerGeneration) {
  auto store = this->Make();
  auto a = store->Create(kT, "a", SmallGeometry(), 60);
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(2))).ok());
  if (TypeParam::kDurable) store = this->Reopen(&store);  // Start from a cold cache.
  auto first = store->Get(kT, a->id);
  auto second = store->Get(kT, a->id);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(first->maps.get(), second->maps.get());  // Decoded once, not per call.
  ASSERT_TRUE(store->Update(kT, a->id, Store(SmallMaps(3))).ok());
  auto third = store->Get(kT, a->id);
  EXPECT_NE(third->maps.get(), first->maps.get());
  EXPECT_EQ(third->maps->size(), 3);
  EXPECT_EQ(first->maps->size(), 2);  // An old snapshot is never disturbed.
}

}  // namespace
}  // namespace rescueplan::server::testing
