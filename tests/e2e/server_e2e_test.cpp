// End to end: the real rescueplan-server binary on 127.0.0.1:0, a three-hypothesis scenario
// uploaded over TCP in row chunks, a plan checked against the core library's own Plan on the same
// maps (same planning path, same L_w for every strategy), then SIGTERM and exit code 0.
//
// The scenario is the paper's base scenario from scenarios/base/ when present (algorithms.md §9:
// weights 0.4 / 0.3 / 0.3, start (44,4), goal (5,48)); otherwise a 50 x 50 map set built below.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/movingai.h"
#include "rescueplan/core/strategies.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "planner_rpc.h"
#include "server_process.h"

namespace rescueplan::e2e {
namespace {

namespace pb = ::rescueplan::v1;
using ::rescueplan::testing::UnaryCall;
using ::rescueplan::testing::UploadStream;
using ::testing::HasSubstr;

struct Scenario {
  std::string source;
  std::vector<Hypothesis> hypotheses;
  Cell start, goal;
};

// A 50 x 50 look-alike: a fixed wall across row 25 (open at the right), a fixed wall down
// column 30 (rows 0..20), and one random obstacle per hypothesis (the third has none).
Scenario BuiltScenario() {
  Scenario s;
  s.source = "built-in 50x50";
  const double weights[3] = {0.4, 0.3, 0.3};
  for (int k = 0; k < 3; ++k) {
    Grid g(50, 50);
    for (int c = 0; c <= 40; ++c) g.SetBlocked(25, c, true);
    for (int r = 0; r <= 20; ++r) g.SetBlocked(r, 30, true);
    if (k == 0)
      for (int r = 26; r <= 30; ++r)
        for (int c = 43; c <= 47; ++c) g.SetBlocked(r, c, true);
    if (k == 1)
      for (int r = 10; r <= 14; ++r)
        for (int c = 35; c <= 40; ++c) g.SetBlocked(r, c, true);
    s.hypotheses.push_back({"map" + std::to_string(k + 1), weights[k], g});
  }
  s.start = {44, 4};
  s.goal = {5, 48};
  return s;
}

Scenario LoadScenario() {
  const std::string dir = std::string(RESCUEPLAN_SOURCE_DIR) + "/scenarios/base";
  Scenario s;
  s.source = dir;
  const double weights[3] = {0.4, 0.3, 0.3};
  for (int k = 0; k < 3; ++k) {
    const std::string path = dir + "/map" + std::to_string(k + 1) + ".map";
    if (!std::filesystem::exists(path)) return BuiltScenario();
    Result<Grid> g = ReadMovingAiMap(path);
    if (!g.ok()) return BuiltScenario();
    s.hypotheses.push_back({"map" + std::to_string(k + 1), weights[k], *g});
  }
  s.start = {44, 4};
  s.goal = {5, 48};
  return s;
}

std::vector<int> Indices(const google::protobuf::RepeatedPtrField<pb::Cell>& cells, int cols) {
  std::vector<int> out;
  for (const auto& c : cells) out.push_back(c.row() * cols + c.col());
  return out;
}

constexpr std::chrono::seconds kServerCallTimeout{120};

TEST(ServerE2eTest, BaseScenarioPlanMatchesTheCoreLibraryThenSigtermExitsZero) {
  ServerProcess server;
  std::string error;
  ASSERT_TRUE(
      server.Start(RESCUEPLAN_SERVER_BIN, {"--workers", "2", "--shutdown-grace-s", "1"}, &error))
      << error;
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = pb::PlannerService::NewStub(channel);
  const Scenario scenario = LoadScenario();
  const int rows = scenario.hypotheses[0].grid.rows();
  const int cols = scenario.hypotheses[0].grid.cols();
  SCOPED_TRACE("scenario: " + scenario.source);

  pb::CreateSessionRequest create;
  create.set_rows(rows);
  create.set_cols(cols);
  create.set_label("e2e base");
  pb::CreateSessionResponse created;
  grpc::Status st = UnaryCall(*stub, &pb::PlannerService::Stub::CreateSession, create, &created,
                              kServerCallTimeout);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const std::string id = created.session().session_id();

  // Upload: every hypothesis as text rows in two chunks (top half, bottom half).
  std::vector<pb::UploadHypothesesRequest> messages;
  for (const Hypothesis& h : scenario.hypotheses) {
    for (int half = 0; half < 2; ++half) {
      pb::UploadHypothesesRequest m;
      if (messages.empty()) m.set_session_id(id);
      auto* chunk = m.mutable_hypothesis();
      chunk->set_continuation(half == 1);
      if (half == 0) {
        chunk->set_name(h.name);
        chunk->set_weight(h.weight);
      }
      for (int r = half * rows / 2; r < (half + 1) * rows / 2 + (half == 1 ? rows % 2 : 0); ++r) {
        std::string row(std::size_t(cols), '.');
        for (int c = 0; c < cols; ++c)
          if (h.grid.Blocked(r, c)) row[std::size_t(c)] = '#';
        chunk->add_rows(row);
      }
      messages.push_back(std::move(m));
    }
  }
  pb::UploadHypothesesResponse uploaded;
  st = UploadStream(*stub, messages, &uploaded, kServerCallTimeout);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(uploaded.hypotheses_received(), 3);
  EXPECT_EQ(uploaded.messages_received(), 6);

  pb::PlanRequest plan;
  plan.set_session_id(id);
  plan.mutable_start()->set_row(scenario.start.row);
  plan.mutable_start()->set_col(scenario.start.col);
  plan.mutable_goal()->set_row(scenario.goal.row);
  plan.mutable_goal()->set_col(scenario.goal.col);
  plan.set_include_baselines(true);
  pb::PlanResponse answer;
  st = UnaryCall(*stub, &pb::PlannerService::Stub::Plan, plan, &answer, kServerCallTimeout);
  ASSERT_TRUE(st.ok()) << st.error_message();

  // The core library's own answer on the same maps.
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.hypotheses = scenario.hypotheses;
  Result<MapSet> maps = MapSet::Create(in);
  ASSERT_TRUE(maps.ok()) << maps.status().ToString();
  PlanRequest core_request;
  core_request.start = scenario.start;
  core_request.goal = scenario.goal;
  core_request.include_baselines = true;
  Result<PlanReport> core = rescueplan::Plan(*maps, core_request);
  ASSERT_TRUE(core.ok()) << core.status().ToString();

  EXPECT_EQ(Indices(answer.primary().planning_path(), cols), core->primary.planning_path);
  EXPECT_NEAR(answer.primary().summary().weighted_length(), core->primary.weighted_length, 1e-9);
  EXPECT_NEAR(answer.clairvoyant_bound(), core->clairvoyant_bound, 1e-9);
  ASSERT_EQ(answer.baselines_size(), int(core->baselines.size()));
  for (int b = 0; b < answer.baselines_size(); ++b) {
    EXPECT_EQ(answer.baselines(b).label(), core->baselines[b].label);
    EXPECT_EQ(answer.baselines(b).has_path(), core->baselines[b].status.ok());
    if (core->baselines[b].status.ok()) {
      EXPECT_NEAR(answer.baselines(b).summary().weighted_length(),
                  core->baselines[b].weighted_length, 1e-9)
          << core->baselines[b].label;
    }
  }

  // The service's log: the start-up line with the bound address and one line per RPC (tenant
  // "-" without a tokens file; the session id quoted, as every user string in the log is).
  const std::string log = server.Log();
  EXPECT_THAT(log, HasSubstr("rescueplan-server listening on " + server.address()));
  EXPECT_THAT(log, HasSubstr("rpc Plan tenant=- session='" + id + "' status=OK"));
  EXPECT_THAT(log, HasSubstr("rpc UploadHypotheses tenant=- session='" + id + "' status=OK"));

  EXPECT_EQ(server.Stop(SIGTERM), 0) << server.Log();
  if (::testing::Test::HasFailure() || std::getenv("RESCUEPLAN_E2E_LOG")) std::cerr << server.Log();
}

TEST(ServerE2eTest, SigintAlsoExitsZeroAndBadFlagsExitNonZero) {
  ServerProcess server;
  std::string error;
  ASSERT_TRUE(server.Start(RESCUEPLAN_SERVER_BIN, {}, &error)) << error;
  EXPECT_EQ(server.Stop(SIGINT), 0) << server.Log();

  ServerProcess bad;
  EXPECT_FALSE(bad.Start(RESCUEPLAN_SERVER_BIN, {"--max-hypotheses", "99"}, &error));
  EXPECT_THAT(error, HasSubstr("--max-hypotheses"));
}

}  // namespace
}  // namespace rescueplan::e2e
