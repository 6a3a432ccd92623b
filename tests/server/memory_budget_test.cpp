// MemoryBudget: reservations count, release on destruction, refuse past the limit with a message
// naming it, and stay counted while an attached object is referenced.
#include "rescueplan/server/memory_budget.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace rescueplan::server {
namespace {

TEST(MemoryBudgetTest, ReservesAndReleases) {
  MemoryBudget budget(1000);
  {
    Result<Reservation> a = budget.Reserve(600, "upload");
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(budget.used(), 600);
    Result<Reservation> b = budget.Reserve(500, "plan workspace");
    ASSERT_FALSE(b.ok());
    EXPECT_EQ(b.status().code(), StatusCode::kResourceExhausted);
    EXPECT_NE(b.status().message().find("plan workspace needs 500 bytes but only 400"),
              std::string::npos)
        << b.status().message();
    EXPECT_NE(b.status().message().find("--max-memory-bytes"), std::string::npos);
    EXPECT_EQ(budget.used(), 600);  // A refused reservation takes nothing.
  }
  EXPECT_EQ(budget.used(), 0);
}

TEST(MemoryBudgetTest, MoveKeepsOneOwner) {
  MemoryBudget budget(100);
  Result<Reservation> a = budget.Reserve(40, "a");
  ASSERT_TRUE(a.ok());
  Reservation moved = std::move(a).value();
  EXPECT_EQ(budget.used(), 40);
  Reservation other;
  other = std::move(moved);
  EXPECT_EQ(budget.used(), 40);
  other.Release();
  other.Release();
  EXPECT_EQ(budget.used(), 0);
}

TEST(MemoryBudgetTest, ResizeGrowsOnlyWithinTheLimit) {
  MemoryBudget budget(100);
  Result<Reservation> r = budget.Reserve(10, "buffer");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->Resize(90, "buffer").ok());
  EXPECT_EQ(budget.used(), 90);
  Status too_much = r->Resize(101, "buffer");
  EXPECT_EQ(too_much.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(r->bytes(), 90);
  EXPECT_EQ(budget.used(), 90);
  EXPECT_TRUE(r->Resize(5, "buffer").ok());
  EXPECT_EQ(budget.used(), 5);
}

TEST(MemoryBudgetTest, AttachedBytesLiveAsLongAsTheObject) {
  MemoryBudget budget(100);
  std::shared_ptr<const int> held;
  {
    Result<Reservation> r = budget.Reserve(70, "map set");
    ASSERT_TRUE(r.ok());
    std::shared_ptr<const int> object =
        Attach(std::make_shared<const int>(7), std::move(r).value());
    held = object;  // A plan still holds it after the session replaced it.
    EXPECT_EQ(*held, 7);
  }
  EXPECT_EQ(budget.used(), 70);
  held.reset();
  EXPECT_EQ(budget.used(), 0);
}

TEST(MemoryBudgetTest, ConcurrentReservationsNeverPassTheLimit) {
  MemoryBudget budget(1000);
  std::atomic<int> granted{0};
  std::vector<std::thread> threads;
  std::vector<Reservation> kept[8];
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 100; ++i) {
        Result<Reservation> r = budget.Reserve(7, "x");
        if (r.ok()) {
          ++granted;
          kept[t].push_back(std::move(r).value());
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(granted.load(), 1000 / 7);
  EXPECT_EQ(budget.used(), (1000 / 7) * 7);
}

}  // namespace
}  // namespace rescueplan::server
