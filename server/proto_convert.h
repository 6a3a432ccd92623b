// proto_convert: the one place where rescueplan.v1 messages meet core types. Data flows one way:
// request message -> core input (validated, errors naming the field) -> core call -> core result
// -> response message. ToGrpcStatus is THE mapping from core StatusCode to grpc::Status; nothing
// else in the server builds a non-OK grpc::Status from a core status.
//
// Thread-safety: free functions on values; safe from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/strategies.h"
#include "rescueplan/v1/planner.pb.h"
#include "session_store.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

// THE status mapping (STYLE: nav2 createPlan classifies failures in one place):
//   kInvalidArgument -> INVALID_ARGUMENT (malformed input, start == goal)
//   kFailedPrecondition -> FAILED_PRECONDITION (start/goal blocked, goal unreachable in some
//                          hypothesis, session without hypotheses)
//   kNotFound -> NOT_FOUND (unknown session; no path, with a message saying so)
//   kResourceExhausted -> RESOURCE_EXHAUSTED (limits)
//   kDeadlineExceeded -> DEADLINE_EXCEEDED, kCancelled -> CANCELLED, kInternal -> INTERNAL.
grpc::Status ToGrpcStatus(const Status& status);
// Upper-case name of a gRPC code ("INVALID_ARGUMENT"), for logs and the client's error line.
const char* GrpcCodeName(grpc::StatusCode code);

// The server limits the conversions enforce.
struct ConvertLimits {
  std::int64_t max_cells = 4'194'304;
  int max_hypotheses = kMaxHypotheses;
  std::uint64_t max_exact_states = 16'000'000;
  std::int64_t default_plan_ms = 30'000;
  std::int64_t max_plan_ms = 300'000;
  std::int64_t default_ttl_s = 3600;
  std::int64_t max_ttl_s = 86'400;
};

// CreateSession: geometry and TTL (kInvalidArgument naming the field; kResourceExhausted when
// rows * cols passes max_cells).
Status ToSessionGeometry(const pb::CreateSessionRequest& request, const ConvertLimits& limits,
                         SessionGeometry* geometry, std::int64_t* ttl_s);

// Text-row characters (SPEC 3's MovingAI set plus '#'): returns 0 free, 1 blocked, -1 unknown.
int CellCharValue(char c);

// A whole layer (GenerateHypotheses' fixed obstacles): empty means all free. `field` names it in
// errors, e.g. "fixed".
Result<Grid> ToGrid(const pb::CellLayer& layer, const SessionGeometry& geometry,
                    const std::string& field);

// Plan options; `time_limit_ms` is resolved against the limits into *budget_ms.
Result<PlanOptions> ToPlanOptions(const pb::PlanOptions& options, const ConvertLimits& limits);
Status ToTimeBudget(std::uint32_t time_limit_ms, const ConvertLimits& limits,
                    std::int64_t* budget_ms);

// Plan request: start/goal (cells or world points), options, strategy.
Result<PlanRequest> ToPlanRequest(const pb::PlanRequest& request, const MapSet& maps,
                                  const ConvertLimits& limits);

// EvaluatePath's path: every cell inside the grid (the core checks the steps).
Result<Path> ToPath(const google::protobuf::RepeatedPtrField<pb::Cell>& cells, const MapSet& maps,
                    const std::string& field);

// GenerateHypotheses: the prior and the generator options.
Result<HypothesisPrior> ToPrior(const pb::GenerateHypothesesRequest& request,
                                const SessionGeometry& geometry);
Result<GeneratorOptions> ToGeneratorOptions(const pb::GenerateHypothesesRequest& request,
                                            const ConvertLimits& limits);

// Responses.
void FillSessionInfo(const SessionSnapshot& snapshot, bool include_rows, pb::SessionInfo* out);
// `opt_lengths` may be empty (EvaluatePath): opt_length is then L(obs) - C.
void FillStrategyReport(const StrategyResult& result, const MapSet& maps,
                        const std::vector<double>& opt_lengths, double clairvoyant_bound,
                        bool omit_paths, pb::StrategyReport* out);
void FillPlanResponse(const PlanReport& report, const MapSet& maps, bool omit_paths,
                      pb::PlanResponse* out);

pb::Cell ToProtoCell(Cell c);
pb::Strategy ToProtoStrategy(StrategyKind kind);

}  // namespace rescueplan::server
