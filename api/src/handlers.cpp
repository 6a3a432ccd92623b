// The RPC bodies shared by the server's reactors and the client's --local mode (see handlers.h).
#include "rescueplan/api/handlers.h"

#include "rescueplan/api/safe_text.h"

namespace rescueplan::api {

Status RequireSessionId(const std::string& id) { return CheckSessionId(id, "session_id"); }

Status RequireMaps(const SessionSnapshot& session) {
  if (session.maps) return Status::Ok();
  return Status::FailedPrecondition("session '" + session.id +
                                    "' has no hypotheses yet: upload some (UploadHypotheses) or "
                                    "generate them (GenerateHypotheses) first");
}

Result<CreateSessionCall> PrepareCreateSession(const pb::CreateSessionRequest& request,
                                               const Limits& limits) {
  CreateSessionCall call;
  call.label = request.label();
  if (Status s = ToSessionGeometry(request, limits, &call.geometry, &call.ttl_s); !s.ok()) return s;
  if (request.has_mismatch_factor()) {
    if (Status s = CheckMismatchFactor(request.mismatch_factor(), "mismatch_factor"); !s.ok())
      return s;
    call.mismatch_factor = request.mismatch_factor();
  }
  return call;
}

Result<int> ToPageSize(const pb::ListSessionsRequest& request) {
  const int size = request.page_size() == 0 ? 100 : request.page_size();
  if (size < 0 || size > 1000)
    return Status::InvalidArgument("page_size must be in 0..1000, got " +
                                   std::to_string(request.page_size()));
  return size;
}

Status ToPageToken(const pb::ListSessionsRequest& request) {
  if (request.page_token().empty()) return Status::Ok();
  if (IsSessionId(request.page_token())) return Status::Ok();
  return Status::InvalidArgument(
      "page_token must be empty or the next_page_token of a previous "
      "page (a session id), got " +
      Quoted(request.page_token()));
}

Result<PlanCall> PreparePlan(const pb::PlanRequest& request, const MapSet& maps,
                             const Limits& limits) {
  PlanCall call;
  Result<PlanRequest> plan = ToPlanRequest(request, maps, limits);
  if (!plan.ok()) return plan.status();
  call.request = std::move(plan).value();
  if (Status s = ToTimeBudget(request.time_limit_ms(), limits, &call.budget_ms); !s.ok()) return s;
  return call;
}

Status RunPlan(const PlanCall& call, const MapSet& maps, bool omit_paths, const StopCheck& stop,
               pb::PlanResponse* response) {
  Result<PlanReport> report = rescueplan::Plan(maps, call.request, stop);
  if (!report.ok()) return report.status();
  *response->mutable_start() = ToProtoCell(call.request.start);
  *response->mutable_goal() = ToProtoCell(call.request.goal);
  FillPlanResponse(*report, maps, omit_paths, response);
  return Status::Ok();
}

Result<EvaluateCall> PrepareEvaluate(const pb::EvaluatePathRequest& request, const MapSet& maps,
                                     const Limits& limits) {
  EvaluateCall call;
  Result<Path> path = ToPath(request.path(), maps, "path");
  if (!path.ok()) return path.status();
  call.path = std::move(path).value();
  Result<PlanOptions> options = ToPlanOptions(request.options(), limits);
  if (!options.ok()) return options.status();
  call.options = *options;
  if (Status s = ToTimeBudget(request.time_limit_ms(), limits, &call.budget_ms); !s.ok()) return s;
  return call;
}

Status RunEvaluate(const EvaluateCall& call, const MapSet& maps, bool omit_paths,
                   const StopCheck& stop, pb::EvaluatePathResponse* response) {
  Result<StrategyResult> result = rescueplan::EvaluatePath(maps, call.path, call.options, stop);
  if (!result.ok()) return result.status();
  FillStrategyReport(*result, maps, {}, ClairvoyantBound(maps, *result), omit_paths,
                     response->mutable_evaluation());
  // No search ran: the path is the client's, so neither a strategy nor a gamma produced it.
  response->mutable_evaluation()->set_strategy(pb::STRATEGY_EVALUATED);
  response->mutable_evaluation()->set_gamma(0.0);
  response->set_seconds(result->seconds);
  return Status::Ok();
}

Result<GenerateCall> PrepareGenerate(const pb::GenerateHypothesesRequest& request,
                                     const SessionGeometry& geometry, const Limits& limits) {
  GenerateCall call;
  Result<HypothesisPrior> prior = ToPrior(request, geometry);
  if (!prior.ok()) return prior.status();
  call.prior = std::move(prior).value();
  Result<GeneratorOptions> options = ToGeneratorOptions(request, limits);
  if (!options.ok()) return options.status();
  call.options = *options;
  call.budget_ms = limits.default_plan_ms;
  return call;
}

Result<MapSet> RunGenerate(const GenerateCall& call, const StopCheck& stop) {
  return rescueplan::GenerateHypotheses(call.prior, call.options, stop);
}

}  // namespace rescueplan::api
