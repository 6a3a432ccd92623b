// Local (rescueplan_api handlers in-process) and remote (gRPC) mission backends (see
// mission_backend.h).
#include "rescueplan/client/mission_backend.h"

#include "rescueplan/api/limits.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/api/session.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

// One in-memory session run through the server's own RPC bodies, committed the way a session
// store commits a SessionChange (belief, eps, belief generation + 1).
class LocalMissionBackend final : public MissionBackend {
 public:
  explicit LocalMissionBackend(std::shared_ptr<const MapSet> maps) {
    session_.id = "local";
    session_.label = "local";
    session_.geometry.rows = maps->rows();
    session_.geometry.cols = maps->cols();
    session_.geometry.resolution = maps->resolution();
    session_.geometry.origin_x = maps->origin_x();
    session_.geometry.origin_y = maps->origin_y();
    session_.counts = std::make_shared<const api::CellCounts>(api::CountCells(*maps));
    session_.maps = std::move(maps);
    session_.generation = 1;
    session_.belief_generation = 1;
  }

  std::string session_id() const override { return session_.id; }

  Outcome Simulate(pb::SimulateMissionRequest request, pb::SimulateMissionResponse* out) override {
    request.set_session_id(session_.id);
    std::int64_t budget_ms = 0;
    if (Status s = api::ToTimeBudget(request.time_limit_ms(), limits_, &budget_ms); !s.ok())
      return FromStatus(s);
    Result<api::SimulateCall> call = api::PrepareSimulate(request, session_, limits_);
    if (!call.ok()) return FromStatus(call.status());
    if (Status s = api::RunSimulate(*call, StopAfterMs(budget_ms), out); !s.ok())
      return FromStatus(s);
    out->set_session_id(session_.id);
    out->set_session_generation(session_.generation);
    return std::nullopt;
  }

  Outcome Observe(pb::ObserveRequest request, pb::ObserveResponse* out) override {
    request.set_session_id(session_.id);
    Result<api::ObserveCall> call = api::PrepareObserve(request, *session_.maps, limits_);
    if (!call.ok()) return FromStatus(call.status());
    const StopCheck stop = StopAfterMs(call->budget_ms);
    Result<api::ObserveOutcome> outcome = api::ApplyObserve(*call, session_, limits_);
    if (!outcome.ok()) return FromStatus(outcome.status());
    Commit(outcome->change);
    api::FillObserveResponse(*call, *outcome, session_, out);
    if (!call->plan) return std::nullopt;
    pb::PlanResponse* plan = out->mutable_plan();
    const Status s = api::RunBeliefPlan(*call->plan, *outcome->belief, session_.belief_generation,
                                        /*fields=*/nullptr, /*fields_cached=*/false, stop, plan);
    if (!s.ok()) return FromStatus(s);
    plan->set_session_id(session_.id);
    plan->set_session_generation(session_.generation);
    return std::nullopt;
  }

 private:
  void Commit(const api::SessionChange& change) {
    if (!change.change_belief) return;
    session_.belief = change.belief;
    session_.mismatch_factor = change.mismatch_factor;
    ++session_.belief_generation;
    if (change.on_commit) change.on_commit(session_);
  }

  api::SessionSnapshot session_;
  const api::Limits limits_;  // The defaults: what a default server enforces.
};

class RemoteMissionBackend final : public MissionBackend {
 public:
  RemoteMissionBackend(std::shared_ptr<grpc::Channel> channel, std::string session_id,
                       double timeout)
      : stub_(pb::PlannerService::NewStub(channel)),
        session_id_(std::move(session_id)),
        timeout_(timeout) {}

  std::string session_id() const override { return session_id_; }

  Outcome Simulate(pb::SimulateMissionRequest request, pb::SimulateMissionResponse* out) override {
    request.set_session_id(session_id_);
    return CallRemote(*stub_, &pb::PlannerService::Stub::SimulateMission, request, out, timeout_);
  }

  Outcome Observe(pb::ObserveRequest request, pb::ObserveResponse* out) override {
    request.set_session_id(session_id_);
    return CallRemote(*stub_, &pb::PlannerService::Stub::Observe, request, out, timeout_);
  }

 private:
  std::unique_ptr<pb::PlannerService::Stub> stub_;
  std::string session_id_;
  double timeout_;
};

}  // namespace

std::unique_ptr<MissionBackend> MakeLocalMissionBackend(std::shared_ptr<const MapSet> maps) {
  return std::make_unique<LocalMissionBackend>(std::move(maps));
}

std::unique_ptr<MissionBackend> MakeRemoteMissionBackend(std::shared_ptr<grpc::Channel> channel,
                                                         std::string session_id,
                                                         double timeout_seconds) {
  return std::make_unique<RemoteMissionBackend>(std::move(channel), std::move(session_id),
                                                timeout_seconds);
}

}  // namespace rescueplan::client
