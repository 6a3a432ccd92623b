// mission: conversions and RPC bodies of the mission loop (algorithms.md §10; docs/decisions.md,
// "Mission loop"): Observe, ResetBelief, Plan under a session's belief and SimulateMission (the
// belief message of GetSession and WatchSession, FillBeliefInfo, is convert.h's). Like handlers.h,
// each CPU-bound RPC has a Prepare (validation against the session and the limits, errors naming
// the field) and a Run/Apply part.
//
// A session's belief changes only through SessionStore::Update: ApplyObserve / ResetChange build
// the api::SessionChange that Update commits, from the session's current state (in the writer's
// turn), and never touch the stored belief (they copy it).
//
// Thread-safety: free functions on values; safe from any thread. BeliefFields arguments are only
// read.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "rescueplan/api/convert.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/api/session.h"
#include "rescueplan/core/belief.h"
#include "rescueplan/core/goal_fields.h"
#include "rescueplan/core/mission.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::api {

// Who asks for a strategy under a belief.
enum class StrategyUse {
  kPlan,     // Plan on a session with a belief: OPTIMISTIC means FREESPACE (reported as such),
             // so one Plan request works on the prior and under a belief.
  kMission,  // Observe's plan and SimulateMission: every accepted strategy runs as itself.
};
// A strategy under a belief (see the note after the proto's Strategy enum); gamma is the
// options' gamma. kInvalidArgument naming `field` and the value for MAP_K, EVALUATED (response
// only), a value the enum does not have, and for kMission OPTIMISTIC (use FREESPACE).
Result<MissionStrategy> ToMissionStrategy(pb::Strategy strategy, double gamma,
                                          const std::string& field, StrategyUse use);

// --- Plan under a belief ---------------------------------------------------------------------

struct BeliefPlanCall {
  Cell robot;
  Cell goal;
  MissionStrategy strategy;
  pb::Strategy proto_strategy = pb::STRATEGY_FUSED;  // As requested (never UNSPECIFIED).
  PlanOptions options;
  bool omit_paths = false;
  std::int64_t budget_ms = 0;
};
// Plan's request on a session with a belief (start = the robot's cell).
Result<BeliefPlanCall> PrepareBeliefPlan(const pb::PlanRequest& request, const MapSet& maps,
                                         const Limits& limits);
// Plans under `state` and fills the response (start, goal, primary, options used, belief);
// session_id, session_generation and server_seconds are the caller's. `fields`, when not null,
// must follow state.belief for this goal and move model (the replanning cache's).
// `fields_cached` is reported as BeliefPlan.fields_cached.
Status RunBeliefPlan(const BeliefPlanCall& call, const BeliefState& state,
                     std::uint64_t belief_generation, const BeliefFields* fields,
                     bool fields_cached, const StopCheck& stop, pb::PlanResponse* response);

// --- Observe ---------------------------------------------------------------------------------

struct ObserveCall {
  Cell robot;
  Observation observation;  // The request's cells and patches, and the robot's cell as free.
  std::optional<double> mismatch_factor;
  std::optional<BeliefPlanCall> plan;  // When the request asked for a plan (robot = robot).
  std::int64_t budget_ms = 0;
};
// Validates everything that does not depend on the belief: the robot location, every cell inside
// the grid (naming the list and entry: "free_cells[3] (12, 40) is outside the grid"), patch
// characters, eps, the plan request.
Result<ObserveCall> PrepareObserve(const pb::ObserveRequest& request, const MapSet& maps,
                                   const Limits& limits);

struct ObserveOutcome {
  SessionChange change;                       // What to commit (empty when nothing changed).
  std::shared_ptr<const BeliefState> belief;  // The belief after the call.
  ObserveResult result;                       // Changes, distinct cells observed.
};
// The session's next belief (inside SessionStore::Update, on `current`): a copy of its belief (or
// a fresh one from the prior) with eps set and the observation applied. Errors: contradictions
// (kInvalidArgument naming the cell), more known cells than limits.max_observed_cells
// (kResourceExhausted), a session without hypotheses (kFailedPrecondition), and for a requested
// plan the checks that need the new belief (plan.goal equal to the robot cell: kInvalidArgument;
// plan.goal known blocked: kFailedPrecondition); nothing changes then.
Result<ObserveOutcome> ApplyObserve(const ObserveCall& call, const SessionSnapshot& current,
                                    const Limits& limits);

// Fills everything but the plan (session_id, robot, belief, counts, fallback flag) from the
// committed snapshot.
void FillObserveResponse(const ObserveCall& call, const ObserveOutcome& outcome,
                         const SessionSnapshot& committed, pb::ObserveResponse* out);

// --- ResetBelief -----------------------------------------------------------------------------

// The change ResetBelief commits: no belief, eps as given (else the session's). kInvalidArgument
// for a bad eps.
Result<SessionChange> ResetChange(const pb::ResetBeliefRequest& request,
                                  const SessionSnapshot& current);

// --- SimulateMission -------------------------------------------------------------------------

struct SimulateCall {
  MissionInput input;
  bool omit_path = false;
  bool omit_trace = false;
  std::int64_t budget_ms = 0;
};
// Validates the request against the session (its map set and eps). The truth layer is read here
// (O(cells)); call it on a worker.
Result<SimulateCall> PrepareSimulate(const pb::SimulateMissionRequest& request,
                                     const SessionSnapshot& session, const Limits& limits);
// Runs the mission and fills the response (session_id and generation are the caller's).
Status RunSimulate(const SimulateCall& call, const StopCheck& stop,
                   pb::SimulateMissionResponse* response);

}  // namespace rescueplan::api
