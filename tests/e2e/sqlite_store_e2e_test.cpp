// End to end with --store sqlite:PATH: the real rescueplan-server binary is killed with SIGKILL
// and restarted on the same file; every acknowledged session comes back with the same id,
// generation, contents (compared through GetSession and Plan) and expiry. A server killed in the
// middle of an upload stream leaves the session's previous map set. On a full disk (a small tmpfs
// mounted for the test) uploads fail with RESOURCE_EXHAUSTED and deletes still work.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>

#include "server_process.h"
#include "store_e2e_client.h"

namespace rescueplan::e2e {
namespace {

constexpr int kSqliteRows = 24, kSqliteCols = 30;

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
  void StartServer(std::vector<std::string> extra = {}) {
    std::string error;
    std::vector<std::string> args = {"--store", "sqlite:" + dir_ + "/sessions.db", "--workers",
                                     "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    ASSERT_TRUE(server_.Start(RESCUEPLAN_SERVER_BIN, args, &error)) << error;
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
    ASSERT_TRUE(
        CreateSession(stub_.get(), kSqliteRows, kSqliteCols, "site " + std::to_string(s), &id)
            .ok());
    Expected& e = expected[id];
    if (s == 3) continue;  // One session stays without maps.
    e.maps = RandomMaps(kSqliteRows, kSqliteCols, 2 + s, 100 + s);
    grpc::Status st = Upload(stub_.get(), id, e.maps, false, &e.generation);
    ASSERT_TRUE(st.ok()) << st.error_message();
    if (s == 0) {  // A second, appended upload: generation 2, three hypotheses.
      auto more = RandomMaps(kSqliteRows, kSqliteCols, 1, 7);
      more[0].name = "late";
      st = Upload(stub_.get(), id, more, true, &e.generation);
      ASSERT_TRUE(st.ok()) << st.error_message();
      // An append ORs the session's fixed obstacles (blocked in every hypothesis) into the new one.
      for (int r = 0; r < kSqliteRows; ++r)
        for (int c = 0; c < kSqliteCols; ++c) {
          bool fixed = true;
          for (const auto& h : e.maps) fixed = fixed && h.rows[r][c] == '#';
          if (fixed) more[0].rows[r][c] = '#';
        }
      e.maps.push_back(more[0]);
      EXPECT_EQ(e.generation, 2u);
    }
    ASSERT_TRUE(PlanCorners(stub_.get(), id, kSqliteRows, kSqliteCols, &e.plan).ok());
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
    ASSERT_TRUE(PlanCorners(stub_.get(), id, kSqliteRows, kSqliteCols, &plan).ok());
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
  ASSERT_TRUE(CreateSession(stub_.get(), kSqliteRows, kSqliteCols, "old", &id).ok());
  const auto old_maps = RandomMaps(kSqliteRows, kSqliteCols, 2, 1);
  ASSERT_TRUE(Upload(stub_.get(), id, old_maps, false).ok());

  // A slow replacing upload: two of its hypotheses are sent, the stream is never closed.
  {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    pb::UploadHypothesesResponse resp;
    auto writer = stub_->UploadHypotheses(&ctx, &resp);
    const auto new_maps = RandomMaps(kSqliteRows, kSqliteCols, 2, 2);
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

// A tmpfs of `bytes` mounted on `dir` for the life of the object (unmounted lazily at the end).
// A real file system that runs full: SQLite's own ENOSPC paths (the WAL that cannot grow, the
// checkpoint that cannot extend the database) are what the test must see. SQLite's
// max_page_count would not do: it bounds only the database's pages, so a DELETE (which never
// adds pages) passes under it whether or not deletes survive a full disk.
class TinyDisk {
 public:
  TinyDisk(const std::string& dir, std::int64_t bytes) : dir_(dir) {
    const std::string options = "size=" + std::to_string(bytes) + ",mode=0700";
    mounted_ = ::mount("rescueplan-e2e", dir_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV,
                       options.c_str()) == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~TinyDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }

 private:
  std::string dir_;
  bool mounted_ = false;
  std::string error_;
};

// Writes zeros to `path` until the disk refuses (at most `limit` bytes); the bytes written.
std::int64_t FillDisk(const std::string& path, std::int64_t limit) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return -1;
  const std::string block(4096, '\0');
  std::int64_t written = 0;
  while (written < limit) {
    const ssize_t n = ::write(fd, block.data(), block.size());
    if (n <= 0) break;
    written += n;
  }
  ::close(fd);
  return written;
}

TEST_F(SqliteStoreE2eTest, OnAFullDiskUploadsAreRefusedAndDeletesStillWork) {
  TinyDisk disk(dir_, 8 << 20);
  if (!disk.mounted()) {
    // CI runs as root on a VM, where mount works; elsewhere (a container without CAP_SYS_ADMIN)
    // the test cannot make a full disk of its own.
    if (const char* ci = std::getenv("CI"); ci && std::string(ci) == "true")
      FAIL() << "cannot mount a tmpfs for the full disk: " << disk.error();
    GTEST_SKIP() << "cannot mount a tmpfs (needs root): " << disk.error();
  }
  const std::vector<std::string> flags = {"--sqlite-reserve-bytes", "1048576",
                                          "--sweep-interval-ms", "200"};
  StartServer(flags);
  constexpr int kBig = 128;  // 128 x 128 cells, 8 hypotheses: 16 KiB stored per session.
  std::vector<std::string> ids(4);
  std::vector<std::vector<TextHypothesis>> maps(4);
  for (int s = 0; s < 4; ++s) {
    ASSERT_TRUE(CreateSession(stub_.get(), kBig, kBig, "s" + std::to_string(s), &ids[s]).ok());
    maps[s] = RandomMaps(kBig, kBig, 8, 40 + s);
    grpc::Status st = Upload(stub_.get(), ids[s], maps[s], false);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  const std::string reserve = dir_ + "/sessions.db-reserve";
  ASSERT_TRUE(std::filesystem::exists(reserve));
  EXPECT_EQ(std::filesystem::file_size(reserve), 1u << 20);
  // Something else fills the disk.
  const std::int64_t filled = FillDisk(dir_ + "/filler", 16 << 20);
  ASSERT_GT(filled, 0);
  ASSERT_LT(filled, 8 << 20);

  // A new map set does not fit: refused, naming the disk, with nothing changed.
  grpc::Status st = Upload(stub_.get(), ids[3], RandomMaps(kBig, kBig, 8, 99), false);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_THAT(st.error_message(), ::testing::HasSubstr("disk"));
  EXPECT_THAT(st.error_message(), ::testing::HasSubstr("DeleteSession"));
  // Reads go on (a TTL renewal that cannot be written is skipped): wait for one to be due.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  pb::SessionInfo info;
  ASSERT_TRUE(GetSession(stub_.get(), ids[3], &info).ok());
  EXPECT_EQ(RowsOf(info), RowsOf(maps[3]));
  // Deletes work on the full disk: the reserve is given back for them.
  for (int s = 0; s < 2; ++s) {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    pb::DeleteSessionRequest req;
    req.set_session_id(ids[s]);
    pb::DeleteSessionResponse resp;
    grpc::Status deleted = stub_->DeleteSession(&ctx, req, &resp);
    ASSERT_TRUE(deleted.ok()) << "delete " << s << " on a full disk: " << deleted.error_message();
  }
  EXPECT_FALSE(std::filesystem::exists(reserve));
  // The space the deleted sessions held is the store's again: a map set of their size fits.
  st = Upload(stub_.get(), ids[2], RandomMaps(kBig, kBig, 8, 77), false);
  EXPECT_TRUE(st.ok()) << st.error_message();

  // The deletes were durable: after a kill -9 and a restart (on the still full disk) the two
  // deleted sessions are gone and the others are whole.
  EXPECT_EQ(server_.Stop(SIGKILL), 128 + SIGKILL);
  StartServer(flags);
  std::vector<pb::SessionInfo> all;
  ASSERT_TRUE(ListAll(stub_.get(), &all).ok());
  ASSERT_EQ(all.size(), 2u);
  ASSERT_TRUE(GetSession(stub_.get(), ids[3], &info).ok());
  EXPECT_EQ(RowsOf(info), RowsOf(maps[3]));
  pb::SessionInfo gone;
  EXPECT_EQ(GetSession(stub_.get(), ids[0], &gone).error_code(), grpc::StatusCode::NOT_FOUND);

  // Once the disk has room again, the next sweep makes the reserve again (bounded wait).
  std::filesystem::remove(dir_ + "/filler");
  bool back = false;
  for (int i = 0; i < 100 && !back; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    back = std::filesystem::exists(reserve) && std::filesystem::file_size(reserve) == 1u << 20;
  }
  EXPECT_TRUE(back) << "the reserve was not made again";
  server_.Stop(SIGKILL);  // Before the tmpfs goes.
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
