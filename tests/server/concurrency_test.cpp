// Concurrency, TTL expiry, deadlines, cancellation and shutdown of the service.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <condition_variable>
#include <future>
#include <map>
#include <mutex>
#include <thread>

#include "generic_call.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

// A serpentine maze, n x n: a wall in every 4th column with a gap alternately at the bottom and
// the top, so A* from (0,0) to the far side must expand most of the grid. `variant` adds one
// random obstacle inside the first corridor (it never cuts the way).
std::string SerpentineCells(int n, int variant) {
  std::string cells(std::size_t(n) * n, '\0');
  for (int c = 3, wall = 0; c < n; c += 4, ++wall) {
    for (int r = 0; r < n; ++r) cells[std::size_t(r) * n + c] = 1;
    const int gap = wall % 2 == 0 ? n - 1 : 0;
    cells[std::size_t(gap) * n + c] = 0;
  }
  if (variant > 0) cells[std::size_t(n / 2) * n + std::size_t(variant)] = 1;
  return cells;
}

class ConcurrencyTest : public ServiceFixture {
 protected:
  // A session with three serpentine hypotheses of n x n cells; the goal is (0, n - 1).
  std::string BigSession(int n) {
    const std::string id = CreateSession(n, n);
    std::vector<pb::UploadHypothesesRequest> msgs(3);
    for (int v = 0; v < 3; ++v) {
      if (v == 0) msgs[0].set_session_id(id);
      msgs[v].mutable_hypothesis()->set_name("serpentine" + std::to_string(v));
      msgs[v].mutable_hypothesis()->set_weight(v == 0 ? 0.4 : 0.3);
      msgs[v].mutable_hypothesis()->set_cells(SerpentineCells(n, v));
    }
    grpc::Status st = UploadMessages(msgs);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return id;
  }

  // A plan across a fresh BigSession(kBig) with baselines: long enough to be cut short.
  pb::PlanRequest BigPlanRequest();

  // The workers are free again: a plan on a small session works.
  void ExpectASmallPlanWorks() {
    const std::string small = CreateSession();
    ASSERT_TRUE(Upload(small, DefaultHypotheses()).ok());
    pb::PlanResponse resp;
    EXPECT_TRUE(Plan(PlanRequestFor(small, 0, 0, 0, 9), &resp).ok());
  }
};

constexpr int kBig = 601;  // Walls at columns 3, 7, ..., 599; column 600 is free.

pb::PlanRequest ConcurrencyTest::BigPlanRequest() {
  pb::PlanRequest req = PlanRequestFor(BigSession(kBig), 0, 0, 0, kBig - 1);
  req.set_include_baselines(true);
  return req;
}

// A Plan call through the async stub, started by the constructor; `done` holds its status once
// it finished.
struct AsyncPlan {
  AsyncPlan(Stub* stub, const pb::PlanRequest& request) : req(request) {
    SetDeadline(&ctx);
    stub->async()->Plan(&ctx, &req, &resp, [this](grpc::Status s) { finished.set_value(s); });
  }
  pb::PlanRequest req;
  pb::PlanResponse resp;
  grpc::ClientContext ctx;
  std::promise<grpc::Status> finished;
  std::future<grpc::Status> done = finished.get_future();
};

// Holds every worker of the service with a job that waits until Release(), so jobs queued
// meanwhile deterministically wait. Released (at the latest) when it goes out of scope.
class WorkerHold {
 public:
  explicit WorkerHold(PlannerService& service) : pool_(service.pool()) {
    for (int i = 0; i < pool_.threads(); ++i)
      EXPECT_TRUE(pool_.TrySubmit([this] {
        std::unique_lock<std::mutex> lock(mu_);
        ++holding_;
        cv_.notify_all();
        cv_.wait(lock, [this] { return released_; });
        --holding_;
        cv_.notify_all();
      }));
    std::unique_lock<std::mutex> lock(mu_);
    EXPECT_TRUE(cv_.wait_for(lock, 60s, [this] { return holding_ == pool_.threads(); }));
  }
  // Waits for the holding jobs to leave, as they touch this object.
  ~WorkerHold() {
    Release();
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return holding_ == 0; });
  }

  void Release() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
    cv_.notify_all();
  }
  // True once `n` jobs wait in the pool's queue (polled; bounded by `timeout`).
  bool WaitQueued(int n, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (pool_.queued() < n) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(1ms);
    }
    return true;
  }
  // True once a job queued now has run, i.e. every job queued before it started (bounded).
  bool WaitIdle(std::chrono::milliseconds timeout) {
    auto ran = std::make_shared<std::promise<void>>();
    std::future<void> f = ran->get_future();
    if (!pool_.TrySubmit([ran] { ran->set_value(); })) return false;
    return f.wait_for(timeout) == std::future_status::ready;
  }

 private:
  WorkerPool& pool_;
  std::mutex mu_;
  std::condition_variable cv_;
  int holding_ = 0;
  bool released_ = false;
};

TEST_F(ConcurrencyTest, TimeBudgetStopsTheSearchWithDeadlineExceeded) {
  pb::PlanRequest req = BigPlanRequest();
  req.set_time_limit_ms(1);
  pb::PlanResponse resp;
  grpc::Status st = Plan(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_THAT(st.error_message(), HasSubstr("time budget"));
  ExpectASmallPlanWorks();
}

TEST_F(ConcurrencyTest, CallDeadlineOfOneMillisecondIsDeadlineExceeded) {
  pb::PlanResponse resp;
  EXPECT_EQ(Plan(BigPlanRequest(), &resp, 1ms).error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ExpectASmallPlanWorks();
}

// A GetSession started while every worker is held: whether it answered within `wait`, and that
// health (on the callback threads) answered SERVING meanwhile. The call completes once the
// holder lets the workers go (the caller's WorkerHold), and its status is returned in *status.
bool GetSessionAnswersWhileWorkersAreHeld(PlannerService& service, pb::PlannerService::Stub* stub,
                                          const std::shared_ptr<grpc::Channel>& channel,
                                          const std::string& id, grpc::Status* status) {
  pb::GetSessionRequest req;
  req.set_session_id(id);
  pb::GetSessionResponse resp;
  grpc::ClientContext ctx;
  SetDeadline(&ctx);
  std::promise<grpc::Status> done;
  std::future<grpc::Status> answered = done.get_future();
  bool answered_early = false;
  {
    WorkerHold hold(service);
    stub->async()->GetSession(&ctx, &req, &resp, [&done](grpc::Status st) { done.set_value(st); });
    std::string health;
    const grpc::Status h = RawUnary(channel, "/grpc.health.v1.Health/Check", "", &health);
    EXPECT_TRUE(h.ok()) << h.error_message();
    EXPECT_EQ(health, std::string("\x08\x01", 2));  // status: SERVING
    answered_early = answered.wait_for(500ms) == std::future_status::ready;
  }
  EXPECT_EQ(answered.wait_for(60s), std::future_status::ready);
  *status = answered.get();
  return answered_early;
}

// A durable store's reads may block (file or network I/O, a whole map set decoded on a cache
// miss), so the service makes them on a worker, never on a gRPC callback thread: with every worker
// held, a GetSession on a SQLite session waits while health still answers. The memory store's
// reads take short locks only: there GetSession answers at once.
TEST_F(ConcurrencyTest, DurableStoreReadsWaitForAWorkerNotTheCallbackThreads) {
  const std::string memory_id = CreateSession();
  ASSERT_TRUE(Upload(memory_id, DefaultHypotheses()).ok());
  grpc::Status st;
  EXPECT_TRUE(GetSessionAnswersWhileWorkersAreHeld(server_->service(), stub_.get(), channel_,
                                                   memory_id, &st));
  EXPECT_TRUE(st.ok()) << st.error_message();

  char dir[] = "/tmp/rescueplan-offcb-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  StopServer();
  ServerConfig config = TestConfig();
  config.store = std::string("sqlite:") + dir + "/sessions.db";
  StartServer(config);
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  EXPECT_FALSE(
      GetSessionAnswersWhileWorkersAreHeld(server_->service(), stub_.get(), channel_, id, &st));
  EXPECT_TRUE(st.ok()) << st.error_message();
  StopServer();
  std::filesystem::remove_all(dir);
}

TEST_F(ConcurrencyTest, ClientCancelIsCancelled) {
  const pb::PlanRequest req = BigPlanRequest();
  // Every worker is held, so the plan cannot have run (let alone finished) when the cancel
  // lands: the answer is CANCELLED, never OK.
  WorkerHold hold(server_->service());
  AsyncPlan plan(stub_.get(), req);
  ASSERT_TRUE(hold.WaitQueued(1, 60s));  // The plan's job waits behind the hold.
  plan.ctx.TryCancel();
  ASSERT_EQ(plan.done.wait_for(60s), std::future_status::ready);
  const grpc::Status st = plan.done.get();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::CANCELLED) << st.error_message();
  EXPECT_FALSE(plan.resp.has_primary());
  // Released, the workers run the cancelled plan (its stop check ends it) and are free again.
  hold.Release();
  ASSERT_TRUE(hold.WaitIdle(120s));
  ExpectASmallPlanWorks();
}

TEST_F(ConcurrencyTest, ManyClientsOnOneSessionStayConsistent) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  // Two kinds of upload: 2 or 3 hypotheses. Every plan must see one whole generation.
  const std::vector<TestHypothesis> two = DefaultHypotheses();
  const std::vector<TestHypothesis> three = {{"A", 0.5, WallRows(true, false)},
                                             {"B", 0.25, WallRows(false, false)},
                                             {"C", 0.25, WallRows(false, true)}};
  std::mutex mu;
  std::map<std::uint64_t, int> hypotheses_of_generation = {{1, 2}};
  std::vector<std::pair<std::uint64_t, int>> plans_seen;
  std::atomic<int> unexpected{0};
  auto expect_code = [&](const grpc::Status& st, std::initializer_list<grpc::StatusCode> ok) {
    for (auto c : ok)
      if (st.error_code() == c) return;
    ADD_FAILURE() << "unexpected status " << st.error_code() << ": " << st.error_message();
    unexpected++;
  };
  constexpr int kIterations = 25;
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < kIterations; ++i) {
        pb::UploadHypothesesResponse resp;
        grpc::Status st =
            Upload(id, (i + t) % 2 ? three : two, pb::UPLOAD_MODE_REPLACE, false, &resp);
        expect_code(st, {grpc::StatusCode::OK});
        if (st.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          hypotheses_of_generation[resp.session().generation()] = resp.session().hypotheses_size();
        }
      }
    });
  for (int t = 0; t < 3; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < kIterations; ++i) {
        pb::PlanResponse resp;
        pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
        req.set_include_baselines(i % 5 == 0);
        grpc::Status st = Plan(req, &resp);
        expect_code(st, {grpc::StatusCode::OK});
        if (st.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          plans_seen.emplace_back(resp.session_generation(), resp.primary().hypotheses_size());
        }
        pb::GetSessionResponse g;
        expect_code(Get(id, &g), {grpc::StatusCode::OK});
      }
    });
  // A second session is created, used and deleted meanwhile.
  threads.emplace_back([&] {
    for (int i = 0; i < kIterations; ++i) {
      const std::string other = CreateSession();
      expect_code(Upload(other, two), {grpc::StatusCode::OK});
      pb::PlanResponse resp;
      std::thread deleter([&] { expect_code(Delete(other), {grpc::StatusCode::OK}); });
      expect_code(Plan(PlanRequestFor(other, 0, 0, 0, 9), &resp),
                  {grpc::StatusCode::OK, grpc::StatusCode::NOT_FOUND});
      deleter.join();
    }
  });
  for (auto& th : threads) th.join();
  EXPECT_EQ(unexpected.load(), 0);

  // Every plan used one whole generation: as many hypotheses as that upload stored.
  for (const auto& [generation, n] : plans_seen) {
    ASSERT_TRUE(hypotheses_of_generation.count(generation)) << generation;
    EXPECT_EQ(n, hypotheses_of_generation[generation]) << "generation " << generation;
  }
  // Final state: 1 + 2 * kIterations commits, the last upload's hypotheses, weights summing to 1.
  pb::GetSessionResponse final_state;
  ASSERT_TRUE(Get(id, &final_state).ok());
  EXPECT_EQ(final_state.session().generation(), 1u + 2 * kIterations);
  EXPECT_EQ(final_state.session().hypotheses_size(),
            hypotheses_of_generation[final_state.session().generation()]);
  double sum = 0;
  for (const auto& h : final_state.session().hypotheses()) sum += h.weight();
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_EQ(server_->service().store().session_count(), 1);
  EXPECT_EQ(server_->service().store().memory_bytes(), final_state.session().memory_bytes());
}

TEST_F(ConcurrencyTest, IdleSessionExpiresAfterItsTtl) {
  const std::string id = CreateSession(10, 10, 1);
  pb::GetSessionResponse resp;
  ASSERT_TRUE(Get(id, &resp).ok());
  EXPECT_EQ(resp.session().ttl_seconds(), 1u);
  EXPECT_GT(resp.session().expires_unix_ms(), resp.session().created_unix_ms());
  std::this_thread::sleep_for(1300ms);
  grpc::Status st = Get(id, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(st.error_message(), HasSubstr("expired"));
}

class SweepTest : public ServiceFixture {
 protected:
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.sweep_interval_ms = 50;
    StartServer(c);
  }
};

TEST_F(SweepTest, TheSweepDeletesExpiredSessionsWithoutAccess) {
  const std::string id = CreateSession(10, 10, 1);
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  EXPECT_EQ(server_->service().store().session_count(), 1);
  EXPECT_GT(server_->service().store().memory_bytes(), 0);
  for (int i = 0; i < 60 && server_->service().store().session_count() > 0; ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_EQ(server_->service().store().session_count(), 0);
  EXPECT_EQ(server_->service().store().memory_bytes(), 0);
}

class ShutdownTest : public ConcurrencyTest {
 protected:
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.workers = 1;
    StartServer(c);
  }
};

TEST_F(ShutdownTest, ShutdownWithACallInFlightEndsIt) {
  const pb::PlanRequest req = BigPlanRequest();
  // The one worker is held, so the plan is still queued when the server shuts down: it cannot
  // answer OK first. A shutdown without grace closes the transport under the call: the client
  // sees UNAVAILABLE (retry elsewhere or later), which is what a client should get here.
  WorkerHold hold(server_->service());
  AsyncPlan plan(stub_.get(), req);
  ASSERT_TRUE(hold.WaitQueued(1, 60s));  // The plan's job waits behind the hold.
  // Shutdown returns once every call finished, i.e. after the held worker ran the plan's job.
  std::thread shutdown([this] { server_->Shutdown(0ms); });
  const bool answered = plan.done.wait_for(60s) == std::future_status::ready;
  hold.Release();
  shutdown.join();
  ASSERT_TRUE(answered);
  const grpc::Status st = plan.done.get();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_FALSE(plan.resp.has_primary());
}

}  // namespace
}  // namespace rescueplan::server::testing
