// http_api: the HTTP/JSON routes of the gateway, as a table of (method, path pattern, RPC,
// handler). Every handler turns the HTTP request into the RPC's request message (BuildRequest:
// protobuf JSON body, query parameters and path parameters set by field name), calls the RPC
// through a PlannerService stub on the server's in-process channel, and turns the answer back
// into protobuf JSON, or into an error body whose HTTP status comes from HttpStatusFromGrpc (the
// conversions are http_call.h's). So HTTP uses exactly the handlers, limits, tokens (the
// `authorization` header is forwarded as call metadata) and error mapping of gRPC. Nothing here
// knows HTTP framing: http_gateway does that.
//
// Adding an RPC to HTTP is one line in PlannerRoutes (see http_api.cpp).
//
// Thread-safety: the route table is read-only once built; handlers run concurrently on the
// gateway's threads (the stub and the CallGate are thread-safe).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rescueplan/server/http/http_call.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

struct ApiRoute {
  // "GET", "POST" or "DELETE".
  std::string method;
  // Path with parameters in braces naming request fields: "/v1/sessions/{session_id}:plan".
  std::string pattern;
  // The RPC it calls, e.g. "rescueplan.v1.PlannerService/Plan".
  std::string rpc;
  std::function<ApiReply(const ApiRequest&)> handle;
  // Set instead of `handle` for a route answered as Server-Sent Events.
  StreamOpener open_stream = nullptr;
};

// The routes of rescueplan.v1.PlannerService (docs/http.md). `stub` and `gate` must outlive
// the routes.
std::vector<ApiRoute> PlannerRoutes(pb::PlannerService::Stub* stub, CallGate* gate);

// The route list as JSON for GET /v1/capabilities: {"routes": [{"method", "path", "rpc"}...]}.
// Consoles use it to show controls only for routes the server has.
std::string CapabilitiesJson(const std::vector<ApiRoute>& routes, bool tls);

}  // namespace rescueplan::server
