// Local (core) and remote (gRPC) planner backends (see backend.h).
#include "rescueplan/client/backend.h"

#include "rescueplan/api/handlers.h"
#include "rescueplan/api/limits.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

// Runs the server's own RPC bodies (rescueplan_api's handlers) with the default limits, so --local
// accepts and rejects what a default server does and reports the same figures.
class LocalBackend final : public PlannerBackend {
 public:
  explicit LocalBackend(std::shared_ptr<const MapSet> maps) : maps_(std::move(maps)) {}

  std::string session_id() const override { return "local"; }

  Outcome Plan(pb::PlanRequest request, pb::PlanResponse* out) override {
    Result<api::PlanCall> call = api::PreparePlan(request, *maps_, limits_);
    if (!call.ok()) return FromStatus(call.status());
    const Status s =
        api::RunPlan(*call, *maps_, request.omit_paths(), StopAfterMs(call->budget_ms), out);
    if (!s.ok()) return FromStatus(s);
    out->set_session_id(session_id());
    return std::nullopt;
  }

  Outcome Evaluate(pb::EvaluatePathRequest request, pb::EvaluatePathResponse* out) override {
    Result<api::EvaluateCall> call = api::PrepareEvaluate(request, *maps_, limits_);
    if (!call.ok()) return FromStatus(call.status());
    const Status s =
        api::RunEvaluate(*call, *maps_, request.omit_paths(), StopAfterMs(call->budget_ms), out);
    if (!s.ok()) return FromStatus(s);
    out->set_session_id(session_id());
    return std::nullopt;
  }

  Outcome Maps(std::shared_ptr<const MapSet>* out) override {
    *out = maps_;
    return std::nullopt;
  }

  Outcome Belief(pb::BeliefInfo* out) override {
    out->Clear();
    return std::nullopt;
  }

 private:
  std::shared_ptr<const MapSet> maps_;
  const api::Limits limits_;  // The defaults: what a default server enforces.
};

class RemoteBackend final : public PlannerBackend {
 public:
  RemoteBackend(std::shared_ptr<grpc::Channel> channel, std::string session_id, double timeout)
      : stub_(pb::PlannerService::NewStub(channel)),
        session_id_(std::move(session_id)),
        timeout_(timeout) {}

  std::string session_id() const override { return session_id_; }

  Outcome Plan(pb::PlanRequest request, pb::PlanResponse* out) override {
    request.set_session_id(session_id_);
    return CallRemote(*stub_, &pb::PlannerService::Stub::Plan, request, out, timeout_);
  }

  Outcome Evaluate(pb::EvaluatePathRequest request, pb::EvaluatePathResponse* out) override {
    request.set_session_id(session_id_);
    return CallRemote(*stub_, &pb::PlannerService::Stub::EvaluatePath, request, out, timeout_);
  }

  Outcome Maps(std::shared_ptr<const MapSet>* out) override {
    pb::GetSessionRequest request;
    request.set_session_id(session_id_);
    request.set_include_rows(true);
    pb::GetSessionResponse response;
    if (Outcome bad =
            CallRemote(*stub_, &pb::PlannerService::Stub::GetSession, request, &response, timeout_))
      return bad;
    const pb::SessionInfo& info = response.session();
    MapSetInput input;
    CopyGeometry(info, &input);
    // Stored weights sum to 1 already; normalising absorbs the rounding of their JSON/binary trip.
    input.normalise_weights = true;
    for (const pb::HypothesisSummary& h : info.hypotheses()) {
      std::vector<std::string> rows(h.rows().begin(), h.rows().end());
      Result<Grid> grid = Grid::FromText(rows);
      if (!grid.ok())
        return Failure{"INTERNAL", "server sent unreadable rows for hypothesis " +
                                       std::to_string(h.index()) + ": " + grid.status().message()};
      input.hypotheses.push_back(Hypothesis{h.name(), h.weight(), std::move(*grid)});
    }
    if (input.hypotheses.empty())
      return Failure{"FAILED_PRECONDITION", "session " + session_id_ + " holds no hypotheses yet"};
    return BuildMapSet(std::move(input), out);
  }

  Outcome Belief(pb::BeliefInfo* out) override {
    pb::GetSessionRequest request;
    request.set_session_id(session_id_);
    pb::GetSessionResponse response;
    if (Outcome bad =
            CallRemote(*stub_, &pb::PlannerService::Stub::GetSession, request, &response, timeout_))
      return bad;
    *out = response.session().belief();
    return std::nullopt;
  }

 private:
  std::unique_ptr<pb::PlannerService::Stub> stub_;
  std::string session_id_;
  double timeout_;
};

}  // namespace

std::unique_ptr<PlannerBackend> MakeLocalBackend(std::shared_ptr<const MapSet> maps) {
  return std::make_unique<LocalBackend>(std::move(maps));
}

std::unique_ptr<PlannerBackend> MakeRemoteBackend(std::shared_ptr<grpc::Channel> channel,
                                                  std::string session_id, double timeout_seconds) {
  return std::make_unique<RemoteBackend>(std::move(channel), std::move(session_id),
                                         timeout_seconds);
}

Outcome BuildMapSet(MapSetInput input, std::shared_ptr<const MapSet>* out) {
  Result<MapSet> maps = MapSet::Create(std::move(input));
  if (!maps.ok()) return FromStatus(maps.status());
  *out = std::make_shared<const MapSet>(std::move(*maps));
  return std::nullopt;
}

}  // namespace rescueplan::client
