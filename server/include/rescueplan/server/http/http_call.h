// http_call: one HTTP call as a gateway route handler sees it (ApiRequest in, ApiReply or an
// ApiEventStream out, the CallGate that admits its in-process gRPC call) and the conversions every
// handler uses between HTTP/JSON and protobuf/gRPC: the request message from the body, query and
// path (BuildRequest), the caller's Authorization header as call metadata, protobuf JSON, and
// the gRPC code's HTTP status (HttpStatusFromGrpc) in the API's error body. The route table
// (http_api.h) and the event stream (http_events.h) both build on it; nothing here knows HTTP
// framing (http_gateway does that) or a particular RPC.
//
// Thread-safety: free functions on their arguments; CallGate implementations are thread-safe.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

namespace rescueplan::server {

// THE mapping from a gRPC code to an HTTP status, as Google's API conventions map them:
// INVALID_ARGUMENT, FAILED_PRECONDITION, OUT_OF_RANGE -> 400; UNAUTHENTICATED 401;
// PERMISSION_DENIED 403; NOT_FOUND 404; ALREADY_EXISTS, ABORTED 409; RESOURCE_EXHAUSTED 429;
// CANCELLED 499; UNIMPLEMENTED 501; UNAVAILABLE 503; DEADLINE_EXCEEDED 504; OK 200; else 500.
int HttpStatusFromGrpc(grpc::StatusCode code);

// THE error body of every HTTP error, whoever finds it (the service, the gateway's gate, httplib,
// the connection hub): {"error":{"code":<HTTP status>,"status":"INVALID_ARGUMENT","message":
// "..."}}, keys always in that order, no spaces.
std::string JsonErrorBody(const grpc::Status& status);
// The same shape with an explicit HTTP status, for errors the HTTP layer finds itself (no such
// route 404, wrong method 405, body too large 413, ...).
std::string JsonErrorBody(int http_status, grpc::StatusCode code, const std::string& message);
// `text` as a JSON string literal, quotes included: escapes only '"', '\\' and control
// characters; invalid UTF-8 becomes U+FFFD, so the body is always valid JSON.
std::string JsonString(std::string_view text);

// A message as protobuf JSON: lowerCamelCase names, zero values and empty lists printed (so a
// cell at row 0 reads {"row": 0, "col": 4}), enums by name, 64-bit integers as strings.
std::string ToJson(const google::protobuf::Message& message);

// Parses protobuf JSON into `message` (both name styles accepted, unknown fields rejected).
// INVALID_ARGUMENT naming `what` and the parser's reason on failure.
grpc::Status FromJson(const std::string& json, const std::string& what,
                      google::protobuf::Message* message);

// Sets a top-level scalar field (bool, integer, floating point, string, enum by name) from text,
// the field named as in the .proto or in lowerCamelCase. INVALID_ARGUMENT naming `what` (e.g.
// "query parameter page_size") when the field is unknown, not scalar, or the text does not fit.
grpc::Status SetFieldFromText(const std::string& name, const std::string& text,
                              const std::string& what, google::protobuf::Message* message);

// Splits a JSON array into its top-level elements' text (a non-array body is one element).
// Only the structure is scanned (strings and nesting); each element is parsed later by protobuf.
grpc::Status SplitJsonArray(const std::string& body, std::vector<std::string>* elements);

// Admits calls to the in-process channel while the gateway runs (so no call starts after the
// gRPC server began its shutdown) and lets the gateway cancel the ones in flight.
class CallGate {
 public:
  virtual ~CallGate() = default;
  // False once the gateway is closing: the caller must not start the call.
  virtual bool Enter(grpc::ClientContext* context) = 0;
  // As Enter, for a stream that has no end of its own (WatchSession): the gateway's shutdown
  // cancels it at once instead of waiting its grace period. False also when too many streams
  // are open (the caller answers RESOURCE_EXHAUSTED).
  virtual bool EnterStream(grpc::ClientContext* context) = 0;
  virtual void Leave(grpc::ClientContext* context) = 0;
  // True once the gateway began its shutdown.
  virtual bool closing() = 0;
};

// What a handler sees of an HTTP request.
struct ApiRequest {
  std::string body;
  // Decoded query parameters, in order.
  std::vector<std::pair<std::string, std::string>> query;
  // Path parameters: (field name from the pattern, decoded value), e.g. ("session_id", "ab12").
  std::vector<std::pair<std::string, std::string>> path_params;
  // The Authorization header (empty when absent), forwarded as `authorization` metadata.
  std::string authorization;
};

struct ApiReply {
  int http_status = 200;
  std::string json;
};

// An open server stream as Server-Sent Events (http_events.h has the one implementation).
class ApiEventStream {
 public:
  virtual ~ApiEventStream() = default;  // Cancels the call if it still runs.
  // Waits up to `wait` for the next event and sets `chunk` to its SSE text ("event: ...\ndata:
  // ...\n\n"), or to a keep-alive comment when none came. False once the stream ended (`chunk`
  // then holds its last text, possibly empty).
  virtual bool Next(std::chrono::milliseconds wait, std::string* chunk) = 0;
};

// Opens a stream: either `stream` is set, or the reply is the error to send instead.
using StreamOpener =
    std::function<ApiReply(const ApiRequest&, std::shared_ptr<ApiEventStream>* stream)>;

// Body (protobuf JSON), then query parameters, then path parameters into `message`.
grpc::Status BuildRequest(const ApiRequest& in, google::protobuf::Message* message);
// Puts the caller's Authorization header on `context` as `authorization` metadata
// (INVALID_ARGUMENT when it holds a control character).
grpc::Status ForwardAuthorization(const ApiRequest& in, grpc::ClientContext* context);
// {"error": ...} reply with the HTTP status of `status`.
ApiReply ErrorReply(const grpc::Status& status);

}  // namespace rescueplan::server
