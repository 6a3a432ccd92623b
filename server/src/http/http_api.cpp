// HTTP/JSON routes onto the PlannerService stub (see http_api.h).
#include "rescueplan/server/http/http_api.h"

#include "rescueplan/server/http/http_events.h"

namespace rescueplan::server {
namespace {

// Starts `call` on a fresh context carrying the caller's authorization, through the gate.
template <class Call>
grpc::Status CallThroughGate(CallGate* gate, const ApiRequest& in, Call&& call) {
  grpc::ClientContext context;
  if (grpc::Status s = ForwardAuthorization(in, &context); !s.ok()) return s;
  if (!gate->Enter(&context))
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down");
  grpc::Status status = call(&context);
  gate->Leave(&context);
  return status;
}

template <class Req, class Resp>
using UnaryMethod = grpc::Status (pb::PlannerService::Stub::*)(grpc::ClientContext*, const Req&,
                                                               Resp*);

// The generic unary bridge: every unary RPC of the table goes through it.
template <class Req, class Resp>
std::function<ApiReply(const ApiRequest&)> Unary(pb::PlannerService::Stub* stub,
                                                 UnaryMethod<Req, Resp> method, CallGate* gate) {
  return [stub, method, gate](const ApiRequest& in) -> ApiReply {
    Req request;
    if (grpc::Status s = BuildRequest(in, &request); !s.ok()) return ErrorReply(s);
    Resp response;
    grpc::Status s = CallThroughGate(gate, in, [&](grpc::ClientContext* context) {
      return (stub->*method)(context, request, &response);
    });
    if (!s.ok()) return ErrorReply(s);
    return {200, ToJson(response)};
  };
}

// UploadHypotheses: the body is a JSON array of UploadHypothesesRequest messages (or one
// message); the path's session id goes into the first, and they are streamed in order.
std::function<ApiReply(const ApiRequest&)> Upload(pb::PlannerService::Stub* stub, CallGate* gate) {
  return [stub, gate](const ApiRequest& in) -> ApiReply {
    std::vector<std::string> parts;
    if (grpc::Status s = SplitJsonArray(in.body, &parts); !s.ok()) return ErrorReply(s);
    if (parts.empty())
      return ErrorReply(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                     "the request body holds no upload message (send a JSON "
                                     "array of UploadHypothesesRequest messages, or one message)"));
    std::vector<pb::UploadHypothesesRequest> messages(parts.size());
    for (std::size_t k = 0; k < parts.size(); ++k) {
      grpc::Status s = FromJson(
          parts[k],
          "body element " + std::to_string(k) + " (0-based, an UploadHypothesesRequest in JSON)",
          &messages[k]);
      if (!s.ok()) return ErrorReply(s);
    }
    ApiRequest header;  // The request without its (possibly large) body.
    header.query = in.query;
    header.path_params = in.path_params;
    if (grpc::Status s = BuildRequest(header, &messages[0]); !s.ok()) return ErrorReply(s);
    pb::UploadHypothesesResponse response;
    grpc::Status s = CallThroughGate(gate, in, [&](grpc::ClientContext* context) {
      auto writer = stub->UploadHypotheses(context, &response);
      for (const auto& m : messages)
        if (!writer->Write(m)) break;  // The server ended the stream early: read its status.
      writer->WritesDone();
      return writer->Finish();
    });
    if (!s.ok()) return ErrorReply(s);
    return {200, ToJson(response)};
  };
}

}  // namespace

std::vector<ApiRoute> PlannerRoutes(pb::PlannerService::Stub* stub, CallGate* gate) {
  using S = pb::PlannerService::Stub;
  const std::string svc = "rescueplan.v1.PlannerService/";
  const std::string one = "/v1/sessions/{session_id}";
  // One line per RPC. WatchSession, a server stream, is answered as Server-Sent Events.
  return {
      {"POST", "/v1/sessions", svc + "CreateSession", Unary(stub, &S::CreateSession, gate)},
      {"GET", "/v1/sessions", svc + "ListSessions", Unary(stub, &S::ListSessions, gate)},
      {"GET", one, svc + "GetSession", Unary(stub, &S::GetSession, gate)},
      {"DELETE", one, svc + "DeleteSession", Unary(stub, &S::DeleteSession, gate)},
      {"POST", one + "/hypotheses", svc + "UploadHypotheses", Upload(stub, gate)},
      {"POST", one + ":generate", svc + "GenerateHypotheses",
       Unary(stub, &S::GenerateHypotheses, gate)},
      {"POST", one + ":plan", svc + "Plan", Unary(stub, &S::Plan, gate)},
      {"POST", one + ":evaluate", svc + "EvaluatePath", Unary(stub, &S::EvaluatePath, gate)},
      {"POST", one + ":observe", svc + "Observe", Unary(stub, &S::Observe, gate)},
      {"POST", one + ":resetBelief", svc + "ResetBelief", Unary(stub, &S::ResetBelief, gate)},
      {"POST", one + ":simulate", svc + "SimulateMission", Unary(stub, &S::SimulateMission, gate)},
      {"GET", one + "/events", svc + "WatchSession", nullptr, WatchEvents(stub, gate)},
  };
}

std::string CapabilitiesJson(const std::vector<ApiRoute>& routes, bool tls) {
  // Written directly (JsonString escapes), in route-table order, so the answer is the same bytes
  // on every start.
  std::string out = "{\"routes\":[";
  for (std::size_t i = 0; i < routes.size(); ++i) {
    const ApiRoute& r = routes[i];
    if (i > 0) out += ",";
    out += "{\"method\":" + JsonString(r.method) + ",\"path\":" + JsonString(r.pattern) +
           ",\"rpc\":" + JsonString(r.rpc) + "}";
  }
  out += std::string("],\"tls\":") + (tls ? "true" : "false") + "}";
  return out;
}

}  // namespace rescueplan::server
