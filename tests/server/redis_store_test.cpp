// What only the Redis store has, beyond the contract: two stores on one Redis are two replicas
// of one service (a commit through one is seen by the other, concurrent appends through both are
// never lost), Redis' own expiry drops an untouched session (a real 1 s TTL: the one wait here,
// bounded), a Redis outage is kUnavailable with nothing changed, then full service again, and a
// stalled Redis (SIGSTOP) fails every call within the store timeout and runs none of them late.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <spdlog/spdlog.h>

#include <mutex>
#include <set>
#include <thread>

#include "planner_rpc.h"
#include "rescueplan/server/server.h"
#include "store_backends.h"

namespace rescueplan::server::testing {
namespace {

// The tenant of every call but the isolation test's (the anonymous one of a server without
// tokens).
const std::string kT;

using ::testing::HasSubstr;

// Two stores on one Redis key prefix, with limits of `max_sessions` sessions and 1 MiB: two
// replicas of one service, on a clock the test drives.
struct TwoReplicas {
  explicit TwoReplicas(int max_sessions)
      : a(backend.Options(&clock), StoreLimits(max_sessions, 1 << 20)),
        b(backend.Options(&clock), StoreLimits(max_sessions, 1 << 20)) {}
  RedisBackend backend;
  TestClock clock;
  RedisSessionStore a, b;
};

// Creates a 6 x 6 session through `stub`; its id.
void CreateSixBySixSession(::rescueplan::v1::PlannerService::Stub& stub, std::string* id) {
  namespace pb = ::rescueplan::v1;
  pb::CreateSessionRequest create;
  create.set_rows(6);
  create.set_cols(6);
  pb::CreateSessionResponse created;
  ASSERT_TRUE(rescueplan::testing::UnaryCall(stub, &pb::PlannerService::Stub::CreateSession, create,
                                             &created)
                  .ok());
  *id = created.session().session_id();
}

SessionStore::BuildFn AddOne() {
  return [](const SessionSnapshot& cur) -> Result<api::SessionChange> {
    return api::SessionChange::ReplaceMaps(SmallMaps(cur.maps ? cur.maps->size() + 1 : 1));
  };
}

TEST(RedisStoreTest, AReplicaSeesTheOthersCommitAndRereadsOnlyWhenTheGenerationMoved) {
  TwoReplicas replicas(10);
  RedisSessionStore &a = replicas.a, &b = replicas.b;
  auto s = a.Create(kT, "shared", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_TRUE(b.Update(kT, s->id, AddOne()).ok());
  auto seen = a.Get(kT, s->id);
  ASSERT_TRUE(seen.ok());
  EXPECT_EQ(seen->generation, 1u);
  EXPECT_EQ(seen->maps->size(), 1);
  auto again = a.Get(kT, s->id);
  EXPECT_EQ(again->maps.get(), seen->maps.get());  // Same generation: the cached copy.
  ASSERT_TRUE(b.Update(kT, s->id, AddOne()).ok());
  auto moved = a.Get(kT, s->id);
  EXPECT_EQ(moved->generation, 2u);
  EXPECT_EQ(moved->maps->size(), 2);
  EXPECT_EQ(a.cache().size(), 1);
  ASSERT_TRUE(b.Delete(kT, s->id).ok());
  EXPECT_EQ(a.Get(kT, s->id).status().code(), StatusCode::kNotFound);
}

TEST(RedisStoreTest, ConcurrentAppendsThroughTwoReplicasAreNeverLost) {
  TwoReplicas replicas(10);
  RedisSessionStore &a = replicas.a, &b = replicas.b;
  auto s = a.Create(kT, "contended", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok());
  constexpr int kThreads = 4, kEach = 10;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    RedisSessionStore* store = t % 2 == 0 ? &a : &b;  // Two writers per replica.
    threads.emplace_back([&, store] {
      for (int i = 0; i < kEach; ++i)
        if (!store->Update(kT, s->id, AddOne()).ok()) ++failures;
    });
  }
  for (auto& t : threads) t.join();
  // Each replica lets one of its writers at a time through; across replicas the generation check
  // in Redis makes the loser rebuild. A writer may give up after kUpdateAttempts lost races: then
  // it says so, and nothing it did is stored.
  auto end = b.Get(kT, s->id);
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->generation, std::uint64_t(kThreads * kEach - failures.load()));
  EXPECT_EQ(end->maps->size(), kThreads * kEach - failures.load());
  EXPECT_LE(failures.load(), 2);
}

TEST(RedisStoreTest, RedisExpiresAnUntouchedSessionByItself) {
  RedisBackend backend;
  TestClock frozen;  // Never advanced: the store's own expiry check never fires, only Redis'.
  frozen.unix_ms = WallClockUnixMs();
  const api::Limits limits = StoreLimits(10, 1 << 20);
  RedisSessionStore store(backend.Options(&frozen), limits);
  auto s = store.Create(kT, "brief", SmallGeometry(), 1);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(store.Update(kT, s->id, AddOne()).ok());
  EXPECT_GT(store.memory_bytes(), 0);
  Result<SessionSnapshot> gone = Status::Ok();
  for (int i = 0; i < 40; ++i) {  // Up to 2 s for a 1 s TTL.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::string next;
    auto page = store.List(kT, "", 10, &next);  // Does not touch.
    ASSERT_TRUE(page.ok());
    if (page->empty()) break;
  }
  gone = store.Get(kT, s->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);  // "unknown": the List pruned it.
  EXPECT_EQ(store.session_count(), 0);
  EXPECT_EQ(store.memory_bytes(), 0);  // The total forgot the expired map set.
}

TEST(RedisStoreTest, AnOutageIsUnavailableWithNothingChangedThenServiceResumes) {
  rescueplan::testing::RedisProcess redis;
  std::string error;
  ASSERT_TRUE(redis.Start(&error)) << error;
  RedisSessionStore::Options options;
  options.port = redis.port();
  options.connect_timeout_ms = 500;
  RedisSessionStore store(options, StoreLimits(10, 1 << 20));
  auto s = store.Create(kT, "before", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(store.Ping().ok());
  redis.Stop();
  EXPECT_EQ(store.Ping().code(), StatusCode::kUnavailable);
  auto create = store.Create(kT, "during", SmallGeometry(), 60);
  EXPECT_EQ(create.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(create.status().message(), HasSubstr("unreachable"));
  EXPECT_THAT(create.status().message(),
              HasSubstr("redis://127.0.0.1:" + std::to_string(redis.port())));
  EXPECT_EQ(store.Get(kT, s->id).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.Update(kT, s->id, AddOne()).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.Delete(kT, s->id).code(), StatusCode::kUnavailable);
  std::string next;
  EXPECT_EQ(store.List(kT, "", 10, &next).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(store.SweepExpired(), 0);
  EXPECT_EQ(store.session_count(), -1);
  ASSERT_TRUE(redis.Restart(&error)) << error;  // Empty: no persistence in tests.
  EXPECT_TRUE(store.Ping().ok());
  EXPECT_EQ(store.Get(kT, s->id).status().code(), StatusCode::kNotFound);
  auto after = store.Create(kT, "after", SmallGeometry(), 60);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_TRUE(store.Update(kT, after->id, AddOne()).ok());
}

// Stops a redis-server (SIGSTOP) until Resume or destruction (SIGCONT), so that no failing
// assertion leaves it stopped.
class Stall {
 public:
  explicit Stall(pid_t pid) : pid_(pid) {
    if (pid_ > 0) kill(pid_, SIGSTOP);
  }
  ~Stall() { Resume(); }
  Stall(const Stall&) = delete;
  Stall& operator=(const Stall&) = delete;
  void Resume() {
    if (pid_ > 0) kill(pid_, SIGCONT);
    pid_ = -1;
  }

 private:
  pid_t pid_;
};

TEST(RedisStoreTest, AStalledRedisFailsEveryCallWithinTheTimeoutAndRunsNoneOfThemLate) {
  rescueplan::testing::RedisProcess redis;
  std::string error;
  ASSERT_TRUE(redis.Start(&error)) << error;
  ASSERT_GT(redis.pid(), 0);
  RedisSessionStore::Options options;
  options.port = redis.port();
  options.connect_timeout_ms = options.command_timeout_ms = 300;
  RedisSessionStore store(options, StoreLimits(10, 1 << 20));
  auto s = store.Create(kT, "before", SmallGeometry(), 60);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_TRUE(store.Update(kT, s->id, AddOne()).ok());
  // Each call below must fail UNAVAILABLE, naming the store and the flag, within the timeout
  // (plus scheduling slack: well below two timeouts, so nothing is retried).
  auto expect_timed_out = [&](const char* what, auto call) {
    SCOPED_TRACE(what);
    const auto start = std::chrono::steady_clock::now();
    const Status st = call();
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                        std::chrono::steady_clock::now() - start)
                        .count();
    EXPECT_EQ(st.code(), StatusCode::kUnavailable) << st.ToString();
    EXPECT_THAT(st.message(), HasSubstr(store.url()));
    EXPECT_THAT(st.message(), HasSubstr("did not answer within 300 ms"));
    EXPECT_THAT(st.message(), HasSubstr("--store-timeout-ms"));
    EXPECT_GE(ms, 250);
    EXPECT_LT(ms, 550);
  };
  {
    Stall stall(redis.pid());
    expect_timed_out("Create",
                     [&] { return store.Create(kT, "during", SmallGeometry(), 60).status(); });
    expect_timed_out("Get", [&] { return store.Get(kT, s->id).status(); });
    expect_timed_out("Update", [&] { return store.Update(kT, s->id, AddOne()).status(); });
    expect_timed_out("Delete", [&] { return store.Delete(kT, s->id); });
    expect_timed_out("List", [&] {
      std::string next;
      return store.List(kT, "", 10, &next).status();
    });
    expect_timed_out("Ping", [&] { return store.Ping(); });
  }
  // Redis runs again and reads the Create and the Delete its callers gave up on: it began them
  // past their deadlines, so they changed nothing: the session is there, alone and unchanged.
  ASSERT_TRUE(store.Ping().ok());
  auto after = store.Get(kT, s->id);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(after->generation, 1u);
  EXPECT_EQ(store.session_count(), 1);
  auto next = store.Update(kT, s->id, AddOne());
  ASSERT_TRUE(next.ok()) << next.status().ToString();
  EXPECT_EQ(next->generation, 2u);
}

// docs/deploy.md, "Replicas": an upload that loses a race with another replica's commit is not
// built again; it fails FAILED_PRECONDITION "upload again" and stores nothing. So of APPEND
// uploads racing through two replicas, each lands whole or is refused that way, and the session
// holds exactly the hypotheses of the acknowledged ones.
TEST(RedisStoreTest, RacingAppendUploadsThroughTwoReplicasEachLandWholeOrSayUploadAgain) {
  ASSERT_NE(RedisBackend::Server(), nullptr);
  spdlog::set_level(spdlog::level::warn);  // Not a line per refused upload.
  namespace pb = ::rescueplan::v1;
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.workers = 4;
  config.log_level = "warn";
  config.store = "redis://127.0.0.1:" + std::to_string(RedisBackend::Server()->port());
  auto one = PlannerServer::Start(config);
  auto two = PlannerServer::Start(config);
  ASSERT_TRUE(one.ok() && two.ok());
  auto stub_one = pb::PlannerService::NewStub((*one)->InProcessChannel());
  auto stub_two = pb::PlannerService::NewStub((*two)->InProcessChannel());
  std::string id;
  ASSERT_NO_FATAL_FAILURE(CreateSixBySixSession(*stub_one, &id));
  auto upload = [&](pb::PlannerService::Stub& stub, const std::string& name, bool append) {
    pb::UploadHypothesesRequest m;
    m.set_session_id(id);
    m.set_mode(append ? pb::UPLOAD_MODE_APPEND : pb::UPLOAD_MODE_REPLACE);
    m.set_normalise_weights(true);
    m.mutable_hypothesis()->set_name(name);
    m.mutable_hypothesis()->set_weight(1.0);
    for (int r = 0; r < 6; ++r) m.mutable_hypothesis()->add_rows("......");
    pb::UploadHypothesesResponse response;
    return rescueplan::testing::UploadStream(stub, {m}, &response);
  };
  ASSERT_TRUE(upload(*stub_one, "base", false).ok());
  constexpr int kThreadsPerReplica = 3, kEach = 6;
  std::mutex mu;
  std::set<std::string> landed = {"base"};
  int refused = 0;
  std::vector<std::string> unexpected;
  std::vector<std::thread> threads;
  for (int t = 0; t < 2 * kThreadsPerReplica; ++t) {
    threads.emplace_back([&, t] {
      pb::PlannerService::Stub& stub = t % 2 == 0 ? *stub_one : *stub_two;
      for (int i = 0; i < kEach; ++i) {
        const std::string name = "t" + std::to_string(t) + "i" + std::to_string(i);
        const grpc::Status st = upload(stub, name, true);
        std::lock_guard<std::mutex> lock(mu);
        if (st.ok()) {
          landed.insert(name);
        } else if (st.error_code() == grpc::StatusCode::FAILED_PRECONDITION &&
                   st.error_message().find("nothing was stored, upload again") !=
                       std::string::npos) {
          ++refused;
        } else {
          unexpected.push_back(std::to_string(st.error_code()) + " " + st.error_message());
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_TRUE(unexpected.empty()) << unexpected.front();
  ::testing::Test::RecordProperty("refused_uploads", refused);
  pb::GetSessionRequest get;
  get.set_session_id(id);
  pb::GetSessionResponse got;
  ASSERT_TRUE(
      rescueplan::testing::UnaryCall(*stub_two, &pb::PlannerService::Stub::GetSession, get, &got)
          .ok());
  std::set<std::string> stored;
  for (const auto& h : got.session().hypotheses()) stored.insert(h.name());
  EXPECT_EQ(got.session().hypotheses_size(), int(stored.size())) << "a hypothesis twice";
  EXPECT_EQ(stored, landed);  // Every acknowledged append, and no refused one.
  EXPECT_EQ(got.session().generation(), std::uint64_t(landed.size()));
  EXPECT_EQ(int(landed.size()) - 1 + refused, 2 * kThreadsPerReplica * kEach);
  (*one)->Shutdown(std::chrono::milliseconds(0));
  (*two)->Shutdown(std::chrono::milliseconds(0));
}

// WatchSession on one replica sees what is done through another: the replicas share events
// through Redis pub/sub (RedisSessionStore::Broadcast).
TEST(RedisStoreTest, AWatcherOnOneReplicaSeesObserveAndDeleteDoneThroughAnother) {
  ASSERT_NE(RedisBackend::Server(), nullptr);
  spdlog::set_level(spdlog::level::warn);
  namespace pb = ::rescueplan::v1;
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.workers = 2;
  config.store = "redis://127.0.0.1:" + std::to_string(RedisBackend::Server()->port()) + "/2";
  auto one = PlannerServer::Start(config);
  auto two = PlannerServer::Start(config);
  ASSERT_TRUE(one.ok() && two.ok());
  auto stub_one = pb::PlannerService::NewStub((*one)->InProcessChannel());
  auto stub_two = pb::PlannerService::NewStub((*two)->InProcessChannel());
  std::string id;
  ASSERT_NO_FATAL_FAILURE(CreateSixBySixSession(*stub_one, &id));
  // Two hypotheses; (3, 2) is blocked in the second only, so observing it blocked changes the
  // belief.
  std::vector<pb::UploadHypothesesRequest> messages;
  for (int h = 0; h < 2; ++h) {
    pb::UploadHypothesesRequest m;
    if (h == 0) m.set_session_id(id);
    m.mutable_hypothesis()->set_name("h" + std::to_string(h));
    m.mutable_hypothesis()->set_weight(0.5);
    for (int r = 0; r < 6; ++r)
      m.mutable_hypothesis()->add_rows(r == 3 && h == 1 ? "..#..." : "......");
    messages.push_back(m);
  }
  pb::UploadHypothesesResponse uploaded;
  ASSERT_TRUE(rescueplan::testing::UploadStream(*stub_one, messages, &uploaded).ok());

  // The watcher, on replica two.
  grpc::ClientContext watch;
  rescueplan::testing::SetDeadline(&watch, std::chrono::seconds(20));
  pb::WatchSessionRequest request;
  request.set_session_id(id);
  request.set_send_current(true);
  auto reader = stub_two->WatchSession(&watch, request);
  pb::SessionEvent event;
  ASSERT_TRUE(reader->Read(&event));  // The current belief: the watch is subscribed.
  EXPECT_EQ(event.belief_changed().reason(), pb::BELIEF_CHANGE_REASON_CURRENT);

  // Observe through replica one.
  pb::ObserveRequest observe;
  observe.set_session_id(id);
  observe.mutable_robot()->set_row(3);
  observe.mutable_robot()->set_col(1);
  pb::Cell* seen = observe.add_blocked_cells();
  seen->set_row(3);
  seen->set_col(2);
  pb::ObserveResponse observed;
  grpc::Status st = rescueplan::testing::UnaryCall(*stub_one, &pb::PlannerService::Stub::Observe,
                                                   observe, &observed);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_TRUE(reader->Read(&event)) << "replica two's watcher heard nothing of the Observe";
  ASSERT_TRUE(event.has_belief_changed()) << event.DebugString();
  EXPECT_EQ(event.belief_changed().reason(), pb::BELIEF_CHANGE_REASON_OBSERVE);
  EXPECT_EQ(event.belief_changed().robot().row(), 3);
  EXPECT_EQ(event.belief_changed().changed_cells(), observed.changed_cells());
  EXPECT_EQ(event.belief_changed().belief().generation(), observed.belief().generation());
  EXPECT_EQ(event.session_id(), id);

  // Delete through replica one: the watcher on two is ended, as a local delete would end it.
  pb::DeleteSessionRequest del;
  del.set_session_id(id);
  pb::DeleteSessionResponse deleted;
  ASSERT_TRUE(rescueplan::testing::UnaryCall(*stub_one, &pb::PlannerService::Stub::DeleteSession,
                                             del, &deleted)
                  .ok());
  ASSERT_TRUE(reader->Read(&event)) << "replica two's watcher heard nothing of the delete";
  ASSERT_TRUE(event.has_ended()) << event.DebugString();
  EXPECT_EQ(event.ended().reason(), pb::WATCH_END_REASON_SESSION_DELETED);
  EXPECT_FALSE(reader->Read(&event));
  st = reader->Finish();
  EXPECT_TRUE(st.ok()) << st.error_message();
  (*one)->Shutdown(std::chrono::milliseconds(0));
  (*two)->Shutdown(std::chrono::milliseconds(0));
}

// Pub/sub keeps nothing for a subscriber that was away: when a replica's event feed breaks, its
// watchers are ended with UNAVAILABLE (watch again) instead of silently missing events.
TEST(RedisStoreTest, AWatcherIsEndedWhenTheReplicasEventFeedBreaks) {
  rescueplan::testing::RedisProcess redis;
  std::string error;
  ASSERT_TRUE(redis.Start(&error)) << error;
  spdlog::set_level(spdlog::level::warn);
  namespace pb = ::rescueplan::v1;
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.workers = 2;
  config.store = redis.url();
  auto server = PlannerServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto stub = pb::PlannerService::NewStub((*server)->InProcessChannel());
  pb::CreateSessionRequest create;
  create.set_rows(4);
  create.set_cols(4);
  pb::CreateSessionResponse created;
  ASSERT_TRUE(rescueplan::testing::UnaryCall(*stub, &pb::PlannerService::Stub::CreateSession,
                                             create, &created)
                  .ok());
  grpc::ClientContext watch;
  rescueplan::testing::SetDeadline(&watch, std::chrono::seconds(20));
  pb::WatchSessionRequest request;
  request.set_session_id(created.session().session_id());
  request.set_send_current(true);
  auto reader = stub->WatchSession(&watch, request);
  pb::SessionEvent event;
  ASSERT_TRUE(reader->Read(&event));
  redis.Stop();
  EXPECT_FALSE(reader->Read(&event));
  const grpc::Status st = reader->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("watch again"));
  (*server)->Shutdown(std::chrono::milliseconds(0));
}

TEST(RedisStoreTest, TheSessionLimitHoldsAcrossReplicas) {
  TwoReplicas replicas(3);
  RedisSessionStore &a = replicas.a, &b = replicas.b;
  ASSERT_TRUE(a.Create(kT, "1", SmallGeometry(), 60).ok());
  ASSERT_TRUE(b.Create(kT, "2", SmallGeometry(), 60).ok());
  ASSERT_TRUE(a.Create(kT, "3", SmallGeometry(), 60).ok());
  EXPECT_EQ(b.Create(kT, "4", SmallGeometry(), 60).status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(b.session_count(), 3);
}

}  // namespace
}  // namespace rescueplan::server::testing
