// The HTTP gateway under hostile clients: browser safety (Host allowlist against DNS
// rebinding, Origin check against cross-site requests), slow and idle clients and open event
// streams that must starve no one (/healthz within 200 ms), and tokens checked before a body is
// read. A real PlannerServer and HttpGateway on 127.0.0.1:0, driven with raw sockets
// (http_test_client.h) so every header and every byte is the test's. Every wait is bounded.
#include <google/protobuf/util/json_util.h>
#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "rescueplan/server/http/http_connections.h"
#include "rescueplan/server/http/http_gateway.h"
#include "rescueplan/server/security/auth.h"
#include "http_test_client.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

class SafetyFixture : public ServiceFixture {
 protected:
  void SetUp() override { ServiceFixture::SetUp(); }
  void TearDown() override {
    if (gateway_) gateway_->Shutdown(milliseconds(0));  // Before the gRPC server.
    gateway_.reset();
    ServiceFixture::TearDown();
  }
  static HttpGatewayOptions Options() {
    HttpGatewayOptions o;
    o.listen = "127.0.0.1:0";
    o.threads = 4;
    o.max_event_streams = 8;
    return o;
  }
  void Start(const HttpGatewayOptions& options) {
    auto started = HttpGateway::Start(options, server_->grpc_server());
    ASSERT_TRUE(started.ok()) << started.status().ToString();
    gateway_ = std::move(started).value();
  }
  int port() const { return gateway_->port(); }
  std::string HostHeader() const { return "Host: 127.0.0.1:" + std::to_string(port()) + "\r\n"; }

  // One request on a connection of its own.
  RawHttp::Response Request(const std::string& text, milliseconds timeout = milliseconds(10000)) {
    RawHttp c(port());
    EXPECT_TRUE(c.connected());
    EXPECT_TRUE(c.Send(text));
    return c.Read(timeout);
  }
  static std::string JsonPost(const std::string& path, const std::string& headers,
                              const std::string& body) {
    return "POST " + path + " HTTP/1.1\r\n" + headers + "Content-Type: application/json\r\n" +
           "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  }
  int SessionCount() {
    pb::ListSessionsRequest req;
    pb::ListSessionsResponse resp;
    EXPECT_TRUE(UnaryCall(*stub_, &Stub::ListSessions, req, &resp).ok());
    return resp.sessions_size();
  }
  // GET /healthz on a new connection: the time it took (a large value when it failed).
  milliseconds HealthTime() {
    const auto begin = Clock::now();
    RawHttp::Response r =
        Request("GET /healthz HTTP/1.1\r\n" + HostHeader() + "\r\n", milliseconds(5000));
    const auto took = std::chrono::duration_cast<milliseconds>(Clock::now() - begin);
    EXPECT_EQ(r.status, 200) << r.body;
    return r.status == 200 ? took : milliseconds(100000);
  }

  std::unique_ptr<HttpGateway> gateway_;
};

// ---- Browser safety ----

TEST_F(SafetyFixture, CrossOriginPostIsRefusedNamingTheOriginAndTheFlag) {
  Start(Options());
  const std::string body = R"({"rows": 3, "cols": 3})";
  // The issue's probe: a page on evil.example posting text/plain (a "simple" request, no
  // preflight), and the same with JSON.
  for (const char* type : {"text/plain", "application/json"}) {
    RawHttp::Response r =
        Request("POST /v1/sessions HTTP/1.1\r\n" + HostHeader() +
                "Origin: https://evil.example\r\nContent-Type: " + type +
                "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
    EXPECT_EQ(r.status, 403) << type << ": " << r.body;
    EXPECT_NE(r.body.find("\"status\":\"PERMISSION_DENIED\""), std::string::npos) << r.body;
    EXPECT_NE(r.body.find("Origin 'https://evil.example'"), std::string::npos) << r.body;
    EXPECT_NE(r.body.find("--http-allowed-origins"), std::string::npos) << r.body;
  }
  // DELETE too; an opaque origin ("null": sandboxed frames, file: pages) is never same-origin;
  // a browser that sends no Origin but says cross-site is refused as well.
  const std::string id = CreateSession();
  for (const std::string& extra :
       {std::string("Origin: https://evil.example\r\n"), std::string("Origin: null\r\n"),
        std::string("Sec-Fetch-Site: cross-site\r\n")}) {
    RawHttp::Response r =
        Request("DELETE /v1/sessions/" + id + " HTTP/1.1\r\n" + HostHeader() + extra + "\r\n");
    EXPECT_EQ(r.status, 403) << extra << r.body;
  }
  EXPECT_EQ(SessionCount(), 1);
}

TEST_F(SafetyFixture, SameOriginAndCurlStyleRequestsWork) {
  Start(Options());
  const std::string body = R"({"rows": 3, "cols": 3})";
  const std::string p = std::to_string(port());
  // The console (same origin, under each loopback name) and curl (no Origin at all).
  for (const std::string& headers :
       {HostHeader() + "Origin: http://127.0.0.1:" + p + "\r\nSec-Fetch-Site: same-origin\r\n",
        "Host: localhost:" + p + "\r\nOrigin: http://localhost:" + p + "\r\n",
        "Host: [::1]:" + p + "\r\nOrigin: http://[::1]:" + p + "\r\n", HostHeader()}) {
    RawHttp::Response r = Request(JsonPost("/v1/sessions", headers, body));
    EXPECT_EQ(r.status, 200) << headers << r.body;
  }
  // The console's page and files load under those names.
  RawHttp::Response page = Request("GET / HTTP/1.1\r\nHost: localhost:" + p + "\r\n\r\n");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("<title>rescueplan console</title>"), std::string::npos);
  // Same host, other port or scheme: another origin.
  RawHttp::Response other =
      Request(JsonPost("/v1/sessions", HostHeader() + "Origin: http://127.0.0.1:1\r\n", body));
  EXPECT_EQ(other.status, 403) << other.body;
  RawHttp::Response https = Request(
      JsonPost("/v1/sessions", HostHeader() + "Origin: https://127.0.0.1:" + p + "\r\n", body));
  EXPECT_EQ(https.status, 403) << https.body;
  EXPECT_EQ(SessionCount(), 4);
}

TEST_F(SafetyFixture, AllowedOriginsAndHostsFromTheFlags) {
  HttpGatewayOptions o = Options();
  o.allowed_origins = {"https://Console.Example:443"};
  o.allowed_hosts = {"planner.example", "pinned.example:9999"};
  Start(o);
  const std::string body = R"({"rows": 3, "cols": 3})";
  const std::string p = std::to_string(port());
  RawHttp::Response listed =
      Request(JsonPost("/v1/sessions", HostHeader() + "Origin: https://console.example\r\n", body));
  EXPECT_EQ(listed.status, 200) << listed.body;
  RawHttp::Response plain_http =
      Request(JsonPost("/v1/sessions", HostHeader() + "Origin: http://console.example\r\n", body));
  EXPECT_EQ(plain_http.status, 403) << plain_http.body;
  // A name of the flag on any port; a name:port entry on that port only.
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: planner.example:" + p + "\r\n\r\n").status,
            200);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: PLANNER.example\r\n\r\n").status, 200);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: pinned.example:" + p + "\r\n\r\n").status,
            403);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: pinned.example:9999\r\n\r\n").status, 200);

  // Bad entries stop the gateway, naming the flag.
  HttpGatewayOptions bad_origin = Options();
  bad_origin.allowed_origins = {"console.example"};
  auto refused = HttpGateway::Start(bad_origin, server_->grpc_server());
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--http-allowed-origins"), std::string::npos);
  HttpGatewayOptions bad_host = Options();
  bad_host.allowed_hosts = {"planner.example/x"};
  refused = HttpGateway::Start(bad_host, server_->grpc_server());
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--http-allowed-hosts"), std::string::npos);
}

TEST_F(SafetyFixture, ForeignHostIsRefusedIncludingDnsRebinding) {
  Start(Options());
  CreateSession();
  const std::string p = std::to_string(port());
  // DNS rebinding: attacker.example resolved to 127.0.0.1, so the browser connects here and
  // sends Host: attacker.example:PORT. Reading the list (or the console, or health) is refused.
  for (const char* path : {"/v1/sessions", "/", "/healthz", "/v1/capabilities"}) {
    RawHttp::Response r = Request(std::string("GET ") + path +
                                  " HTTP/1.1\r\nHost: attacker.example:" + p + "\r\n\r\n");
    EXPECT_EQ(r.status, 403) << path << ": " << r.body;
    EXPECT_EQ(r.body.find("sessionId"), std::string::npos) << r.body;
  }
  RawHttp::Response r = Request("GET /v1/sessions HTTP/1.1\r\nHost: attacker.example\r\n\r\n");
  EXPECT_EQ(r.status, 403);
  EXPECT_NE(r.body.find("the Host header 'attacker.example' is not a name of this server"),
            std::string::npos)
      << r.body;
  EXPECT_NE(r.body.find("--http-allowed-hosts 'attacker.example'"), std::string::npos) << r.body;
  // Another address than the one listened on, a malformed Host, none at all (HTTP/1.1), two.
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: 10.1.2.3:" + p + "\r\n\r\n").status, 403);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\nHost: a b\r\n\r\n").status, 403);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\n" + HostHeader() + HostHeader() + "\r\n").status,
            400);
  // The names of a loopback listen.
  for (const std::string& host :
       {"127.0.0.1:" + p, "localhost:" + p, "[::1]:" + p, std::string("LocalHost")}) {
    RawHttp::Response ok = Request("GET /v1/sessions HTTP/1.1\r\nHost: " + host + "\r\n\r\n");
    EXPECT_EQ(ok.status, 200) << host << ": " << ok.body;
    EXPECT_NE(ok.body.find("sessionId"), std::string::npos) << ok.body;
  }
}

// ---- Slow clients and streams ----

// Reads GET .../events on a thread of its own until told to stop (bounded).
class StreamHolder {
 public:
  StreamHolder(int port, const std::string& path) {
    thread_ = std::thread([this, port, path] {
      httplib::Client client("127.0.0.1", port);
      client.set_read_timeout(30, 0);
      client.Get(path.c_str(), [this](const char* data, std::size_t size) {
        std::lock_guard<std::mutex> lock(mu_);
        text_.append(data, size);
        changed_.notify_all();
        return !stop_;
      });
    });
  }
  ~StreamHolder() {
    if (thread_.joinable()) thread_.join();
  }
  bool WaitOpen() {
    std::unique_lock<std::mutex> lock(mu_);
    return changed_.wait_for(lock, std::chrono::seconds(10), [&] {
      return text_.find("event: belief_changed") != std::string::npos;
    });
  }
  // The reader stops at the next keep-alive or event; the gateway's shutdown also ends it.
  void Stop() {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }

 private:
  std::mutex mu_;
  std::condition_variable changed_;
  std::string text_;
  bool stop_ = false;
  std::thread thread_;
};

TEST_F(SafetyFixture, HealthAnswersWhileSlowClientsIdleSocketsAndStreamsHoldOn) {
  HttpGatewayOptions o = Options();  // 4 request threads, 8 event streams.
  o.header_timeout = milliseconds(2500);
  o.idle_timeout = milliseconds(1500);
  Start(o);
  const std::string id = CreateSession();
  const auto begin = Clock::now();
  // 8 event streams (twice the request threads) stay open throughout.
  std::vector<std::unique_ptr<StreamHolder>> streams;
  for (int i = 0; i < 8; ++i)
    streams.push_back(
        std::make_unique<StreamHolder>(port(), "/v1/sessions/" + id + "/events?send_current=true"));
  for (auto& s : streams) ASSERT_TRUE(s->WaitOpen());
  // 16 clients sending their head one byte at a time, and 8 that connect and send nothing.
  std::vector<std::unique_ptr<RawHttp>> slow, idle;
  for (int i = 0; i < 16; ++i) slow.push_back(std::make_unique<RawHttp>(port()));
  for (int i = 0; i < 8; ++i) idle.push_back(std::make_unique<RawHttp>(port()));
  const std::string head = "GET /v1/sessions HTTP/1.1\r\n" + HostHeader() + "X-Slow: yes\r\n\r\n";
  // For ~2 s: a byte from every slow client every 250 ms, health measured in between.
  milliseconds worst(0);
  for (std::size_t k = 0; k < 8; ++k) {
    for (auto& c : slow) EXPECT_EQ(c->SendSome(&head[k], 1), 1u);
    worst = std::max(worst, HealthTime());
    std::this_thread::sleep_for(milliseconds(250));
  }
  EXPECT_LT(worst, milliseconds(200)) << "health was slow while 16 slow clients, 8 idle sockets "
                                         "and 8 event streams were connected";
  // An API call on the request lane is just as quick.
  const auto api_begin = Clock::now();
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\n" + HostHeader() + "\r\n").status, 200);
  EXPECT_LT(Clock::now() - api_begin, milliseconds(200));
  // The idle sockets are closed after --http-idle-timeout-ms, the slow heads answered 408 after
  // --http-header-timeout-ms (counted from their first byte).
  for (auto& c : idle) EXPECT_TRUE(c->WaitClosed(milliseconds(3000)));
  RawHttp::Response late = slow[0]->Read(milliseconds(3000));
  EXPECT_EQ(late.status, 408) << late.body;
  EXPECT_NE(late.body.find("--http-header-timeout-ms"), std::string::npos) << late.body;
  for (auto& c : slow) EXPECT_TRUE(c->WaitClosed(milliseconds(3000)));
  for (auto& s : streams) s->Stop();
  gateway_->Shutdown(milliseconds(0));  // Ends the streams at once.
  streams.clear();
  EXPECT_LT(Clock::now() - begin, std::chrono::seconds(15));
}

TEST_F(SafetyFixture, EventStreamsBeyondTheLimitAre429AtOnce) {
  HttpGatewayOptions o = Options();
  o.max_event_streams = 2;
  Start(o);
  const std::string id = CreateSession();
  std::vector<std::unique_ptr<StreamHolder>> streams;
  for (int i = 0; i < 2; ++i)
    streams.push_back(
        std::make_unique<StreamHolder>(port(), "/v1/sessions/" + id + "/events?send_current=true"));
  for (auto& s : streams) ASSERT_TRUE(s->WaitOpen());
  const auto begin = Clock::now();
  RawHttp::Response third =
      Request("GET /v1/sessions/" + id + "/events HTTP/1.1\r\n" + HostHeader() + "\r\n");
  EXPECT_EQ(third.status, 429) << third.body;
  EXPECT_NE(third.body.find("--http-max-event-streams"), std::string::npos) << third.body;
  EXPECT_LT(Clock::now() - begin, milliseconds(1000));
  // The streams hold none of the request threads: API calls go on.
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\n" + HostHeader() + "\r\n").status, 200);
  for (auto& s : streams) s->Stop();
  gateway_->Shutdown(milliseconds(0));
  streams.clear();
}

TEST_F(SafetyFixture, SlowBodiesAreCutOffAndHealthAnswersMeanwhile) {
  HttpGatewayOptions o = Options();
  o.threads = 2;
  o.body_timeout = milliseconds(800);
  Start(o);
  // Two bodies trickled a byte per 100 ms hold both request threads; health has its own.
  std::vector<std::unique_ptr<RawHttp>> bodies;
  for (int i = 0; i < 2; ++i) {
    bodies.push_back(std::make_unique<RawHttp>(port()));
    ASSERT_TRUE(bodies.back()->Send("POST /v1/sessions HTTP/1.1\r\n" + HostHeader() +
                                    "Content-Type: application/json\r\nContent-Length: 1000\r\n"
                                    "\r\n{"));
  }
  milliseconds worst(0);
  const auto begin = Clock::now();
  bool cut = false;
  for (int k = 0; k < 30 && !cut; ++k) {
    for (auto& b : bodies) b->SendSome(" ", 1);
    worst = std::max(worst, HealthTime());
    cut = bodies[0]->Readable(milliseconds(100));
  }
  EXPECT_LT(worst, milliseconds(200));
  // The body's average rate is far below the minimum: 408 after about --http-body-timeout-ms.
  RawHttp::Response r = bodies[0]->Read(milliseconds(3000));
  EXPECT_EQ(r.status, 408) << r.body;
  EXPECT_NE(r.body.find("--http-body-timeout-ms"), std::string::npos) << r.body;
  EXPECT_LT(Clock::now() - begin, milliseconds(2500));
  EXPECT_EQ(bodies[1]->Read(milliseconds(3000)).status, 408);
}

TEST_F(SafetyFixture, KeepAliveIsLimitedAndConnectionsAreCapped) {
  HttpGatewayOptions o = Options();
  o.keep_alive_requests = 2;
  o.max_connections = 6;
  o.idle_timeout = milliseconds(20000);
  Start(o);
  // Two requests on one connection, then the server closes it.
  RawHttp c(port());
  const std::string get = "GET /healthz HTTP/1.1\r\n" + HostHeader() + "\r\n";
  ASSERT_TRUE(c.Send(get));
  RawHttp::Response first = c.Read();
  EXPECT_EQ(first.status, 200);
  EXPECT_NE(first.header("keep-alive"), "");
  ASSERT_TRUE(c.Send(get));
  RawHttp::Response second = c.Read();
  EXPECT_EQ(second.status, 200);
  EXPECT_EQ(second.header("connection"), "close");
  EXPECT_TRUE(c.WaitClosed(milliseconds(2000)));
  // At the cap, a new connection evicts the one waiting longest, so health still answers.
  std::vector<std::unique_ptr<RawHttp>> idle;
  for (int i = 0; i < 6; ++i) {
    idle.push_back(std::make_unique<RawHttp>(port()));
    std::this_thread::sleep_for(milliseconds(20));  // A distinct age each.
  }
  EXPECT_LT(HealthTime(), milliseconds(200));
  EXPECT_TRUE(idle[0]->WaitClosed(milliseconds(2000)));
  EXPECT_LE(gateway_->open_connections(), 6);
}

// ---- Tokens before the body ----

// The resident memory of this process (server and clients), sampled every 2 ms: its peak above
// the start.
class RssPeak {
 public:
  RssPeak() : start_(Now()), peak_(start_) {
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        peak_ = std::max(peak_.load(), Now());
        std::this_thread::sleep_for(milliseconds(2));
      }
    });
  }
  ~RssPeak() { Stop(); }
  // Bytes above the start at the peak.
  long long Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return peak_.load() - start_;
  }

 private:
  static long long Now() {
    long long pages = 0, resident = 0;
    if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
      if (std::fscanf(f, "%lld %lld", &pages, &resident) != 2) resident = 0;
      std::fclose(f);
    }
    return resident * ::sysconf(_SC_PAGESIZE);
  }
  const long long start_;
  std::atomic<long long> peak_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class TokenFixture : public SafetyFixture {
 protected:
  static constexpr const char* kToken = "http-safety-token";
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("rescueplan_http_safety_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    tokens_file_ = (dir_ / "tokens.txt").string();
    const Authenticator::Digest d = Authenticator::Sha256(kToken);
    std::string hex;
    char two[3];
    for (std::uint8_t b : d) {
      std::snprintf(two, sizeof(two), "%02x", b);
      hex += two;
    }
    std::ofstream(tokens_file_) << hex << " team-a\n";
    ServerConfig c = TestConfig();
    c.auth_tokens_file = tokens_file_;
    StartServer(c);
    HttpGatewayOptions o = Options();
    o.auth_tokens_file = tokens_file_;
    Start(o);
  }
  void TearDown() override {
    SafetyFixture::TearDown();
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
  std::string tokens_file_;
};

TEST_F(TokenFixture, MessagesAreWrittenForCurlUsers) {
  const std::string body = R"({"rows": 3, "cols": 3})";
  struct Case {
    std::string header, says;
  };
  for (const Case& c :
       {Case{"", "missing credentials: send the header Authorization: Bearer <token>"},
        Case{"Authorization: Basic abc\r\n", "the Authorization header must be Bearer <token>"},
        Case{"Authorization: Bearer wrong\r\n", "bearer token is not known"}}) {
    RawHttp::Response r = Request(JsonPost("/v1/sessions", HostHeader() + c.header, body));
    EXPECT_EQ(r.status, 401) << r.body;
    EXPECT_NE(r.body.find("\"status\":\"UNAUTHENTICATED\""), std::string::npos) << r.body;
    EXPECT_NE(r.body.find(c.says), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find("\\u003c"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find("--token"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find("metadata"), std::string::npos) << r.body;
    EXPECT_EQ(r.header("www-authenticate"), "Bearer realm=\"rescueplan\"");
  }
  // GET routes too; health and the console stay open.
  EXPECT_EQ(Request("GET /v1/sessions HTTP/1.1\r\n" + HostHeader() + "\r\n").status, 401);
  EXPECT_EQ(Request("GET /healthz HTTP/1.1\r\n" + HostHeader() + "\r\n").status, 200);
  EXPECT_EQ(Request("GET / HTTP/1.1\r\n" + HostHeader() + "\r\n").status, 200);
  // With the token, the same request works.
  RawHttp::Response ok = Request(
      JsonPost("/v1/sessions", HostHeader() + "Authorization: Bearer " + kToken + "\r\n", body));
  EXPECT_EQ(ok.status, 200) << ok.body;
}

TEST_F(TokenFixture, AnUnauthenticatedBodyIsNeitherReadNorBuffered) {
  constexpr std::size_t kBody = 8 << 20;
  const std::string filler(1 << 16, ' ');
  const std::uint64_t before = gateway_->bytes_received() - gateway_->bytes_discarded();
  RssPeak rss;
  const auto begin = Clock::now();
  RawHttp c(port());
  ASSERT_TRUE(c.Send(
      "POST /v1/sessions/0123456789abcdef0123456789abcdef/hypotheses HTTP/1.1\r\n" + HostHeader() +
      "Content-Type: application/json\r\nContent-Length: " + std::to_string(kBody) + "\r\n\r\n["));
  // Push the body until the connection takes no more for 200 ms (the server does not read it).
  std::size_t sent = 0;
  for (auto last = Clock::now(); sent < kBody && Clock::now() - last < milliseconds(200) &&
                                 Clock::now() - begin < std::chrono::seconds(10);) {
    const std::size_t n = c.SendSome(filler.data(), std::min(filler.size(), kBody - sent));
    sent += n;
    if (n > 0) last = Clock::now();
    else std::this_thread::sleep_for(milliseconds(1));
  }
  RawHttp::Response r = c.Read(milliseconds(5000));
  EXPECT_EQ(r.status, 401) << r.body;
  EXPECT_EQ(r.header("connection"), "close");
  EXPECT_NE(r.body.find("send the header Authorization: Bearer <token>"), std::string::npos)
      << r.body;
  EXPECT_TRUE(c.WaitClosed(milliseconds(5000)));
  // Of the 8 MiB the gateway kept at most its head buffer (32 KiB, the head included): the rest
  // it either never read or read after the 401 only to discard it.
  const std::uint64_t kept = gateway_->bytes_received() - gateway_->bytes_discarded() - before;
  EXPECT_GT(sent, std::size_t(1) << 20);  // The test did offer the server a large body.
  EXPECT_LE(kept, 32u << 10) << "sent " << sent;
  EXPECT_LT(rss.Stop(), 4 << 20);
  EXPECT_LT(Clock::now() - begin, std::chrono::seconds(8));
}

TEST_F(TokenFixture, ExpectContinueGetsTheRefusalBeforeTheBody) {
  RawHttp c(port());
  ASSERT_TRUE(c.Send("POST /v1/sessions HTTP/1.1\r\n" + HostHeader() +
                     "Content-Type: application/json\r\nContent-Length: 60000000\r\n"
                     "Expect: 100-continue\r\n\r\n"));
  RawHttp::Response r = c.Read(milliseconds(5000));
  EXPECT_EQ(r.status, 401) << r.body;  // No "100 Continue" first.
  EXPECT_TRUE(c.WaitClosed(milliseconds(3000)));
  // With the token: 100 Continue, then the answer.
  RawHttp ok(port());
  const std::string body = R"({"rows": 3, "cols": 3})";
  ASSERT_TRUE(ok.Send("POST /v1/sessions HTTP/1.1\r\n" + HostHeader() + "Authorization: Bearer " +
                      kToken + "\r\nContent-Type: application/json\r\nContent-Length: " +
                      std::to_string(body.size()) + "\r\nExpect: 100-continue\r\n\r\n"));
  EXPECT_EQ(ok.Read(milliseconds(5000)).status, 100);
  ASSERT_TRUE(ok.Send(body));
  EXPECT_EQ(ok.Read(milliseconds(5000)).status, 200);
}

TEST_F(TokenFixture, ManyConcurrentUnauthenticatedUploadsReadLittle) {
  constexpr int kClients = 16;
  constexpr std::size_t kBody = 8 << 20;
  const std::uint64_t before = gateway_->bytes_received() - gateway_->bytes_discarded();
  RssPeak rss;
  std::atomic<int> refused{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i)
    clients.emplace_back([&] {
      const std::string filler(1 << 16, ' ');
      RawHttp c(port());
      if (!c.Send("POST /v1/sessions HTTP/1.1\r\n" + HostHeader() +
                  "Content-Type: application/json\r\nContent-Length: " + std::to_string(kBody) +
                  "\r\n\r\n"))
        return;
      const auto begin = Clock::now();
      std::size_t sent = 0;
      while (sent < kBody && !c.Readable(milliseconds(1)) &&
             Clock::now() - begin < std::chrono::seconds(10))
        sent += c.SendSome(filler.data(), std::min(filler.size(), kBody - sent));
      if (c.Read(milliseconds(5000)).status == 401) ++refused;
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(refused.load(), kClients);
  EXPECT_LE(gateway_->bytes_received() - gateway_->bytes_discarded() - before,
            std::uint64_t(kClients) * (32u << 10));
  // 128 MiB offered; the old gateway held several times each body before its 401.
  EXPECT_LT(rss.Stop(), 32 << 20);
}

}  // namespace
}  // namespace rescueplan::server::testing
