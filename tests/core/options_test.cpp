// ValidateOptions: defaults are valid; every bad field is rejected with a message naming it.
#include "rescueplan/core/options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace rescueplan {
namespace {

void ExpectRejected(const PlanOptions& o, const std::string& field) {
  const Status s = ValidateOptions(o);
  ASSERT_FALSE(s.ok()) << field;
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(field), std::string::npos) << s.message();
}

TEST(OptionsTest, DefaultsAreValid) {
  const PlanOptions o;
  EXPECT_TRUE(ValidateOptions(o).ok());
  EXPECT_EQ(o.gamma, 1.0);
  EXPECT_EQ(o.search.connectivity, Connectivity::kEight);
  EXPECT_FALSE(o.search.allow_corner_cutting);
  EXPECT_EQ(o.repair, RepairRule::kLocal);
}

TEST(OptionsTest, Gamma) {
  PlanOptions o;
  for (double bad : {0.5, 0.999999, -1.0, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()}) {
    o.gamma = bad;
    ExpectRejected(o, "gamma");
  }
  o.gamma = 0.5;
  EXPECT_NE(ValidateOptions(o).message().find("0.5"), std::string::npos);  // says what it got
  for (double good : {1.0, 1.2, 1.4, 100.0}) {
    o.gamma = good;
    EXPECT_TRUE(ValidateOptions(o).ok()) << good;
  }
}

TEST(OptionsTest, ExactStateBudget) {
  PlanOptions o;
  o.exact_state_budget = 0;
  ExpectRejected(o, "exact_state_budget");
  o.exact_state_budget = 1;
  EXPECT_TRUE(ValidateOptions(o).ok());
}

TEST(OptionsTest, EnumsOutOfRange) {
  PlanOptions o;
  o.search.connectivity = static_cast<Connectivity>(7);
  ExpectRejected(o, "connectivity");
  o = PlanOptions();
  o.search.heuristic = static_cast<Heuristic>(-1);
  ExpectRejected(o, "heuristic");
  o = PlanOptions();
  o.repair = static_cast<RepairRule>(2);
  ExpectRejected(o, "repair");
  o = PlanOptions();
  o.search.connectivity = Connectivity::kFour;
  o.search.heuristic = Heuristic::kEuclidean;
  o.repair = RepairRule::kReplan;
  o.search.allow_corner_cutting = true;
  EXPECT_TRUE(ValidateOptions(o).ok());
}

TEST(OptionsTest, Names) {
  EXPECT_STREQ(ConnectivityName(Connectivity::kEight), "eight");
  EXPECT_STREQ(ConnectivityName(Connectivity::kFour), "four");
  EXPECT_STREQ(HeuristicName(Heuristic::kMoveModel), "move_model");
  EXPECT_STREQ(HeuristicName(Heuristic::kEuclidean), "euclidean");
  EXPECT_STREQ(RepairRuleName(RepairRule::kLocal), "local");
  EXPECT_STREQ(RepairRuleName(RepairRule::kReplan), "replan");
}

}  // namespace
}  // namespace rescueplan
