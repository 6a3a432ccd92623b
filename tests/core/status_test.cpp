// Tests of Status and Result (status.h): a Result holds a value or an error, never an OK status
// without a value, and reading the value of an error aborts loudly in every build type. Also
// OrNeverStop (stop.h), the stop check a search polls.
#include "rescueplan/core/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "rescueplan/core/stop.h"

namespace rescueplan {
namespace {

Result<int> Half(int v) {
  if (v % 2 != 0) return Status::InvalidArgument("odd value " + std::to_string(v));
  return v / 2;
}

TEST(ResultTest, HoldsAValueOrAnError) {
  Result<int> ok = Half(8);
  ASSERT_TRUE(ok.ok());
  EXPECT_TRUE(ok.status().ok());
  EXPECT_EQ(ok.value(), 4);
  EXPECT_EQ(*ok, 4);
  Result<int> bad = Half(3);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().ToString(), "INVALID_ARGUMENT: odd value 3");
}

TEST(ResultTest, MovesItsValueOut) {
  Result<std::unique_ptr<int>> r = std::make_unique<int>(7);
  ASSERT_TRUE(r.ok());
  std::unique_ptr<int> p = std::move(r).value();
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(*p, 7);
}

TEST(ResultTest, AnOkStatusWithoutValueBecomesAnInternalError) {
  Result<int> r = Status::Ok();
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInternal);
  EXPECT_NE(r.status().message().find("OK status"), std::string::npos) << r.status().ToString();
}

TEST(ResultDeathTest, ValueOfAnErrorAbortsAndPrintsTheStatus) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const Result<int> bad = Half(5);
  EXPECT_DEATH((void)bad.value(),
               "Result::value\\(\\) called on an error: INVALID_ARGUMENT: odd value 5");
  EXPECT_DEATH((void)*bad, "INVALID_ARGUMENT: odd value 5");
  Result<std::string> none = Status::NotFound("no such map");
  EXPECT_DEATH((void)none->size(), "NOT_FOUND: no such map");
  EXPECT_DEATH((void)std::move(none).value(), "NOT_FOUND: no such map");
  Result<int> empty = Status::Ok();
  EXPECT_DEATH((void)empty.value(), "INTERNAL: a Result was built from an OK status");
}

TEST(StatusTest, NamesEveryCode) {
  EXPECT_EQ(Status::Ok().ToString(), "OK");
  EXPECT_STREQ(StatusCodeName(StatusCode::kResourceExhausted), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(Status::Cancelled("gone").ToString(), "CANCELLED: gone");
}

TEST(StopTest, AnEmptyCheckBecomesOneSharedNeverStop) {
  const StopCheck empty;
  const StopCheck& a = OrNeverStop(empty);
  EXPECT_TRUE(a().ok());
  EXPECT_EQ(&a, &OrNeverStop(StopCheck())) << "one shared object, not a copy per call";
  const StopCheck cancel = [] { return Status::Cancelled("gone"); };
  EXPECT_EQ(&OrNeverStop(cancel), &cancel) << "a given check is passed through";
  EXPECT_EQ(OrNeverStop(cancel)().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace rescueplan
