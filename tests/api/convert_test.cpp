// Unit tests of rescueplan_api's conversions (no server, no gRPC calls): the status mapping,
// plan options, cell layers.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rescueplan/api/convert.h"
#include "rescueplan/api/grpc_status.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::api {
namespace {

using ::testing::HasSubstr;

TEST(GrpcStatusTest, StatusMappingIsOneToOne) {
  const std::pair<StatusCode, grpc::StatusCode> table[] = {
      {StatusCode::kOk, grpc::StatusCode::OK},
      {StatusCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {StatusCode::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
      {StatusCode::kNotFound, grpc::StatusCode::NOT_FOUND},
      {StatusCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {StatusCode::kDeadlineExceeded, grpc::StatusCode::DEADLINE_EXCEEDED},
      {StatusCode::kCancelled, grpc::StatusCode::CANCELLED},
      {StatusCode::kInternal, grpc::StatusCode::INTERNAL},
      {StatusCode::kUnavailable, grpc::StatusCode::UNAVAILABLE},
  };
  for (const auto& [core, grpc_code] : table) {
    grpc::Status st = ToGrpcStatus(Status(core, "why"));
    EXPECT_EQ(st.error_code(), grpc_code) << StatusCodeName(core);
    if (core != StatusCode::kOk) {
      EXPECT_EQ(st.error_message(), "why");
    }
  }
}

// ToPlanOptions(o) succeeds with these values.
void ExpectPlanOptions(const pb::PlanOptions& o, const Limits& limits, double gamma,
                       Connectivity connectivity, Heuristic heuristic, RepairRule repair,
                       bool allow_corner_cutting) {
  Result<PlanOptions> p = ToPlanOptions(o, limits);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->gamma, gamma);
  EXPECT_EQ(p->search.connectivity, connectivity);
  EXPECT_EQ(p->search.heuristic, heuristic);
  EXPECT_EQ(p->repair, repair);
  EXPECT_EQ(p->search.allow_corner_cutting, allow_corner_cutting);
}

TEST(ConvertTest, PlanOptionsDefaultsAndRejections) {
  Limits limits;
  pb::PlanOptions o;
  ExpectPlanOptions(o, limits, 1.0, Connectivity::kEight, Heuristic::kMoveModel, RepairRule::kLocal,
                    false);
  o.set_gamma(1.2);
  o.set_connectivity(pb::CONNECTIVITY_FOUR);
  o.set_heuristic(pb::HEURISTIC_EUCLIDEAN);
  o.set_repair(pb::REPAIR_RULE_REPLAN);
  o.set_allow_corner_cutting(true);
  ExpectPlanOptions(o, limits, 1.2, Connectivity::kFour, Heuristic::kEuclidean, RepairRule::kReplan,
                    true);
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

TEST(ConvertTest, BadRowCharacterNamesItAndEveryAcceptedOne) {
  SessionGeometry g{1, 3};
  pb::CellLayer rows;
  rows.add_rows(".x#");
  Result<Grid> bad = ToGrid(rows, g, "fixed");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("fixed row 0 col 1"));
  EXPECT_THAT(bad.status().message(), HasSubstr("'x'"));
  EXPECT_THAT(bad.status().message(), HasSubstr(AcceptedCellChars()));
  pb::CellLayer outside;
  auto* c = outside.add_blocked_cells();
  c->set_row(1);
  c->set_col(2);
  EXPECT_THAT(ToGrid(outside, g, "fixed").status().message(), HasSubstr("(row 1, col 2)"));
}

}  // namespace
}  // namespace rescueplan::api
