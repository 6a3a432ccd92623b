// Unit tests of rescueplan_api's strict JSON parser (api::ParseJsonStrict), which the client's
// manifest reader and the HTTP gateway both use.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rescueplan/api/json.h"
#include "rescueplan/v1/manifest.pb.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::api {
namespace {

using ::testing::HasSubstr;
namespace pb = ::rescueplan::v1;

TEST(ParseJsonStrictTest, AcceptsKnownFieldsInBothSpellings) {
  pb::PlanRequest r;
  ASSERT_TRUE(
      ParseJsonStrict(R"({"session_id": "x", "start": {"row": 2}, "goal": {"col": 3}})", &r).ok());
  EXPECT_EQ(r.session_id(), "x");
  EXPECT_EQ(r.start().row(), 2);
  EXPECT_EQ(r.goal().col(), 3);
  ASSERT_TRUE(ParseJsonStrict(R"({"sessionId": "y"})", &r).ok());
  EXPECT_EQ(r.session_id(), "y");
  EXPECT_FALSE(r.has_start());  // Cleared first: nothing of the previous parse is left.
}

TEST(ParseJsonStrictTest, RejectsUnknownKeysAndSyntaxErrors) {
  pb::PlanRequest r;
  const Status typo = ParseJsonStrict(R"({"strat": 1})", &r);
  EXPECT_EQ(typo.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(typo.message(), HasSubstr("strat"));
  EXPECT_EQ(ParseJsonStrict("{", &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseJsonStrict(R"({"": 1})", &r).code(), StatusCode::kInvalidArgument);
}

// protobuf 3.21 accepts `"": {}` inside an element of a repeated field and files it as an unknown
// field (the manifest fuzzer's finding); the strict parser names where it is and leaves the message
// empty.
TEST(ParseJsonStrictTest, RejectsAnEmptyKeyInANestedObject) {
  rescueplan::v1::Manifest m;
  const Status s = ParseJsonStrict(R"({"hypotheses": [{"weight": 1}, {"weight": 0, "": {}}]})", &m);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("hypotheses[1]: a key names no field"));
  EXPECT_EQ(m.hypotheses_size(), 0);
  pb::ObserveRequest o;
  const Status cell = ParseJsonStrict(R"({"blocked_cells": [{"row": 1, "": {}}]})", &o);
  EXPECT_THAT(cell.message(), HasSubstr("blockedCells[0]: a key names no field"));
  // In a singular nested object protobuf rejects the empty key itself.
  pb::PlanRequest r;
  EXPECT_EQ(ParseJsonStrict(R"({"start": {"": {}}})", &r).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rescueplan::api
