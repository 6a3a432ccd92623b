// In-process tests of every PlannerService RPC and every status code the service promises.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/strategies.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

MapSet CoreMaps(const std::vector<TestHypothesis>& hyps) {
  MapSetInput in;
  in.rows = int(hyps[0].rows.size());
  in.cols = int(hyps[0].rows[0].size());
  for (const auto& h : hyps) {
    Result<Grid> g = Grid::FromText(h.rows);
    EXPECT_TRUE(g.ok());
    in.hypotheses.push_back({h.name, h.weight, *g});
  }
  Result<MapSet> m = MapSet::Create(in);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::move(m).value();
}

std::vector<int> Indices(const google::protobuf::RepeatedPtrField<pb::Cell>& cells, int cols) {
  std::vector<int> out;
  for (const auto& c : cells) out.push_back(c.row() * cols + c.col());
  return out;
}

class ServiceTest : public ServiceFixture {};

TEST_F(ServiceTest, CreateSessionGivesDistinctUnguessableIds) {
  std::set<std::string> ids;
  for (int i = 0; i < 20; ++i) {
    const std::string id = CreateSession();
    ASSERT_EQ(id.size(), 32u);
    for (char c : id) EXPECT_TRUE(std::isxdigit(static_cast<unsigned char>(c))) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 20u);
}

TEST_F(ServiceTest, CreateSessionRejectsBadGeometry) {
  auto call = [&](int rows, int cols, double res, std::uint32_t ttl) {
    pb::CreateSessionRequest req;
    req.set_rows(rows);
    req.set_cols(cols);
    req.set_resolution(res);
    req.set_ttl_seconds(ttl);
    pb::CreateSessionResponse resp;
    return UnaryCall(*stub_, &Stub::CreateSession, req, &resp);
  };
  grpc::Status st = call(0, 10, 1, 0);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("rows"));
  st = call(10, 10, -1, 0);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("resolution"));
  st = call(10, 10, 1, 10'000'000);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("ttl_seconds"));
  st = call(4096, 4096, 1, 0);  // 16.7 M cells > the default 4.2 M limit.
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-cells"));
}

TEST_F(ServiceTest, GetSessionReportsGeometryObstaclesAndMemory) {
  const std::string id = CreateSession();
  pb::GetSessionResponse before;
  ASSERT_TRUE(Get(id, &before).ok());
  EXPECT_EQ(before.session().rows(), 10);
  EXPECT_EQ(before.session().cols(), 10);
  EXPECT_EQ(before.session().resolution(), 1.0);  // 0 in the request means the default 1.0.
  EXPECT_EQ(before.session().generation(), 0u);
  EXPECT_EQ(before.session().hypotheses_size(), 0);
  EXPECT_EQ(before.session().memory_bytes(), 0);

  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  pb::GetSessionResponse after;
  ASSERT_TRUE(Get(id, &after, true).ok());
  const pb::SessionInfo& s = after.session();
  EXPECT_EQ(s.generation(), 1u);
  ASSERT_EQ(s.hypotheses_size(), 2);
  EXPECT_EQ(s.hypotheses(0).name(), "A");
  EXPECT_DOUBLE_EQ(s.hypotheses(0).weight(), 0.6);
  EXPECT_EQ(s.hypotheses(0).blocked_cells(), 9);  // Wall (8) + (8,5).
  EXPECT_EQ(s.hypotheses(1).blocked_cells(), 8);
  EXPECT_EQ(s.fixed_cells(), 8);
  EXPECT_EQ(s.random_cells(), 1);
  EXPECT_GT(s.memory_bytes(), 200);  // At least one byte per cell per hypothesis.
  EXPECT_EQ(server_->service().store().memory_bytes(), s.memory_bytes());
  ASSERT_EQ(s.hypotheses(0).rows_size(), 10);
  const auto rows = WallRows(true, false);
  for (int r = 0; r < 10; ++r) EXPECT_EQ(s.hypotheses(0).rows(r), rows[r]);
}

TEST_F(ServiceTest, ListSessionsPagesInIdOrder) {
  std::set<std::string> created;
  for (int i = 0; i < 5; ++i) created.insert(CreateSession());
  std::vector<std::string> seen;
  std::string token;
  for (int page = 0; page < 10; ++page) {
    pb::ListSessionsRequest req;
    req.set_page_size(2);
    req.set_page_token(token);
    pb::ListSessionsResponse resp;
    ASSERT_TRUE(UnaryCall(*stub_, &Stub::ListSessions, req, &resp).ok());
    EXPECT_LE(resp.sessions_size(), 2);
    for (const auto& s : resp.sessions()) seen.push_back(s.session_id());
    token = resp.next_page_token();
    if (token.empty()) break;
  }
  EXPECT_EQ(std::set<std::string>(seen.begin(), seen.end()), created);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.size(), created.size());
}

TEST_F(ServiceTest, DeleteSessionThenItIsGone) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  EXPECT_TRUE(Delete(id).ok());
  pb::GetSessionResponse resp;
  EXPECT_EQ(Get(id, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(Delete(id).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(server_->service().store().memory_bytes(), 0);
  EXPECT_EQ(Delete("").error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServiceTest, UnknownSessionIsNotFoundEverywhere) {
  const std::string id = "00000000000000000000000000000000";
  pb::GetSessionResponse g;
  EXPECT_EQ(Get(id, &g).error_code(), grpc::StatusCode::NOT_FOUND);
  pb::PlanResponse p;
  grpc::Status st = Plan(PlanRequestFor(id, 0, 0, 0, 9), &p);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(st.error_message(), HasSubstr("unknown session"));
  EXPECT_EQ(Upload(id, DefaultHypotheses()).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(Plan(PlanRequestFor("", 0, 0, 0, 9), &p).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServiceTest, PlanMatchesCoreAndHandDerivedLengths) {
  const std::string id = CreateSession();
  const auto hyps = DefaultHypotheses();
  ASSERT_TRUE(Upload(id, hyps).ok());
  pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
  req.set_include_baselines(true);
  pb::PlanResponse resp;
  grpc::Status st = Plan(req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();

  // Hand-derived optimal lengths and clairvoyant bound (see service_fixture.h).
  ASSERT_EQ(resp.hypotheses_size(), 2);
  EXPECT_NEAR(resp.hypotheses(0).opt_length(), kLengthA, 1e-9);
  EXPECT_NEAR(resp.hypotheses(1).opt_length(), kLengthB, 1e-9);
  EXPECT_NEAR(resp.clairvoyant_bound(), 0.6 * kLengthA + 0.4 * kLengthB, 1e-9);
  EXPECT_EQ(resp.repair(), pb::REPAIR_RULE_LOCAL);
  EXPECT_EQ(resp.connectivity(), pb::CONNECTIVITY_EIGHT);
  EXPECT_EQ(resp.primary().strategy(), pb::STRATEGY_FUSED);
  EXPECT_TRUE(resp.primary().has_path());

  // The pessimistic path is A's optimum, legal in both worlds: L_w = kLengthA and R = 0.
  bool saw_pessimistic = false;
  for (const auto& b : resp.baselines()) {
    if (b.strategy() != pb::STRATEGY_PESSIMISTIC) continue;
    saw_pessimistic = true;
    EXPECT_NEAR(b.summary().weighted_length(), kLengthA, 1e-9);
    EXPECT_NEAR(b.summary().redundancy_percent(), 0.0, 1e-9);
  }
  EXPECT_TRUE(saw_pessimistic);

  // The same answer as the core library on the same maps.
  const MapSet maps = CoreMaps(hyps);
  PlanRequest core_req;
  core_req.start = {0, 0};
  core_req.goal = {0, 9};
  core_req.include_baselines = true;
  Result<PlanReport> core = rescueplan::Plan(maps, core_req);
  ASSERT_TRUE(core.ok()) << core.status().ToString();
  EXPECT_EQ(Indices(resp.primary().planning_path(), 10), core->primary.planning_path);
  EXPECT_DOUBLE_EQ(resp.primary().summary().weighted_length(), core->primary.weighted_length);
  EXPECT_DOUBLE_EQ(resp.primary().summary().planning_length(), core->primary.planning_length);
  EXPECT_EQ(resp.baselines_size(), int(core->baselines.size()));
  ASSERT_EQ(resp.primary().hypotheses_size(), 2);
  for (int i = 0; i < 2; ++i) {
    const auto& o = resp.primary().hypotheses(i);
    EXPECT_EQ(Indices(o.obs_path(), 10), core->primary.per_hypothesis[i].obs_path);
    EXPECT_DOUBLE_EQ(o.obs_length(), core->primary.per_hypothesis[i].obs_length);
    EXPECT_NEAR(o.closeness(), o.obs_length() - o.opt_length(), 1e-9);  // Formula 7.
    EXPECT_EQ(Indices(resp.hypotheses(i).opt_path(), 10), core->opt_paths[i]);
  }
  // Every path starts at the start and ends at the goal.
  const auto& pp = resp.primary().planning_path();
  ASSERT_GE(pp.size(), 2);
  EXPECT_EQ(pp[0].row(), 0);
  EXPECT_EQ(pp[0].col(), 0);
  EXPECT_EQ(pp[pp.size() - 1].col(), 9);
}

TEST_F(ServiceTest, PlanWithWorldCoordinatesUsesTheContainingCell) {
  pb::CreateSessionRequest creq;
  creq.set_rows(10);
  creq.set_cols(10);
  creq.set_resolution(0.5);
  creq.set_origin_x(100);
  creq.set_origin_y(-20);
  pb::CreateSessionResponse cresp;
  ASSERT_TRUE(UnaryCall(*stub_, &Stub::CreateSession, creq, &cresp).ok());
  const std::string id = cresp.session().session_id();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  // Cell (r, c) covers x in [100 + 0.5c, 100 + 0.5(c+1)), y in [-20 + 0.5(9-r), -20 + 0.5(10-r)).
  // Cell (0,0): centre x = 100.25, y = -15.25. Cell (0,9): x = 104.75, y = -15.25.
  pb::PlanRequest req;
  req.set_session_id(id);
  req.mutable_start_world()->set_x(100.25);
  req.mutable_start_world()->set_y(-15.25);
  req.mutable_goal_world()->set_x(104.75);
  req.mutable_goal_world()->set_y(-15.1);
  pb::PlanResponse resp;
  grpc::Status st = Plan(req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.start().row(), 0);
  EXPECT_EQ(resp.start().col(), 0);
  EXPECT_EQ(resp.goal().row(), 0);
  EXPECT_EQ(resp.goal().col(), 9);
  // Lengths scale with the resolution.
  EXPECT_NEAR(resp.hypotheses(1).opt_length(), 0.5 * kLengthB, 1e-9);

  req.mutable_goal_world()->set_x(105.01);  // Right of the grid.
  st = Plan(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("goal_world"));
}

TEST_F(ServiceTest, PlanRejectsBadRequestsWithTheRightCode) {
  const std::string id = CreateSession();
  pb::PlanResponse resp;
  // No hypotheses yet.
  grpc::Status st = Plan(PlanRequestFor(id, 0, 0, 0, 9), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("no hypotheses"));

  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  st = Plan(PlanRequestFor(id, 3, 3, 3, 3), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  st = Plan(PlanRequestFor(id, 0, 0, 10, 9), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("outside"));
  pb::PlanRequest missing;
  missing.set_session_id(id);
  st = Plan(missing, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("start"));

  // (8,5) is blocked in hypothesis A only: FAILED_PRECONDITION naming A.
  st = Plan(PlanRequestFor(id, 8, 5, 0, 9), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("A"));
  // The fixed wall blocks the goal everywhere.
  st = Plan(PlanRequestFor(id, 0, 0, 0, 5), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);

  pb::PlanRequest bad = PlanRequestFor(id, 0, 0, 0, 9);
  bad.mutable_options()->set_gamma(0.5);
  st = Plan(bad, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("gamma"));
  bad = PlanRequestFor(id, 0, 0, 0, 9);
  bad.set_strategy(pb::STRATEGY_MAP_K);
  bad.set_map_index(2);
  st = Plan(bad, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("map_index"));
  bad = PlanRequestFor(id, 0, 0, 0, 9);
  bad.set_time_limit_ms(100'000'000);
  st = Plan(bad, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("time_limit_ms"));
  bad = PlanRequestFor(id, 0, 0, 0, 9);
  bad.mutable_options()->set_connectivity(static_cast<pb::Connectivity>(17));
  st = Plan(bad, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServiceTest, GoalUnreachableInOneHypothesisNamesIt) {
  const std::string id = CreateSession();
  ASSERT_TRUE(
      Upload(id, {{"open", 0.5, WallRows(false, false)}, {"closed", 0.5, WallRows(true, true)}})
          .ok());
  pb::PlanResponse resp;
  grpc::Status st = Plan(PlanRequestFor(id, 0, 0, 0, 9), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("closed"));
  EXPECT_THAT(st.error_message(), HasSubstr("reachable"));
}

TEST_F(ServiceTest, NoPathIsNotFoundSayingSo) {
  // Each world leaves one gap open, a different one: the pessimistic world has none.
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, {{"top-gap", 0.5, WallRows(false, true)},
                          {"bottom-gap", 0.5, WallRows(true, false)}})
                  .ok());
  pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
  req.set_strategy(pb::STRATEGY_PESSIMISTIC);
  pb::PlanResponse resp;
  grpc::Status st = Plan(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(st.error_message(), HasSubstr("path"));
  // As a baseline the same strategy is reported without failing the call.
  req.set_strategy(pb::STRATEGY_FUSED);
  req.set_include_baselines(true);
  st = Plan(req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  bool found = false;
  for (const auto& b : resp.baselines())
    if (b.strategy() == pb::STRATEGY_PESSIMISTIC) {
      found = true;
      EXPECT_FALSE(b.has_path());
      EXPECT_EQ(b.status_code(), "NOT_FOUND");
      EXPECT_EQ(b.planning_path_size(), 0);
    }
  EXPECT_TRUE(found);
}

TEST_F(ServiceTest, EveryStrategyAnswersAndOmitPathsDropsPaths) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  for (pb::Strategy s : {pb::STRATEGY_FUSED, pb::STRATEGY_AUTO, pb::STRATEGY_MAP_K,
                         pb::STRATEGY_OPTIMISTIC, pb::STRATEGY_PESSIMISTIC, pb::STRATEGY_EXACT}) {
    pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
    req.set_strategy(s);
    if (s == pb::STRATEGY_MAP_K) req.set_map_index(1);
    if (s == pb::STRATEGY_EXACT) req.mutable_options()->set_repair(pb::REPAIR_RULE_REPLAN);
    req.set_omit_paths(true);
    pb::PlanResponse resp;
    grpc::Status st = Plan(req, &resp);
    ASSERT_TRUE(st.ok()) << pb::Strategy_Name(s) << ": " << st.error_message();
    EXPECT_EQ(resp.primary().strategy(), s);
    EXPECT_EQ(resp.primary().planning_path_size(), 0);
    EXPECT_GT(resp.primary().summary().planning_length(), 0);
    // No plan fixed in advance beats the clairvoyant bound.
    EXPECT_GE(resp.primary().summary().weighted_length(), resp.clairvoyant_bound() - 1e-9);
    EXPECT_GE(resp.primary().summary().gap_percent(), -1e-9);
  }
}

TEST_F(ServiceTest, EvaluatePathScoresThePlannedPathTheSameWay) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  pb::PlanResponse plan;
  ASSERT_TRUE(Plan(PlanRequestFor(id, 0, 0, 0, 9), &plan).ok());
  pb::EvaluatePathRequest req;
  req.set_session_id(id);
  *req.mutable_path() = plan.primary().planning_path();
  pb::EvaluatePathResponse resp;
  grpc::Status st = UnaryCall(*stub_, &Stub::EvaluatePath, req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_NEAR(resp.evaluation().summary().weighted_length(),
              plan.primary().summary().weighted_length(), 1e-9);
  EXPECT_NEAR(resp.evaluation().summary().clairvoyant_bound(), plan.clairvoyant_bound(), 1e-9);
  EXPECT_EQ(resp.session_generation(), 1u);

  // A jump of two cells is not a move.
  req.clear_path();
  *req.add_path() = MakeCell(0, 0);
  *req.add_path() = MakeCell(0, 2);
  EXPECT_EQ(UnaryCall(*stub_, &Stub::EvaluatePath, req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  *req.add_path() = MakeCell(0, 12);
  st = UnaryCall(*stub_, &Stub::EvaluatePath, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("path[2]"));
}

TEST_F(ServiceTest, GenerateHypothesesStoresADeterministicMapSet) {
  const std::string id = CreateSession();
  pb::GenerateHypothesesRequest req;
  req.set_session_id(id);
  for (const std::string& r : WallRows(false, false)) req.mutable_fixed()->add_rows(r);
  auto* rubble = req.add_obstacles();
  rubble->set_name("rubble");
  rubble->set_probability(0.5);
  *rubble->add_cells() = MakeCell(8, 5);
  auto* car = req.add_obstacles();
  car->set_name("car");
  car->set_probability(0.3);
  *car->add_rectangles() = MakeRectangle(2, 1, 2, 2);
  req.set_samples(50);
  req.set_clusters(3);
  req.set_seed(7);
  req.set_include_rows(true);
  pb::GenerateHypothesesResponse first, second;
  {
    grpc::Status st = UnaryCall(*stub_, &Stub::GenerateHypotheses, req, &first);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  const pb::SessionInfo& s = first.session();
  ASSERT_GE(s.hypotheses_size(), 1);
  ASSERT_LE(s.hypotheses_size(), 3);
  double sum = 0;
  for (const auto& h : s.hypotheses()) {
    sum += h.weight();
    ASSERT_EQ(h.rows_size(), 10);
    for (int r = 0; r < 8; ++r) EXPECT_EQ(h.rows(r)[5], '#');  // The fixed wall is in each.
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_EQ(s.generation(), 1u);
  ASSERT_TRUE(UnaryCall(*stub_, &Stub::GenerateHypotheses, req, &second).ok());
  ASSERT_EQ(second.session().hypotheses_size(), s.hypotheses_size());
  for (int i = 0; i < s.hypotheses_size(); ++i) {
    EXPECT_EQ(second.session().hypotheses(i).weight(), s.hypotheses(i).weight());
    for (int r = 0; r < 10; ++r)
      EXPECT_EQ(second.session().hypotheses(i).rows(r), s.hypotheses(i).rows(r));
  }
  EXPECT_EQ(second.session().generation(), 2u);

  // Bad inputs: a probability above 1, too many clusters for the server.
  rubble->set_probability(1.5);
  grpc::Status st = UnaryCall(*stub_, &Stub::GenerateHypotheses, req, &first);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("rubble"));
  rubble->set_probability(0.5);
  req.set_clusters(65);
  EXPECT_EQ(UnaryCall(*stub_, &Stub::GenerateHypotheses, req, &first).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

}  // namespace
}  // namespace rescueplan::server::testing
