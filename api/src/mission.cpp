// The mission loop's conversions and RPC bodies (see mission.h).
#include "rescueplan/api/mission.h"

#include <chrono>
#include <cmath>

#include "rescueplan/api/handlers.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/metrics.h"

namespace rescueplan::api {
namespace {

using SteadyClock = std::chrono::steady_clock;

std::string GridSize(const MapSet& maps) {
  return std::to_string(maps.rows()) + " x " + std::to_string(maps.cols());
}

// `status` with "<prefix>" before its message (same code).
Status Prefixed(const std::string& prefix, const Status& status) {
  if (status.ok()) return status;
  return Status(status.code(), prefix + status.message());
}

Status InsideGrid(int row, int col, const MapSet& maps, const std::string& field) {
  if (row >= 0 && col >= 0 && row < maps.rows() && col < maps.cols()) return Status::Ok();
  return Status::InvalidArgument(field + " " + FormatCell(row, col) + " is outside the grid (" +
                                 GridSize(maps) + ")");
}

// Cells of a repeated Cell field, each inside the grid.
Status ToCells(const google::protobuf::RepeatedPtrField<pb::Cell>& in, const MapSet& maps,
               const std::string& field, std::vector<Cell>* out) {
  out->reserve(std::size_t(in.size()));
  for (int k = 0; k < in.size(); ++k) {
    const pb::Cell& c = in[k];
    if (Status s = InsideGrid(c.row(), c.col(), maps, field + "[" + std::to_string(k) + "]");
        !s.ok())
      return s;
    out->push_back(Cell{c.row(), c.col()});
  }
  return Status::Ok();
}

// Patch characters: '.' free, '#' blocked (and the MovingAI set), '?' not observed.
Status ToPatch(const pb::ObservedPatch& in, const MapSet& maps, const std::string& field,
               ObservedPatch* out) {
  if (!in.has_top_left()) return Status::InvalidArgument(field + ".top_left is required");
  out->top_left = Cell{in.top_left().row(), in.top_left().col()};
  for (int j = 0; j < in.rows_size(); ++j) {
    const std::string& row = in.rows(j);
    const std::string where = field + ".rows[" + std::to_string(j) + "]";
    std::vector<std::int8_t> values(row.size(), -1);
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (row[k] == '?') continue;
      const int v = CellCharValue(row[k]);
      if (v < 0)
        return Status::InvalidArgument(where + " character " + std::to_string(k) +
                                       ": unknown character " + Quoted(std::string(1, row[k])) +
                                       " (" + AcceptedCellChars() + "; '?' not observed)");
      const int r = out->top_left.row + j, c = out->top_left.col + int(k);
      if (Status s = InsideGrid(r, c, maps, where + " character " + std::to_string(k) + ", cell");
          !s.ok())
        return s;
      values[k] = std::int8_t(v);
    }
    out->rows.push_back(std::move(values));
  }
  return Status::Ok();
}

// The robot stands on its cell: the request must not say it is blocked.
Status RobotNotBlocked(const ObserveCall& call) {
  const std::string where =
      "robot " + FormatCell(call.robot.row, call.robot.col) + " is observed blocked in ";
  for (std::size_t k = 0; k < call.observation.blocked_cells.size(); ++k)
    if (call.observation.blocked_cells[k] == call.robot)
      return Status::InvalidArgument(where + "blocked_cells[" + std::to_string(k) +
                                     "], but the robot stands there");
  for (std::size_t p = 0; p < call.observation.patches.size(); ++p) {
    const ObservedPatch& patch = call.observation.patches[p];
    const int j = call.robot.row - patch.top_left.row, k = call.robot.col - patch.top_left.col;
    if (j >= 0 && k >= 0 && j < int(patch.rows.size()) && k < int(patch.rows[j].size()) &&
        patch.rows[j][k] == 1)
      return Status::InvalidArgument(where + "patches[" + std::to_string(p) +
                                     "], but the robot stands there");
  }
  return Status::Ok();
}

// The proto value a strategy under a belief reports (PlanResponse.primary.strategy): the mission
// kinds are not the prior's StrategyKind (convert.h's ToProtoStrategy), and OPTIMISTIC asked
// under a belief reports FREESPACE, which it means there.
pb::Strategy MissionProtoStrategy(MissionStrategyKind kind) {
  switch (kind) {
    case MissionStrategyKind::kFreeSpace: return pb::STRATEGY_FREESPACE;
    case MissionStrategyKind::kMostLikely: return pb::STRATEGY_MOST_LIKELY;
    case MissionStrategyKind::kPessimistic: return pb::STRATEGY_PESSIMISTIC;
    case MissionStrategyKind::kFused: return pb::STRATEGY_FUSED;
    case MissionStrategyKind::kExact: return pb::STRATEGY_EXACT;
    case MissionStrategyKind::kAuto: return pb::STRATEGY_AUTO;
  }
  return pb::STRATEGY_UNSPECIFIED;
}

// ToMissionStrategy into *strategy, and the proto value it reports into *proto.
Status ToBeliefStrategy(pb::Strategy requested, double gamma, const std::string& field,
                        StrategyUse use, MissionStrategy* strategy, pb::Strategy* proto) {
  Result<MissionStrategy> converted = ToMissionStrategy(requested, gamma, field, use);
  if (!converted.ok()) return converted.status();
  *strategy = *converted;
  *proto = MissionProtoStrategy(strategy->kind);
  return Status::Ok();
}

}  // namespace

Result<MissionStrategy> ToMissionStrategy(pb::Strategy strategy, double gamma,
                                          const std::string& field, StrategyUse use) {
  MissionStrategy out;
  out.gamma = gamma;
  switch (strategy) {
    case pb::STRATEGY_UNSPECIFIED:
    case pb::STRATEGY_FUSED: out.kind = MissionStrategyKind::kFused; break;
    case pb::STRATEGY_AUTO: out.kind = MissionStrategyKind::kAuto; break;
    case pb::STRATEGY_OPTIMISTIC:
      if (use == StrategyUse::kMission)
        return Status::InvalidArgument(
            field +
            ": STRATEGY_OPTIMISTIC is not a mission strategy (it would ignore what the robot "
            "observes); use STRATEGY_FREESPACE, A* on the known world");
      out.kind = MissionStrategyKind::kFreeSpace;
      break;
    case pb::STRATEGY_FREESPACE: out.kind = MissionStrategyKind::kFreeSpace; break;
    case pb::STRATEGY_PESSIMISTIC: out.kind = MissionStrategyKind::kPessimistic; break;
    case pb::STRATEGY_EXACT: out.kind = MissionStrategyKind::kExact; break;
    case pb::STRATEGY_MOST_LIKELY: out.kind = MissionStrategyKind::kMostLikely; break;
    case pb::STRATEGY_MAP_K:
      return Status::InvalidArgument(field +
                                     ": STRATEGY_MAP_K is not available under a belief "
                                     "(use STRATEGY_MOST_LIKELY, or use_prior to plan on the "
                                     "prior hypotheses)");
    case pb::STRATEGY_EVALUATED:
      return Status::InvalidArgument(field +
                                     ": STRATEGY_EVALUATED is a response value only (a path "
                                     "scored by EvaluatePath); ask for a strategy that plans");
    default:
      return Status::InvalidArgument(field + ": unknown Strategy value " +
                                     std::to_string(int(strategy)));
  }
  return out;
}

// --- Plan under a belief ---------------------------------------------------------------------

Result<BeliefPlanCall> PrepareBeliefPlan(const pb::PlanRequest& r, const MapSet& maps,
                                         const Limits& limits) {
  BeliefPlanCall call;
  if (Status s = ResolveStartGoal(r, maps, &call.robot, &call.goal); !s.ok()) return s;
  Result<PlanOptions> options = ToPlanOptions(r.options(), limits);
  if (!options.ok()) return options.status();
  call.options = *options;
  if (Status s = ToBeliefStrategy(r.strategy(), call.options.gamma, "strategy", StrategyUse::kPlan,
                                  &call.strategy, &call.proto_strategy);
      !s.ok())
    return s;
  if (r.map_index() != 0)
    return Status::InvalidArgument("map_index is only meaningful with STRATEGY_MAP_K");
  call.omit_paths = r.omit_paths();
  if (Status s = ToTimeBudget(r.time_limit_ms(), limits, &call.budget_ms); !s.ok()) return s;
  return call;
}

Status RunBeliefPlan(const BeliefPlanCall& call, const BeliefState& state,
                     std::uint64_t belief_generation, const BeliefFields* fields,
                     bool fields_cached, const StopCheck& stop, pb::PlanResponse* out) {
  const auto start = SteadyClock::now();
  const Belief& belief = state.belief;
  const MapSet& maps = belief.prior();
  Result<MissionPlan> plan =
      PlanUnderBelief(belief, call.robot, call.goal, call.strategy, call.options, fields, stop);
  if (!plan.ok()) return plan.status();
  const double seconds = std::chrono::duration<double>(SteadyClock::now() - start).count();
  const double res = maps.resolution();
  *out->mutable_start() = ToProtoCell(call.robot);
  *out->mutable_goal() = ToProtoCell(call.goal);
  pb::StrategyReport* p = out->mutable_primary();
  p->set_label(MissionStrategyLabel(call.strategy));
  p->set_strategy(call.proto_strategy);
  p->set_gamma(call.strategy.kind == MissionStrategyKind::kFused ? call.strategy.gamma : 0.0);
  p->set_has_path(true);
  p->set_status_code(StatusCodeName(StatusCode::kOk));
  p->set_auto_pick(plan->auto_pick);
  p->set_seconds(seconds);
  if (!call.omit_paths) FillPath(plan->path, maps.cols(), p->mutable_planning_path());
  FillTurns(ComputeTurnStats(plan->path, maps.cols()), p->mutable_planning_turns());
  pb::StrategySummary* sum = p->mutable_summary();
  sum->set_planning_length(plan->length * res);
  sum->set_weighted_length(plan->expected_length * res);
  if (plan->length > 0)
    sum->set_redundancy_percent((plan->expected_length - plan->length) / plan->length * 100);
  out->set_repair(pb::REPAIR_RULE_REPLAN);
  const SearchOptions& so = call.options.search;
  out->set_connectivity(so.connectivity == Connectivity::kFour ? pb::CONNECTIVITY_FOUR
                                                               : pb::CONNECTIVITY_EIGHT);
  out->set_heuristic(so.heuristic == Heuristic::kEuclidean ? pb::HEURISTIC_EUCLIDEAN
                                                           : pb::HEURISTIC_MOVE_MODEL);
  out->set_allow_corner_cutting(so.allow_corner_cutting);
  out->set_seconds(seconds);
  pb::BeliefPlan* b = out->mutable_belief();
  b->set_belief_generation(belief_generation);
  b->set_belief_fallback(plan->belief_fallback);
  b->set_fallback_reason(plan->fallback_reason);
  b->set_strategy_fallback(plan->strategy_fallback);
  b->set_planner(plan->planner);
  b->set_fields_cached(fields != nullptr && fields_cached);
  for (std::size_t i = 0; i < plan->use.size(); ++i) {
    pb::BeliefPlanHypothesis* h = b->add_hypotheses();
    h->set_index(int(i));
    h->set_use(pb::HypothesisUse(int(plan->use[i]) + 1));  // core kUsed = 0 is proto 1, ...
    if (i < plan->weights.size()) h->set_weight(plan->weights[i]);
  }
  return Status::Ok();
}

// --- Observe ---------------------------------------------------------------------------------

Result<ObserveCall> PrepareObserve(const pb::ObserveRequest& r, const MapSet& maps,
                                   const Limits& limits) {
  ObserveCall call;
  Result<Cell> robot = ResolveLocation(r.has_robot(), r.robot(), r.has_robot_world(),
                                       r.robot_world(), maps, "robot");
  if (!robot.ok()) return robot.status();
  call.robot = *robot;
  if (Status s = ToCells(r.free_cells(), maps, "free_cells", &call.observation.free_cells); !s.ok())
    return s;
  if (Status s = ToCells(r.blocked_cells(), maps, "blocked_cells", &call.observation.blocked_cells);
      !s.ok())
    return s;
  for (int k = 0; k < r.patches_size(); ++k) {
    ObservedPatch patch;
    if (Status s = ToPatch(r.patches(k), maps, "patches[" + std::to_string(k) + "]", &patch);
        !s.ok())
      return s;
    call.observation.patches.push_back(std::move(patch));
  }
  if (Status s = RobotNotBlocked(call); !s.ok()) return s;
  call.observation.free_cells.push_back(call.robot);
  if (r.has_mismatch_factor()) {
    if (Status s = CheckMismatchFactor(r.mismatch_factor(), "mismatch_factor"); !s.ok()) return s;
    call.mismatch_factor = r.mismatch_factor();
  }
  std::uint32_t time_limit_ms = 0;
  if (r.has_plan()) {
    const pb::ObservePlanRequest& p = r.plan();
    BeliefPlanCall plan;
    plan.robot = call.robot;
    Result<Cell> goal = ResolveLocation(p.has_goal(), p.goal(), p.has_goal_world(), p.goal_world(),
                                        maps, "plan.goal");
    if (!goal.ok()) return goal.status();
    plan.goal = *goal;
    Result<PlanOptions> options = ToPlanOptions(p.options(), limits);
    if (!options.ok()) return Prefixed("plan.", options.status());
    plan.options = *options;
    if (Status s = ToBeliefStrategy(p.strategy(), plan.options.gamma, "plan.strategy",
                                    StrategyUse::kMission, &plan.strategy, &plan.proto_strategy);
        !s.ok())
      return s;
    plan.omit_paths = p.omit_paths();
    time_limit_ms = p.time_limit_ms();
    call.plan = plan;
  }
  if (Status s = ToTimeBudget(time_limit_ms, limits, &call.budget_ms); !s.ok())
    return Prefixed("plan.", s);
  if (call.plan) call.plan->budget_ms = call.budget_ms;
  return call;
}

Result<ObserveOutcome> ApplyObserve(const ObserveCall& call, const SessionSnapshot& current,
                                    const Limits& limits) {
  if (Status s = RequireMaps(current); !s.ok()) return s;
  const BeliefState* old = current.belief.get();
  if (old != nullptr && old->map_generation != current.generation) old = nullptr;
  auto state = std::make_shared<BeliefState>();
  state->map_generation = current.generation;
  if (old != nullptr) {
    state->belief = old->belief;
    state->known_blocked = old->known_blocked;
  } else {
    Result<Belief> fresh = Belief::Create(current.maps, current.mismatch_factor);
    if (!fresh.ok()) return fresh.status();
    state->belief = std::move(fresh).value();
  }
  Belief& belief = state->belief;
  const double eps = call.mismatch_factor.value_or(current.mismatch_factor);
  const bool eps_changed = eps != belief.mismatch_factor();
  if (eps_changed) {
    if (Status s = belief.SetMismatchFactor(eps); !s.ok()) return Prefixed("mismatch_factor: ", s);
  }
  Result<ObserveResult> result = belief.Observe(call.observation);
  if (!result.ok()) return Prefixed("observation: ", result.status());
  if (belief.known_cells() > limits.max_observed_cells)
    return Status::ResourceExhausted(
        "session '" + current.id + "' would know " + std::to_string(belief.known_cells()) +
        " cells, above the server's limit of " + std::to_string(limits.max_observed_cells) +
        " observed cells per session (--max-observed-cells); ResetBelief starts over; the "
        "session is unchanged");
  if (call.plan) {
    const Cell goal = call.plan->goal;
    if (goal == call.robot)
      return Status::InvalidArgument("plan.goal " + FormatCell(goal.row, goal.col) +
                                     " equals the robot cell; the session is unchanged");
    if (belief.Known(goal.row * belief.prior().cols() + goal.col) == CellKnowledge::kBlocked)
      return Status::FailedPrecondition("plan.goal " + FormatCell(goal.row, goal.col) +
                                        " is known blocked after this observation; the session "
                                        "is unchanged");
  }
  for (const CellChange& ch : result->changes) {
    if (ch.before == CellKnowledge::kBlocked) --state->known_blocked;
    if (ch.after == CellKnowledge::kBlocked) ++state->known_blocked;
  }
  ObserveOutcome out;
  out.result = std::move(result).value();
  const bool changed = old == nullptr || eps_changed || !out.result.changes.empty();
  if (changed) {
    out.change.change_belief = true;
    out.change.belief = state;
    out.change.mismatch_factor = eps;
    out.belief = std::move(state);
  } else {
    out.belief = current.belief;
  }
  return out;
}

void FillObserveResponse(const ObserveCall& call, const ObserveOutcome& outcome,
                         const SessionSnapshot& committed, pb::ObserveResponse* out) {
  out->set_session_id(committed.id);
  out->set_session_generation(committed.generation);
  *out->mutable_robot() = ToProtoCell(call.robot);
  FillBeliefInfo(committed, false, out->mutable_belief());
  out->set_observed_cells(outcome.result.observed_cells);
  out->set_changed_cells(int(outcome.result.changes.size()));
  out->set_belief_fallback(!out->belief().usable());
}

// --- ResetBelief -----------------------------------------------------------------------------

Result<SessionChange> ResetChange(const pb::ResetBeliefRequest& request,
                                  const SessionSnapshot& current) {
  SessionChange change;
  change.change_belief = true;
  change.mismatch_factor = current.mismatch_factor;
  if (request.has_mismatch_factor()) {
    if (Status s = CheckMismatchFactor(request.mismatch_factor(), "mismatch_factor"); !s.ok())
      return s;
    change.mismatch_factor = request.mismatch_factor();
  }
  return change;
}

// --- SimulateMission -------------------------------------------------------------------------

Result<SimulateCall> PrepareSimulate(const pb::SimulateMissionRequest& r,
                                     const SessionSnapshot& session, const Limits& limits) {
  if (Status s = RequireMaps(session); !s.ok()) return s;
  const MapSet& maps = *session.maps;
  SimulateCall call;
  MissionInput& in = call.input;
  in.maps = session.maps;
  Result<Grid> truth = ToGrid(r.truth(), session.geometry, "truth");
  if (!truth.ok()) return truth.status();
  in.truth = std::move(truth).value();
  if (Status s = ResolveStartGoal(r, maps, &in.start, &in.goal); !s.ok()) return s;
  in.sensor.radius = r.sensor_radius() == 0 ? 1 : r.sensor_radius();
  if (in.sensor.radius < 1 || in.sensor.radius > 64)
    return Status::InvalidArgument("sensor_radius must be in 0..64 cells (0 means 1), got " +
                                   std::to_string(r.sensor_radius()));
  Result<PlanOptions> options = ToPlanOptions(r.options(), limits);
  if (!options.ok()) return options.status();
  in.options = *options;
  Result<MissionStrategy> strategy =
      ToMissionStrategy(r.strategy(), in.options.gamma, "strategy", StrategyUse::kMission);
  if (!strategy.ok()) return strategy.status();
  in.strategy = *strategy;
  in.mismatch_factor = session.mismatch_factor;
  if (r.has_mismatch_factor()) {
    if (Status s = CheckMismatchFactor(r.mismatch_factor(), "mismatch_factor"); !s.ok()) return s;
    in.mismatch_factor = r.mismatch_factor();
  }
  switch (r.replan()) {
    case pb::REPLAN_RULE_UNSPECIFIED:
    case pb::REPLAN_RULE_ON_CHANGE: in.replan = ReplanRule::kOnChange; break;
    case pb::REPLAN_RULE_EVERY_STEP: in.replan = ReplanRule::kEveryStep; break;
    default:
      return Status::InvalidArgument("replan: unknown value " + std::to_string(int(r.replan())));
  }
  const std::int64_t max_steps = 4 * std::int64_t(maps.cells());
  if (r.step_bound() < 0 || r.step_bound() > max_steps)
    return Status::InvalidArgument("step_bound must be in 0.." + std::to_string(max_steps) +
                                   " (0 means 4 x rows x cols), got " +
                                   std::to_string(r.step_bound()));
  in.step_bound = r.step_bound();
  in.record_trace = !r.omit_trace();
  call.omit_path = r.omit_path();
  call.omit_trace = r.omit_trace();
  if (Status s = ToTimeBudget(r.time_limit_ms(), limits, &call.budget_ms); !s.ok()) return s;
  return call;
}

Status RunSimulate(const SimulateCall& call, const StopCheck& stop,
                   pb::SimulateMissionResponse* out) {
  const auto start = SteadyClock::now();
  const MissionInput& in = call.input;
  Result<MissionResult> result = SimulateMission(in, stop);
  if (!result.ok()) return result.status();
  const MapSet& maps = *in.maps;
  const MissionResult& m = *result;
  out->set_strategy_label(MissionStrategyLabel(in.strategy));
  *out->mutable_start() = ToProtoCell(in.start);
  *out->mutable_goal() = ToProtoCell(in.goal);
  if (!call.omit_path) FillPath(m.driven, maps.cols(), out->mutable_driven_path());
  out->set_reached_goal(m.reached_goal);
  out->set_step_bound_hit(m.step_bound_hit);
  out->set_steps(m.steps);
  out->set_driven_length(m.driven_length);
  out->set_optimal_length(m.optimal_length);
  out->set_ratio(m.ratio);
  out->set_replans(m.replans);
  out->set_max_cell_visits(m.max_cell_visits);
  out->set_belief_fallback_plans(m.belief_fallback_plans);
  out->set_strategy_fallback_plans(m.strategy_fallback_plans);
  out->set_planning_seconds(m.planning_seconds);
  for (const BeliefTraceEntry& t : m.trace) {
    pb::BeliefTracePoint* p = out->add_trace();
    p->set_step(t.step);
    p->set_known_cells(t.known_cells);
    for (double w : t.weights) p->add_weights(w);
  }
  for (const HypothesisDeath& d : m.deaths) {
    pb::HypothesisDeath* p = out->add_deaths();
    p->set_index(d.hypothesis);
    p->set_name(maps.hypothesis(d.hypothesis).name);
    p->set_step(d.step);
    *p->mutable_robot() = ToProtoCell(d.robot);
    *p->mutable_cell() = ToProtoCell(d.cell);
  }
  for (double w : m.final_weights) out->add_final_weights(w);
  out->set_seconds(std::chrono::duration<double>(SteadyClock::now() - start).count());
  return Status::Ok();
}

}  // namespace rescueplan::api
