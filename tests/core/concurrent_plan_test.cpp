// The core's concurrency contract, as the server relies on it: one immutable MapSet planned on
// from several threads at once (each with its own thread_local workspaces) gives exactly the
// results of planning alone, and a stop check fed by another thread ends a search. This test is
// also part of the ThreadSanitizer build (tests/CMakeLists.txt, RESCUEPLAN_TSAN_CORE_TESTS).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/strategies.h"

namespace rescueplan {
namespace {

// n x n, `hypotheses` worlds: a shared sprinkling of fixed obstacles plus per-world ones, from a
// small linear congruential generator so the maps are the same everywhere.
MapSet SharedMaps(int n, int hypotheses) {
  std::uint32_t state = 12345;
  auto next = [&state] { return (state = state * 1664525u + 1013904223u) >> 8; };
  MapSetInput in;
  in.rows = n;
  in.cols = n;
  Grid fixed(n, n);
  for (int i = 0; i < n * n / 20; ++i) fixed.SetBlocked(int(next() % (n * n)), true);
  for (int k = 0; k < hypotheses; ++k) {
    Hypothesis h;
    h.weight = 1.0 / hypotheses;
    h.grid = fixed;
    for (int i = 0; i < n * n / 25; ++i) h.grid.SetBlocked(int(next() % (n * n)), true);
    in.hypotheses.push_back(std::move(h));
  }
  for (Hypothesis& h : in.hypotheses) {  // Keep the query corners free.
    h.grid.SetBlocked(0, 0, false);
    h.grid.SetBlocked(n - 1, n - 1, false);
    h.grid.SetBlocked(0, n - 1, false);
    h.grid.SetBlocked(n - 1, 0, false);
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::move(m).value();
}

std::vector<PlanRequest> Requests(int n) {
  std::vector<PlanRequest> out;
  const Cell corners[] = {{0, 0}, {n - 1, n - 1}, {0, n - 1}, {n - 1, 0}};
  for (int i = 0; i < 4; ++i) {
    PlanRequest r;
    r.start = corners[i];
    r.goal = corners[(i + 1) % 4];
    r.strategy.kind = i % 2 == 0 ? StrategyKind::kFused : StrategyKind::kAuto;
    r.strategy.gamma = 1.2;
    r.include_baselines = i == 1;
    r.options.repair = i == 2 ? RepairRule::kReplan : RepairRule::kLocal;
    r.options.exact_state_budget = 200'000;
    out.push_back(r);
  }
  return out;
}

// What must come out the same: every strategy's status, path and L_w.
struct Outcome {
  std::vector<int> codes;
  std::vector<Path> paths;
  std::vector<double> weighted;
  friend bool operator==(const Outcome&, const Outcome&) = default;
};

Outcome Summarise(const Result<PlanReport>& report) {
  Outcome o;
  if (!report.ok()) {
    o.codes.push_back(-int(report.status().code()) - 1);
    return o;
  }
  auto add = [&o](const StrategyResult& r) {
    o.codes.push_back(int(r.status.code()));
    o.paths.push_back(r.planning_path);
    o.weighted.push_back(r.weighted_length);
  };
  add(report->primary);
  for (const StrategyResult& b : report->baselines) add(b);
  return o;
}

TEST(ConcurrentPlan, ThreadsSharingOneMapSetGetTheSerialResults) {
  constexpr int kN = 40, kThreads = 4, kRounds = 2;
  const MapSet maps = SharedMaps(kN, 4);
  const std::vector<PlanRequest> requests = Requests(kN);
  std::vector<Outcome> serial;
  for (const PlanRequest& r : requests) serial.push_back(Summarise(Plan(maps, r)));
  ASSERT_FALSE(serial[1].paths.empty());  // The baselines query found paths.

  std::vector<std::vector<Outcome>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      // Each thread walks the requests in its own rotation, so different searches overlap.
      for (int round = 0; round < kRounds; ++round)
        for (std::size_t i = 0; i < requests.size(); ++i) {
          const std::size_t q = (i + std::size_t(t)) % requests.size();
          if (round == kRounds - 1) got[std::size_t(t)].resize(requests.size());
          Outcome o = Summarise(Plan(maps, requests[q]));
          if (round == kRounds - 1) got[std::size_t(t)][q] = std::move(o);
        }
    });
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t)
    for (std::size_t q = 0; q < requests.size(); ++q)
      EXPECT_TRUE(got[std::size_t(t)][q] == serial[q]) << "thread " << t << ", request " << q;
}

TEST(ConcurrentPlan, AStopCheckFedByAnotherThreadEndsThePlan) {
  constexpr int kN = 64;
  const MapSet maps = SharedMaps(kN, 3);
  PlanRequest r = Requests(kN)[1];  // Auto with every baseline: far more than one poll of work.
  std::mutex mu;
  std::condition_variable cv;
  bool polled = false;
  std::atomic<bool> cancel{false};
  // The first poll (made before the search starts) waits until the other thread cancelled, so
  // the cancel deterministically lands while the plan is under way.
  StopCheck stop = [&]() -> Status {
    {
      std::unique_lock<std::mutex> lock(mu);
      if (!polled) {
        polled = true;
        cv.notify_all();
        cv.wait_for(lock, std::chrono::seconds(60), [&] { return cancel.load(); });
      }
    }
    if (cancel.load()) return Status::Cancelled("cancelled by the test");
    return Status::Ok();
  };
  std::thread canceller([&] {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait_for(lock, std::chrono::seconds(60), [&] { return polled; });
    cancel = true;
    cv.notify_all();
  });
  Result<PlanReport> report = Plan(maps, r, stop);
  canceller.join();
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.status().code(), StatusCode::kCancelled) << report.status().ToString();
}

}  // namespace
}  // namespace rescueplan
