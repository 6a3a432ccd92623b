// Unit tests of rescueplan_api's RPC bodies (handlers.h), the cell counts kept at commit and the
// upload assembly, called in-process without a server: what the server's reactors and the
// client's --local run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rescueplan/api/handlers.h"
#include "rescueplan/api/upload_assembler.h"

namespace rescueplan::api {
namespace {

using ::testing::HasSubstr;

// 4 x 4: column 2 blocked in rows 0-1 in both hypotheses (fixed); (2,2) blocked in "a" only, so
// "a" passes the wall through (3,2) and "b" through (2,2).
std::shared_ptr<const MapSet> Maps() {
  MapSetInput in;
  in.rows = 4;
  in.cols = 4;
  Result<Grid> a = Grid::FromText({"..#.", "..#.", "..#.", "...."});
  Result<Grid> b = Grid::FromText({"..#.", "..#.", "....", "...."});
  EXPECT_TRUE(a.ok() && b.ok());
  in.hypotheses.push_back({"a", 0.25, *a});
  in.hypotheses.push_back({"b", 0.75, *b});
  Result<MapSet> m = MapSet::Create(in);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const MapSet>(std::move(m).value());
}

pb::PlanRequest PlanFromTo(int sr, int sc, int gr, int gc) {
  pb::PlanRequest r;
  r.mutable_start()->set_row(sr);
  r.mutable_start()->set_col(sc);
  r.mutable_goal()->set_row(gr);
  r.mutable_goal()->set_col(gc);
  return r;
}

TEST(CountCellsTest, FixedRandomAndPerHypothesisBlockedCells) {
  const CellCounts c = CountCells(*Maps());
  EXPECT_EQ(c.fixed_cells, 2);   // (0,2), (1,2).
  EXPECT_EQ(c.random_cells, 1);  // (2,2).
  EXPECT_EQ(c.blocked_cells, (std::vector<std::int64_t>{3, 2}));
}

TEST(FillSessionInfoTest, ReportsTheCountsKeptInTheSnapshot) {
  SessionSnapshot s;
  s.id = "x";
  s.geometry = {4, 4};
  s.maps = Maps();
  s.counts = std::make_shared<const CellCounts>(CountCells(*s.maps));
  pb::SessionInfo info;
  FillSessionInfo(s, false, &info);
  EXPECT_EQ(info.fixed_cells(), 2);
  EXPECT_EQ(info.random_cells(), 1);
  ASSERT_EQ(info.hypotheses_size(), 2);
  EXPECT_EQ(info.hypotheses(0).blocked_cells(), 3);
  EXPECT_EQ(info.hypotheses(1).blocked_cells(), 2);
  EXPECT_EQ(info.hypotheses(0).rows_size(), 0);
  pb::SessionInfo with_rows;
  FillSessionInfo(s, true, &with_rows);
  ASSERT_EQ(with_rows.hypotheses(0).rows_size(), 4);
  EXPECT_EQ(with_rows.hypotheses(0).rows(2), "..#.");
}

TEST(HandlersTest, SessionChecksNameWhatIsMissing) {
  EXPECT_EQ(RequireSessionId("").code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(RequireSessionId("0123456789abcdef0123456789abcdef").ok());
  // Ids are 32 lower-case hex digits; anything else is refused, quoted and bounded.
  EXPECT_THAT(RequireSessionId("a\nb").message(), HasSubstr("'a\\nb'"));
  EXPECT_THAT(RequireSessionId("a\nb").message(), HasSubstr("'a\\nb'"));
  EXPECT_EQ(RequireSessionId("0123456789ABCDEF0123456789ABCDEF").code(),
            StatusCode::kInvalidArgument);
  const std::string huge(1 << 20, 'x');
  EXPECT_LT(RequireSessionId(huge).message().size(), 120u);
  EXPECT_THAT(RequireSessionId("a\nb").message(), HasSubstr("'a\\nb'"));
  SessionSnapshot empty;
  empty.id = "abc";
  EXPECT_EQ(RequireMaps(empty).code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(RequireMaps(empty).message(), HasSubstr("UploadHypotheses"));
  pb::ListSessionsRequest list;
  EXPECT_EQ(*ToPageSize(list), 100);
  list.set_page_size(1001);
  EXPECT_THAT(ToPageSize(list).status().message(), HasSubstr("page_size"));
}

TEST(HandlersTest, PreparePlanResolvesTheBudgetAgainstTheLimits) {
  Limits limits;
  auto maps = Maps();
  Result<PlanCall> call = PreparePlan(PlanFromTo(0, 0, 0, 3), *maps, limits);
  ASSERT_TRUE(call.ok()) << call.status().ToString();
  EXPECT_EQ(call->budget_ms, limits.default_plan_ms);
  pb::PlanRequest slow = PlanFromTo(0, 0, 0, 3);
  slow.set_time_limit_ms(std::uint32_t(limits.max_plan_ms + 1));
  EXPECT_THAT(PreparePlan(slow, *maps, limits).status().message(), HasSubstr("--max-plan-ms"));
  pb::PlanRequest outside = PlanFromTo(0, 0, 4, 0);
  EXPECT_EQ(PreparePlan(outside, *maps, limits).status().code(), StatusCode::kInvalidArgument);
}

TEST(HandlersTest, EvaluatingThePlannedPathGivesThePlansBound) {
  Limits limits;
  auto maps = Maps();
  pb::PlanRequest request = PlanFromTo(0, 0, 0, 3);
  Result<PlanCall> call = PreparePlan(request, *maps, limits);
  ASSERT_TRUE(call.ok());
  pb::PlanResponse plan;
  ASSERT_TRUE(RunPlan(*call, *maps, false, NeverStop(), &plan).ok());
  EXPECT_EQ(plan.start().col(), 0);
  EXPECT_EQ(plan.goal().col(), 3);
  ASSERT_EQ(plan.hypotheses_size(), 2);
  ASSERT_GT(plan.primary().planning_path_size(), 1);

  pb::EvaluatePathRequest eval;
  *eval.mutable_path() = plan.primary().planning_path();
  Result<EvaluateCall> ecall = PrepareEvaluate(eval, *maps, limits);
  ASSERT_TRUE(ecall.ok()) << ecall.status().ToString();
  pb::EvaluatePathResponse out;
  ASSERT_TRUE(RunEvaluate(*ecall, *maps, false, NeverStop(), &out).ok());
  // B from the evaluation's closeness equals B from the plan's opt paths (algorithms.md §6).
  EXPECT_NEAR(out.evaluation().summary().clairvoyant_bound(), plan.clairvoyant_bound(), 1e-9);
  EXPECT_NEAR(out.evaluation().summary().weighted_length(),
              plan.primary().summary().weighted_length(), 1e-9);
}

TEST(HandlersTest, RunPlanReturnsTheStopChecksStatus) {
  auto maps = Maps();
  Result<PlanCall> call = PreparePlan(PlanFromTo(0, 0, 0, 3), *maps, Limits());
  ASSERT_TRUE(call.ok());
  pb::PlanResponse out;
  const Status s = RunPlan(
      *call, *maps, false, [] { return Status::Cancelled("stopped by the test"); }, &out);
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
}

TEST(HandlersTest, PrepareGenerateUsesTheDefaultBudgetAndTheHypothesisLimit) {
  Limits limits;
  limits.max_hypotheses = 2;
  pb::GenerateHypothesesRequest r;
  r.set_clusters(3);
  EXPECT_EQ(PrepareGenerate(r, {4, 4}, limits).status().code(), StatusCode::kResourceExhausted);
  r.set_clusters(2);
  Result<GenerateCall> call = PrepareGenerate(r, {4, 4}, limits);
  ASSERT_TRUE(call.ok()) << call.status().ToString();
  EXPECT_EQ(call->budget_ms, limits.default_plan_ms);
  Result<MapSet> maps = RunGenerate(*call, NeverStop());
  ASSERT_TRUE(maps.ok()) << maps.status().ToString();
  EXPECT_EQ(maps->rows(), 4);
}

TEST(UploadTest, AppendKeepsTheSessionsHypothesesAndChecksTheLimit) {
  SessionSnapshot current;
  current.id = "s";
  current.geometry = {4, 4};
  current.maps = Maps();
  UploadAssembler upload("s", current.geometry, 64, 1 << 20);
  pb::UploadHypothesesRequest m;
  m.set_session_id("s");
  m.set_mode(pb::UPLOAD_MODE_APPEND);
  m.set_normalise_weights(true);
  m.mutable_hypothesis()->set_name("c");
  m.mutable_hypothesis()->set_weight(1.0);
  for (const char* row : {"....", "....", "#...", "...."}) m.mutable_hypothesis()->add_rows(row);
  ASSERT_TRUE(upload.Add(m).ok());
  ASSERT_TRUE(upload.Finish().ok());
  Limits limits;
  Result<MapSet> maps = BuildUploadedMapSet(upload, current, limits);
  ASSERT_TRUE(maps.ok()) << maps.status().ToString();
  ASSERT_EQ(maps->size(), 3);
  EXPECT_EQ(maps->hypothesis(2).name, "c");
  limits.max_hypotheses = 2;
  Result<MapSet> refused = BuildUploadedMapSet(upload, current, limits);
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(refused.status().message(), HasSubstr("the session is unchanged"));
}

}  // namespace
}  // namespace rescueplan::api
