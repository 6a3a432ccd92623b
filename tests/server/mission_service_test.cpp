// Observe, ResetBelief, Plan under a belief and SimulateMission through the in-process service
// (algorithms.md §10). The world is service_fixture.h's: A (w 0.6, (8,5) blocked) and B (w 0.4);
// the wall col 5, rows 0..7, is fixed. Belief figures are derived by hand in each test.
#include <gmock/gmock.h>

#include <cmath>

#include "mission_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

bool PathHas(const google::protobuf::RepeatedPtrField<pb::Cell>& path, int row, int col) {
  for (const pb::Cell& c : path)
    if (c.row() == row && c.col() == col) return true;
  return false;
}

class MissionServiceTest : public MissionFixture {};

TEST_F(MissionServiceTest, ObserveScoresEveryHypothesisByHand) {
  const std::string id = WorldSession();
  const std::uint64_t before = BeliefOf(id).generation();
  EXPECT_FALSE(BeliefOf(id).active());
  // The robot at (8,4) (free in both) sees (8,5) free: A gets it wrong, B right.
  pb::ObserveResponse resp;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &resp).ok());
  const pb::BeliefInfo& b = resp.belief();
  EXPECT_TRUE(b.active());
  EXPECT_EQ(b.generation(), before + 1);
  EXPECT_EQ(b.known_cells(), 2);  // (8,5) and the robot's own cell.
  EXPECT_EQ(b.known_free_cells(), 2);
  EXPECT_EQ(b.known_blocked_cells(), 0);
  EXPECT_EQ(resp.observed_cells(), 2);
  EXPECT_EQ(resp.changed_cells(), 2);
  ASSERT_EQ(b.hypotheses_size(), 2);
  EXPECT_EQ(b.hypotheses(0).wrong_cells(), 1);
  EXPECT_EQ(b.hypotheses(0).right_cells(), 1);
  EXPECT_FALSE(b.hypotheses(0).consistent());
  EXPECT_EQ(b.hypotheses(1).wrong_cells(), 0);
  EXPECT_EQ(b.hypotheses(1).right_cells(), 2);
  EXPECT_TRUE(b.hypotheses(1).consistent());
  // eps = 0.1: A ~ 0.6 * 0.1 * 0.9 = 0.054, B ~ 0.4 * 0.9^2 = 0.324; A = 0.054 / 0.378 = 1/7.
  EXPECT_NEAR(b.hypotheses(0).weight(), 1.0 / 7.0, 1e-12);
  EXPECT_NEAR(b.hypotheses(1).weight(), 6.0 / 7.0, 1e-12);
  EXPECT_DOUBLE_EQ(b.hypotheses(0).prior_weight(), 0.6);
  EXPECT_FALSE(resp.belief_fallback());
  EXPECT_FALSE(resp.has_plan());
  // GetSession shows the same belief.
  pb::BeliefInfo got = BeliefOf(id);
  EXPECT_EQ(got.generation(), b.generation());
  EXPECT_NEAR(got.hypotheses(0).weight(), 1.0 / 7.0, 1e-12);

  // eps = 0.3 from now on (counts kept): A ~ 0.6 * 0.3 * 0.7 = 0.126, B ~ 0.4 * 0.7^2 = 0.196.
  pb::ObserveRequest again = ObserveAt(id, 8, 4);
  again.set_mismatch_factor(0.3);
  ASSERT_TRUE(Observe(again, &resp).ok());
  EXPECT_EQ(resp.belief().generation(), before + 2);  // eps changed, no cell did.
  EXPECT_EQ(resp.changed_cells(), 0);
  EXPECT_DOUBLE_EQ(resp.belief().mismatch_factor(), 0.3);
  EXPECT_NEAR(resp.belief().hypotheses(0).weight(), 0.126 / 0.322, 1e-12);
  EXPECT_NEAR(resp.belief().hypotheses(1).weight(), 0.196 / 0.322, 1e-12);

  // Nothing new: no generation moves.
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &resp).ok());
  EXPECT_EQ(resp.belief().generation(), before + 2);
}

TEST_F(MissionServiceTest, HardEliminationAndTheFallbackWhenEveryHypothesisDies) {
  const double eps = 0;
  const std::string id = WorldSession(&eps);
  pb::ObserveResponse resp;
  // (8,5) free kills A; B survives with weight 1.
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &resp).ok());
  EXPECT_DOUBLE_EQ(resp.belief().hypotheses(0).weight(), 0.0);
  EXPECT_TRUE(resp.belief().hypotheses(0).negligible());
  EXPECT_DOUBLE_EQ(resp.belief().hypotheses(1).weight(), 1.0);
  EXPECT_TRUE(resp.belief().usable());
  // (9,5) blocked kills B too (both have it free): no usable hypothesis.
  pb::ObserveRequest req = ObserveAt(id, 8, 4, {}, {{9, 5}});
  AskPlan(&req, 8, 6);
  ASSERT_TRUE(Observe(req, &resp).ok());
  EXPECT_FALSE(resp.belief().usable());
  EXPECT_TRUE(resp.belief_fallback());
  EXPECT_DOUBLE_EQ(resp.belief().hypotheses(1).weight(), 0.0);
  ASSERT_TRUE(resp.has_plan());
  const pb::BeliefPlan& plan = resp.plan().belief();
  EXPECT_TRUE(plan.belief_fallback());
  EXPECT_FALSE(plan.fallback_reason().empty());
  for (const pb::BeliefPlanHypothesis& h : plan.hypotheses())
    EXPECT_EQ(h.use(), pb::HYPOTHESIS_USE_NEGLIGIBLE);
  // The known world: (8,5) known free, so (8,4) -> (8,5) -> (8,6).
  EXPECT_DOUBLE_EQ(resp.plan().primary().summary().planning_length(), 2.0);
  EXPECT_TRUE(PathHas(resp.plan().primary().planning_path(), 8, 5));
}

TEST_F(MissionServiceTest, ObservedCellsOverrideFixedAndRandomObstacles) {
  const std::string id = WorldSession();
  pb::ObserveResponse resp;
  // A fixed obstacle seen free: every strategy may now pass (0,5).
  pb::ObserveRequest through = ObserveAt(id, 0, 4, {{0, 5}});
  AskPlan(&through, 0, 6, pb::STRATEGY_EXACT);
  ASSERT_TRUE(Observe(through, &resp).ok()) << resp.DebugString();
  EXPECT_DOUBLE_EQ(resp.plan().primary().summary().planning_length(), 2.0);
  EXPECT_TRUE(PathHas(resp.plan().primary().planning_path(), 0, 5));

  // A random obstacle: free space would cross (8,5) (2 cells); seen blocked, it goes round by
  // (9,4), (9,5), (9,6) (no diagonal may cut (8,5)'s corners): 4 cells.
  pb::PlanRequest before = PlanRequestFor(id, 8, 4, 8, 6);
  before.set_strategy(pb::STRATEGY_FREESPACE);
  pb::PlanResponse plan;
  ASSERT_TRUE(Plan(before, &plan).ok());
  EXPECT_DOUBLE_EQ(plan.primary().summary().planning_length(), 2.0);
  pb::ObserveRequest seen = ObserveAt(id, 8, 4, {}, {{8, 5}});
  AskPlan(&seen, 8, 6, pb::STRATEGY_FREESPACE);
  ASSERT_TRUE(Observe(seen, &resp).ok());
  EXPECT_DOUBLE_EQ(resp.plan().primary().summary().planning_length(), 4.0);
  EXPECT_FALSE(PathHas(resp.plan().primary().planning_path(), 8, 5));
  EXPECT_EQ(resp.belief().known_blocked_cells(), 1);
}

TEST_F(MissionServiceTest, PlanUsesTheBeliefUnlessAskedForThePrior) {
  const double eps = 0;
  const std::string id = WorldSession(&eps);
  pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
  req.set_strategy(pb::STRATEGY_MOST_LIKELY);
  pb::PlanResponse prior;
  ASSERT_TRUE(Plan(req, &prior).ok());
  EXPECT_FALSE(
      prior.has_belief());  // Nothing observed yet: algorithms.md §7's report on the prior.
  EXPECT_NEAR(prior.primary().summary().planning_length(), kLengthA, 1e-9);  // A is heavier.

  pb::ObserveResponse obs;
  ASSERT_TRUE(Observe(ObserveAt(id, 7, 4, {{8, 5}}), &obs).ok());  // A eliminated.
  pb::PlanResponse under;
  ASSERT_TRUE(Plan(req, &under).ok());
  ASSERT_TRUE(under.has_belief());
  EXPECT_EQ(under.belief().belief_generation(), obs.belief().generation());
  EXPECT_NEAR(under.primary().summary().planning_length(), kLengthB, 1e-9);
  EXPECT_EQ(under.primary().strategy(), pb::STRATEGY_MOST_LIKELY);
  ASSERT_EQ(under.belief().hypotheses_size(), 2);
  EXPECT_EQ(under.belief().hypotheses(0).use(), pb::HYPOTHESIS_USE_NEGLIGIBLE);
  EXPECT_EQ(under.belief().hypotheses(1).use(), pb::HYPOTHESIS_USE_USED);
  EXPECT_DOUBLE_EQ(under.belief().hypotheses(1).weight(), 1.0);
  // Exact under the belief: only B is left, so its optimum, L_w = L_p.
  req.set_strategy(pb::STRATEGY_EXACT);
  ASSERT_TRUE(Plan(req, &under).ok());
  EXPECT_NEAR(under.primary().summary().weighted_length(), kLengthB, 1e-9);

  req.set_strategy(pb::STRATEGY_MOST_LIKELY);
  req.set_use_prior(true);
  pb::PlanResponse asked_prior;
  ASSERT_TRUE(Plan(req, &asked_prior).ok());
  EXPECT_FALSE(asked_prior.has_belief());
  EXPECT_NEAR(asked_prior.primary().summary().planning_length(), kLengthA, 1e-9);

  // MAP_K has no meaning under a belief.
  req.set_use_prior(false);
  req.set_strategy(pb::STRATEGY_MAP_K);
  EXPECT_EQ(Plan(req, &under).error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // ResetBelief: back to the prior.
  pb::ResetBeliefResponse reset;
  ASSERT_TRUE(Reset(id, nullptr, &reset).ok());
  EXPECT_FALSE(reset.belief().active());
  EXPECT_EQ(reset.belief().generation(), obs.belief().generation() + 1);
  EXPECT_DOUBLE_EQ(reset.belief().hypotheses(0).weight(), 0.6);
  req.set_strategy(pb::STRATEGY_MOST_LIKELY);
  ASSERT_TRUE(Plan(req, &under).ok());
  EXPECT_FALSE(under.has_belief());
  EXPECT_NEAR(under.primary().summary().planning_length(), kLengthA, 1e-9);
}

TEST_F(MissionServiceTest, BadObservationsAreRejectedAndChangeNothing) {
  const std::string id = WorldSession();
  pb::ObserveResponse resp;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &resp).ok());
  const std::string stored = StoredState(id);
  struct Case {
    const char* what;
    pb::ObserveRequest request;
    grpc::StatusCode code;
    const char* message;
  };
  std::vector<Case> cases;
  cases.push_back({"outside", ObserveAt(id, 8, 4, {{1, 1}, {10, 0}}),
                   grpc::StatusCode::INVALID_ARGUMENT, "free_cells[1] (row 10, col 0) is outside"});
  cases.push_back({"negative", ObserveAt(id, 8, 4, {}, {{-1, 3}}),
                   grpc::StatusCode::INVALID_ARGUMENT, "blocked_cells[0]"});
  cases.push_back({"contradiction", ObserveAt(id, 8, 4, {{3, 3}}, {{3, 3}}),
                   grpc::StatusCode::INVALID_ARGUMENT, "(row 3, col 3)"});
  cases.push_back({"robot blocked", ObserveAt(id, 8, 4, {}, {{8, 4}}),
                   grpc::StatusCode::INVALID_ARGUMENT, "the robot stands there"});
  pb::ObserveRequest bad_char = ObserveAt(id, 8, 4);
  pb::ObservedPatch* p = bad_char.add_patches();
  *p->mutable_top_left() = MakeCell(0, 0);
  p->add_rows("..#");
  p->add_rows(".x.");
  cases.push_back({"patch char", bad_char, grpc::StatusCode::INVALID_ARGUMENT,
                   "patches[0].rows[1] character 1"});
  // A newline in a patch row is escaped in the message (and so in the log line): it cannot
  // forge a log line.
  pb::ObserveRequest newline = ObserveAt(id, 8, 4);
  p = newline.add_patches();
  *p->mutable_top_left() = MakeCell(0, 0);
  p->add_rows(".\nINFO forged");
  cases.push_back({"patch newline", newline, grpc::StatusCode::INVALID_ARGUMENT,
                   "patches[0].rows[0] character 1: unknown character '\\n'"});
  pb::ObserveRequest patch_out = ObserveAt(id, 8, 4);
  p = patch_out.add_patches();
  *p->mutable_top_left() = MakeCell(9, 8);
  p->add_rows("?..");
  cases.push_back({"patch outside", patch_out, grpc::StatusCode::INVALID_ARGUMENT,
                   "patches[0].rows[0] character 2"});
  pb::ObserveRequest no_corner = ObserveAt(id, 8, 4);
  no_corner.add_patches()->add_rows("..");
  cases.push_back({"patch corner", no_corner, grpc::StatusCode::INVALID_ARGUMENT,
                   "patches[0].top_left is required"});
  pb::ObserveRequest no_robot = ObserveAt(id, 8, 4);
  no_robot.clear_robot();
  cases.push_back({"no robot", no_robot, grpc::StatusCode::INVALID_ARGUMENT, "robot is required"});
  pb::ObserveRequest world_out = ObserveAt(id, 8, 4);
  world_out.mutable_robot_world()->set_x(-3);
  cases.push_back({"robot world", world_out, grpc::StatusCode::INVALID_ARGUMENT, "robot_world"});
  pb::ObserveRequest eps_one = ObserveAt(id, 8, 4);
  eps_one.set_mismatch_factor(1.0);
  cases.push_back({"eps 1", eps_one, grpc::StatusCode::INVALID_ARGUMENT, "mismatch_factor"});
  pb::ObserveRequest eps_nan = ObserveAt(id, 8, 4);
  eps_nan.set_mismatch_factor(std::nan(""));
  cases.push_back({"eps nan", eps_nan, grpc::StatusCode::INVALID_ARGUMENT, "mismatch_factor"});
  pb::ObserveRequest goal_robot = ObserveAt(id, 8, 4, {{7, 7}});
  AskPlan(&goal_robot, 8, 4);
  cases.push_back({"goal = robot", goal_robot, grpc::StatusCode::INVALID_ARGUMENT,
                   "plan.goal (row 8, col 4) equals the robot cell"});
  pb::ObserveRequest goal_blocked = ObserveAt(id, 8, 4, {}, {{8, 6}});
  AskPlan(&goal_blocked, 8, 6);
  cases.push_back({"goal blocked", goal_blocked, grpc::StatusCode::FAILED_PRECONDITION,
                   "plan.goal (row 8, col 6) is known blocked"});
  pb::ObserveRequest map_k = ObserveAt(id, 8, 4, {{7, 7}});
  AskPlan(&map_k, 0, 9, pb::STRATEGY_MAP_K);
  cases.push_back({"map k", map_k, grpc::StatusCode::INVALID_ARGUMENT, "plan.strategy"});
  pb::ObserveRequest gamma = ObserveAt(id, 8, 4, {{7, 7}});
  AskPlan(&gamma, 0, 9);
  gamma.mutable_plan()->mutable_options()->set_gamma(0.5);
  cases.push_back({"gamma", gamma, grpc::StatusCode::INVALID_ARGUMENT, "plan.options.gamma"});
  for (const Case& c : cases) {
    pb::ObserveResponse r;
    grpc::Status st = Observe(c.request, &r);
    EXPECT_EQ(st.error_code(), c.code) << c.what << ": " << st.error_message();
    EXPECT_THAT(st.error_message(), HasSubstr(c.message)) << c.what;
    EXPECT_EQ(st.error_message().find('\n'), std::string::npos) << c.what;
    EXPECT_EQ(StoredState(id), stored) << c.what << " changed the session";
  }
  EXPECT_EQ(Observe(ObserveAt(std::string(32, 'f'), 1, 1), &resp).error_code(),
            grpc::StatusCode::NOT_FOUND);
  const std::string empty = CreateSession();
  EXPECT_EQ(Observe(ObserveAt(empty, 1, 1), &resp).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

TEST_F(MissionServiceTest, KnownCellsAreBoundedPerSession) {
  StopServer();
  ServerConfig config = TestConfig();
  config.limits.max_observed_cells = 3;
  StartServer(config);
  const std::string id = WorldSession();
  pb::ObserveResponse resp;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 3}}), &resp).ok());  // 2 known.
  const std::string stored = StoredState(id);
  grpc::Status st = Observe(ObserveAt(id, 8, 4, {{7, 3}, {7, 4}}), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-observed-cells"));
  EXPECT_EQ(StoredState(id), stored);
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{7, 4}}), &resp).ok());  // 3: at the bound is fine.
  EXPECT_EQ(resp.belief().known_cells(), 3);
}

TEST_F(MissionServiceTest, MismatchFactorAtCreationResetAndUpload) {
  pb::CreateSessionRequest bad;
  bad.set_rows(4);
  bad.set_cols(4);
  bad.set_mismatch_factor(-0.1);
  pb::CreateSessionResponse created;
  grpc::Status st = UnaryCall(*stub_, &Stub::CreateSession, bad, &created);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("mismatch_factor"));

  const double eps = 0.25;
  const std::string id = WorldSession(&eps);
  pb::GetSessionResponse got;
  ASSERT_TRUE(Get(id, &got).ok());
  EXPECT_DOUBLE_EQ(got.session().mismatch_factor(), 0.25);
  pb::ResetBeliefResponse reset;
  const double bad_eps = 1.5;
  EXPECT_EQ(Reset(id, &bad_eps, &reset).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const double zero = 0;
  ASSERT_TRUE(Reset(id, &zero, &reset).ok());
  EXPECT_DOUBLE_EQ(reset.belief().mismatch_factor(), 0.0);
  // The session's eps is what the next observation uses.
  pb::ObserveResponse resp;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &resp).ok());
  EXPECT_DOUBLE_EQ(resp.belief().hypotheses(0).weight(), 0.0);
  // A new map set drops the belief.
  const std::uint64_t generation = resp.belief().generation();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  pb::BeliefInfo after = BeliefOf(id);
  EXPECT_FALSE(after.active());
  EXPECT_EQ(after.known_cells(), 0);
  EXPECT_EQ(after.generation(), generation + 1);
  EXPECT_DOUBLE_EQ(after.mismatch_factor(), 0.0);  // eps is the session's, it stays.
}

TEST_F(MissionServiceTest, GetSessionShowsTheKnownOverlayWhenAsked) {
  const std::string id = WorldSession();
  pb::ObserveResponse resp;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}, {{9, 5}}), &resp).ok());
  pb::GetSessionRequest req;
  req.set_session_id(id);
  req.set_include_known_rows(true);
  pb::GetSessionResponse got;
  ASSERT_TRUE(UnaryCall(*stub_, &Stub::GetSession, req, &got).ok());
  const pb::BeliefInfo& b = got.session().belief();
  ASSERT_EQ(b.known_rows_size(), 10);
  EXPECT_EQ(b.known_rows(8), "????..????");
  EXPECT_EQ(b.known_rows(9), "?????#????");
  EXPECT_EQ(b.known_rows(0), "??????????");
  EXPECT_EQ(got.session().hypotheses(0).rows_size(), 0);  // Hypothesis rows were not asked for.
}

// Every move of `path` is legal in `truth` (8-connected, no corner cutting) and starts and ends
// where it should.
void ExpectLegalDrive(const pb::SimulateMissionResponse& r, const std::vector<std::string>& truth) {
  ASSERT_GE(r.driven_path_size(), 2);
  EXPECT_EQ(r.driven_path(0).row(), r.start().row());
  EXPECT_EQ(r.driven_path(0).col(), r.start().col());
  const pb::Cell& end = r.driven_path(r.driven_path_size() - 1);
  EXPECT_EQ(end.row(), r.goal().row());
  EXPECT_EQ(end.col(), r.goal().col());
  auto free = [&](int row, int col) { return truth[row][col] == '.'; };
  double length = 0;
  for (int k = 1; k < r.driven_path_size(); ++k) {
    const pb::Cell& a = r.driven_path(k - 1);
    const pb::Cell& b = r.driven_path(k);
    const int dr = b.row() - a.row(), dc = b.col() - a.col();
    ASSERT_TRUE(std::abs(dr) <= 1 && std::abs(dc) <= 1 && (dr != 0 || dc != 0)) << k;
    ASSERT_TRUE(free(b.row(), b.col())) << "step " << k << " enters a blocked cell";
    if (dr != 0 && dc != 0) {
      EXPECT_TRUE(free(a.row(), b.col()) && free(b.row(), a.col())) << "corner cut at " << k;
      length += kSqrt2Test;
    } else {
      length += 1;
    }
  }
  EXPECT_NEAR(r.driven_length(), length, 1e-9);
  EXPECT_EQ(r.steps(), r.driven_path_size() - 1);
}

TEST_F(MissionServiceTest, SimulatedMissionsDriveLegallyInTheTrueWorld) {
  const std::string id = WorldSession();
  const std::string stored = StoredState(id);
  // The truth is neither hypothesis: (8,5) open as in B, (9,5) blocked as in neither.
  const std::vector<std::string> truth = WallRows(false, true);
  const pb::Strategy strategies[] = {pb::STRATEGY_FREESPACE,   pb::STRATEGY_MOST_LIKELY,
                                     pb::STRATEGY_PESSIMISTIC, pb::STRATEGY_FUSED,
                                     pb::STRATEGY_EXACT,       pb::STRATEGY_AUTO};
  for (int radius : {1, 3}) {
    for (pb::Strategy s : strategies) {
      pb::SimulateMissionRequest req;
      req.set_session_id(id);
      for (const std::string& row : truth) req.mutable_truth()->add_rows(row);
      *req.mutable_start() = MakeCell(0, 0);
      *req.mutable_goal() = MakeCell(0, 9);
      req.set_sensor_radius(radius);
      req.set_strategy(s);
      pb::SimulateMissionResponse r;
      grpc::Status st = Simulate(req, &r);
      ASSERT_TRUE(st.ok()) << pb::Strategy_Name(s) << ": " << st.error_message();
      SCOPED_TRACE(r.strategy_label() + " radius " + std::to_string(radius));
      EXPECT_TRUE(r.reached_goal());
      EXPECT_FALSE(r.step_bound_hit());
      ExpectLegalDrive(r, truth);
      EXPECT_NEAR(r.optimal_length(), kLengthB, 1e-9);  // The truth's own optimum, via (8,5).
      EXPECT_GE(r.ratio(), 1 - 1e-12);
      EXPECT_NEAR(r.ratio(), r.driven_length() / r.optimal_length(), 1e-12);
      EXPECT_EQ(r.final_weights_size(), 2);
      ASSERT_GE(r.trace_size(), 1);
      EXPECT_EQ(r.trace(0).step(), 0);
      for (const pb::HypothesisDeath& d : r.deaths()) {
        EXPECT_GE(d.index(), 0);
        EXPECT_LT(d.index(), 2);
        EXPECT_EQ(d.name(), d.index() == 0 ? "A" : "B");
      }
    }
  }
  EXPECT_EQ(StoredState(id), stored);  // A simulation changes nothing in the session.
}

TEST_F(MissionServiceTest, SimulateMissionRejectsBadRequests) {
  const std::string id = WorldSession();
  auto base = [&] {
    pb::SimulateMissionRequest req;
    req.set_session_id(id);
    for (const std::string& row : WallRows(false, true)) req.mutable_truth()->add_rows(row);
    *req.mutable_start() = MakeCell(0, 0);
    *req.mutable_goal() = MakeCell(0, 9);
    return req;
  };
  pb::SimulateMissionResponse r;
  pb::SimulateMissionRequest short_truth = base();
  short_truth.mutable_truth()->mutable_rows()->RemoveLast();
  grpc::Status st = Simulate(short_truth, &r);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("truth"));
  pb::SimulateMissionRequest map_k = base();
  map_k.set_strategy(pb::STRATEGY_MAP_K);
  EXPECT_EQ(Simulate(map_k, &r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  pb::SimulateMissionRequest radius = base();
  radius.set_sensor_radius(65);
  st = Simulate(radius, &r);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("sensor_radius"));
  pb::SimulateMissionRequest blocked = base();
  *blocked.mutable_goal() = MakeCell(9, 5);  // Blocked in the truth.
  EXPECT_EQ(Simulate(blocked, &r).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  pb::SimulateMissionRequest eps = base();
  eps.set_mismatch_factor(1);
  EXPECT_EQ(Simulate(eps, &r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // The step bound is reported, not an error.
  pb::SimulateMissionRequest bound = base();
  bound.set_step_bound(3);
  ASSERT_TRUE(Simulate(bound, &r).ok());
  EXPECT_TRUE(r.step_bound_hit());
  EXPECT_FALSE(r.reached_goal());
  EXPECT_EQ(r.steps(), 3);
}

TEST_F(MissionServiceTest, MissionStrategiesRunAsThemselvesOrAreRefusedByName) {
  const std::string id = WorldSession();
  const std::string stored = StoredState(id);
  auto simulate = [&](pb::Strategy s) {
    pb::SimulateMissionRequest req;
    req.set_session_id(id);
    for (const std::string& row : WallRows(false, true)) req.mutable_truth()->add_rows(row);
    *req.mutable_start() = MakeCell(0, 0);
    *req.mutable_goal() = MakeCell(0, 9);
    req.set_strategy(s);
    return req;
  };
  // Every strategy SimulateMission accepts runs as itself: its label names it.
  const std::pair<pb::Strategy, const char*> accepted[] = {
      {pb::STRATEGY_UNSPECIFIED, "fused(1.0)"},
      {pb::STRATEGY_FUSED, "fused(1.0)"},
      {pb::STRATEGY_FREESPACE, "freespace"},
      {pb::STRATEGY_MOST_LIKELY, "most_likely"},
      {pb::STRATEGY_PESSIMISTIC, "pessimistic"},
      {pb::STRATEGY_EXACT, "exact"},
      {pb::STRATEGY_AUTO, "auto"}};
  pb::SimulateMissionResponse r;
  for (const auto& [s, label] : accepted) {
    grpc::Status st = Simulate(simulate(s), &r);
    ASSERT_TRUE(st.ok()) << pb::Strategy_Name(s) << ": " << st.error_message();
    EXPECT_EQ(r.strategy_label(), label);
  }
  // Any other is refused with a message that names it, by SimulateMission and by Observe.
  const std::pair<int, const char*> refused[] = {{pb::STRATEGY_OPTIMISTIC, "STRATEGY_OPTIMISTIC"},
                                                 {pb::STRATEGY_MAP_K, "STRATEGY_MAP_K"},
                                                 {pb::STRATEGY_EVALUATED, "STRATEGY_EVALUATED"},
                                                 {42, "42"}};
  for (const auto& [value, name] : refused) {
    grpc::Status st = Simulate(simulate(pb::Strategy(value)), &r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_THAT(st.error_message(), HasSubstr(name));
    pb::ObserveRequest obs = ObserveAt(id, 0, 0);
    AskPlan(&obs, 0, 9, pb::Strategy(value));
    pb::ObserveResponse o;
    st = Observe(obs, &o);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_THAT(st.error_message(), HasSubstr("plan.strategy: "));
    EXPECT_THAT(st.error_message(), HasSubstr(name));
  }
  EXPECT_EQ(StoredState(id), stored);  // Refused Observes changed nothing.
  // Plan keeps one request meaningful on the prior and under a belief: there OPTIMISTIC plans
  // FREESPACE and the response says so.
  pb::ObserveResponse o;
  ASSERT_TRUE(Observe(ObserveAt(id, 0, 0), &o).ok());
  pb::PlanRequest plan = PlanRequestFor(id, 0, 0, 0, 9);
  plan.set_strategy(pb::STRATEGY_OPTIMISTIC);
  pb::PlanResponse p;
  grpc::Status st = Plan(plan, &p);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(p.primary().strategy(), pb::STRATEGY_FREESPACE);
  EXPECT_EQ(p.primary().label(), "freespace");
  plan.set_strategy(pb::STRATEGY_EVALUATED);
  st = Plan(plan, &p);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("STRATEGY_EVALUATED"));
}

}  // namespace
}  // namespace rescueplan::server::testing
