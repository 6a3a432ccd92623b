// WatchSession: the bounded subscriber queue and hub on their own (deterministic: a
// fake transport whose writes never complete), then the RPC: delivery to two subscribers in
// order, ends on delete, the slow-subscriber rule, cancel, and shutdown with open streams.
#include <gmock/gmock.h>

#include <thread>

#include "rescueplan/server/store/memory_session_store.h"
#include "mission_fixture.h"
#include "rescueplan/server/rpc/session_events.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

// A transport that records writes and completes them only when told.
class FakeSubscriber final : public QueuedSubscriber {
 public:
  explicit FakeSubscriber(std::size_t bound) : QueuedSubscriber(bound) {}
  std::vector<std::uint64_t> written;      // Sequences, in write order.
  std::vector<std::uint64_t> generations;  // Their belief generations.
  int finishes = 0;
  grpc::Status status;

 protected:
  void DoWrite(const pb::SessionEvent& e) override {
    written.push_back(e.sequence());
    generations.push_back(e.belief_changed().belief().generation());
  }
  void DoFinish(const grpc::Status& s) override {
    ++finishes;
    status = s;
  }
};

pb::SessionEvent BeliefEvent(std::uint64_t generation) {
  pb::SessionEvent e;
  e.mutable_belief_changed()->mutable_belief()->set_generation(generation);
  return e;
}

TEST(SessionEventHubTest, ASubscriberThatNeverCompletesAWriteIsEndedAtTheBound) {
  SessionEventHub hub;
  auto slow = std::make_shared<FakeSubscriber>(2);
  auto fast = std::make_shared<FakeSubscriber>(2);
  ASSERT_TRUE(hub.Subscribe("s", slow, nullptr));
  ASSERT_TRUE(hub.Subscribe("s", fast, nullptr));
  hub.Publish("s", BeliefEvent(1));  // Slow: in flight, never done.
  fast->WriteDone(true);
  hub.Publish("s", BeliefEvent(2));  // Slow: queued 1.
  fast->WriteDone(true);
  hub.Publish("s", BeliefEvent(3));  // Slow: queued 2 (the bound).
  fast->WriteDone(true);
  EXPECT_EQ(slow->queued(), 2u);
  EXPECT_EQ(slow->finishes, 0);
  hub.Publish("s", BeliefEvent(4));  // Slow: one more: it is ending, the queue is dropped.
  fast->WriteDone(true);
  EXPECT_EQ(slow->queued(), 0u);
  EXPECT_EQ(slow->finishes, 0);  // Not while its write is in flight.
  slow->WriteDone(true);
  EXPECT_EQ(slow->finishes, 1);
  EXPECT_EQ(slow->status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(slow->status.error_message(), HasSubstr("--watch-queue-events"));
  EXPECT_EQ(slow->written, (std::vector<std::uint64_t>{1}));
  // The one that keeps up got everything, in order, and goes on.
  EXPECT_EQ(fast->written, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_FALSE(fast->finished());
  // Closing drains and ends with an `ended` event and OK.
  hub.Publish("s", BeliefEvent(5));
  hub.Close("s", pb::WATCH_END_REASON_SESSION_DELETED);
  fast->WriteDone(true);
  EXPECT_EQ(fast->written, (std::vector<std::uint64_t>{1, 2, 3, 4, 5, 6}));
  fast->WriteDone(true);
  EXPECT_EQ(fast->finishes, 1);
  EXPECT_TRUE(fast->status.ok());
  hub.Unsubscribe("s", slow.get());
  hub.Unsubscribe("s", fast.get());
  EXPECT_EQ(hub.subscriber_count(), 0u);
}

TEST(SessionEventHubTest, CurrentStateComesFirstAndShutdownEndsEveryone) {
  SessionEventHub hub;
  EXPECT_EQ(hub.Publish("s", BeliefEvent(1)), 0u);  // Nobody ever watched "s": dropped.
  auto first = std::make_shared<FakeSubscriber>(8);
  ASSERT_TRUE(hub.Subscribe("s", first, nullptr));
  EXPECT_EQ(hub.Publish("s", BeliefEvent(7)), 1u);
  EXPECT_EQ(hub.Publish("s", pb::SessionEvent()), 2u);  // Not a belief event: current stays 7.
  auto sub = std::make_shared<FakeSubscriber>(4);
  pb::SessionEvent stale = BeliefEvent(3);  // Read before subscribing: older than what was sent.
  ASSERT_TRUE(hub.Subscribe("s", sub, &stale));
  ASSERT_EQ(sub->written, (std::vector<std::uint64_t>{2}));      // The latest sequence so far.
  EXPECT_EQ(sub->generations, (std::vector<std::uint64_t>{7}));  // Not the stale 3.
  hub.Publish("s", BeliefEvent(8));
  sub->WriteDone(true);
  EXPECT_EQ(sub->written, (std::vector<std::uint64_t>{2, 3}));
  hub.Publish("s", BeliefEvent(9));  // Queued behind the write in flight.
  hub.Shutdown();
  EXPECT_EQ(sub->finishes, 0);
  sub->WriteDone(true);
  EXPECT_EQ(sub->finishes, 1);
  EXPECT_EQ(sub->status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(sub->written.size(), 2u);  // Shutdown drops what was queued.
  EXPECT_FALSE(hub.Subscribe("s", std::make_shared<FakeSubscriber>(4), nullptr));
}

// The store tells its listener about every session it erases for expiry (so the service ends
// their watches and drops their cached fields), lazily or by the sweep, but not about deletes.
TEST(SessionExpiryTest, TheListenerHearsEveryExpiredSessionOnce) {
  MemorySessionStore::Clock::time_point now{};
  MemorySessionStore store(api::Limits(), [&] { return now; });
  std::vector<std::string> heard;
  store.SetExpiryListener([&](const std::string& id) { heard.push_back(id); });
  auto a = store.Create("", "a", {4, 4}, 10);
  auto b = store.Create("", "b", {4, 4}, 20);
  auto c = store.Create("", "c", {4, 4}, 10);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_TRUE(store.Delete("", c->id).ok());
  now += std::chrono::seconds(15);
  EXPECT_EQ(store.Get("", a->id).status().code(), StatusCode::kNotFound);  // Lazily.
  EXPECT_EQ(heard, (std::vector<std::string>{a->id}));
  now += std::chrono::seconds(10);
  EXPECT_EQ(store.SweepExpired(), 1);  // By the sweep.
  EXPECT_EQ(heard, (std::vector<std::string>{a->id, b->id}));
  EXPECT_EQ(store.SweepExpired(), 0);
  EXPECT_EQ(heard.size(), 2u);
}

class WatchTest : public MissionFixture {
 protected:
  std::unique_ptr<grpc::ClientReader<pb::SessionEvent>> Watch(grpc::ClientContext* ctx,
                                                              const std::string& id) {
    pb::WatchSessionRequest req;
    req.set_session_id(id);
    req.set_send_current(true);
    SetDeadline(ctx);
    return stub_->WatchSession(ctx, req);
  }

  // Waits (bounded) until the hub has `n` subscribers.
  bool WaitForSubscribers(std::size_t n) {
    for (int i = 0; i < 2000; ++i) {
      if (server_->service().events().subscriber_count() == n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
};

TEST_F(WatchTest, TwoSubscribersSeeEveryChangeAndPlanInOrder) {
  const std::string id = WorldSession();
  grpc::ClientContext c1, c2;
  auto r1 = Watch(&c1, id);
  auto r2 = Watch(&c2, id);
  pb::SessionEvent e;
  for (auto* r : {r1.get(), r2.get()}) {  // The current state first: both are subscribed.
    ASSERT_TRUE(r->Read(&e));
    EXPECT_EQ(e.belief_changed().reason(), pb::BELIEF_CHANGE_REASON_CURRENT);
    EXPECT_FALSE(e.belief_changed().belief().active());
  }
  pb::ObserveResponse obs;
  ASSERT_TRUE(Observe(ObserveAt(id, 8, 4, {{8, 5}}), &obs).ok());
  pb::ObserveRequest with_plan = ObserveAt(id, 8, 4, {}, {{9, 5}});
  AskPlan(&with_plan, 0, 9);
  ASSERT_TRUE(Observe(with_plan, &obs).ok());
  pb::ResetBeliefResponse reset;
  ASSERT_TRUE(Reset(id, nullptr, &reset).ok());
  ASSERT_TRUE(Delete(id).ok());
  for (auto* r : {r1.get(), r2.get()}) {
    std::vector<pb::SessionEvent> got;
    while (got.size() < 10 && r->Read(&e)) got.push_back(e);
    ASSERT_EQ(got.size(), 5u);
    for (std::size_t k = 1; k < got.size(); ++k)
      EXPECT_EQ(got[k].sequence(), got[k - 1].sequence() + 1);
    EXPECT_EQ(got[0].belief_changed().reason(), pb::BELIEF_CHANGE_REASON_OBSERVE);
    EXPECT_EQ(got[0].belief_changed().changed_cells(), 2);
    EXPECT_EQ(got[0].belief_changed().robot().col(), 4);
    EXPECT_EQ(got[1].belief_changed().reason(), pb::BELIEF_CHANGE_REASON_OBSERVE);
    EXPECT_EQ(got[1].belief_changed().belief().generation(), obs.belief().generation());
    ASSERT_TRUE(got[2].has_plan());
    EXPECT_EQ(got[2].plan().belief().belief_generation(), obs.belief().generation());
    EXPECT_EQ(got[2].plan().primary().planning_path_size(),
              obs.plan().primary().planning_path_size());
    EXPECT_EQ(got[3].belief_changed().reason(), pb::BELIEF_CHANGE_REASON_RESET);
    EXPECT_EQ(got[4].ended().reason(), pb::WATCH_END_REASON_SESSION_DELETED);
    EXPECT_EQ(got[4].session_id(), id);
  }
  EXPECT_TRUE(r1->Finish().ok());
  EXPECT_TRUE(r2->Finish().ok());
  EXPECT_TRUE(WaitForSubscribers(0));
}

TEST_F(WatchTest, UnknownSessionIsNotFound) {
  grpc::ClientContext ctx;
  auto r = Watch(&ctx, "00000000000000000000000000000000");
  pb::SessionEvent e;
  EXPECT_FALSE(r->Read(&e));
  EXPECT_EQ(r->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(WatchTest, CancelledWatchIsCleanedUp) {
  const std::string id = WorldSession();
  grpc::ClientContext ctx;
  auto r = Watch(&ctx, id);
  pb::SessionEvent e;
  ASSERT_TRUE(r->Read(&e));
  ASSERT_TRUE(WaitForSubscribers(1));
  ctx.TryCancel();
  while (r->Read(&e)) {
  }
  EXPECT_EQ(r->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(WaitForSubscribers(0));
}

TEST_F(WatchTest, SubscriberThatDoesNotReadIsEndedWithResourceExhausted) {
  // Over TCP, where a client that does not read stops the server's writes (flow control).
  StopServer();
  ServerConfig config = TestConfig();
  config.watch_queue_events = 1;
  StartServer(config);
  const std::string id = WorldSession();
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);  // Keep the receive window at its initial size.
  auto channel =
      grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args);
  auto stub = pb::PlannerService::NewStub(channel);
  grpc::ClientContext ctx;
  SetDeadline(&ctx);
  pb::WatchSessionRequest req;
  req.set_session_id(id);
  auto reader = stub->WatchSession(&ctx, req);
  ASSERT_TRUE(WaitForSubscribers(1));
  // Large events, published straight into the hub, until the subscriber overflows (bounded).
  pb::SessionEvent big;
  for (int k = 0; k < 4000; ++k)
    *big.mutable_plan()->mutable_primary()->add_planning_path() = MakeCell(k % 10, k % 7);
  int published = 0;
  for (; published < 2000 && server_->service().events().overflows() == 0; ++published)
    server_->service().events().Publish(id, big);
  ASSERT_EQ(server_->service().events().overflows(), 1u) << "after " << published << " events";
  // Now read what was sent: consecutive events from 1, then RESOURCE_EXHAUSTED.
  pb::SessionEvent e;
  std::uint64_t expected = 1;
  int read = 0;
  while (read < published && reader->Read(&e)) {
    EXPECT_EQ(e.sequence(), expected++);
    ++read;
  }
  EXPECT_LT(read, published);
  grpc::Status st = reader->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("fell behind"));
  EXPECT_TRUE(WaitForSubscribers(0));
}

TEST_F(WatchTest, ShutdownEndsOpenWatchesWithoutWaitingForTheGrace) {
  const std::string id = WorldSession();
  grpc::ClientContext ctx;
  auto r = Watch(&ctx, id);
  pb::SessionEvent e;
  ASSERT_TRUE(r->Read(&e));
  // A grace as long as the call's deadline: if shutdown waited for the watch, the stream would
  // end by cancellation (CANCELLED) or by its deadline, not UNAVAILABLE.
  stub_.reset();
  server_->Shutdown(std::chrono::seconds(60));
  while (r->Read(&e)) {
  }
  EXPECT_EQ(r->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(server_->service().events().subscriber_count(), 0u);
}

}  // namespace
}  // namespace rescueplan::server::testing
