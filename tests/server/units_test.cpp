// Unit tests of the server's parts without gRPC calls: the session store (with a driven clock),
// the configuration (flags and environment variables), the worker pool and the conversions.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "config.h"
#include "proto_convert.h"
#include "session_store.h"
#include "worker_pool.h"

namespace rescueplan::server {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const MapSet> SmallMaps(int hypotheses) {
  MapSetInput in;
  in.rows = in.cols = 4;
  for (int i = 0; i < hypotheses; ++i)
    in.hypotheses.push_back({"h" + std::to_string(i), 1.0 / hypotheses, Grid(4, 4)});
  Result<MapSet> m = MapSet::Create(in);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const MapSet>(std::move(m).value());
}

TEST(SessionStoreTest, IdleTtlExpiresAndAccessRenewsIt) {
  SessionStore::Clock::time_point now{};
  SessionStore store(SessionLimits{10, 1 << 20}, [&] { return now; });
  auto a = store.Create("a", {4, 4}, 10);
  ASSERT_TRUE(a.ok());
  now += std::chrono::seconds(9);
  EXPECT_TRUE(store.Get(a->id).ok());  // Renews: idle time starts again.
  now += std::chrono::seconds(9);
  EXPECT_TRUE(store.Get(a->id).ok());
  now += std::chrono::seconds(10);
  auto gone = store.Get(a->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(gone.status().message(), HasSubstr("expired"));
  EXPECT_EQ(store.session_count(), 0);
}

TEST(SessionStoreTest, SweepRemovesOnlyExpiredSessionsAndFreesMemory) {
  SessionStore::Clock::time_point now{};
  SessionStore store(SessionLimits{10, 1 << 20}, [&] { return now; });
  auto a = store.Create("a", {4, 4}, 5);
  auto b = store.Create("b", {4, 4}, 50);
  ASSERT_TRUE(store.Commit(a->id, 0, SmallMaps(2)).ok());
  ASSERT_TRUE(store.Commit(b->id, 0, SmallMaps(3)).ok());
  const std::int64_t bytes_b = std::int64_t(SmallMaps(3)->MemoryBytes());
  now += std::chrono::seconds(6);
  EXPECT_EQ(store.SweepExpired(), 1);
  EXPECT_EQ(store.session_count(), 1);
  EXPECT_EQ(store.memory_bytes(), bytes_b);
  EXPECT_TRUE(store.Get(b->id).ok());
}

TEST(SessionStoreTest, CommitChecksGenerationAndMemory) {
  SessionStore store(SessionLimits{10, std::int64_t(SmallMaps(2)->MemoryBytes())});
  auto a = store.Create("a", {4, 4}, 60);
  auto c1 = store.Commit(a->id, 0, SmallMaps(2));
  ASSERT_TRUE(c1.ok());
  EXPECT_EQ(c1->generation, 1u);
  EXPECT_EQ(store.Commit(a->id, 0, SmallMaps(2)).status().code(), StatusCode::kFailedPrecondition);
  // Three hypotheses need more bytes than the limit: refused, the old map set stays.
  auto big = store.Commit(a->id, 1, SmallMaps(3));
  EXPECT_EQ(big.status().code(), StatusCode::kResourceExhausted);
  auto still = store.Get(a->id);
  EXPECT_EQ(still->generation, 1u);
  EXPECT_EQ(still->maps->size(), 2);
  EXPECT_EQ(store.Commit("nope", 0, SmallMaps(1)).status().code(), StatusCode::kNotFound);
}

TEST(SessionStoreTest, SessionCountIsBounded) {
  SessionStore store(SessionLimits{2, 1 << 20});
  ASSERT_TRUE(store.Create("a", {4, 4}, 60).ok());
  ASSERT_TRUE(store.Create("b", {4, 4}, 60).ok());
  EXPECT_EQ(store.Create("c", {4, 4}, 60).status().code(), StatusCode::kResourceExhausted);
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
  EXPECT_EQ(c.max_sessions, 7);          // From the environment.
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.max_hypotheses, 64);  // Default.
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
  e.max_plan_ms = 10;
  EXPECT_THAT(ValidateConfig(e).message(), HasSubstr("--max-plan-ms"));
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

TEST(ConvertTest, PlanOptionsDefaultsAndRejections) {
  ConvertLimits limits;
  pb::PlanOptions o;
  Result<PlanOptions> d = ToPlanOptions(o, limits);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->gamma, 1.0);
  EXPECT_EQ(d->search.connectivity, Connectivity::kEight);
  EXPECT_EQ(d->search.heuristic, Heuristic::kMoveModel);
  EXPECT_EQ(d->repair, RepairRule::kLocal);
  EXPECT_FALSE(d->search.allow_corner_cutting);
  o.set_gamma(1.2);
  o.set_connectivity(pb::CONNECTIVITY_FOUR);
  o.set_heuristic(pb::HEURISTIC_EUCLIDEAN);
  o.set_repair(pb::REPAIR_RULE_REPLAN);
  o.set_allow_corner_cutting(true);
  Result<PlanOptions> s = ToPlanOptions(o, limits);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->gamma, 1.2);
  EXPECT_EQ(s->search.connectivity, Connectivity::kFour);
  EXPECT_EQ(s->search.heuristic, Heuristic::kEuclidean);
  EXPECT_EQ(s->repair, RepairRule::kReplan);
  EXPECT_TRUE(s->search.allow_corner_cutting);
  o.set_exact_state_budget(limits.max_exact_states + 1);
  EXPECT_THAT(ToPlanOptions(o, limits).status().message(), HasSubstr("exact_state_budget"));
}

TEST(ConvertTest, CellLayerEncodings) {
  SessionGeometry g{2, 3};
  pb::CellLayer rows;
  rows.add_rows(".#.");
  rows.add_rows("@..");
  Result<Grid> a = ToGrid(rows, g, "fixed");
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->Blocked(0, 1));
  EXPECT_TRUE(a->Blocked(1, 0));
  EXPECT_FALSE(a->Blocked(1, 1));
  pb::CellLayer both = rows;
  both.set_cells(std::string(6, '\0'));
  EXPECT_THAT(ToGrid(both, g, "fixed").status().message(), HasSubstr("not several"));
  pb::CellLayer sparse;
  auto* c = sparse.add_blocked_cells();
  c->set_row(2);
  EXPECT_THAT(ToGrid(sparse, g, "fixed").status().message(), HasSubstr("outside"));
  EXPECT_TRUE(ToGrid(pb::CellLayer(), g, "fixed").ok());  // Empty: all free.
}

}  // namespace
}  // namespace rescueplan::server
