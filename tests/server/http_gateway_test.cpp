// The HTTP/JSON gateway: the status mapping, the JSON helpers, and every route against a real
// PlannerServer + HttpGateway on 127.0.0.1:0 (HTTP answers compared with the gRPC answers for
// the same request, so the gateway is shown to add nothing and lose nothing).
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <httplib.h>

#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <regex>
#include <thread>

#include "rescueplan/server/http/http_api.h"
#include "rescueplan/server/http/http_gateway.h"
#include "rescueplan/api/grpc_status.h"
#include "http_test_client.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using google::protobuf::util::JsonStringToMessage;

TEST(HttpStatusFromGrpc, FollowsGoogleApiConventions) {
  using C = grpc::StatusCode;
  const std::pair<C, int> table[] = {
      {C::OK, 200},
      {C::INVALID_ARGUMENT, 400},
      {C::FAILED_PRECONDITION, 400},
      {C::OUT_OF_RANGE, 400},
      {C::UNAUTHENTICATED, 401},
      {C::PERMISSION_DENIED, 403},
      {C::NOT_FOUND, 404},
      {C::ALREADY_EXISTS, 409},
      {C::ABORTED, 409},
      {C::RESOURCE_EXHAUSTED, 429},
      {C::CANCELLED, 499},
      {C::UNIMPLEMENTED, 501},
      {C::UNAVAILABLE, 503},
      {C::DEADLINE_EXCEEDED, 504},
      {C::UNKNOWN, 500},
      {C::INTERNAL, 500},
      {C::DATA_LOSS, 500},
  };
  for (const auto& [code, http] : table)
    EXPECT_EQ(HttpStatusFromGrpc(code), http) << api::GrpcCodeName(code);
}

TEST(JsonErrorBody, HasCodeStatusAndEscapedMessage) {
  const std::string body = JsonErrorBody(
      grpc::Status(grpc::StatusCode::FAILED_PRECONDITION, "start \"(row 0, col 1)\"\nis blocked"));
  google::protobuf::Struct parsed;
  ASSERT_TRUE(JsonStringToMessage(body, &parsed).ok()) << body;
  const auto& error = parsed.fields().at("error").struct_value().fields();
  EXPECT_EQ(error.at("code").number_value(), 400);
  EXPECT_EQ(error.at("status").string_value(), "FAILED_PRECONDITION");
  EXPECT_EQ(error.at("message").string_value(), "start \"(row 0, col 1)\"\nis blocked");
  EXPECT_NE(body.find("\"code\":400"), std::string::npos) << body;  // An integer, not 400.0.
}

TEST(SplitJsonArray, SplitsTopLevelElementsOnly) {
  std::vector<std::string> parts;
  ASSERT_TRUE(SplitJsonArray(R"( [ {"a": "],\"x"}, {"b": [1, {"c": 2}]} ] )", &parts).ok());
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0], R"({"a": "],\"x"})");
  EXPECT_EQ(parts[1], R"({"b": [1, {"c": 2}]})");
  ASSERT_TRUE(SplitJsonArray(R"({"one": 1})", &parts).ok());
  EXPECT_EQ(parts, std::vector<std::string>{R"({"one": 1})"});
  ASSERT_TRUE(SplitJsonArray(" [ ] ", &parts).ok());
  EXPECT_TRUE(parts.empty());
  ASSERT_TRUE(SplitJsonArray("", &parts).ok());
  EXPECT_TRUE(parts.empty());
}

TEST(SplitJsonArray, RejectsBrokenArrays) {
  std::vector<std::string> parts;
  grpc::Status s = SplitJsonArray("[{}, ]", &parts);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("body element 1"), std::string::npos) << s.error_message();
  s = SplitJsonArray("[{}", &parts);
  EXPECT_NE(s.error_message().find("closing ']'"), std::string::npos) << s.error_message();
  s = SplitJsonArray("[{}] {}", &parts);
  EXPECT_NE(s.error_message().find("after its JSON array"), std::string::npos) << s.error_message();
}

TEST(SetFieldFromText, SetsScalarsByEitherNameAndNamesBadOnes) {
  pb::ListSessionsRequest list;
  ASSERT_TRUE(SetFieldFromText("page_size", "5", "q", &list).ok());
  EXPECT_EQ(list.page_size(), 5);
  ASSERT_TRUE(SetFieldFromText("pageToken", "abc", "q", &list).ok());
  EXPECT_EQ(list.page_token(), "abc");
  grpc::Status s = SetFieldFromText("page_size", "5x", "query parameter 'page_size'", &list);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("query parameter 'page_size'"), std::string::npos);
  s = SetFieldFromText("page_size", "4294967296", "q", &list);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  s = SetFieldFromText("pages", "1", "query parameter 'pages'", &list);
  EXPECT_NE(s.error_message().find("has no such field"), std::string::npos) << s.error_message();

  pb::GetSessionRequest get;
  ASSERT_TRUE(SetFieldFromText("include_rows", "true", "q", &get).ok());
  EXPECT_TRUE(get.include_rows());
  EXPECT_FALSE(SetFieldFromText("include_rows", "yes", "q", &get).ok());

  pb::PlanRequest plan;
  ASSERT_TRUE(SetFieldFromText("strategy", "STRATEGY_EXACT", "q", &plan).ok());
  EXPECT_EQ(plan.strategy(), pb::STRATEGY_EXACT);
  EXPECT_FALSE(SetFieldFromText("strategy", "EXACT", "q", &plan).ok());
  s = SetFieldFromText("start", "1", "q", &plan);
  EXPECT_NE(s.error_message().find("not a scalar field"), std::string::npos) << s.error_message();
  ASSERT_TRUE(SetFieldFromText("time_limit_ms", "100", "q", &plan).ok());
  EXPECT_FALSE(SetFieldFromText("time_limit_ms", "-1", "q", &plan).ok());
}

// A PlannerServer plus an HttpGateway on 127.0.0.1:0, and an HTTP client for it.
class GatewayFixture : public ServiceFixture {
 protected:
  void SetUp() override {
    ServiceFixture::SetUp();
    StartGateway(GatewayOptions());
  }
  void TearDown() override {
    StopGateway();  // Before the gRPC server (see http_gateway.h).
    ServiceFixture::TearDown();
  }
  HttpGatewayOptions GatewayOptions() {
    HttpGatewayOptions o;
    o.listen = "127.0.0.1:0";
    o.threads = 4;
    return o;
  }
  void StartGateway(const HttpGatewayOptions& options) {
    auto started = HttpGateway::Start(options, server_->grpc_server());
    ASSERT_TRUE(started.ok()) << started.status().ToString();
    gateway_ = std::move(started).value();
    client_ = std::make_unique<httplib::Client>("127.0.0.1", gateway_->port());
    client_->set_read_timeout(60, 0);
  }
  void StopGateway() {
    client_.reset();
    if (gateway_) gateway_->Shutdown(std::chrono::milliseconds(0));
    gateway_.reset();
  }

  struct Reply {
    int status = 0;
    std::string body;
    std::string content_type;
  };
  Reply Send(const std::string& method, const std::string& path, const std::string& body = "") {
    httplib::Result r = method == "GET" ? client_->Get(path.c_str())
                        : method == "DELETE"
                            ? client_->Delete(path.c_str())
                            : client_->Post(path.c_str(), body, "application/json");
    EXPECT_TRUE(r) << method << " " << path << ": " << httplib::to_string(r.error());
    if (!r) return {};
    return {r->status, r->body, r->get_header_value("Content-Type")};
  }
  // The error object of an error reply.
  static google::protobuf::Struct Error(const Reply& reply) {
    google::protobuf::Struct parsed;
    EXPECT_TRUE(JsonStringToMessage(reply.body, &parsed).ok()) << reply.body;
    return parsed.fields().count("error") ? parsed.fields().at("error").struct_value()
                                          : google::protobuf::Struct();
  }
  static std::string ErrorStatus(const Reply& r) {
    return Error(r).fields().count("status") ? Error(r).fields().at("status").string_value() : "";
  }
  static std::string ErrorMessage(const Reply& r) {
    return Error(r).fields().count("message") ? Error(r).fields().at("message").string_value() : "";
  }

  std::string CreateViaHttp() {
    Reply r = Send("POST", "/v1/sessions", R"({"rows": 10, "cols": 10, "label": "http"})");
    EXPECT_EQ(r.status, 200) << r.body;
    pb::CreateSessionResponse resp;
    EXPECT_TRUE(JsonStringToMessage(r.body, &resp).ok()) << r.body;
    return resp.session().session_id();
  }
  // The default hypotheses as a JSON array of upload messages (no session id: the path has it).
  static std::string UploadBody() {
    std::string body = "[";
    for (const auto& m : Messages("", DefaultHypotheses())) {
      if (body.size() > 1) body += ",";
      body += ToJson(m);
    }
    return body + "]";
  }

  std::unique_ptr<HttpGateway> gateway_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(GatewayFixture, CreateUploadPlanMatchGrpcAnswers) {
  const std::string id = CreateViaHttp();
  ASSERT_EQ(id.size(), 32u);
  Reply up = Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody());
  ASSERT_EQ(up.status, 200) << up.body;
  EXPECT_EQ(up.content_type, "application/json");
  pb::UploadHypothesesResponse uploaded;
  ASSERT_TRUE(JsonStringToMessage(up.body, &uploaded).ok());
  EXPECT_EQ(uploaded.hypotheses_received(), 2);
  EXPECT_EQ(uploaded.session().hypotheses_size(), 2);

  const std::string plan_body = R"({"start": {"row": 0, "col": 0}, "goal": {"row": 0, "col": 9},
      "include_baselines": true, "options": {"repair": "REPAIR_RULE_REPLAN"}})";
  Reply plan = Send("POST", "/v1/sessions/" + id + ":plan", plan_body);
  ASSERT_EQ(plan.status, 200) << plan.body;
  // Zero values are printed: the start cell reads row 0 and col 0, not {}.
  EXPECT_NE(plan.body.find(R"("start":{"row":0,"col":0})"), std::string::npos);
  pb::PlanResponse via_http;
  ASSERT_TRUE(JsonStringToMessage(plan.body, &via_http).ok());

  pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
  req.set_include_baselines(true);
  req.mutable_options()->set_repair(pb::REPAIR_RULE_REPLAN);
  pb::PlanResponse via_grpc;
  ASSERT_TRUE(Plan(req, &via_grpc).ok());
  // Timings differ from call to call; everything else must be the same.
  google::protobuf::util::MessageDifferencer diff;
  const auto* d = pb::PlanResponse::descriptor();
  const auto* sr = pb::StrategyReport::descriptor();
  diff.IgnoreField(d->FindFieldByName("seconds"));
  diff.IgnoreField(d->FindFieldByName("server_seconds"));
  diff.IgnoreField(sr->FindFieldByName("seconds"));
  std::string why;
  diff.ReportDifferencesToString(&why);
  EXPECT_TRUE(diff.Compare(via_grpc, via_http)) << why;
  EXPECT_NEAR(via_http.hypotheses(1).opt_length(), kLengthB, 1e-9);
}

TEST_F(GatewayFixture, GetListDeleteAndQueryParameters) {
  const std::string id = CreateViaHttp();
  CreateViaHttp();
  ASSERT_EQ(Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody()).status, 200);
  Reply get = Send("GET", "/v1/sessions/" + id + "?include_rows=true");
  ASSERT_EQ(get.status, 200) << get.body;
  pb::GetSessionResponse session;
  ASSERT_TRUE(JsonStringToMessage(get.body, &session).ok());
  ASSERT_EQ(session.session().hypotheses_size(), 2);
  EXPECT_EQ(session.session().hypotheses(0).rows_size(), 10);
  EXPECT_EQ(session.session().hypotheses(0).rows(8), WallRows(true, false)[8]);

  Reply page = Send("GET", "/v1/sessions?page_size=1");
  ASSERT_EQ(page.status, 200) << page.body;
  pb::ListSessionsResponse list;
  ASSERT_TRUE(JsonStringToMessage(page.body, &list).ok());
  EXPECT_EQ(list.sessions_size(), 1);
  EXPECT_FALSE(list.next_page_token().empty());

  Reply bad = Send("GET", "/v1/sessions?page_size=lots");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(ErrorStatus(bad), "INVALID_ARGUMENT");
  EXPECT_NE(ErrorMessage(bad).find("page_size"), std::string::npos) << bad.body;

  Reply del = Send("DELETE", "/v1/sessions/" + id);
  ASSERT_EQ(del.status, 200) << del.body;
  Reply gone = Send("GET", "/v1/sessions/" + id);
  EXPECT_EQ(gone.status, 404);
  EXPECT_EQ(ErrorStatus(gone), "NOT_FOUND");
  EXPECT_EQ(Error(gone).fields().at("code").number_value(), 404);
}

TEST_F(GatewayFixture, ErrorsKeepTheServiceCodeAndMessage) {
  const std::string id = CreateViaHttp();
  ASSERT_EQ(Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody()).status, 200);
  // start == goal: the service's own INVALID_ARGUMENT, word for word.
  Reply same = Send("POST", "/v1/sessions/" + id + ":plan",
                    R"({"start": {"row": 0, "col": 0}, "goal": {"row": 0, "col": 0}})");
  pb::PlanResponse unused;
  grpc::Status direct = Plan(PlanRequestFor(id, 0, 0, 0, 0), &unused);
  ASSERT_EQ(direct.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(same.status, 400);
  EXPECT_EQ(ErrorStatus(same), "INVALID_ARGUMENT");
  EXPECT_EQ(ErrorMessage(same), direct.error_message());
  // A blocked start: FAILED_PRECONDITION is 400 too.
  Reply blocked = Send("POST", "/v1/sessions/" + id + ":plan",
                       R"({"start": {"row": 0, "col": 5}, "goal": {"row": 0, "col": 9}})");
  EXPECT_EQ(blocked.status, 400);
  EXPECT_EQ(ErrorStatus(blocked), "FAILED_PRECONDITION");
  // Malformed JSON names the body and the parser's reason.
  Reply broken = Send("POST", "/v1/sessions/" + id + ":plan", R"({"start": {"row": 0,)");
  EXPECT_EQ(broken.status, 400);
  EXPECT_EQ(ErrorStatus(broken), "INVALID_ARGUMENT");
  EXPECT_NE(ErrorMessage(broken).find("request body (PlanRequest in JSON)"), std::string::npos)
      << broken.body;
  // A JSON body sent as a form (curl -d's Content-Type) is refused: JSON only (see
  // BodiesMustBeJson).
  httplib::Result form = client_->Post("/v1/sessions", R"({"rows": 3, "cols": 4})",
                                       "application/x-www-form-urlencoded");
  ASSERT_TRUE(form);
  EXPECT_EQ(form->status, 415) << form->body;
  // Unknown fields are refused, not ignored.
  Reply unknown = Send("POST", "/v1/sessions/" + id + ":plan", R"({"strat": 1})");
  EXPECT_EQ(unknown.status, 400);
  EXPECT_NE(ErrorMessage(unknown).find("strat"), std::string::npos) << unknown.body;
  // An empty key in an element of a repeated field: protobuf's parser alone would accept it.
  Reply empty_key = Send("POST", "/v1/sessions/" + id + ":observe",
                         R"({"robot": {}, "freeCells": [{"row": 0, "": {}}]})");
  EXPECT_EQ(empty_key.status, 400) << empty_key.body;
  EXPECT_NE(ErrorMessage(empty_key).find("freeCells[0]: a key names no field"), std::string::npos)
      << empty_key.body;
  // A body naming another session than the path.
  Reply other = Send("POST", "/v1/sessions/" + id + ":plan", R"({"session_id": "abc"})");
  EXPECT_EQ(other.status, 400);
  EXPECT_NE(ErrorMessage(other).find("differs"), std::string::npos) << other.body;
  // Upload element 1 unparsable: the session keeps what it had.
  const std::string before = StoredState(id);
  Reply element = Send("POST", "/v1/sessions/" + id + "/hypotheses",
                       R"([{"hypothesis": {"name": "x", "weight": 1}}, {"hypothesis": 3}])");
  EXPECT_EQ(element.status, 400);
  EXPECT_NE(ErrorMessage(element).find("body element 1"), std::string::npos) << element.body;
  EXPECT_EQ(StoredState(id), before);
  // Unknown session, unknown route.
  EXPECT_EQ(Send("POST", "/v1/sessions/0123456789abcdef0123456789abcdef:plan", "{}").status, 404);
  Reply no_route = Send("GET", "/v2/nothing");
  EXPECT_EQ(no_route.status, 404);
  EXPECT_EQ(ErrorStatus(no_route), "NOT_FOUND");
  EXPECT_NE(ErrorMessage(no_route).find("no route GET /v2/nothing"), std::string::npos);
}

TEST_F(GatewayFixture, ObserveAndResetBeliefRoutes) {
  const std::string id = CreateViaHttp();
  ASSERT_EQ(Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody()).status, 200);
  Reply seen = Send("POST", "/v1/sessions/" + id + ":observe",
                    R"({"robot": {"row": 0, "col": 0}, "free_cells": [{"row": 0, "col": 1}]})");
  ASSERT_EQ(seen.status, 200) << seen.body;
  pb::ObserveResponse observed;
  ASSERT_TRUE(JsonStringToMessage(seen.body, &observed).ok()) << seen.body;
  EXPECT_TRUE(observed.belief().active());
  EXPECT_EQ(observed.belief().known_free_cells(), 2);  // The robot's cell and (0, 1).

  Reply outside = Send("POST", "/v1/sessions/" + id + ":observe",
                       R"({"robot": {"row": 0, "col": 0}, "free_cells": [{"row": 10, "col": 0}]})");
  EXPECT_EQ(outside.status, 400);
  EXPECT_EQ(ErrorStatus(outside), "INVALID_ARGUMENT");
  EXPECT_NE(ErrorMessage(outside).find("free_cells[0] (row 10, col 0) is outside"),
            std::string::npos)
      << outside.body;

  Reply reset = Send("POST", "/v1/sessions/" + id + ":resetBelief", "{}");
  ASSERT_EQ(reset.status, 200) << reset.body;
  pb::GetSessionResponse info;
  ASSERT_TRUE(Get(id, &info).ok());
  EXPECT_FALSE(info.session().belief().active());
}

// GET /v1/sessions/{id}/events read on a thread of its own with its own client, so the test can
// call the gateway meanwhile. Every wait is bounded.
class EventStreamReader {
 public:
  EventStreamReader(int port, const std::string& path) {
    thread_ = std::thread([this, port, path] {
      httplib::Client client("127.0.0.1", port);
      client.set_read_timeout(60, 0);
      httplib::Result r = client.Get(
          path.c_str(),
          [this](const httplib::Response& response) {
            std::lock_guard<std::mutex> lock(mu_);
            status_ = response.status;
            content_type_ = response.get_header_value("Content-Type");
            return true;
          },
          [this](const char* data, std::size_t size) {
            std::lock_guard<std::mutex> lock(mu_);
            text_.append(data, size);
            changed_.notify_all();
            return true;
          });
      std::lock_guard<std::mutex> lock(mu_);
      ended_ = true;
      changed_.notify_all();
    });
  }
  ~EventStreamReader() {
    if (thread_.joinable()) thread_.join();
  }
  // Waits (at most 30 s) until the text received holds `needle`.
  bool WaitFor(const std::string& needle) {
    std::unique_lock<std::mutex> lock(mu_);
    return changed_.wait_for(lock, std::chrono::seconds(30),
                             [&] { return text_.find(needle) != std::string::npos; });
  }
  // Waits (at most 30 s) until the HTTP response is over.
  bool WaitEnded() {
    std::unique_lock<std::mutex> lock(mu_);
    return changed_.wait_for(lock, std::chrono::seconds(30), [&] { return ended_; });
  }
  std::string text() {
    std::lock_guard<std::mutex> lock(mu_);
    return text_;
  }
  int status() {
    std::lock_guard<std::mutex> lock(mu_);
    return status_;
  }
  std::string content_type() {
    std::lock_guard<std::mutex> lock(mu_);
    return content_type_;
  }

 private:
  std::mutex mu_;
  std::condition_variable changed_;
  std::string text_;
  std::string content_type_;
  int status_ = 0;
  bool ended_ = false;
  std::thread thread_;
};

// The data line of the first SSE event named `kind` after position `from`, parsed.
bool ParseEvent(const std::string& text, const std::string& kind, std::size_t from,
                pb::SessionEvent* event) {
  const std::size_t at = text.find("event: " + kind + "\ndata: ", from);
  if (at == std::string::npos) return false;
  const std::size_t data = text.find("data: ", at) + 6;
  const std::size_t end = text.find("\n\n", data);
  if (end == std::string::npos) return false;
  return JsonStringToMessage(text.substr(data, end - data), event).ok();
}

TEST_F(GatewayFixture, EventsStreamFollowsObserveAndEndsOnDelete) {
  const std::string id = CreateViaHttp();
  ASSERT_EQ(Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody()).status, 200);
  EventStreamReader stream(gateway_->port(), "/v1/sessions/" + id + "/events?send_current=true");
  // The current belief first: the stream is subscribed from here on.
  ASSERT_TRUE(stream.WaitFor("event: belief_changed\n")) << stream.text();
  EXPECT_EQ(stream.status(), 200);
  EXPECT_EQ(stream.content_type(), "text/event-stream");
  pb::SessionEvent current;
  ASSERT_TRUE(ParseEvent(stream.text(), "belief_changed", 0, &current)) << stream.text();
  EXPECT_EQ(current.belief_changed().reason(), pb::BELIEF_CHANGE_REASON_CURRENT);
  EXPECT_FALSE(current.belief_changed().belief().active());
  const std::size_t after_current = stream.text().size();

  Reply seen = Send("POST", "/v1/sessions/" + id + ":observe",
                    R"({"robot": {"row": 2, "col": 3}, "blocked_cells": [{"row": 2, "col": 4}]})");
  ASSERT_EQ(seen.status, 200) << seen.body;
  pb::ObserveResponse observed;
  ASSERT_TRUE(JsonStringToMessage(seen.body, &observed).ok());
  ASSERT_TRUE(stream.WaitFor("\"reason\":\"BELIEF_CHANGE_REASON_OBSERVE\"")) << stream.text();
  pb::SessionEvent change;
  ASSERT_TRUE(ParseEvent(stream.text(), "belief_changed", after_current, &change)) << stream.text();
  EXPECT_EQ(change.session_id(), id);
  EXPECT_EQ(change.belief_changed().robot().row(), 2);
  EXPECT_EQ(change.belief_changed().robot().col(), 3);
  EXPECT_EQ(change.belief_changed().belief().generation(), observed.belief().generation());
  EXPECT_EQ(change.belief_changed().belief().known_blocked_cells(), 1);
  ASSERT_EQ(change.belief_changed().belief().hypotheses_size(),
            observed.belief().hypotheses_size());
  for (int i = 0; i < observed.belief().hypotheses_size(); ++i)
    EXPECT_DOUBLE_EQ(change.belief_changed().belief().hypotheses(i).weight(),
                     observed.belief().hypotheses(i).weight());

  ASSERT_EQ(Send("DELETE", "/v1/sessions/" + id).status, 200);
  ASSERT_TRUE(stream.WaitEnded()) << stream.text();
  pb::SessionEvent ended;
  ASSERT_TRUE(ParseEvent(stream.text(), "ended", 0, &ended)) << stream.text();
  EXPECT_EQ(ended.ended().reason(), pb::WATCH_END_REASON_SESSION_DELETED);
  EXPECT_EQ(stream.text().find("event: error"), std::string::npos) << stream.text();
}

TEST_F(GatewayFixture, EventsStreamErrorsBeforeTheStreamAreJson) {
  Reply unknown = Send("GET", "/v1/sessions/0123456789abcdef0123456789abcdef/events");
  EXPECT_EQ(unknown.status, 404) << unknown.body;
  EXPECT_EQ(unknown.content_type, "application/json");
  EXPECT_EQ(ErrorStatus(unknown), "NOT_FOUND");
  const std::string id = CreateViaHttp();
  Reply bad = Send("GET", "/v1/sessions/" + id + "/events?send_current=perhaps");
  EXPECT_EQ(bad.status, 400) << bad.body;
  EXPECT_NE(ErrorMessage(bad).find("send_current"), std::string::npos) << bad.body;
}

TEST_F(GatewayFixture, ShutdownEndsOpenEventStreamsAtOnce) {
  const std::string id = CreateViaHttp();
  EventStreamReader stream(gateway_->port(), "/v1/sessions/" + id + "/events?send_current=true");
  ASSERT_TRUE(stream.WaitFor("event: belief_changed\n")) << stream.text();
  // A grace period far longer than the test may take: the stream must not wait it out.
  const auto begin = std::chrono::steady_clock::now();
  gateway_->Shutdown(std::chrono::minutes(10));
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::minutes(1));
  ASSERT_TRUE(stream.WaitEnded()) << stream.text();
  pb::SessionEvent unused;
  EXPECT_FALSE(ParseEvent(stream.text(), "ended", 0, &unused)) << stream.text();
  EXPECT_NE(stream.text().find("event: error\ndata: "), std::string::npos) << stream.text();
  EXPECT_NE(stream.text().find("shutting down"), std::string::npos) << stream.text();
}

TEST_F(GatewayFixture, HealthCapabilitiesAndConsole) {
  Reply health = Send("GET", "/healthz");
  EXPECT_EQ(health.status, 200);
  EXPECT_NE(health.body.find("SERVING"), std::string::npos) << health.body;

  Reply caps = Send("GET", "/v1/capabilities");
  ASSERT_EQ(caps.status, 200);
  google::protobuf::Struct parsed;
  ASSERT_TRUE(JsonStringToMessage(caps.body, &parsed).ok()) << caps.body;
  const auto& routes = parsed.fields().at("routes").list_value().values();
  // Every PlannerService RPC, WatchSession as the events stream.
  EXPECT_EQ(routes.size(), 12);
  bool plan = false, observe = false, events = false;
  for (const auto& r : routes) {
    const std::string& p = r.struct_value().fields().at("path").string_value();
    plan = plan || p == "/v1/sessions/{session_id}:plan";
    observe = observe || p == "/v1/sessions/{session_id}:observe";
    events = events || (p == "/v1/sessions/{session_id}/events" &&
                        r.struct_value().fields().at("rpc").string_value() ==
                            "rescueplan.v1.PlannerService/WatchSession");
  }
  EXPECT_TRUE(plan) << caps.body;
  EXPECT_TRUE(observe) << caps.body;
  EXPECT_TRUE(events) << caps.body;

  httplib::Result page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'self'"),
            std::string::npos);
  EXPECT_NE(page->body.find("<title>rescueplan console</title>"), std::string::npos);
  EXPECT_EQ(Send("GET", "/console/nothing.js").status, 404);
}

TEST_F(GatewayFixture, BodyLargerThanTheLimitIs413) {
  StopGateway();
  HttpGatewayOptions small = GatewayOptions();
  small.max_body_bytes = 2048;
  StartGateway(small);
  Reply big = Send("POST", "/v1/sessions", std::string(4096, ' ') + "{}");
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(ErrorStatus(big), "RESOURCE_EXHAUSTED");
  EXPECT_NE(ErrorMessage(big).find("2048 bytes"), std::string::npos) << big.body;
  EXPECT_EQ(Send("POST", "/v1/sessions", R"({"rows": 2, "cols": 2})").status, 200);
}

// HTTP conventions: 405 with Allow, empty bodies, 415, messages for curl users, a true
// 413, one error shape.
TEST_F(GatewayFixture, WrongMethodOnAKnownRouteIs405WithAllow) {
  const std::string id = CreateViaHttp();
  Reply get_plan = Send("GET", "/v1/sessions/" + id + ":plan");
  EXPECT_EQ(get_plan.status, 405) << get_plan.body;
  EXPECT_EQ(ErrorStatus(get_plan), "UNIMPLEMENTED");
  EXPECT_NE(ErrorMessage(get_plan).find("it takes POST"), std::string::npos) << get_plan.body;
  httplib::Result r = client_->Get(("/v1/sessions/" + id + ":plan").c_str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->get_header_value("Allow"), "POST");
  httplib::Result put = client_->Put("/v1/sessions", "{}", "application/json");
  ASSERT_TRUE(put);
  EXPECT_EQ(put->status, 405);
  EXPECT_EQ(put->get_header_value("Allow"), "GET, HEAD, POST");
  httplib::Result post_one =
      client_->Post(("/v1/sessions/" + id).c_str(), "{}", "application/json");
  ASSERT_TRUE(post_one);
  EXPECT_EQ(post_one->status, 405);
  EXPECT_EQ(post_one->get_header_value("Allow"), "DELETE, GET, HEAD");
  httplib::Result del_health = client_->Delete("/healthz");
  ASSERT_TRUE(del_health);
  EXPECT_EQ(del_health->status, 405);
  EXPECT_EQ(del_health->get_header_value("Allow"), "GET, HEAD");
  // An unknown path stays 404, and the session was left alone.
  EXPECT_EQ(Send("GET", "/v1/session").status, 404);
  EXPECT_EQ(Send("GET", "/v1/sessions/" + id).status, 200);
}

TEST_F(GatewayFixture, EmptyBodyIsAcceptedWhereNoFieldIsRequired) {
  const std::string id = CreateViaHttp();
  ASSERT_EQ(Send("POST", "/v1/sessions/" + id + "/hypotheses", UploadBody()).status, 200);
  const std::string host = "Host: 127.0.0.1:" + std::to_string(gateway_->port()) + "\r\n";
  // curl -X POST URL: neither Content-Length nor a body, so the request has no body (RFC 9112);
  // before, the gateway waited for one until its read timeout and answered 400.
  const auto begin = std::chrono::steady_clock::now();
  RawHttp bare(gateway_->port());
  ASSERT_TRUE(bare.Send("POST /v1/sessions/" + id + ":resetBelief HTTP/1.1\r\n" + host + "\r\n"));
  RawHttp::Response reset = bare.Read();
  ASSERT_TRUE(reset.complete);
  EXPECT_EQ(reset.status, 200) << reset.body;
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(2));
  // Content-Length: 0, with curl -d ''`s form type or none at all.
  for (const char* type : {"", "Content-Type: application/x-www-form-urlencoded\r\n"}) {
    RawHttp empty(gateway_->port());
    ASSERT_TRUE(empty.Send("POST /v1/sessions/" + id + ":resetBelief HTTP/1.1\r\n" + host + type +
                           "Content-Length: 0\r\n\r\n"));
    RawHttp::Response answer = empty.Read();
    EXPECT_EQ(answer.status, 200) << type << answer.body;
  }
  // Where a field is required, the service says which.
  Reply no_upload = Send("POST", "/v1/sessions/" + id + "/hypotheses", "");
  EXPECT_EQ(no_upload.status, 400);
  EXPECT_NE(ErrorMessage(no_upload).find("no upload message"), std::string::npos) << no_upload.body;
}

TEST_F(GatewayFixture, BodiesMustBeJson) {
  const std::string body = R"({"rows": 3, "cols": 4})";
  for (const char* type : {"application/x-www-form-urlencoded", "text/plain", "multipart/form-data",
                           "application/json; charset=iso-8859-1", "application/jsonx"}) {
    httplib::Result r = client_->Post("/v1/sessions", body, type);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 415) << type << ": " << r->body;
    Reply reply{r->status, r->body, r->get_header_value("Content-Type")};
    EXPECT_NE(ErrorMessage(reply).find("send the header Content-Type: application/json (curl: "
                                       "--json, or -H 'Content-Type: application/json')"),
              std::string::npos)
        << r->body;
  }
  for (const char* type : {"application/json", "application/json; charset=utf-8",
                           "Application/JSON;charset=\"UTF-8\""}) {
    httplib::Result r = client_->Post("/v1/sessions", body, type);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << type << ": " << r->body;
  }
  // A body without any Content-Type, and a compressed one.
  const std::string host = "Host: 127.0.0.1:" + std::to_string(gateway_->port()) + "\r\n";
  RawHttp untyped(gateway_->port());
  ASSERT_TRUE(untyped.Send("POST /v1/sessions HTTP/1.1\r\n" + host +
                           "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body));
  RawHttp::Response no_type = untyped.Read();
  EXPECT_EQ(no_type.status, 415) << no_type.body;
  EXPECT_NE(no_type.body.find("has no Content-Type"), std::string::npos) << no_type.body;
  RawHttp gzip(gateway_->port());
  ASSERT_TRUE(gzip.Send("POST /v1/sessions HTTP/1.1\r\n" + host +
                        "Content-Type: application/json\r\nContent-Encoding: gzip\r\n"
                        "Content-Length: 4\r\n\r\nabcd"));
  RawHttp::Response zipped = gzip.Read();
  EXPECT_EQ(zipped.status, 415) << zipped.body;
  EXPECT_NE(zipped.body.find("must not be compressed"), std::string::npos) << zipped.body;
}

TEST_F(GatewayFixture, TooLargeSaysTheTrueSize) {
  // A form-encoded body over 8 KiB: 415 (it is not JSON), never "larger than 67108864 bytes".
  const std::string big_json = R"({"label": ")" + std::string(9000, 'x') + R"("})";
  httplib::Result form =
      client_->Post("/v1/sessions", big_json, "application/x-www-form-urlencoded");
  ASSERT_TRUE(form);
  EXPECT_EQ(form->status, 415) << form->body;
  // The same 9 KB as JSON is read whole: the service judges it (a label longer than 64 bytes).
  Reply label = Send("POST", "/v1/sessions", big_json);
  EXPECT_EQ(label.status, 400) << label.body;
  EXPECT_EQ(ErrorStatus(label), "INVALID_ARGUMENT");
  // Over the limit: the announced size and the limit, before any of it is read.
  StopGateway();
  HttpGatewayOptions small = GatewayOptions();
  small.max_body_bytes = 4096;
  StartGateway(small);
  Reply big = Send("POST", "/v1/sessions", big_json);
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(ErrorStatus(big), "RESOURCE_EXHAUSTED");
  EXPECT_NE(ErrorMessage(big).find("the request body is " + std::to_string(big_json.size()) +
                                   " bytes, more than this server takes (4096 bytes, "
                                   "--max-message-bytes)"),
            std::string::npos)
      << big.body;
  // Chunked, without a length: cut off at the limit.
  RawHttp chunked(gateway_->port());
  const std::string chunk = std::string(3000, ' ');
  ASSERT_TRUE(chunked.Send(
      "POST /v1/sessions HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(gateway_->port()) +
      "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
      "bb8\r\n" +
      chunk + "\r\nbb8\r\n" + chunk + "\r\n0\r\n\r\n"));
  RawHttp::Response cut = chunked.Read();
  EXPECT_EQ(cut.status, 413) << cut.body;
  EXPECT_NE(cut.body.find("larger than this server takes (4096 bytes"), std::string::npos)
      << cut.body;
}

TEST_F(GatewayFixture, EveryErrorHasOneShapeWithItsKeysInOrder) {
  const std::string id = CreateViaHttp();
  const std::regex shape(
      R"(\{"error":\{"code":([0-9]{3}),"status":"[A-Z_]+","message":"([^"\\]|\\.)*"\}\})");
  std::vector<std::pair<int, std::string>> bodies;
  auto add = [&](httplib::Result r) {
    ASSERT_TRUE(r);
    bodies.emplace_back(r->status, r->body);
  };
  add(client_->Get("/v2/<nothing>"));                           // 404, the gateway's.
  add(client_->Get(("/v1/sessions/" + id + ":plan").c_str()));  // 405.
  add(client_->Post("/v1/sessions", "{}", "text/plain"));       // 415.
  add(client_->Post(("/v1/sessions/" + id + ":plan").c_str(), "{", "application/json"));  // 400.
  add(client_->Get("/v1/sessions/0123456789abcdef0123456789abcdef"));  // 404, the service's.
  add(client_->Get("/console/missing.js"));                            // 404, the console's.
  add(client_->Get("/v1/sessions?page_size=lots"));                    // 400.
  for (const auto& [status, body] : bodies) {
    std::smatch m;
    ASSERT_TRUE(std::regex_match(body, m, shape)) << body;
    EXPECT_EQ(std::stoi(m[1].str()), status) << body;
  }
  // Text for people: '<' stays '<' (protobuf's printer wrote \u003c).
  EXPECT_NE(bodies[0].second.find("no route GET /v2/<nothing>"), std::string::npos)
      << bodies[0].second;
  EXPECT_EQ(bodies[0].second.find("\\u003c"), std::string::npos) << bodies[0].second;
  // Control characters and invalid UTF-8 are escaped or replaced: still valid JSON.
  const std::string odd = JsonErrorBody(400, grpc::StatusCode::INVALID_ARGUMENT,
                                        std::string("a\x01\"\\\n\xff\xc3\xa9<b>"));
  EXPECT_EQ(odd,
            "{\"error\":{\"code\":400,\"status\":\"INVALID_ARGUMENT\",\"message\":"
            "\"a\\u0001\\\"\\\\\\n\xef\xbf\xbd\xc3\xa9<b>\"}}");
  google::protobuf::Struct parsed;
  EXPECT_TRUE(JsonStringToMessage(odd, &parsed).ok()) << odd;
}

TEST_F(GatewayFixture, PortInUseIsRefusedAndShutdownRefusesNewCalls) {
  HttpGatewayOptions same = GatewayOptions();
  same.listen = "127.0.0.1:" + std::to_string(gateway_->port());
  auto second = HttpGateway::Start(same, server_->grpc_server());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(second.status().message().find("could not listen for HTTP"), std::string::npos);

  HttpGatewayOptions no_port = GatewayOptions();
  no_port.listen = "localhost";
  auto bad = HttpGateway::Start(no_port, server_->grpc_server());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);

  gateway_->Shutdown(std::chrono::milliseconds(0));
  EXPECT_FALSE(client_->Get("/healthz"));  // The listener is closed.
}

// HTTPS with a certificate made at test time by the openssl command.
TEST_F(GatewayFixture, ServesHttpsWithACertificate) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rescueplan_https_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string cert = (dir / "cert.pem").string(), key = (dir / "key.pem").string();
  const std::string cmd =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 "
      "-addext subjectAltName=IP:127.0.0.1 -keyout " +
      key + " -out " + cert + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "openssl is needed (scripts/setup.sh installs it)";
  StopGateway();
  HttpGatewayOptions tls = GatewayOptions();
  tls.tls_cert_file = cert;
  tls.tls_key_file = key;
  auto started = HttpGateway::Start(tls, server_->grpc_server());
  ASSERT_TRUE(started.ok()) << started.status().ToString();
  gateway_ = std::move(started).value();
  EXPECT_EQ(gateway_->console_url(), "https://127.0.0.1:" + std::to_string(gateway_->port()) + "/");
  httplib::SSLClient https("127.0.0.1", gateway_->port());
  https.set_ca_cert_path(cert.c_str());
  https.enable_server_certificate_verification(true);
  // Connections that never finish their TLS handshake (8, twice the request threads) hold no
  // thread: a full HTTPS request still gets through at once.
  std::vector<std::unique_ptr<RawHttp>> stalled;
  for (int i = 0; i < 8; ++i) {
    stalled.push_back(std::make_unique<RawHttp>(gateway_->port()));
    stalled.back()->Send(std::string("\x16\x03\x01", 3));  // The start of a ClientHello.
  }
  const auto begin = std::chrono::steady_clock::now();
  httplib::Result r = https.Get("/healthz");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(2));
  stalled.clear();
  // Plain HTTP to the HTTPS port gets no HTTP answer.
  httplib::Client plain("127.0.0.1", gateway_->port());
  plain.set_read_timeout(5, 0);
  httplib::Result p = plain.Get("/healthz");
  EXPECT_TRUE(!p || p->status != 200);

  tls.tls_key_file = (dir / "missing.pem").string();
  auto broken = HttpGateway::Start(tls, server_->grpc_server());
  EXPECT_EQ(broken.status().code(), StatusCode::kInvalidArgument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rescueplan::server::testing
