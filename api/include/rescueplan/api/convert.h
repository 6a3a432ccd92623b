// convert: the one place where rescueplan.v1 messages meet core types. Data flows one way:
// request message -> core input (validated, errors naming the field) -> core call -> core result
// -> response message. Errors are core Statuses; grpc_status.h maps them to gRPC in one place.
//
// Thread-safety: free functions on values; safe from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/strategies.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/api/session.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::api {

namespace pb = ::rescueplan::v1;

// CreateSession: geometry and TTL (kInvalidArgument naming the field; kResourceExhausted when
// rows * cols passes max_cells).
Status ToSessionGeometry(const pb::CreateSessionRequest& request, const Limits& limits,
                         SessionGeometry* geometry, std::int64_t* ttl_s);

// Hypothesis and obstacle names: at most kMaxNameBytes bytes, no control characters (they appear
// in messages). kInvalidArgument naming `field`.
Status CheckName(const std::string& name, const std::string& field);

// A belief's mismatch factor eps: kInvalidArgument naming `field` unless finite and in [0, 1).
Status CheckMismatchFactor(double eps, const std::string& field);

// A whole layer (GenerateHypotheses' fixed obstacles): empty means all free. `field` names it in
// errors, e.g. "fixed".
Result<Grid> ToGrid(const pb::CellLayer& layer, const SessionGeometry& geometry,
                    const std::string& field);

// Plan options; `time_limit_ms` is resolved against the limits into *budget_ms.
Result<PlanOptions> ToPlanOptions(const pb::PlanOptions& options, const Limits& limits);
Status ToTimeBudget(std::uint32_t time_limit_ms, const Limits& limits, std::int64_t* budget_ms);

// Plan request: start/goal (cells or world points), options, strategy.
Result<PlanRequest> ToPlanRequest(const pb::PlanRequest& request, const MapSet& maps,
                                  const Limits& limits);

// EvaluatePath's path: every cell inside the grid (the core checks the steps).
Result<Path> ToPath(const google::protobuf::RepeatedPtrField<pb::Cell>& cells, const MapSet& maps,
                    const std::string& field);

// GenerateHypotheses: the prior and the generator options.
Result<HypothesisPrior> ToPrior(const pb::GenerateHypothesesRequest& request,
                                const SessionGeometry& geometry);
Result<GeneratorOptions> ToGeneratorOptions(const pb::GenerateHypothesesRequest& request,
                                            const Limits& limits);

// Responses.
// Costs O(hypotheses) (the counts were computed at commit) unless include_rows asks for the grids.
void FillSessionInfo(const SessionSnapshot& snapshot, bool include_rows, pb::SessionInfo* out);
// The belief message of a session (GetSession, WatchSession, the mission RPCs): its active
// belief, or the prior weights when it has none. known_rows only when `include_known_rows`
// (O(cells)).
void FillBeliefInfo(const SessionSnapshot& session, bool include_known_rows, pb::BeliefInfo* out);
// `opt_lengths` may be empty (EvaluatePath): opt_length is then L(obs) - C.
void FillStrategyReport(const StrategyResult& result, const MapSet& maps,
                        const std::vector<double>& opt_lengths, double clairvoyant_bound,
                        bool omit_paths, pb::StrategyReport* out);
void FillPlanResponse(const PlanReport& report, const MapSet& maps, bool omit_paths,
                      pb::PlanResponse* out);

// A location given as a cell or a world point (the cell containing it), named `field` in errors
// ("start", "goal", "robot": the world form is `field`_world). kInvalidArgument when outside or
// neither is given.
Result<Cell> ResolveLocation(bool has_cell, const pb::Cell& cell, bool has_world,
                             const pb::WorldPoint& world, const MapSet& maps,
                             const std::string& field);
// A request's start and goal (the cell or world forms of "start" and "goal"), resolved as
// ResolveLocation does, the start first.
Status ResolveStartGoal(const pb::PlanRequest& request, const MapSet& maps, Cell* start,
                        Cell* goal);
Status ResolveStartGoal(const pb::SimulateMissionRequest& request, const MapSet& maps, Cell* start,
                        Cell* goal);
void FillPath(const Path& path, int cols, google::protobuf::RepeatedPtrField<pb::Cell>* out);
void FillTurns(const TurnStats& t, pb::TurnStats* out);

pb::Cell ToProtoCell(Cell c);
pb::Strategy ToProtoStrategy(StrategyKind kind);

}  // namespace rescueplan::api
