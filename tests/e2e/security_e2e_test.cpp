// End to end with the real binaries: TLS, mutual TLS, bearer tokens and tenant isolation, the
// refusal to serve a non-loopback address unprotected, no port sharing, and the client's --token
// and --tls-* options. Certificates (a CA, a server certificate for localhost / 127.0.0.1, a
// client certificate) and a token are made with the openssl command at test time in a temporary
// directory. Every server listens on 127.0.0.1; the non-loopback case is refused before binding.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rescueplan/v1/planner.grpc.pb.h"
#include "server_process.h"

namespace rescueplan::e2e {
namespace {

namespace pb = ::rescueplan::v1;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kTokenA = "token-of-alpha-3f9c";
const std::string kTokenB = "token-of-bravo-77ab";

// Runs a shell command, returning its exit code and (stdout + stderr) in *output.
int Shell(const std::string& command, std::string* output) {
  const std::string full = "(" + command + ") 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf{};
  std::string out;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Runs the server with `args` and waits (bounded by `timeout` 30 s) for it to exit by itself:
// for starts that must be refused. Returns the exit code; *output is its log.
int RunServerToExit(const std::vector<std::string>& args, std::string* output) {
  std::string command = "timeout 30 " + std::string(RESCUEPLAN_SERVER_BIN);
  for (const std::string& a : args) command += " '" + a + "'";
  return Shell(command, output);
}

class SecurityE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char dir_template[] = "/tmp/rescueplan-sec-XXXXXX";
    ASSERT_NE(mkdtemp(dir_template), nullptr);
    dir_ = dir_template;
    // An EC CA, a server certificate for localhost and 127.0.0.1, a client certificate.
    const std::string script =
        "set -e; cd " + dir_ +
        ";"
        "K='-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes';"
        "openssl req -x509 $K -keyout ca.key -out ca.pem -days 2 -subj /CN=rescueplan-test-ca;"
        "openssl req $K -keyout server.key -out server.csr -subj /CN=localhost;"
        "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext;"
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
        "  -out server.pem -days 2 -extfile san.ext;"
        "openssl req $K -keyout client.key -out client.csr -subj /CN=rescueplan-test-client;"
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
        "  -out client.pem -days 2;"
        "printf '# test tokens\\n%s alpha\\n%s bravo\\n'"
        "  $(printf %s '" +
        kTokenA +
        "' | sha256sum | cut -d' ' -f1)"
        "  $(printf %s '" +
        kTokenB +
        "' | sha256sum | cut -d' ' -f1) > tokens.txt;"
        "printf 'type octile\\nheight 4\\nwidth 4\\nmap\\n....\\n.@@.\\n....\\n....\\n' > tiny.map";
    std::string out;
    ASSERT_EQ(Shell(script, &out), 0) << out;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static std::string File(const std::string& name) { return dir_ + "/" + name; }
  static std::string Read(const std::string& name) {
    std::ifstream in(File(name));
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  void Start(ServerProcess* server, std::vector<std::string> extra) {
    std::string error;
    ASSERT_TRUE(server->Start(RESCUEPLAN_SERVER_BIN, extra, &error)) << error;
  }

  static std::shared_ptr<grpc::Channel> Tls(const std::string& address, bool client_cert) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = Read("ca.pem");
    if (client_cert) {
      ssl.pem_cert_chain = Read("client.pem");
      ssl.pem_private_key = Read("client.key");
    }
    return grpc::CreateChannel(address, grpc::SslCredentials(ssl));
  }
  static std::shared_ptr<grpc::Channel> Plain(const std::string& address) {
    return grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  }

  static grpc::Status Create(const std::shared_ptr<grpc::Channel>& channel,
                             const std::string& token, std::string* id = nullptr) {
    auto stub = pb::PlannerService::NewStub(channel);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
    pb::CreateSessionRequest req;
    req.set_rows(4);
    req.set_cols(4);
    pb::CreateSessionResponse resp;
    grpc::Status st = stub->CreateSession(&ctx, req, &resp);
    if (id) *id = resp.session().session_id();
    return st;
  }

  static std::string dir_;
};

std::string SecurityE2eTest::dir_;

TEST_F(SecurityE2eTest, TlsServesTlsOnlyAndTheTokenStillCounts) {
  ServerProcess server;
  Start(&server, {"--tls-cert-file", File("server.pem"), "--tls-key-file", File("server.key"),
                  "--auth-tokens-file", File("tokens.txt")});
  EXPECT_TRUE(Create(Tls(server.address(), false), kTokenA).ok());
  grpc::Status no_token = Create(Tls(server.address(), false), "");
  EXPECT_EQ(no_token.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  // A plaintext client gets no answer from a TLS server.
  grpc::Status plain = Create(Plain(server.address()), kTokenA);
  EXPECT_EQ(plain.error_code(), grpc::StatusCode::UNAVAILABLE) << plain.error_message();
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_THAT(server.Log(), Not(HasSubstr(kTokenA)));
}

TEST_F(SecurityE2eTest, MutualTlsNeedsAClientCertificate) {
  ServerProcess server;
  Start(&server, {"--tls-cert-file", File("server.pem"), "--tls-key-file", File("server.key"),
                  "--tls-client-ca-file", File("ca.pem")});
  grpc::Status without = Create(Tls(server.address(), false), "");
  EXPECT_EQ(without.error_code(), grpc::StatusCode::UNAVAILABLE) << without.error_message();
  grpc::Status with = Create(Tls(server.address(), true), "");
  EXPECT_TRUE(with.ok()) << with.error_message();
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(SecurityE2eTest, TokensMissingWrongAndRight) {
  ServerProcess server;
  Start(&server, {"--auth-tokens-file", File("tokens.txt")});
  grpc::Status missing = Create(Plain(server.address()), "");
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_THAT(missing.error_message(), HasSubstr("missing"));
  grpc::Status wrong = Create(Plain(server.address()), "not-" + kTokenA);
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_THAT(wrong.error_message(), Not(HasSubstr(kTokenA)));
  EXPECT_TRUE(Create(Plain(server.address()), kTokenA).ok());
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_THAT(server.Log(), Not(HasSubstr(kTokenA)));
  EXPECT_THAT(server.Log(), HasSubstr("tenant=alpha"));
}

TEST_F(SecurityE2eTest, TenantsAreIsolated) {
  ServerProcess server;
  Start(&server, {"--auth-tokens-file", File("tokens.txt")});
  auto channel = Plain(server.address());
  std::string id_a;
  ASSERT_TRUE(Create(channel, kTokenA, &id_a).ok());
  auto stub = pb::PlannerService::NewStub(channel);
  auto call = [&](const std::string& token, auto method, const auto& request, auto* response) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    ctx.AddMetadata("authorization", "Bearer " + token);
    return ((*stub).*method)(&ctx, request, response);
  };
  pb::GetSessionRequest get;
  get.set_session_id(id_a);
  pb::GetSessionResponse got;
  grpc::Status foreign = call(kTokenB, &pb::PlannerService::Stub::GetSession, get, &got);
  EXPECT_EQ(foreign.error_code(), grpc::StatusCode::NOT_FOUND);
  pb::DeleteSessionRequest del;
  del.set_session_id(id_a);
  pb::DeleteSessionResponse deleted;
  EXPECT_EQ(call(kTokenB, &pb::PlannerService::Stub::DeleteSession, del, &deleted).error_code(),
            grpc::StatusCode::NOT_FOUND);
  pb::ListSessionsResponse list_b, list_a;
  ASSERT_TRUE(
      call(kTokenB, &pb::PlannerService::Stub::ListSessions, pb::ListSessionsRequest(), &list_b)
          .ok());
  EXPECT_EQ(list_b.sessions_size(), 0);
  ASSERT_TRUE(
      call(kTokenA, &pb::PlannerService::Stub::ListSessions, pb::ListSessionsRequest(), &list_a)
          .ok());
  ASSERT_EQ(list_a.sessions_size(), 1);
  EXPECT_EQ(list_a.sessions(0).session_id(), id_a);
  EXPECT_TRUE(call(kTokenA, &pb::PlannerService::Stub::GetSession, get, &got).ok());
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(SecurityE2eTest, TheClientSendsItsTokenAndSpeaksTls) {
  ServerProcess server;
  Start(&server, {"--tls-cert-file", File("server.pem"), "--tls-key-file", File("server.key"),
                  "--auth-tokens-file", File("tokens.txt")});
  const std::string client = std::string(RESCUEPLAN_CLIENT_BIN) +
                             " upload --no-progress --address " + server.address() + " --map " +
                             File("tiny.map") + " --weight 1";
  std::string out;
  EXPECT_EQ(Shell(client + " --tls-ca-file " + File("ca.pem") + " --token " + kTokenA, &out), 0)
      << out;
  EXPECT_EQ(Shell("RESCUEPLAN_TOKEN=" + kTokenA + " RESCUEPLAN_TLS_CA_FILE=" + File("ca.pem") +
                      " " + client,
                  &out),
            0)
      << out;
  EXPECT_NE(Shell(client + " --tls-ca-file " + File("ca.pem"), &out), 0);
  EXPECT_THAT(out, HasSubstr("UNAUTHENTICATED"));
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(SecurityE2eTest, ANonLoopbackListenWithoutProtectionIsRefusedBeforeBinding) {
  std::string log;
  EXPECT_NE(RunServerToExit({"--listen", "0.0.0.0:0"}, &log), 0);
  EXPECT_THAT(log, HasSubstr("--allow-insecure"));
  EXPECT_NE(
      RunServerToExit({"--listen", "0.0.0.0:0", "--auth-tokens-file", File("tokens.txt")}, &log),
      0);
  EXPECT_THAT(log, HasSubstr("without TLS"));
}

TEST_F(SecurityE2eTest, ASecondServerOnAUsedPortExitsNonZero) {
  ServerProcess first;
  Start(&first, {});
  std::string log;
  EXPECT_NE(RunServerToExit({"--listen", first.address()}, &log), 0);
  EXPECT_THAT(log, HasSubstr("in use"));
  EXPECT_TRUE(Create(Plain(first.address()), "").ok());  // The first one still serves.
  EXPECT_EQ(first.Stop(), 0);
}

TEST_F(SecurityE2eTest, BadSecurityFilesStopTheStartNamingTheFlag) {
  std::string log;
  std::ofstream(File("bad_tokens.txt")) << "# ok\nzz alpha\n";
  EXPECT_NE(RunServerToExit(
                {"--listen", "127.0.0.1:0", "--auth-tokens-file", File("bad_tokens.txt")}, &log),
            0);
  EXPECT_THAT(log, HasSubstr("line 2"));
  // The client's key with the server's certificate: they do not match.
  EXPECT_NE(RunServerToExit({"--listen", "127.0.0.1:0", "--tls-cert-file", File("server.pem"),
                             "--tls-key-file", File("client.key")},
                            &log),
            0);
  EXPECT_THAT(log, HasSubstr("--tls-key-file"));
}

}  // namespace
}  // namespace rescueplan::e2e
