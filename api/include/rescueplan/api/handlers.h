// handlers: the body of every PlannerService RPC as plain functions, so the server's reactors stay
// thin (find the session, run these, log, Finish) and the client's --local mode runs exactly what
// the server runs. Each CPU-bound RPC comes in two phases:
//   Prepare...: validates the request against the session and the limits (fast; any thread) and
//               resolves the time budget the caller turns into a StopCheck;
//   Run...:     the core call and the response (CPU-bound; the server runs it on a worker).
// Errors are core Statuses naming the field; grpc_status.h maps them to gRPC.
//
// Thread-safety: free functions on values; safe from any thread. The MapSet is immutable.
#pragma once

#include <cstdint>
#include <string>

#include "rescueplan/api/convert.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/api/session.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/core/strategies.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::api {

// kInvalidArgument naming session_id unless it is 32 lower-case hex digits (api/safe_text.h).
Status RequireSessionId(const std::string& id);
// kFailedPrecondition when the session has no map set yet (says how to get one).
Status RequireMaps(const SessionSnapshot& session);

// CreateSession: the new session's label, geometry and TTL.
struct CreateSessionCall {
  std::string label;
  SessionGeometry geometry;
  std::int64_t ttl_s = 0;
  double mismatch_factor = kDefaultMismatchFactor;  // eps of the session's belief.
};
Result<CreateSessionCall> PrepareCreateSession(const pb::CreateSessionRequest& request,
                                               const Limits& limits);

// ListSessions: the page size (0 means 100; 1..1000 allowed).
Result<int> ToPageSize(const pb::ListSessionsRequest& request);
// ListSessions: the page token is empty or a session id (a previous page's next_page_token);
// anything else is kInvalidArgument naming page_token.
Status ToPageToken(const pb::ListSessionsRequest& request);

// Plan.
struct PlanCall {
  PlanRequest request;
  std::int64_t budget_ms = 0;
};
Result<PlanCall> PreparePlan(const pb::PlanRequest& request, const MapSet& maps,
                             const Limits& limits);
// Fills the resolved start/goal and the report; session_id, generation and server_seconds are the
// caller's.
Status RunPlan(const PlanCall& call, const MapSet& maps, bool omit_paths, const StopCheck& stop,
               pb::PlanResponse* response);

// EvaluatePath.
struct EvaluateCall {
  Path path;
  PlanOptions options;
  std::int64_t budget_ms = 0;
};
Result<EvaluateCall> PrepareEvaluate(const pb::EvaluatePathRequest& request, const MapSet& maps,
                                     const Limits& limits);
// Fills the evaluation and its seconds; session_id and generation are the caller's.
Status RunEvaluate(const EvaluateCall& call, const MapSet& maps, bool omit_paths,
                   const StopCheck& stop, pb::EvaluatePathResponse* response);

// GenerateHypotheses (budget: the limits' default_plan_ms).
struct GenerateCall {
  HypothesisPrior prior;
  GeneratorOptions options;
  std::int64_t budget_ms = 0;
};
Result<GenerateCall> PrepareGenerate(const pb::GenerateHypothesesRequest& request,
                                     const SessionGeometry& geometry, const Limits& limits);
Result<MapSet> RunGenerate(const GenerateCall& call, const StopCheck& stop);

}  // namespace rescueplan::api
