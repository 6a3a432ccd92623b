// The fast-replanning cache: its fields equal fields computed from scratch
// after any sequence of belief changes (resets included), it is bounded by entries and by the
// memory budget (least recently used first out), and through the service a cached and an
// uncached server answer a seeded random sequence of Observe / Plan / ResetBelief calls
// identically.
#include <gmock/gmock.h>
#include <google/protobuf/util/message_differencer.h>

#include <random>

#include "mission_fixture.h"
#include "rescueplan/server/rpc/replan_cache.h"

namespace rescueplan::server::testing {
namespace {

// Random hypotheses of `rows` x `cols`: a border-free field with ~`density` blocked cells each.
std::vector<TestHypothesis> RandomHypotheses(std::mt19937& rng, int rows, int cols, int n,
                                             double density) {
  std::bernoulli_distribution blocked(density);
  std::vector<TestHypothesis> out;
  for (int i = 0; i < n; ++i) {
    TestHypothesis h{"h" + std::to_string(i), 1.0 / n, {}};
    for (int r = 0; r < rows; ++r) {
      std::string row(std::size_t(cols), '.');
      for (int c = 0; c < cols; ++c)
        if (blocked(rng)) row[std::size_t(c)] = '#';
      h.rows.push_back(row);
    }
    out.push_back(std::move(h));
  }
  return out;
}

std::shared_ptr<const MapSet> ToMapSet(const std::vector<TestHypothesis>& hyps) {
  MapSetInput in;
  in.rows = int(hyps[0].rows.size());
  in.cols = int(hyps[0].rows[0].size());
  in.normalise_weights = true;
  for (const TestHypothesis& h : hyps) {
    Grid g(in.rows, in.cols);
    for (int r = 0; r < in.rows; ++r)
      for (int c = 0; c < in.cols; ++c) g.SetBlocked(r, c, h.rows[r][c] == '#');
    in.hypotheses.push_back({h.name, h.weight, std::move(g)});
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const MapSet>(std::move(m).value());
}

void ExpectSameFields(const BeliefFields& a, const BeliefFields& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.grid(i).data(), b.grid(i).data()) << "grid of hypothesis " << i;
    EXPECT_EQ(a.field(i).distances(), b.field(i).distances()) << "field of hypothesis " << i;
  }
}

TEST(ReplanCacheTest, FollowsAnyBeliefBitForBit) {
  std::mt19937 rng(11);
  auto maps = ToMapSet(RandomHypotheses(rng, 16, 16, 3, 0.2));
  MemoryBudget budget(std::int64_t(1) << 30);
  ReplanCache cache(&budget, 4);
  Result<Belief> belief = Belief::Create(maps);
  ASSERT_TRUE(belief.ok());
  const Cell goal{15, 15};
  SearchOptions options;
  std::uniform_int_distribution<int> cell(0, 15), value(0, 1);
  std::uint64_t generation = 1;
  bool first = true;
  for (int step = 0; step < 40; ++step) {
    if (step % 13 == 12) {
      belief->Reset();  // Cells go back to unknown: the fields restore each hypothesis' own.
    } else {
      Observation o;
      for (int k = 0; k < 6; ++k)
        (value(rng) ? o.blocked_cells : o.free_cells).push_back({cell(rng), cell(rng)});
      o.free_cells.push_back(goal);
      if (!belief->Observe(o).ok()) continue;  // A random contradiction: skip it.
    }
    ++generation;
    Result<ReplanCache::Lease> lease =
        cache.Acquire("s", 1, generation, *belief, goal, options, NeverStop());
    ASSERT_TRUE(lease.ok()) << lease.status().ToString();
    ASSERT_NE(lease->fields(), nullptr);
    EXPECT_EQ(lease->cached(), !first);
    first = false;
    Result<BeliefFields> fresh = BeliefFields::Create(*belief, goal, options);
    ASSERT_TRUE(fresh.ok());
    ExpectSameFields(*lease->fields(), *fresh);
  }
  const ReplanCache::Stats stats = cache.stats();
  EXPECT_EQ(stats.misses, 1u);
  EXPECT_GT(stats.repairs, 20u);
  EXPECT_EQ(budget.used(), ReplanCache::EntryBytes(*maps));
  cache.DropSession("s");
  EXPECT_EQ(cache.entries(), 0);
  EXPECT_EQ(budget.used(), 0);
}

TEST(ReplanCacheTest, BoundedByEntriesAndByTheMemoryBudgetLeastRecentlyUsedFirst) {
  std::mt19937 rng(5);
  auto maps = ToMapSet(RandomHypotheses(rng, 8, 8, 2, 0.1));
  Result<Belief> belief = Belief::Create(maps);
  ASSERT_TRUE(belief.ok());
  const std::int64_t entry = ReplanCache::EntryBytes(*maps);
  SearchOptions options;
  {
    MemoryBudget budget(100 * entry);
    ReplanCache cache(&budget, 2);
    for (int goal : {1, 2, 1, 3}) {  // 1, 2, touch 1, then 3 evicts 2 (least recently used).
      Result<ReplanCache::Lease> l =
          cache.Acquire("s", 1, 1, *belief, {7, goal}, options, NeverStop());
      ASSERT_TRUE(l.ok());
    }
    EXPECT_EQ(cache.entries(), 2);
    EXPECT_EQ(cache.stats().evictions, 1u);
    EXPECT_TRUE(cache.Acquire("s", 1, 1, *belief, {7, 1}, options, NeverStop())->cached());
    EXPECT_FALSE(cache.Acquire("s", 1, 1, *belief, {7, 2}, options, NeverStop())->cached());
  }
  {
    MemoryBudget budget(entry + entry / 2);  // Room for one entry.
    ReplanCache cache(&budget, 10);
    ASSERT_TRUE(cache.Acquire("s", 1, 1, *belief, {7, 1}, options, NeverStop()).ok());
    ASSERT_TRUE(cache.Acquire("t", 1, 1, *belief, {7, 1}, options, NeverStop()).ok());
    EXPECT_EQ(cache.entries(), 1);
    EXPECT_EQ(cache.stats().evictions, 1u);
    EXPECT_LE(budget.used(), budget.limit());
  }
  {
    MemoryBudget budget(entry / 2);  // No room at all: plans go without the cache.
    ReplanCache cache(&budget, 10);
    Result<ReplanCache::Lease> l = cache.Acquire("s", 1, 1, *belief, {7, 1}, options, NeverStop());
    ASSERT_TRUE(l.ok());
    EXPECT_EQ(l->fields(), nullptr);
    EXPECT_EQ(cache.stats().refused, 1u);
    EXPECT_EQ(budget.used(), 0);
  }
  {
    MemoryBudget budget(100 * entry);
    ReplanCache off(&budget, 0);
    EXPECT_EQ(off.Acquire("s", 1, 1, *belief, {7, 1}, options, NeverStop())->fields(), nullptr);
  }
}

// A stop check that fails: the entry being built is dropped, nothing stays reserved.
TEST(ReplanCacheTest, StoppedBuildLeavesNoEntry) {
  std::mt19937 rng(3);
  auto maps = ToMapSet(RandomHypotheses(rng, 8, 8, 2, 0.1));
  Result<Belief> belief = Belief::Create(maps);
  ASSERT_TRUE(belief.ok());
  MemoryBudget budget(std::int64_t(1) << 30);
  ReplanCache cache(&budget, 4);
  Result<ReplanCache::Lease> l = cache.Acquire("s", 1, 1, *belief, {7, 7}, SearchOptions(), [] {
    return Status::DeadlineExceeded("the time budget passed");
  });
  EXPECT_EQ(l.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(cache.entries(), 0);
  EXPECT_EQ(budget.used(), 0);
}

// Responses without what legitimately differs: timings and where the fields came from.
void Normalise(pb::PlanResponse* p) {
  p->clear_seconds();
  p->clear_server_seconds();
  p->mutable_primary()->clear_seconds();
  p->mutable_belief()->clear_fields_cached();
}

class CachedEqualsUncachedTest : public MissionFixture {
 protected:
  void SetUp() override {
    ServerConfig cached = TestConfig();
    cached.replan_cache_entries = 8;
    StartServer(cached);
    ServerConfig plain = TestConfig();
    plain.replan_cache_entries = 0;
    auto started = PlannerServer::Start(plain);
    ASSERT_TRUE(started.ok());
    uncached_ = std::move(started).value();
    uncached_stub_ = pb::PlannerService::NewStub(uncached_->InProcessChannel());
  }
  void TearDown() override {
    uncached_stub_.reset();
    uncached_->Shutdown(std::chrono::milliseconds(0));
    uncached_.reset();
    StopServer();
  }

  std::unique_ptr<PlannerServer> uncached_;
  std::unique_ptr<pb::PlannerService::Stub> uncached_stub_;
};

TEST_F(CachedEqualsUncachedTest, RandomObservationSequencesGiveIdenticalPlans) {
  constexpr int kRows = 20, kCols = 20;
  std::mt19937 rng(2024);
  const std::vector<TestHypothesis> hyps = RandomHypotheses(rng, kRows, kCols, 4, 0.18);
  const std::vector<TestHypothesis> truth = RandomHypotheses(rng, kRows, kCols, 1, 0.18);
  const std::vector<std::string>& world = truth[0].rows;
  // Two sessions with the same content, one per server.
  auto session_on = [&](pb::PlannerService::Stub* stub) {
    pb::CreateSessionRequest req;
    req.set_rows(kRows);
    req.set_cols(kCols);
    pb::CreateSessionResponse resp;
    EXPECT_TRUE(UnaryCall(*stub, &Stub::CreateSession, req, &resp).ok());
    pb::UploadHypothesesResponse up;
    EXPECT_TRUE(
        ::rescueplan::testing::UploadStream(*stub, Messages(resp.session().session_id(), hyps), &up)
            .ok());
    return resp.session().session_id();
  };
  const std::string a = session_on(stub_.get());
  const std::string b = session_on(uncached_stub_.get());
  std::uniform_int_distribution<int> row(0, kRows - 1), col(0, kCols - 1), coin(0, 9);
  auto free_cell = [&] {
    for (;;) {  // The truth has ~18% blocked: this ends quickly.
      const int r = row(rng), c = col(rng);
      if (world[r][c] == '.') return Cell{r, c};
    }
  };
  const Cell goal = free_cell();
  const pb::Strategy strategies[] = {pb::STRATEGY_EXACT,       pb::STRATEGY_FUSED,
                                     pb::STRATEGY_AUTO,        pb::STRATEGY_MOST_LIKELY,
                                     pb::STRATEGY_PESSIMISTIC, pb::STRATEGY_FREESPACE};
  int compared = 0;
  for (int step = 0; step < 60; ++step) {
    const Cell robot = free_cell();
    if (robot == goal) continue;
    pb::ObserveRequest req;
    *req.mutable_robot() = MakeCell(robot.row, robot.col);
    pb::ObservedPatch* patch = req.add_patches();  // What a radius-2 sensor would see, with holes.
    *patch->mutable_top_left() = MakeCell(std::max(0, robot.row - 2), std::max(0, robot.col - 2));
    for (int r = patch->top_left().row(); r <= std::min(kRows - 1, robot.row + 2); ++r) {
      std::string line;
      for (int c = patch->top_left().col(); c <= std::min(kCols - 1, robot.col + 2); ++c)
        line += coin(rng) < 2 ? '?' : world[r][c];
      patch->add_rows(line);
    }
    AskPlan(&req, goal.row, goal.col, strategies[step % 6]);
    pb::PlanOptions* o = req.mutable_plan()->mutable_options();
    if (step % 10 == 7) o->set_connectivity(pb::CONNECTIVITY_FOUR);  // Another cache key.
    if (step % 10 == 9) o->set_allow_corner_cutting(true);
    pb::ObserveResponse ra, rb;
    req.set_session_id(a);
    grpc::Status sa = Observe(req, &ra);
    req.set_session_id(b);
    grpc::Status sb = UnaryCall(*uncached_stub_, &Stub::Observe, req, &rb);
    ASSERT_EQ(sa.error_code(), sb.error_code())
        << sa.error_message() << " / " << sb.error_message();
    EXPECT_EQ(sa.error_message(), sb.error_message());
    if (sa.ok()) {
      EXPECT_FALSE(rb.plan().belief().fields_cached());
      Normalise(ra.mutable_plan());
      Normalise(rb.mutable_plan());
      ra.clear_session_id();
      rb.clear_session_id();
      ra.mutable_plan()->clear_session_id();
      rb.mutable_plan()->clear_session_id();
      EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(ra, rb))
          << "step " << step << "\n"
          << ra.DebugString() << "\n"
          << rb.DebugString();
      ++compared;
    }
    if (step % 4 == 3) {  // Plan under the belief from elsewhere, with the same key.
      const Cell start = free_cell();
      if (start == goal) continue;
      pb::PlanRequest plan = PlanRequestFor(a, start.row, start.col, goal.row, goal.col);
      plan.set_strategy(strategies[(step / 4) % 6]);
      pb::PlanResponse pa, pb_;
      grpc::Status qa = Plan(plan, &pa);
      plan.set_session_id(b);
      grpc::Status qb = UnaryCall(*uncached_stub_, &Stub::Plan, plan, &pb_);
      ASSERT_EQ(qa.error_code(), qb.error_code()) << qa.error_message();
      if (qa.ok()) {
        Normalise(&pa);
        Normalise(&pb_);
        pa.clear_session_id();
        pb_.clear_session_id();
        EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(pa, pb_)) << "plan " << step;
      }
    }
    if (step % 17 == 16) {  // Reset both: the cache must follow the belief back to the prior.
      pb::ResetBeliefResponse r;
      ASSERT_TRUE(Reset(a, nullptr, &r).ok());
      grpc::ClientContext rctx;
      SetDeadline(&rctx);
      pb::ResetBeliefRequest rr;
      rr.set_session_id(b);
      ASSERT_TRUE(uncached_stub_->ResetBelief(&rctx, rr, &r).ok());
    }
  }
  EXPECT_GE(compared, 30);
  const ReplanCache::Stats stats = server_->service().replan_cache().stats();
  EXPECT_GT(stats.hits, 20u);
  EXPECT_GT(stats.repairs, 10u);  // The incremental repair really ran.
  EXPECT_EQ(uncached_->service().replan_cache().stats().misses, 0u);
}

}  // namespace
}  // namespace rescueplan::server::testing
