// End to end with --store sqlite:PATH: the real rescueplan-server binary is killed with SIGKILL
// and restarted on the same file; every acknowledged session comes back with the same id,
// generation, contents (compared through GetSession and Plan) and expiry. A server killed in the
// middle of an upload stream leaves the session's previous map set.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <thread>

#include "server_process.h"
#include "store_e2e_client.h"

namespace rescueplan::e2e {
namespace {

constexpr int kRows = 24, kCols = 30;

class SqliteStoreE2eTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/rescueplan-sqlite-e2e-XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    dir_ = dir;
  }
  void TearDown() override {
    if (::testing::Test::HasFailure()) std::cerr << server_.Log();
    server_.Stop(SIGKILL);
    std::filesystem::remove_all(dir_);
  }
  void StartServer() {
    std::string error;
    ASSERT_TRUE(server_.Start(RESCUEPLAN_SERVER_BIN,
                              {"--store", "sqlite:" + dir_ + "/sessions.db", "--workers", "2"},
                              &error))
        << error;
    channel_ = grpc::CreateChannel(server_.address(), grpc::InsecureChannelCredentials());
    stub_ = pb::PlannerService::NewStub(channel_);
  }

  std::string dir_;
  ServerProcess server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::PlannerService::Stub> stub_;
};

TEST_F(SqliteStoreE2eTest, KillNineThenRestartKeepsEveryAcknowledgedSession) {
  StartServer();
  struct Expected {
    std::vector<TextHypothesis> maps;
    std::uint64_t generation = 0;
    pb::PlanResponse plan;
  };
  std::map<std::string, Expected> expected;
  for (int s = 0; s < 4; ++s) {
    std::string id;
    ASSERT_TRUE(CreateSession(stub_.get(), kRows, kCols, "site " + std::to_string(s), &id).ok());
    Expected& e = expected[id];
    if (s == 3) continue;  // One session stays without maps.
    e.maps = RandomMaps(kRows, kCols, 2 + s, 100 + s);
    grpc::Status st = Upload(stub_.get(), id, e.maps, false, &e.generation);
    ASSERT_TRUE(st.ok()) << st.error_message();
    if (s == 0) {  // A second, appended upload: generation 2, three hypotheses.
      auto more = RandomMaps(kRows, kCols, 1, 7);
      more[0].name = "late";
      st = Upload(stub_.get(), id, more, true, &e.generation);
      ASSERT_TRUE(st.ok()) << st.error_message();
      // An append ORs the session's fixed obstacles (blocked in every hypothesis) into the new one.
      for (int r = 0; r < kRows; ++r)
        for (int c = 0; c < kCols; ++c) {
          bool fixed = true;
          for (const auto& h : e.maps) fixed = fixed && h.rows[r][c] == '#';
          if (fixed) more[0].rows[r][c] = '#';
        }
      e.maps.push_back(more[0]);
      EXPECT_EQ(e.generation, 2u);
    }
    ASSERT_TRUE(PlanCorners(stub_.get(), id, kRows, kCols, &e.plan).ok());
    pb::SessionInfo stored;
    ASSERT_TRUE(GetSession(stub_.get(), id, &stored).ok());
    ASSERT_EQ(RowsOf(stored), RowsOf(e.maps)) << "before the kill";
  }
  std::vector<pb::SessionInfo> before;
  ASSERT_TRUE(ListAll(stub_.get(), &before).ok());
  ASSERT_EQ(before.size(), 4u);

  EXPECT_EQ(server_.Stop(SIGKILL), 128 + SIGKILL);
  StartServer();

  // ListSessions touches nothing: the same records, expiry included, as before the kill. Only
  // memory_bytes may differ: it is the size of this process's decoded copy (vector capacities).
  std::vector<pb::SessionInfo> after;
  ASSERT_TRUE(ListAll(stub_.get(), &after).ok());
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_NEAR(double(after[i].memory_bytes()), double(before[i].memory_bytes()),
                0.05 * double(before[i].memory_bytes()));
    after[i].clear_memory_bytes();
    before[i].clear_memory_bytes();
  }
  for (std::size_t i = 0; i < after.size(); ++i)
    EXPECT_EQ(after[i].SerializeAsString(), before[i].SerializeAsString())
        << before[i].DebugString() << "\nvs\n"
        << after[i].DebugString();
  for (const auto& [id, e] : expected) {
    SCOPED_TRACE("session " + id);
    pb::SessionInfo info;
    ASSERT_TRUE(GetSession(stub_.get(), id, &info).ok());
    EXPECT_EQ(info.generation(), e.generation);
    if (e.maps.empty()) {
      EXPECT_EQ(info.hypotheses_size(), 0);
      continue;
    }
    EXPECT_EQ(RowsOf(info), RowsOf(e.maps));
    pb::PlanResponse plan;
    ASSERT_TRUE(PlanCorners(stub_.get(), id, kRows, kCols, &plan).ok());
    EXPECT_EQ(plan.session_generation(), e.generation);
    ASSERT_GT(plan.primary().planning_path_size(), 0);
    ASSERT_EQ(plan.primary().planning_path_size(), e.plan.primary().planning_path_size());
    for (int i = 0; i < plan.primary().planning_path_size(); ++i)
      EXPECT_EQ(plan.primary().planning_path(i).SerializeAsString(),
                e.plan.primary().planning_path(i).SerializeAsString());
    EXPECT_EQ(plan.primary().summary().weighted_length(),
              e.plan.primary().summary().weighted_length());
  }
}

TEST_F(SqliteStoreE2eTest, AKillDuringAnUploadStreamLeavesTheOldMapSet) {
  StartServer();
  std::string id;
  ASSERT_TRUE(CreateSession(stub_.get(), kRows, kCols, "old", &id).ok());
  const auto old_maps = RandomMaps(kRows, kCols, 2, 1);
  ASSERT_TRUE(Upload(stub_.get(), id, old_maps, false).ok());

  // A slow replacing upload: two of its hypotheses are sent, the stream is never closed.
  {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    pb::UploadHypothesesResponse resp;
    auto writer = stub_->UploadHypotheses(&ctx, &resp);
    const auto new_maps = RandomMaps(kRows, kCols, 2, 2);
    for (std::size_t i = 0; i < new_maps.size(); ++i) {
      pb::UploadHypothesesRequest m;
      if (i == 0) m.set_session_id(id);
      m.mutable_hypothesis()->set_name(new_maps[i].name);
      m.mutable_hypothesis()->set_weight(new_maps[i].weight);
      for (const auto& r : new_maps[i].rows) m.mutable_hypothesis()->add_rows(r);
      ASSERT_TRUE(writer->Write(m));
    }
    // Give the server time to read what was sent (the outcome must not depend on it).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(server_.Stop(SIGKILL), 128 + SIGKILL);
    ctx.TryCancel();
  }
  StartServer();
  pb::SessionInfo info;
  ASSERT_TRUE(GetSession(stub_.get(), id, &info).ok());
  EXPECT_EQ(info.generation(), 1u);
  EXPECT_EQ(RowsOf(info), RowsOf(old_maps));
}

TEST_F(SqliteStoreE2eTest, ASecondServerOnTheSameFileIsRefused) {
  StartServer();
  ServerProcess second;
  std::string error;
  EXPECT_FALSE(
      second.Start(RESCUEPLAN_SERVER_BIN, {"--store", "sqlite:" + dir_ + "/sessions.db"}, &error));
  EXPECT_THAT(error, ::testing::HasSubstr("another rescueplan-server"));
}

}  // namespace
}  // namespace rescueplan::e2e
