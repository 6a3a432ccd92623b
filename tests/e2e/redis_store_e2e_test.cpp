// End to end with --store redis://: real rescueplan-server replicas on one private redis-server
// (free loopback port, no persistence). Replicas behave as one service; a round-robin client
// keeps working while one replica is killed (failures only UNAVAILABLE, few, and no acknowledged
// upload lost); with Redis stopped or stalled (SIGSTOP) calls are UNAVAILABLE (within
// --store-timeout-ms when stalled) and health NOT_SERVING, and after Redis is back the service is
// whole again.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "redis_process.h"
#include "server_process.h"
#include "store_e2e_client.h"

namespace rescueplan::e2e {
namespace {

using ::testing::HasSubstr;
constexpr int kRedisRows = 16, kRedisCols = 20;

class RedisStoreE2eTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(redis_.Start(&error)) << error;
  }
  void TearDown() override {
    if (::testing::Test::HasFailure())
      for (auto& r : replicas_) std::cerr << "--- replica log:\n" << r->Log();
  }
  // Starts one more replica; its stub through a channel of its own.
  std::unique_ptr<pb::PlannerService::Stub> StartReplica(std::vector<std::string> extra = {}) {
    replicas_.push_back(std::make_unique<ServerProcess>());
    std::string error;
    std::vector<std::string> args = {
        "--store", redis_.url(), "--workers", "2", "--store-probe-interval-ms", "200"};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_TRUE(replicas_.back()->Start(RESCUEPLAN_SERVER_BIN, args, &error)) << error;
    return pb::PlannerService::NewStub(Channel(*replicas_.back()));
  }
  static std::shared_ptr<grpc::Channel> Channel(const ServerProcess& p) {
    return grpc::CreateChannel(p.address(), grpc::InsecureChannelCredentials());
  }
  // Polls the health service until it reports `want` (up to 10 s).
  static bool WaitForHealth(const std::shared_ptr<grpc::Channel>& channel, int want) {
    for (int i = 0; i < 100; ++i) {
      if (HealthStatus(channel) == want) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  rescueplan::testing::RedisProcess redis_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

TEST_F(RedisStoreE2eTest, UploadThroughOnePlanThroughAnotherDeleteThroughAThird) {
  auto one = StartReplica();
  auto two = StartReplica();
  auto three = StartReplica();
  std::string id;
  ASSERT_TRUE(CreateSession(one.get(), kRedisRows, kRedisCols, "shared", &id).ok());
  const auto maps = RandomMaps(kRedisRows, kRedisCols, 3, 11);
  grpc::Status st = Upload(two.get(), id, maps, false);
  ASSERT_TRUE(st.ok()) << st.error_message();
  pb::PlanResponse via_three, via_one;
  ASSERT_TRUE(PlanCorners(three.get(), id, kRedisRows, kRedisCols, &via_three).ok());
  ASSERT_TRUE(PlanCorners(one.get(), id, kRedisRows, kRedisCols, &via_one).ok());
  EXPECT_EQ(via_three.session_generation(), 1u);
  EXPECT_EQ(via_three.primary().summary().weighted_length(),
            via_one.primary().summary().weighted_length());
  pb::SessionInfo info;
  ASSERT_TRUE(GetSession(three.get(), id, &info).ok());
  EXPECT_EQ(RowsOf(info), RowsOf(maps));
  // An append through replica one extends what replica two stored.
  ASSERT_TRUE(Upload(one.get(), id, RandomMaps(kRedisRows, kRedisCols, 1, 12), true).ok());
  ASSERT_TRUE(GetSession(two.get(), id, &info).ok());
  EXPECT_EQ(info.generation(), 2u);
  EXPECT_EQ(info.hypotheses_size(), 4);
  {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    pb::DeleteSessionRequest req;
    req.set_session_id(id);
    pb::DeleteSessionResponse resp;
    ASSERT_TRUE(three->DeleteSession(&ctx, req, &resp).ok());
  }
  EXPECT_EQ(GetSession(one.get(), id, &info).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(RedisStoreE2eTest, ARoundRobinLoadLosesNothingAcknowledgedWhenAReplicaIsKilled) {
  auto survivor = StartReplica();
  StartReplica();
  ServerProcess& victim = *replicas_[1];
  grpc::ChannelArguments args;
  args.SetLoadBalancingPolicyName("round_robin");
  auto channel =
      grpc::CreateCustomChannel("ipv4:" + replicas_[0]->address() + "," + replicas_[1]->address(),
                                grpc::InsecureChannelCredentials(), args);
  auto stub = pb::PlannerService::NewStub(channel);

  struct Acked {
    std::vector<TextHypothesis> maps;
    std::uint64_t generation = 0;
  };
  std::mutex mu;
  std::map<std::string, Acked> acked;
  std::vector<grpc::Status> failures;
  std::atomic<int> acked_count{0};
  constexpr int kThreads = 3, kIterations = 20;
  auto note_failure = [&](const grpc::Status& st) {
    std::lock_guard<std::mutex> lock(mu);
    failures.push_back(st);
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kIterations; ++i) {
        std::string id;
        grpc::Status st = CreateSession(stub.get(), kRedisRows, kRedisCols, "load", &id);
        if (!st.ok()) {
          note_failure(st);
          continue;
        }
        Acked a{RandomMaps(kRedisRows, kRedisCols, 2, std::uint32_t(1000 * t + i)), 0};
        st = Upload(stub.get(), id, a.maps, false, &a.generation);
        if (!st.ok()) {
          note_failure(st);
          continue;
        }
        {
          std::lock_guard<std::mutex> lock(mu);
          acked[id] = a;
        }
        ++acked_count;
        pb::PlanResponse plan;
        st = PlanCorners(stub.get(), id, kRedisRows, kRedisCols, &plan);
        if (!st.ok()) note_failure(st);
      }
    });
  }
  // Kill the second replica once a third of the uploads are acknowledged (bounded wait).
  for (int i = 0; i < 600 && acked_count < kThreads * kIterations / 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::string victim_log = victim.Log();
  EXPECT_EQ(victim.Stop(SIGKILL), 128 + SIGKILL);
  for (auto& t : threads) t.join();

  // Round robin did use both replicas before the kill.
  EXPECT_THAT(victim_log, HasSubstr("rpc UploadHypotheses"));
  EXPECT_THAT(replicas_[0]->Log(), HasSubstr("rpc UploadHypotheses"));
  // Only calls caught by the kill failed, and as UNAVAILABLE.
  EXPECT_LE(int(failures.size()), kThreads * 3);
  for (const grpc::Status& st : failures)
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_GE(int(acked.size()), kThreads * kIterations - kThreads * 3);
  // The survivor serves every acknowledged upload, cell for cell.
  for (const auto& [id, a] : acked) {
    SCOPED_TRACE("session " + id);
    pb::SessionInfo info;
    grpc::Status st = GetSession(survivor.get(), id, &info);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(info.generation(), a.generation);
    EXPECT_EQ(RowsOf(info), RowsOf(a.maps));
    pb::PlanResponse plan;
    EXPECT_TRUE(PlanCorners(survivor.get(), id, kRedisRows, kRedisCols, &plan).ok());
  }
}

TEST_F(RedisStoreE2eTest, RedisDownIsUnavailableAndNotServingThenFullServiceAfter) {
  auto stub = StartReplica();
  auto channel = Channel(*replicas_[0]);
  std::string id;
  ASSERT_TRUE(CreateSession(stub.get(), kRedisRows, kRedisCols, "before", &id).ok());
  ASSERT_TRUE(Upload(stub.get(), id, RandomMaps(kRedisRows, kRedisCols, 2, 5), false).ok());
  EXPECT_EQ(HealthStatus(channel), 1);  // SERVING.

  redis_.Stop();
  std::string other;
  grpc::Status st = CreateSession(stub.get(), kRedisRows, kRedisCols, "during", &other);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(st.error_message(), HasSubstr("unreachable"));
  pb::SessionInfo info;
  EXPECT_EQ(GetSession(stub.get(), id, &info).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(Upload(stub.get(), id, RandomMaps(kRedisRows, kRedisCols, 1, 6), false).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(WaitForHealth(channel, 2)) << "health never reported NOT_SERVING";

  std::string error;
  ASSERT_TRUE(redis_.Restart(&error)) << error;
  EXPECT_TRUE(WaitForHealth(channel, 1)) << "health never reported SERVING again";
  // A test Redis keeps nothing across its restart (see docs/deploy.md: Redis persistence).
  EXPECT_EQ(GetSession(stub.get(), id, &info).error_code(), grpc::StatusCode::NOT_FOUND);
  ASSERT_TRUE(CreateSession(stub.get(), kRedisRows, kRedisCols, "after", &id).ok());
  const auto maps = RandomMaps(kRedisRows, kRedisCols, 2, 7);
  ASSERT_TRUE(Upload(stub.get(), id, maps, false).ok());
  pb::PlanResponse plan;
  EXPECT_TRUE(PlanCorners(stub.get(), id, kRedisRows, kRedisCols, &plan).ok());
  ASSERT_TRUE(GetSession(stub.get(), id, &info).ok());
  EXPECT_EQ(RowsOf(info), RowsOf(maps));
}

TEST_F(RedisStoreE2eTest, AStalledRedisIsUnavailableWithinTheTimeoutAndNotServingUntilItWakes) {
  auto stub = StartReplica({"--store-timeout-ms", "500"});
  auto channel = Channel(*replicas_[0]);
  std::string id;
  ASSERT_TRUE(CreateSession(stub.get(), kRedisRows, kRedisCols, "before", &id).ok());
  const auto maps = RandomMaps(kRedisRows, kRedisCols, 2, 5);
  ASSERT_TRUE(Upload(stub.get(), id, maps, false).ok());
  ASSERT_EQ(HealthStatus(channel), 1);
  ASSERT_GT(redis_.pid(), 0);
  // SIGSTOP keeps Redis' socket open and its connections accepted, but nothing is answered: the
  // stall of the issue, not an outage. SIGCONT on every path out of this block.
  struct Resume {
    pid_t pid;
    ~Resume() { kill(pid, SIGCONT); }
  } resume{redis_.pid()};
  kill(redis_.pid(), SIGSTOP);
  pb::SessionInfo info;
  const auto start = std::chrono::steady_clock::now();
  pb::GetSessionRequest req;
  req.set_session_id(id);
  pb::GetSessionResponse resp;
  grpc::Status st =
      UnaryCall(*stub, &pb::PlannerService::Stub::GetSession, req, &resp, std::chrono::seconds(20));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr(redis_.url()));
  EXPECT_THAT(st.error_message(), HasSubstr("--store-timeout-ms"));
  EXPECT_LT(seconds, 1.5) << "GetSession waited for the stalled Redis";
  std::string other;
  st = CreateSession(stub.get(), kRedisRows, kRedisCols, "during", &other);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  // Health answers at once (it never waits for the store) and says NOT_SERVING.
  EXPECT_TRUE(WaitForHealth(channel, 2)) << "health never reported NOT_SERVING";
  kill(redis_.pid(), SIGCONT);
  EXPECT_TRUE(WaitForHealth(channel, 1)) << "health never reported SERVING again";
  ASSERT_TRUE(GetSession(stub.get(), id, &info).ok());
  EXPECT_EQ(info.generation(), 1u);
  EXPECT_EQ(RowsOf(info), RowsOf(maps));
  std::vector<pb::SessionInfo> all;
  ASSERT_TRUE(ListAll(stub.get(), &all).ok());
  EXPECT_EQ(all.size(), 1u) << "the CreateSession refused during the stall ran afterwards";
}

}  // namespace
}  // namespace rescueplan::e2e
