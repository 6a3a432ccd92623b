// Tokens and tenants: the tokens file format and its errors, the bearer check, the safe-default
// listen rule, tenant isolation in the session store, and the token check on every RPC in
// process (health stays open; another tenant's session reads as unknown).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <google/protobuf/util/json_util.h>
#include <httplib.h>

#include "rescueplan/server/security/auth.h"
#include "rescueplan/server/config.h"
#include "rescueplan/server/http/http_gateway.h"
#include "rescueplan/server/store/memory_session_store.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string Hex(const Authenticator::Digest& d) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : d) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

const std::string kAlphaToken = "alpha-secret-token";
const std::string kBravoToken = "bravo-secret-token";

std::string TokensText() {
  return "# tokens of the test\n\n" + Hex(Authenticator::Sha256(kAlphaToken)) + " alpha\n" +
         Hex(Authenticator::Sha256(kBravoToken)) + "\tbravo\r\n";
}

TEST(AuthenticatorTest, Sha256MatchesTheStandardVector) {
  // FIPS 180-2's example "abc".
  EXPECT_EQ(Hex(Authenticator::Sha256("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(AuthenticatorTest, RightTokenNamesItsTenant) {
  Result<Authenticator> auth = Authenticator::FromText(TokensText(), "tokens.txt");
  ASSERT_TRUE(auth.ok()) << auth.status().ToString();
  EXPECT_EQ(auth->token_count(), 2);
  const std::string alpha = "Bearer " + kAlphaToken, bravo = "Bearer " + kBravoToken;
  const std::string_view a = alpha, b = bravo;
  EXPECT_EQ(*auth->AuthenticateHeader(&a), "alpha");
  EXPECT_EQ(*auth->AuthenticateHeader(&b), "bravo");
}

TEST(AuthenticatorTest, MissingMalformedAndWrongTokensSayWhichWithoutEchoingIt) {
  Result<Authenticator> auth = Authenticator::FromText(TokensText(), "tokens.txt");
  ASSERT_TRUE(auth.ok());
  Result<std::string> missing = auth->AuthenticateHeader(nullptr);
  EXPECT_EQ(missing.status().code(), StatusCode::kUnauthenticated);
  EXPECT_THAT(missing.status().message(), HasSubstr("missing"));
  const std::string_view basic = "Basic c2VjcmV0";
  Result<std::string> malformed = auth->AuthenticateHeader(&basic);
  EXPECT_EQ(malformed.status().code(), StatusCode::kUnauthenticated);
  EXPECT_THAT(malformed.status().message(), HasSubstr("Bearer <token>"));
  EXPECT_THAT(malformed.status().message(), Not(HasSubstr("c2VjcmV0")));
  const std::string_view wrong = "Bearer not-the-alpha-token";
  Result<std::string> bad = auth->AuthenticateHeader(&wrong);
  EXPECT_EQ(bad.status().code(), StatusCode::kUnauthenticated);
  EXPECT_THAT(bad.status().message(), HasSubstr("not known"));
  EXPECT_THAT(bad.status().message(), Not(HasSubstr("not-the-alpha-token")));
}

TEST(AuthenticatorTest, WithoutTokensEveryoneIsTheAnonymousTenant) {
  Authenticator none;
  EXPECT_FALSE(none.enabled());
  Result<std::string> tenant = none.AuthenticateHeader(nullptr);
  ASSERT_TRUE(tenant.ok());
  EXPECT_EQ(*tenant, "");
}

TEST(AuthenticatorTest, BadLinesAreRefusedNamingTheLine) {
  const std::string hash = Hex(Authenticator::Sha256("x"));
  struct Case {
    std::string text;
    std::string line;
    std::string why;
  } cases[] = {
      {"# c\n" + hash + "\n", "line 2", "1 fields"},
      {hash + " a b\n", "line 1", "3 fields"},
      {"\n\nabc alpha\n", "line 3", "64 hex digits"},
      {hash.substr(0, 63) + "g alpha\n", "line 1", "64 hex digits"},
      {hash + "  -\n", "line 1", "sha256sum"},
      {hash + " al/pha\n", "line 1", "[A-Za-z0-9._-]"},
      {hash + " a\n" + hash + " b\n", "line 2", "twice"},
      {"# only comments\n\n", "", "lists no token"},
  };
  for (const Case& c : cases) {
    Result<Authenticator> auth = Authenticator::FromText(c.text, "tokens.txt");
    ASSERT_FALSE(auth.ok()) << c.text;
    EXPECT_EQ(auth.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(auth.status().message(), HasSubstr("tokens.txt"));
    EXPECT_THAT(auth.status().message(), HasSubstr(c.line));
    EXPECT_THAT(auth.status().message(), HasSubstr(c.why));
  }
  Result<Authenticator> unreadable = Authenticator::FromFile("/nonexistent/tokens.txt");
  EXPECT_EQ(unreadable.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(unreadable.status().message(), HasSubstr("--auth-tokens-file"));
}

TEST(SecurityConfigTest, LoopbackAddressesAreRecognised) {
  EXPECT_TRUE(IsLoopbackListen("127.0.0.1:50051"));
  EXPECT_TRUE(IsLoopbackListen("127.1.2.3:0"));
  EXPECT_TRUE(IsLoopbackListen("localhost:1"));
  EXPECT_TRUE(IsLoopbackListen("[::1]:50051"));
  EXPECT_FALSE(IsLoopbackListen("0.0.0.0:50051"));
  EXPECT_FALSE(IsLoopbackListen("[::]:50051"));
  EXPECT_FALSE(IsLoopbackListen("10.0.0.5:50051"));
  EXPECT_FALSE(IsLoopbackListen("128.0.0.1:50051"));
  EXPECT_FALSE(IsLoopbackListen("127.0.0.1.example.com:1"));
  EXPECT_FALSE(IsLoopbackListen("example.com:50051"));
}

// A configuration that `expose` opens beyond loopback is refused (kInvalidArgument, the message
// naming every one of `refused`), still refused with TLS alone (anyone could call: the message
// naming every one of `tls_only`), and accepted with TLS and tokens, or with --allow-insecure.
void ExpectExposedNeedsTlsAndTokens(void (*expose)(ServerConfig*),
                                    const std::vector<std::string>& refused,
                                    const std::vector<std::string>& tls_only) {
  ServerConfig c;
  expose(&c);
  Status s = ValidateConfig(c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  for (const std::string& words : refused) EXPECT_THAT(s.message(), HasSubstr(words));
  c.tls_cert_file = "cert.pem";
  c.tls_key_file = "key.pem";
  s = ValidateConfig(c);
  EXPECT_FALSE(s.ok());
  for (const std::string& words : tls_only) EXPECT_THAT(s.message(), HasSubstr(words));
  c.auth_tokens_file = "tokens.txt";
  EXPECT_TRUE(ValidateConfig(c).ok());
  ServerConfig insecure;
  expose(&insecure);
  insecure.allow_insecure = true;
  EXPECT_TRUE(ValidateConfig(insecure).ok());
}

TEST(SecurityConfigTest, ExposedWithoutTlsAndTokensRefusesNamingAllowInsecure) {
  ExpectExposedNeedsTlsAndTokens([](ServerConfig* c) { c->listen = "0.0.0.0:50051"; },
                                 {"--allow-insecure", "without TLS"}, {"without tokens"});
  EXPECT_TRUE(ValidateConfig(ServerConfig()).ok());  // The embedded default: loopback, open.
}

TEST(SecurityConfigTest, ExposedHttpGatewayNeedsTlsAndTokensToo) {
  // gRPC on loopback, the HTTP gateway on every interface.
  ExpectExposedNeedsTlsAndTokens(
      [](ServerConfig* c) { c->http_listen = "0.0.0.0:8080"; },
      {"--http-listen 0.0.0.0:8080 is not a loopback address", "--allow-insecure"}, {});
  ServerConfig loopback;
  loopback.http_listen = "127.0.0.1:8080";  // scripts/serve.sh's embedded start.
  EXPECT_TRUE(ValidateConfig(loopback).ok());
}

TEST(SecurityConfigTest, TlsFlagsGoTogether) {
  ServerConfig c;
  c.tls_cert_file = "cert.pem";
  EXPECT_THAT(ValidateConfig(c).message(), HasSubstr("--tls-key-file"));
  ServerConfig ca_only;
  ca_only.tls_client_ca_file = "ca.pem";
  EXPECT_THAT(ValidateConfig(ca_only).message(), HasSubstr("--tls-client-ca-file needs"));
}

TEST(SecurityConfigTest, FlagsHaveEnvironmentVariables) {
  ::setenv("RESCUEPLAN_AUTH_TOKENS_FILE", "/etc/tokens", 1);
  ::setenv("RESCUEPLAN_REFLECTION", "false", 1);
  const char* argv[] = {"rescueplan-server", "--tls-cert-file", "c.pem", "--tls-key-file", "k.pem"};
  ServerConfig c;
  bool exit_now = false;
  int code = 0;
  Status st = ParseConfig(5, argv, &c, &exit_now, &code);
  ::unsetenv("RESCUEPLAN_AUTH_TOKENS_FILE");
  ::unsetenv("RESCUEPLAN_REFLECTION");
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(c.auth_tokens_file, "/etc/tokens");
  EXPECT_FALSE(c.reflection);
  EXPECT_EQ(c.tls_cert_file, "c.pem");
}

TEST(TenantStoreTest, AnotherTenantsSessionIsUnknownAndUnlisted) {
  MemorySessionStore store(api::Limits{});
  Result<SessionSnapshot> a = store.Create("alpha", "a", {4, 4}, 60);
  Result<SessionSnapshot> b = store.Create("bravo", "b", {4, 4}, 60);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->tenant, "alpha");
  EXPECT_TRUE(store.Get("alpha", a->id).ok());
  Result<SessionSnapshot> foreign = store.Get("bravo", a->id);
  EXPECT_EQ(foreign.status().code(), StatusCode::kNotFound);
  // Exactly the message of an id nobody has: the id's existence is not confirmed.
  const std::string never = "0123456789abcdef0123456789abcdef";
  std::string unknown = store.Get("bravo", never).status().message();
  const std::size_t at = unknown.find(never);
  ASSERT_NE(at, std::string::npos);
  unknown.replace(at, never.size(), a->id);
  EXPECT_EQ(foreign.status().message(), unknown);
  EXPECT_EQ(store.Delete("bravo", a->id).code(), StatusCode::kNotFound);
  EXPECT_EQ(store
                .Update("bravo", a->id,
                        [](const SessionSnapshot&) -> Result<api::SessionChange> {
                          return api::SessionChange();
                        })
                .status()
                .code(),
            StatusCode::kNotFound);
  EXPECT_TRUE(store.Get("alpha", a->id).ok());  // Untouched by bravo's attempts.
  std::string next;
  Result<std::vector<SessionSnapshot>> listed = store.List("bravo", "", 100, &next);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].id, b->id);
  EXPECT_EQ(next, "");
}

TEST(TenantStoreTest, PagesCountOnlyTheCallersSessions) {
  MemorySessionStore store(api::Limits{});
  std::vector<std::string> mine;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(store.Create("other", "o", {2, 2}, 60).ok());
    mine.push_back(store.Create("me", "m", {2, 2}, 60)->id);
  }
  std::sort(mine.begin(), mine.end());
  std::vector<std::string> seen;
  std::string token;
  for (int page = 0; page < 10; ++page) {  // Bounded: 6 sessions in pages of 4 take 2 pages.
    std::string next;
    Result<std::vector<SessionSnapshot>> listed = store.List("me", token, 4, &next);
    ASSERT_TRUE(listed.ok());
    for (const SessionSnapshot& s : *listed) seen.push_back(s.id);
    if (next.empty()) break;
    token = next;
  }
  EXPECT_EQ(seen, mine);
}

// The service with a tokens file: every PlannerService RPC needs a token, health does not.
class TokenServiceTest : public ServiceFixture {
 protected:
  void SetUp() override {
    char path[] = "/tmp/rescueplan-tokens-XXXXXX";
    const int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    ::close(fd);
    tokens_file_ = path;
    std::ofstream(tokens_file_) << TokensText();
    ServerConfig c = TestConfig();
    c.auth_tokens_file = tokens_file_;
    StartServer(c);
  }
  void TearDown() override {
    StopServer();
    std::remove(tokens_file_.c_str());
  }
  static void WithToken(grpc::ClientContext* ctx, const std::string& token) {
    SetDeadline(ctx);
    ctx->AddMetadata("authorization", "Bearer " + token);
  }
  std::string tokens_file_;
};

TEST_F(TokenServiceTest, EveryRpcNeedsAToken) {
  pb::CreateSessionRequest create;
  create.set_rows(4);
  create.set_cols(4);
  pb::CreateSessionResponse created;
  {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    grpc::Status st = stub_->CreateSession(&ctx, create, &created);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_THAT(st.error_message(), HasSubstr("missing"));
  }
  {
    grpc::ClientContext ctx;
    WithToken(&ctx, "wrong");
    grpc::Status st = stub_->CreateSession(&ctx, create, &created);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_THAT(st.error_message(), HasSubstr("not known"));
  }
  {
    grpc::ClientContext ctx;
    WithToken(&ctx, kAlphaToken);
    ASSERT_TRUE(stub_->CreateSession(&ctx, create, &created).ok());
  }
  const std::string id = created.session().session_id();
  // Without a token, none of the session RPCs answers anything but UNAUTHENTICATED.
  pb::GetSessionRequest get;
  get.set_session_id(id);
  pb::GetSessionResponse got;
  grpc::ClientContext c1;
  SetDeadline(&c1);
  EXPECT_EQ(stub_->GetSession(&c1, get, &got).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  pb::ListSessionsResponse listed;
  grpc::ClientContext c2;
  SetDeadline(&c2);
  EXPECT_EQ(stub_->ListSessions(&c2, pb::ListSessionsRequest(), &listed).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(listed.sessions_size(), 0);
  pb::PlanResponse planned;
  grpc::ClientContext c3;
  SetDeadline(&c3);
  EXPECT_EQ(stub_->Plan(&c3, PlanRequestFor(id, 0, 0, 0, 3), &planned).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  pb::UploadHypothesesResponse uploaded;
  grpc::ClientContext c4;
  SetDeadline(&c4);
  auto writer = stub_->UploadHypotheses(&c4, &uploaded);
  writer->Write(Messages(id, {{"A", 1.0, std::vector<std::string>(4, "....")}})[0]);
  writer->WritesDone();
  EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  pb::DeleteSessionRequest del;
  del.set_session_id(id);
  pb::DeleteSessionResponse deleted;
  grpc::ClientContext c5;
  SetDeadline(&c5);
  EXPECT_EQ(stub_->DeleteSession(&c5, del, &deleted).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // Still there for its tenant.
  grpc::ClientContext c6;
  WithToken(&c6, kAlphaToken);
  EXPECT_TRUE(stub_->GetSession(&c6, get, &got).ok());
}

// The HTTP gateway goes through the same check: the Authorization header becomes the call's
// metadata, so a missing token is 401 and another tenant's session is 404, as over gRPC.
TEST_F(TokenServiceTest, HttpGatewayNeedsTokensAndKeepsTenantsApart) {
  HttpGatewayOptions options;
  options.listen = "127.0.0.1:0";
  options.threads = 2;
  auto gateway = HttpGateway::Start(options, server_->grpc_server());
  ASSERT_TRUE(gateway.ok()) << gateway.status().ToString();
  httplib::Client http("127.0.0.1", (*gateway)->port());
  const std::string body = R"({"rows": 4, "cols": 4})";
  const httplib::Headers alpha = {{"Authorization", "Bearer " + kAlphaToken}};
  const httplib::Headers bravo = {{"Authorization", "Bearer " + kBravoToken}};
  httplib::Result none = http.Post("/v1/sessions", body, "application/json");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401) << none->body;
  EXPECT_THAT(none->body, HasSubstr("UNAUTHENTICATED"));
  httplib::Result created = http.Post("/v1/sessions", alpha, body, "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 200) << created->body;
  pb::CreateSessionResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(created->body, &response).ok());
  const std::string path = "/v1/sessions/" + response.session().session_id();
  httplib::Result mine = http.Get(path.c_str(), alpha);
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->status, 200) << mine->body;
  httplib::Result theirs = http.Get(path.c_str(), bravo);
  ASSERT_TRUE(theirs);
  EXPECT_EQ(theirs->status, 404) << theirs->body;
  // The event stream: the same token check and tenant split, answered before any event.
  const std::string events = path + "/events";
  httplib::Result unsigned_watch = http.Get(events.c_str());
  ASSERT_TRUE(unsigned_watch);
  EXPECT_EQ(unsigned_watch->status, 401) << unsigned_watch->body;
  EXPECT_THAT(unsigned_watch->body, HasSubstr("UNAUTHENTICATED"));
  httplib::Result their_watch = http.Get(events.c_str(), bravo);
  ASSERT_TRUE(their_watch);
  EXPECT_EQ(their_watch->status, 404) << their_watch->body;
  httplib::Result list = http.Get("/v1/sessions", bravo);
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(list->body.find(response.session().session_id()), std::string::npos) << list->body;
  httplib::Result deleted = http.Delete(path.c_str(), bravo);
  ASSERT_TRUE(deleted);
  EXPECT_EQ(deleted->status, 404);
  mine = http.Get(path.c_str(), alpha);  // Bravo's delete changed nothing.
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->status, 200);
  (*gateway)->Shutdown(std::chrono::milliseconds(0));  // Before the gRPC server stops.
}

TEST_F(TokenServiceTest, TenantsSeeOnlyTheirOwnSessions) {
  pb::CreateSessionRequest create;
  create.set_rows(4);
  create.set_cols(4);
  pb::CreateSessionResponse a;
  grpc::ClientContext c1;
  WithToken(&c1, kAlphaToken);
  ASSERT_TRUE(stub_->CreateSession(&c1, create, &a).ok());
  pb::GetSessionRequest get;
  get.set_session_id(a.session().session_id());
  pb::GetSessionResponse got;
  grpc::ClientContext c2;
  WithToken(&c2, kBravoToken);
  grpc::Status st = stub_->GetSession(&c2, get, &got);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(st.error_message(), HasSubstr("unknown session"));
  pb::ListSessionsResponse listed;
  grpc::ClientContext c3;
  WithToken(&c3, kBravoToken);
  ASSERT_TRUE(stub_->ListSessions(&c3, pb::ListSessionsRequest(), &listed).ok());
  EXPECT_EQ(listed.sessions_size(), 0);
  grpc::ClientContext c4;
  WithToken(&c4, kAlphaToken);
  ASSERT_TRUE(stub_->ListSessions(&c4, pb::ListSessionsRequest(), &listed).ok());
  ASSERT_EQ(listed.sessions_size(), 1);
  EXPECT_EQ(listed.sessions(0).session_id(), a.session().session_id());
}

// Per-tenant quotas through the service: with tokens, one tenant cannot take every session or
// every byte of the server.
class TenantQuotaServiceTest : public TokenServiceTest {
 protected:
  void SetUp() override {}  // Each test starts its server with its own limits.
  void Start(ServerConfig c) {
    char path[] = "/tmp/rescueplan-tokens-XXXXXX";
    const int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    ::close(fd);
    tokens_file_ = path;
    std::ofstream(tokens_file_) << TokensText();
    c.auth_tokens_file = tokens_file_;
    StartServer(c);
  }
  grpc::Status CreateAs(const std::string& token, int rows, std::string* id) {
    pb::CreateSessionRequest create;
    create.set_rows(rows);
    create.set_cols(rows);
    pb::CreateSessionResponse created;
    grpc::ClientContext ctx;
    WithToken(&ctx, token);
    grpc::Status st = stub_->CreateSession(&ctx, create, &created);
    if (st.ok() && id) *id = created.session().session_id();
    return st;
  }
  // Four free hypotheses of rows x rows.
  grpc::Status UploadAs(const std::string& token, const std::string& id, int rows) {
    std::vector<TestHypothesis> hyps;
    for (int i = 0; i < 4; ++i)
      hyps.push_back({"h" + std::to_string(i), 0.25,
                      std::vector<std::string>(std::size_t(rows), std::string(rows, '.'))});
    grpc::ClientContext ctx;
    WithToken(&ctx, token);
    pb::UploadHypothesesResponse response;
    auto writer = stub_->UploadHypotheses(&ctx, &response);
    for (const auto& m : Messages(id, hyps))
      if (!writer->Write(m)) break;
    writer->WritesDone();
    return writer->Finish();
  }
};

TEST_F(TenantQuotaServiceTest, ByDefaultOneTenantGetsAtMostHalfTheSessions) {
  ServerConfig c = TestConfig();
  c.limits.max_sessions = 4;  // Default quota with tokens: 2 per tenant.
  Start(c);
  ASSERT_TRUE(CreateAs(kAlphaToken, 4, nullptr).ok());
  ASSERT_TRUE(CreateAs(kAlphaToken, 4, nullptr).ok());
  grpc::Status third = CreateAs(kAlphaToken, 4, nullptr);
  EXPECT_EQ(third.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(third.error_message(), HasSubstr("--max-sessions-per-tenant"));
  EXPECT_THAT(third.error_message(), HasSubstr("'alpha' has 2 sessions"));
  // Bravo still gets its share of the server.
  EXPECT_TRUE(CreateAs(kBravoToken, 4, nullptr).ok());
  EXPECT_TRUE(CreateAs(kBravoToken, 4, nullptr).ok());
  EXPECT_EQ(server_->service().store().session_count(), 4);
}

TEST_F(TenantQuotaServiceTest, ATenantsMemoryQuotaRefusesAnUploadAndKeepsItsSessions) {
  ServerConfig c = TestConfig();
  // One 128 x 128 map set of 4 hypotheses holds about 229 kB (MapSet::MemoryBytes): one fits
  // alpha's quota, two do not.
  c.max_memory_bytes_per_tenant = 300'000;
  Start(c);
  std::string a1, a2, b1;
  ASSERT_TRUE(CreateAs(kAlphaToken, 128, &a1).ok());
  ASSERT_TRUE(CreateAs(kAlphaToken, 128, &a2).ok());
  ASSERT_TRUE(CreateAs(kBravoToken, 128, &b1).ok());
  grpc::Status first = UploadAs(kAlphaToken, a1, 128);
  ASSERT_TRUE(first.ok()) << first.error_message();
  grpc::Status second = UploadAs(kAlphaToken, a2, 128);
  EXPECT_EQ(second.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(second.error_message(), HasSubstr("--max-memory-bytes-per-tenant"));
  pb::GetSessionRequest get;
  get.set_session_id(a2);
  pb::GetSessionResponse got;
  {
    grpc::ClientContext ctx;
    WithToken(&ctx, kAlphaToken);
    ASSERT_TRUE(stub_->GetSession(&ctx, get, &got).ok());
    EXPECT_EQ(got.session().generation(), 0u);  // The refused upload stored nothing.
  }
  grpc::Status bravo = UploadAs(kBravoToken, b1, 128);
  EXPECT_TRUE(bravo.ok()) << bravo.error_message();
  // Deleting alpha's first session frees its bytes for alpha's second.
  pb::DeleteSessionRequest del;
  del.set_session_id(a1);
  pb::DeleteSessionResponse deleted;
  grpc::ClientContext ctx;
  WithToken(&ctx, kAlphaToken);
  ASSERT_TRUE(stub_->DeleteSession(&ctx, del, &deleted).ok());
  grpc::Status retry = UploadAs(kAlphaToken, a2, 128);
  EXPECT_TRUE(retry.ok()) << retry.error_message();
}

TEST(TenantQuotaConfigTest, DefaultsAreHalfTheServerWithTokensAndNoneWithout) {
  ServerConfig c;
  EXPECT_EQ(EffectiveMaxSessionsPerTenant(c), 0);  // One anonymous tenant: no quota.
  EXPECT_EQ(EffectiveMaxMemoryBytesPerTenant(c), 0);
  c.auth_tokens_file = "tokens.txt";
  EXPECT_EQ(EffectiveMaxSessionsPerTenant(c), c.limits.max_sessions / 2);
  EXPECT_EQ(EffectiveMaxMemoryBytesPerTenant(c), c.limits.max_memory_bytes / 2);
  c.max_sessions_per_tenant = 7;
  c.max_memory_bytes_per_tenant = 1 << 20;
  EXPECT_EQ(EffectiveMaxSessionsPerTenant(c), 7);
  EXPECT_EQ(EffectiveMaxMemoryBytesPerTenant(c), 1 << 20);
  c.max_sessions_per_tenant = c.limits.max_sessions + 1;
  Status s = ValidateConfig(c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("--max-sessions-per-tenant"));
  c.max_sessions_per_tenant = 0;
  c.max_memory_bytes_per_tenant = -1;
  s = ValidateConfig(c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("--max-memory-bytes-per-tenant"));
}

TEST(TokenServerStartTest, ABadTokensFileStopsTheStartNamingTheLine) {
  char path[] = "/tmp/rescueplan-tokens-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  std::ofstream(path) << "# header\nnot-a-hash alpha\n";
  ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.auth_tokens_file = path;
  auto started = PlannerServer::Start(c);
  std::remove(path);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("line 2"));
}

}  // namespace
}  // namespace rescueplan::server::testing
