// Load test: 64 concurrent clients against the real server on 127.0.0.1 for
// RESCUEPLAN_LOAD_SECONDS (default 30) seconds. 48 clients loop create, upload, plan, delete on
// small sessions; 16 flood GetSession on one large session (2 of them with include_rows). A
// health checker calls grpc.health.v1.Health/Check every 50 ms. Checked: every call answers OK
// (zero unexpected codes), no planning path enters a fixed obstacle and no obs_path enters a cell
// blocked in its hypothesis, and every health check answers SERVING within 200 ms (400 ms under
// the sanitizers; an orchestrator's probe has 2 s). The worst health latency is printed.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "generic_call.h"
#include "planner_rpc.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "server_process.h"

namespace rescueplan::load {
namespace {

namespace pb = ::rescueplan::v1;
using Clock = std::chrono::steady_clock;

constexpr int kSessionClients = 48;
constexpr int kFloodClients = 16;
constexpr int kSmall = 32;   // Small sessions: 32 x 32.
constexpr int kLarge = 512;  // The flooded session: 512 x 512 x 16 hypotheses.
constexpr int kLargeHypotheses = 16;

// Under the sanitizers (RESCUEPLAN_SANITIZED, set by scripts/test.sh) everything runs several
// times slower: the run is 10 s there; the codes, paths and health bound are checked the same.
bool Sanitized() { return std::getenv("RESCUEPLAN_SANITIZED") != nullptr; }

int LoadSeconds() {
  const char* env = std::getenv("RESCUEPLAN_LOAD_SECONDS");
  const int fallback = Sanitized() ? 10 : 30;
  const int s = env ? std::atoi(env) : fallback;
  return s > 0 && s <= 600 ? s : fallback;
}

// The bound: health answers within 200 ms throughout (an orchestrator's probe has 2 s;
// the original failure held health for seconds behind GetSession scans on the callback threads).
// The test runs alone (RUN_SERIAL in tests/load/CMakeLists.txt): with other tests beside it on 2
// cores a probe once took 240 ms with nothing wrong in the server. Under the sanitizers every
// instruction of the server and of the 64 clients costs several times more, so the same load
// delays a probe longer (184 ms seen under ASan with a build beside it): there the bound is
// 400 ms, still a fifth of an orchestrator's deadline; the Release run holds 200 ms.
double HealthBoundMs() { return Sanitized() ? 400 : 200; }

void Deadline(grpc::ClientContext* ctx, int seconds = 60) {
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
}

// Tallies of every call's code, and every violation found.
struct Tally {
  std::mutex mu;
  std::map<std::string, int> codes;  // "Plan OK" -> count.
  std::vector<std::string> problems;
  void Count(const std::string& rpc, const grpc::Status& st) {
    std::lock_guard<std::mutex> lock(mu);
    codes[rpc + " " + std::to_string(int(st.error_code()))]++;
    if (!st.ok() && problems.size() < 20)
      problems.push_back(rpc + ": code " + std::to_string(int(st.error_code())) + ": " +
                         st.error_message());
  }
  void Problem(const std::string& p) {
    std::lock_guard<std::mutex> lock(mu);
    if (problems.size() < 20) problems.push_back(p);
  }
};

// Hypothesis k of client c: a wall across row 16 with a gap that moves with k, and a block
// that moves with c.
std::vector<std::string> SmallRows(int c, int k) {
  std::vector<std::string> rows(kSmall, std::string(kSmall, '.'));
  for (int col = 0; col < kSmall; ++col)
    if (col < 2 + 8 * k || col > 5 + 8 * k) rows[16][col] = '#';
  rows[4 + c % 8][10] = '#';
  return rows;
}

grpc::Status UploadRows(pb::PlannerService::Stub* stub, const std::string& id,
                        const std::vector<std::vector<std::string>>& hyps) {
  std::vector<pb::UploadHypothesesRequest> messages;
  for (std::size_t k = 0; k < hyps.size(); ++k) {
    pb::UploadHypothesesRequest m;
    if (k == 0) {
      m.set_session_id(id);
      m.set_normalise_weights(true);
    }
    m.mutable_hypothesis()->set_name("h" + std::to_string(k));
    m.mutable_hypothesis()->set_weight(1.0);
    for (const auto& r : hyps[k]) m.mutable_hypothesis()->add_rows(r);
    messages.push_back(std::move(m));
  }
  pb::UploadHypothesesResponse resp;
  return rescueplan::testing::UploadStream(*stub, messages, &resp);
}

bool Blocked(const std::vector<std::string>& rows, const pb::Cell& c) {
  return rows[std::size_t(c.row())][std::size_t(c.col())] == '#';
}

// One session client: create, upload, plan (checking the paths), delete, until `stop`.
void SessionClient(int c, const std::shared_ptr<grpc::Channel>& channel,
                   const std::atomic<bool>& stop, Tally* tally, std::atomic<int>* plans) {
  auto stub = pb::PlannerService::NewStub(channel);
  const std::vector<std::vector<std::string>> hyps = {SmallRows(c, 0), SmallRows(c, 1),
                                                      SmallRows(c, 2)};
  for (int round = 0; round < 100'000 && !stop.load(); ++round) {
    pb::CreateSessionRequest create;
    create.set_rows(kSmall);
    create.set_cols(kSmall);
    pb::CreateSessionResponse created;
    grpc::ClientContext c1;
    Deadline(&c1);
    grpc::Status st = stub->CreateSession(&c1, create, &created);
    tally->Count("CreateSession", st);
    if (!st.ok()) continue;
    const std::string id = created.session().session_id();
    tally->Count("UploadHypotheses", UploadRows(stub.get(), id, hyps));
    pb::PlanRequest plan;
    plan.set_session_id(id);
    plan.mutable_start()->set_row(1);
    plan.mutable_start()->set_col(1);
    plan.mutable_goal()->set_row(30);
    plan.mutable_goal()->set_col(30);
    pb::PlanResponse planned;
    grpc::ClientContext c2;
    Deadline(&c2);
    st = stub->Plan(&c2, plan, &planned);
    tally->Count("Plan", st);
    if (st.ok()) {
      plans->fetch_add(1);
      for (const pb::Cell& cell : planned.primary().planning_path()) {
        bool everywhere = true;
        for (const auto& h : hyps) everywhere = everywhere && Blocked(h, cell);
        if (everywhere)
          tally->Problem("a planning path enters the fixed cell (" + std::to_string(cell.row()) +
                         ", " + std::to_string(cell.col()) + ")");
      }
      for (const pb::HypothesisOutcome& o : planned.primary().hypotheses())
        for (const pb::Cell& cell : o.obs_path())
          if (Blocked(hyps[std::size_t(o.index())], cell))
            tally->Problem("obs_path of hypothesis " + std::to_string(o.index()) +
                           " enters a blocked cell");
    }
    pb::DeleteSessionRequest del;
    del.set_session_id(id);
    pb::DeleteSessionResponse deleted;
    grpc::ClientContext c3;
    Deadline(&c3);
    tally->Count("DeleteSession", stub->DeleteSession(&c3, del, &deleted));
  }
}

void FloodClient(int f, const std::shared_ptr<grpc::Channel>& channel, const std::string& id,
                 const std::atomic<bool>& stop, Tally* tally, std::atomic<int>* gets) {
  auto stub = pb::PlannerService::NewStub(channel);
  for (int i = 0; i < 10'000'000 && !stop.load(); ++i) {
    pb::GetSessionRequest get;
    get.set_session_id(id);
    get.set_include_rows(f < 2 && i % 4 == 0);  // Two flooders also read the rows now and then.
    pb::GetSessionResponse got;
    grpc::ClientContext ctx;
    Deadline(&ctx);
    grpc::Status st = stub->GetSession(&ctx, get, &got);
    tally->Count(get.include_rows() ? "GetSession(rows)" : "GetSession", st);
    if (st.ok()) gets->fetch_add(1);
    if (st.ok() && got.session().hypotheses_size() != kLargeHypotheses)
      tally->Problem("GetSession returned " + std::to_string(got.session().hypotheses_size()) +
                     " hypotheses");
  }
}

TEST(ServerLoadTest, SixtyFourClientsHealthStaysFast) {
  e2e::ServerProcess server;
  std::string error;
  ASSERT_TRUE(
      server.Start(RESCUEPLAN_SERVER_BIN, {"--workers", "2", "--log-level", "warn"}, &error))
      << error;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  // A few channels (connections) shared by the clients, as a fleet of consoles would be.
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < 8; ++i) {
    args.SetInt("rescueplan.load.channel", i);  // Distinct args: distinct connections.
    channels.push_back(
        grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  }
  auto stub = pb::PlannerService::NewStub(channels[0]);

  // The large session the flooders read.
  pb::CreateSessionRequest create;
  create.set_rows(kLarge);
  create.set_cols(kLarge);
  pb::CreateSessionResponse created;
  grpc::ClientContext ctx;
  Deadline(&ctx);
  ASSERT_TRUE(stub->CreateSession(&ctx, create, &created).ok());
  const std::string large = created.session().session_id();
  std::vector<std::vector<std::string>> big;
  for (int k = 0; k < kLargeHypotheses; ++k) {
    std::vector<std::string> rows(kLarge, std::string(kLarge, '.'));
    for (int r = 0; r < kLarge; r += 7)
      rows[std::size_t(r)][std::size_t((r * 13 + k) % kLarge)] = '#';
    big.push_back(std::move(rows));
  }
  ASSERT_TRUE(UploadRows(stub.get(), large, big).ok());

  Tally tally;
  std::atomic<bool> stop{false};
  std::atomic<int> plans{0}, gets{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < kSessionClients; ++c)
    clients.emplace_back(SessionClient, c, channels[std::size_t(c) % channels.size()],
                         std::cref(stop), &tally, &plans);
  for (int f = 0; f < kFloodClients; ++f)
    clients.emplace_back(FloodClient, f, channels[std::size_t(f) % channels.size()], large,
                         std::cref(stop), &tally, &gets);

  // Health every 50 ms on its own channel, for the whole run.
  auto health_channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  const auto end = Clock::now() + std::chrono::seconds(LoadSeconds());
  double worst_ms = 0;
  int checks = 0, slow = 0, failed = 0;
  while (Clock::now() < end) {
    const auto t0 = Clock::now();
    std::string response;
    grpc::Status st =
        server::testing::RawUnary(health_channel, "/grpc.health.v1.Health/Check", "", &response);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ++checks;
    worst_ms = std::max(worst_ms, ms);
    if (!st.ok() || response != std::string("\x08\x01", 2)) ++failed;  // status: SERVING
    if (ms > HealthBoundMs()) ++slow;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  stop = true;
  for (std::thread& t : clients) t.join();

  std::cout << "load: " << LoadSeconds() << " s, " << plans.load() << " plans, " << gets.load()
            << " GetSession calls, " << checks << " health checks, worst health latency "
            << worst_ms << " ms" << std::endl;
  for (const auto& [what, n] : tally.codes) std::cout << "  " << what << ": " << n << std::endl;
  EXPECT_TRUE(tally.problems.empty()) << ::testing::PrintToString(tally.problems);
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(slow, 0) << "worst health latency " << worst_ms << " ms";
  EXPECT_GT(plans.load(), 0);
  EXPECT_GT(checks, 10);
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace rescueplan::load
