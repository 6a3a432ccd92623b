// The one memory budget (--max-memory-bytes) against the requests that once ran past it,
// scaled down to a 64 MiB budget: each must be refused with RESOURCE_EXHAUSTED
// naming the limit before it allocates its bulk, and this process's peak RSS (VmHWM, reset
// before each case) must stay below what it was idle plus the limit plus a small slack for
// gRPC's own buffers. Also: a map set replaced while a plan still holds it stays counted.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <future>
#include <thread>

#include "rescueplan/server/store/memory_session_store.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

constexpr std::int64_t kLimit = std::int64_t(64) << 20;
constexpr std::int64_t kSlack = std::int64_t(24) << 20;  // gRPC buffers, allocator slack.

// A field of /proc/self/status in bytes ("VmRSS", "VmHWM").
std::int64_t StatusBytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == field + ":") {
      std::int64_t kb = 0;
      in >> kb;
      return kb * 1024;
    }
    std::string rest;
    std::getline(in, rest);
  }
  return -1;
}

// Resets VmHWM to the current RSS (Linux: "5" to clear_refs).
bool ResetPeak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  return bool(out);
}

class MemoryLimitTest : public ServiceFixture {
 protected:
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.limits.max_memory_bytes = kLimit;
    StartServer(c);
  }

  // Starts measuring: the idle RSS, and the peak from now on.
  void BeginMeasure() {
    ASSERT_TRUE(ResetPeak()) << "cannot reset VmHWM";
    idle_ = StatusBytes("VmRSS");
    ASSERT_GT(idle_, 0);
  }
  void ExpectPeakBelowLimit() {
    // Under AddressSanitizer RSS is the sanitizer's (shadow memory, quarantine), not the
    // server's: the codes and the budget are still checked, the RSS bound only here.
    if (std::getenv("RESCUEPLAN_SANITIZED") != nullptr) return;
    const std::int64_t peak = StatusBytes("VmHWM");
    EXPECT_LT(peak, idle_ + kLimit + kSlack)
        << "peak RSS " << peak << " bytes, idle " << idle_ << " bytes";
  }

  // A hypothesis given as sparse cells: a few bytes on the wire, a whole grid on the server.
  static pb::UploadHypothesesRequest Sparse(const std::string& id, int k) {
    pb::UploadHypothesesRequest m;
    if (!id.empty()) {
      m.set_session_id(id);
      m.set_normalise_weights(true);
    }
    m.mutable_hypothesis()->set_name("h" + std::to_string(k));
    m.mutable_hypothesis()->set_weight(1.0);
    *m.mutable_hypothesis()->add_blocked_cells() = MakeCell(k, k);
    return m;
  }

  std::int64_t idle_ = 0;
};

TEST_F(MemoryLimitTest, AHugeSamplePoolIsRefusedBeforeTheFirstDraw) {
  const std::string id = CreateSession(512, 512);
  pb::GenerateHypothesesRequest r;
  r.set_session_id(id);
  r.set_samples(2500);
  for (int k = 0; k < 16; ++k) {  // 16 obstacles of 128 x 128 tile the whole grid.
    pb::UncertainObstacle* o = r.add_obstacles();
    o->set_probability(0.5);
    *o->add_rectangles() = MakeRectangle(128 * (k / 4), 128 * (k % 4), 128, 128);
  }
  BeginMeasure();
  pb::GenerateHypothesesResponse resp;
  grpc::Status st = UnaryCall(*stub_, &Stub::GenerateHypotheses, r, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
  EXPECT_THAT(st.error_message(), HasSubstr("2500 samples"));
  EXPECT_THAT(st.error_message(), ::testing::Not(HasSubstr("time_limit_ms")));
  ExpectPeakBelowLimit();
  EXPECT_EQ(server_->service().budget().used(), 0);
}

TEST_F(MemoryLimitTest, ConcurrentUploadsAreRefusedAtTheMessageThatWouldPassTheBudget) {
  // Six uploads of four 2048 x 2048 grids each (16 MiB per upload, 96 MiB together) from
  // messages of a few bytes.
  std::vector<std::string> ids;
  for (int u = 0; u < 6; ++u) ids.push_back(CreateSession(2048, 2048));
  BeginMeasure();
  std::vector<std::future<grpc::Status>> uploads;
  for (int u = 0; u < 6; ++u)
    uploads.push_back(std::async(std::launch::async, [this, id = ids[std::size_t(u)]] {
      std::vector<pb::UploadHypothesesRequest> msgs;
      for (int k = 0; k < 4; ++k) msgs.push_back(Sparse(k == 0 ? id : "", k));
      return UploadMessages(msgs);
    }));
  int ok = 0, refused = 0;
  for (auto& f : uploads) {
    grpc::Status st = f.get();
    if (st.ok()) ++ok;
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++refused;
      EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
      // At the message that would pass the budget, or at the commit (whose masks need 10 bytes
      // a cell more): either way before allocating.
      EXPECT_THAT(st.error_message(), HasSubstr("of the upload to session"));
    }
    EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
        << st.error_message();
  }
  EXPECT_GE(refused, 1);
  EXPECT_EQ(ok + refused, 6);
  ExpectPeakBelowLimit();
  EXPECT_LE(server_->service().budget().used(), kLimit);
  EXPECT_EQ(server_->service().budget().used(), server_->service().store().memory_bytes());
}

TEST_F(MemoryLimitTest, AnExactPlanWhoseDistanceFieldsDoNotFitIsRefusedBeforeTheSearch) {
  // 32 hypotheses of 512 x 512: an 8 MiB map set, but 32 distance fields of 2 MiB each and the
  // exact strategy's states do not fit the rest of the budget.
  const std::string id = CreateSession(512, 512);
  std::vector<pb::UploadHypothesesRequest> msgs;
  for (int k = 0; k < 32; ++k) msgs.push_back(Sparse(k == 0 ? id : "", k + 1));
  ASSERT_TRUE(UploadMessages(msgs).ok());
  const std::int64_t stored = server_->service().budget().used();
  EXPECT_GT(stored, 8 << 20);
  BeginMeasure();
  pb::PlanRequest req = PlanRequestFor(id, 0, 0, 511, 511);
  req.set_strategy(pb::STRATEGY_EXACT);
  pb::PlanResponse resp;
  grpc::Status st = Plan(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
  EXPECT_THAT(st.error_message(), HasSubstr("search workspaces"));
  ExpectPeakBelowLimit();
  EXPECT_EQ(server_->service().budget().used(), stored);
  // A plain A* plan on one hypothesis fits and runs.
  req.set_strategy(pb::STRATEGY_MAP_K);
  EXPECT_TRUE(Plan(req, &resp).ok());
  EXPECT_EQ(server_->service().budget().used(), stored);
}

TEST(MemoryBudgetStoreTest, AReplacedMapSetStaysCountedWhileSomethingHoldsIt) {
  MemoryBudget budget(1 << 20);
  MemorySessionStore store(api::Limits{}, nullptr, &budget);
  auto a = store.Create("", "a", {4, 4}, 60);
  auto maps = [](int n) {
    MapSetInput in;
    in.rows = in.cols = 4;
    for (int i = 0; i < n; ++i) in.hypotheses.push_back({"h", 1.0 / n, Grid(4, 4)});
    return std::make_shared<const MapSet>(std::move(MapSet::Create(in)).value());
  };
  auto put = [&](std::shared_ptr<const MapSet> m) {
    return store.Update("", a->id, [m](const SessionSnapshot&) -> Result<api::SessionChange> {
      return api::SessionChange::ReplaceMaps(m);
    });
  };
  ASSERT_TRUE(put(maps(1)).ok());
  const std::int64_t one = budget.used();
  EXPECT_GT(one, 0);
  std::shared_ptr<const MapSet> held = store.Get("", a->id)->maps;  // A "running plan".
  ASSERT_TRUE(put(maps(2)).ok());
  const std::int64_t two = store.memory_bytes();
  EXPECT_EQ(budget.used(), one + two);  // The replaced one is still held, so still counted.
  held.reset();
  EXPECT_EQ(budget.used(), two);
  ASSERT_TRUE(store.Delete("", a->id).ok());
  EXPECT_EQ(budget.used(), 0);
}

// Under a belief the plan once ran uncharged: Observe with a plan, Plan under the belief and
// SimulateMission. Four 1024 x 1024 hypotheses: a 14 MiB map set, but the goal fields a plan
// under the belief needs (4 x 1 Mi cells x 30 bytes without a replanning cache entry, which does
// not fit either) do not fit the rest of the 64 MiB budget. Each is refused before it allocates,
// and nothing stays charged.
TEST_F(MemoryLimitTest, PlansUnderABeliefAndSimulatedMissionsAreChargedAndRefused) {
  const std::string id = CreateSession(1024, 1024);
  std::vector<pb::UploadHypothesesRequest> msgs;
  for (int k = 0; k < 4; ++k) msgs.push_back(Sparse(k == 0 ? id : "", k + 1));
  ASSERT_TRUE(UploadMessages(msgs).ok());
  const std::int64_t stored = server_->service().budget().used();
  BeginMeasure();
  // Observe with a plan: the observation is recorded, the plan is refused.
  pb::ObserveRequest obs;
  obs.set_session_id(id);
  *obs.mutable_robot() = MakeCell(0, 0);
  *obs.mutable_plan()->mutable_goal() = MakeCell(1023, 1023);
  obs.mutable_plan()->set_strategy(pb::STRATEGY_FUSED);
  pb::ObserveResponse observed;
  grpc::Status st = UnaryCall(*stub_, &Stub::Observe, obs, &observed);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
  EXPECT_THAT(st.error_message(), HasSubstr("the observation was recorded"));
  EXPECT_THAT(st.error_message(), HasSubstr("plan under the belief"));
  // Plan under that belief, every strategy.
  for (pb::Strategy s : {pb::STRATEGY_FUSED, pb::STRATEGY_EXACT, pb::STRATEGY_FREESPACE}) {
    pb::PlanRequest req = PlanRequestFor(id, 0, 0, 1023, 1023);
    req.set_strategy(s);
    pb::PlanResponse resp;
    st = Plan(req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << pb::Strategy_Name(s);
    EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
    EXPECT_THAT(st.error_message(), HasSubstr("plan under the belief"));
  }
  // SimulateMission on a free truth.
  pb::SimulateMissionRequest sim;
  sim.set_session_id(id);
  for (int r = 0; r < 1024; ++r) sim.mutable_truth()->add_rows(std::string(1024, '.'));
  *sim.mutable_start() = MakeCell(0, 0);
  *sim.mutable_goal() = MakeCell(1023, 1023);
  sim.set_strategy(pb::STRATEGY_FREESPACE);
  sim.set_omit_trace(true);
  pb::SimulateMissionResponse simulated;
  st = UnaryCall(*stub_, &Stub::SimulateMission, sim, &simulated);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("--max-memory-bytes"));
  EXPECT_THAT(st.error_message(), HasSubstr("SimulateMission"));
  ExpectPeakBelowLimit();
  // The stored belief (one overlay byte a cell) is all that stays.
  EXPECT_LE(server_->service().budget().used(), stored + (std::int64_t(2) << 20));
  // A small session's plan under a belief and its simulated mission fit and run.
  const std::string small = CreateSession(32, 32);
  std::vector<pb::UploadHypothesesRequest> few;
  for (int k = 0; k < 2; ++k) few.push_back(Sparse(k == 0 ? small : "", k + 1));
  ASSERT_TRUE(UploadMessages(few).ok());
  obs.set_session_id(small);
  *obs.mutable_plan()->mutable_goal() = MakeCell(31, 31);
  st = UnaryCall(*stub_, &Stub::Observe, obs, &observed);
  EXPECT_TRUE(st.ok()) << st.error_message();
  sim.set_session_id(small);
  sim.mutable_truth()->clear_rows();
  for (int r = 0; r < 32; ++r) sim.mutable_truth()->add_rows(std::string(32, '.'));
  *sim.mutable_goal() = MakeCell(31, 31);
  st = UnaryCall(*stub_, &Stub::SimulateMission, sim, &simulated);
  EXPECT_TRUE(st.ok()) << st.error_message();
}

}  // namespace
}  // namespace rescueplan::server::testing
