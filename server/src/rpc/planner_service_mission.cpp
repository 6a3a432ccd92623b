// The mission-loop reactors of PlannerService (algorithms.md §10): Observe, ResetBelief,
// WatchSession, SimulateMission and Plan under a belief. See planner_service.h for the threading
// model; the RPC bodies are in rescueplan_api (api/mission.h). Belief changes go through
// SessionStore::Update only, and their events leave from the commit (on_commit), in commit
// order.
#include <spdlog/spdlog.h>

#include "rescueplan/server/rpc/planner_service.h"
#include "rescueplan/api/grpc_status.h"
#include "rescueplan/api/memory_estimate.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {
namespace {

// An error after the observation was committed: the session did change, say so.
Status AfterCommit(const Status& s, std::uint64_t belief_generation) {
  return Status(s.code(), "the observation was recorded (belief generation " +
                              std::to_string(belief_generation) +
                              "), but the plan failed: " + s.message());
}

// What a plan under a belief charges to the memory budget, in words.
std::string BeliefPlanCharge(const char* method, const std::string& session, bool with_fields) {
  return std::string(method) + " on session " + api::Quoted(session) +
         (with_fields ? " (plan under the belief: search workspaces)"
                      : " (plan under the belief without a replanning cache entry: effective "
                        "grids, goal fields and search workspaces)");
}

}  // namespace

void PlannerService::PublishBelief(const SessionSnapshot& committed, pb::BeliefChangeReason reason,
                                   const Cell* robot, int changed_cells) {
  pb::SessionEvent event;
  pb::BeliefChanged* b = event.mutable_belief_changed();
  b->set_reason(reason);
  b->set_session_generation(committed.generation);
  api::FillBeliefInfo(committed, false, b->mutable_belief());
  if (robot != nullptr) *b->mutable_robot() = api::ToProtoCell(*robot);
  b->set_changed_cells(changed_cells);
  Announce(committed.id, std::move(event));
}

void PlannerService::Announce(const std::string& id, pb::SessionEvent event) {
  if (!store_->BroadcastsEvents()) {
    hub_.Publish(id, std::move(event));
    return;
  }
  const std::string bytes = event.SerializeAsString();  // Before the hub stamps its sequence.
  hub_.Publish(id, std::move(event));
  store_->Broadcast(id, bytes);
}

void PlannerService::OnReplicaEvent(const std::string& id, const std::string& bytes) {
  pb::SessionEvent event;
  if (!event.ParseFromString(bytes)) return;  // Not one of ours: nothing to deliver.
  if (event.has_ended()) {
    cache_.DropSession(id);
    hub_.Close(id, event.ended().reason());
    return;
  }
  if (event.has_belief_changed() &&
      event.belief_changed().reason() == pb::BELIEF_CHANGE_REASON_MAP_SET_REPLACED)
    cache_.DropSession(id);
  hub_.Publish(id, std::move(event));
}

void PlannerService::OnMapSetCommitted(const SessionSnapshot& committed) {
  cache_.DropSession(committed.id);
  PublishBelief(committed, pb::BELIEF_CHANGE_REASON_MAP_SET_REPLACED, nullptr, 0);
}

void PlannerService::OnSessionGone(const std::string& id, pb::WatchEndReason reason) {
  cache_.DropSession(id);
  hub_.Close(id, reason);
  if (store_->BroadcastsEvents()) {
    pb::SessionEvent ended;
    ended.mutable_ended()->set_reason(reason);
    store_->Broadcast(id, ended.SerializeAsString());
  }
}

void PlannerService::EndWatches() { hub_.Shutdown(); }

// --- Observe --------------------------------------------------------------------------------

void PlannerService::ServeObserve(grpc::ServerUnaryReactor* reactor,
                                  grpc::CallbackServerContext* context,
                                  const pb::ObserveRequest* request,
                                  pb::ObserveResponse* response) {
  CallLog log{"Observe", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  if (Status s = RequireMapSet(snap); !s.ok()) return FinishUnary(reactor, log, s);
  Result<api::ObserveCall> call = api::PrepareObserve(*request, *snap->maps, config_.limits);
  if (!call.ok()) return FinishUnary(reactor, log, call.status());
  StopCheck stop = MakeStopCheck(context, call->budget_ms);
  Submit(reactor, log, [this, reactor, log, response, stop, call = std::move(call).value()]() {
    FinishUnary(reactor, log,
                ObserveOnWorker(log.tenant, log.session, call, stop, log.start, response));
  });
}

Status PlannerService::ObserveOnWorker(const std::string& tenant, const std::string& id,
                                       const api::ObserveCall& call, const StopCheck& stop,
                                       SteadyClock::time_point start,
                                       pb::ObserveResponse* response) {
  if (Status s = stop(); !s.ok()) return s;
  api::ObserveOutcome outcome;
  Result<SessionSnapshot> committed =
      store_->Update(tenant, id, [&](const SessionSnapshot& current) -> Result<api::SessionChange> {
        Result<api::ObserveOutcome> o = api::ApplyObserve(call, current, config_.limits);
        if (!o.ok()) return o.status();
        outcome = std::move(o).value();
        api::SessionChange change = outcome.change;
        const int changed = int(outcome.result.changes.size());
        change.on_commit = [this, &call, changed](const SessionSnapshot& c) {
          PublishBelief(c, pb::BELIEF_CHANGE_REASON_OBSERVE, &call.robot, changed);
        };
        return change;
      });
  if (!committed.ok()) return committed.status();
  api::FillObserveResponse(call, outcome, *committed, response);
  if (!call.plan) return Status::Ok();

  const api::BeliefState& state = *outcome.belief;
  const std::uint64_t generation = committed->belief_generation;
  Result<ReplanCache::Lease> lease =
      cache_.Acquire(id, committed->generation, generation, state.belief, call.plan->goal,
                     call.plan->options.search, stop);
  if (!lease.ok()) return AfterCommit(lease.status(), generation);
  Result<std::shared_ptr<Reservation>> workspace = Charge(
      api::EstimateBeliefPlanBytes(*call.plan, state.belief.prior(), lease->fields() != nullptr),
      BeliefPlanCharge("Observe", id, lease->fields() != nullptr));
  if (!workspace.ok()) return AfterCommit(workspace.status(), generation);
  pb::PlanResponse* plan = response->mutable_plan();
  Status s = api::RunBeliefPlan(*call.plan, state, generation, lease->fields(), lease->cached(),
                                stop, plan);
  (*workspace)->Release();
  if (!s.ok()) return AfterCommit(s, generation);
  plan->set_session_id(id);
  plan->set_session_generation(committed->generation);
  plan->set_server_seconds(SecondsSince(start));
  pb::SessionEvent event;
  *event.mutable_plan() = *plan;
  Announce(id, std::move(event));
  return Status::Ok();
}

// --- Plan under a belief --------------------------------------------------------------------

void PlannerService::PlanOnBelief(grpc::ServerUnaryReactor* reactor,
                                  grpc::CallbackServerContext* context,
                                  const pb::PlanRequest* request, pb::PlanResponse* response,
                                  const SessionSnapshot& session) {
  CallLog log{"Plan", request->session_id(), SteadyClock::now(), session.tenant};
  Result<api::BeliefPlanCall> call =
      api::PrepareBeliefPlan(*request, *session.maps, config_.limits);
  if (!call.ok()) return FinishUnary(reactor, log, call.status());
  StopCheck stop = MakeStopCheck(context, call->budget_ms);
  // The job runs on the snapshot's belief: observations meanwhile do not disturb it.
  Submit(reactor, log,
         [this, reactor, log, response, stop, state = session.belief,
          map_generation = session.generation, belief_generation = session.belief_generation,
          call = std::move(call).value()]() {
           Status s = stop();
           Result<ReplanCache::Lease> lease =
               s.ok() ? cache_.Acquire(log.session, map_generation, belief_generation,
                                       state->belief, call.goal, call.options.search, stop)
                      : Result<ReplanCache::Lease>(s);
           if (!lease.ok()) s = lease.status();
           Result<std::shared_ptr<Reservation>> workspace =
               s.ok() ? Charge(api::EstimateBeliefPlanBytes(call, state->belief.prior(),
                                                            lease->fields() != nullptr),
                               BeliefPlanCharge("Plan", log.session, lease->fields() != nullptr))
                      : Result<std::shared_ptr<Reservation>>(s);
           if (!workspace.ok()) s = workspace.status();
           if (s.ok())
             s = api::RunBeliefPlan(call, *state, belief_generation, lease->fields(),
                                    lease->cached(), stop, response);
           if (workspace.ok()) (*workspace)->Release();
           if (s.ok()) {
             response->set_session_id(log.session);
             response->set_session_generation(map_generation);
             response->set_server_seconds(SecondsSince(log.start));
           }
           FinishUnary(reactor, log, s);
         });
}

// --- ResetBelief ----------------------------------------------------------------------------

void PlannerService::ServeResetBelief(grpc::ServerUnaryReactor* reactor,
                                      grpc::CallbackServerContext* context,
                                      const pb::ResetBeliefRequest* request,
                                      pb::ResetBeliefResponse* response) {
  CallLog log{"ResetBelief", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  if (!snap.ok()) return FinishUnary(reactor, log, snap.status());
  // Update waits for the session's writer turn: a worker does it.
  Submit(reactor, log, [this, reactor, log, request, response]() {
    Result<SessionSnapshot> committed =
        store_->Update(log.tenant, log.session, [&](const SessionSnapshot& current) {
          Result<api::SessionChange> change = api::ResetChange(*request, current);
          if (change.ok())
            change->on_commit = [this](const SessionSnapshot& c) {
              PublishBelief(c, pb::BELIEF_CHANGE_REASON_RESET, nullptr, 0);
            };
          return change;
        });
    if (committed.ok()) api::FillBeliefInfo(*committed, false, response->mutable_belief());
    FinishUnary(reactor, log, committed.status());
  });
}

// --- SimulateMission ------------------------------------------------------------------------

void PlannerService::ServeSimulateMission(grpc::ServerUnaryReactor* reactor,
                                          grpc::CallbackServerContext* context,
                                          const pb::SimulateMissionRequest* request,
                                          pb::SimulateMissionResponse* response) {
  CallLog log{"SimulateMission", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  if (Status s = RequireMapSet(snap); !s.ok()) return FinishUnary(reactor, log, s);
  std::int64_t budget_ms = 0;
  if (Status s = api::ToTimeBudget(request->time_limit_ms(), config_.limits, &budget_ms); !s.ok())
    return FinishUnary(reactor, log, s);
  StopCheck stop = MakeStopCheck(context, budget_ms);
  // Reading the truth layer is O(cells): the worker validates the request too.
  Submit(reactor, log, [this, reactor, log, request, response, stop, snap = *snap]() {
    Result<api::SimulateCall> call = api::PrepareSimulate(*request, snap, config_.limits);
    Status s = call.status();
    // The mission's belief, goal fields and plan workspaces, charged before the mission starts.
    Result<std::shared_ptr<Reservation>> workspace =
        s.ok() ? Charge(api::EstimateSimulateBytes(*call),
                        "SimulateMission on session " + api::Quoted(snap.id) +
                            " (belief, goal fields and plan workspaces)")
               : Result<std::shared_ptr<Reservation>>(s);
    if (!workspace.ok()) s = workspace.status();
    if (s.ok()) s = api::RunSimulate(*call, stop, response);
    if (workspace.ok()) (*workspace)->Release();
    if (s.ok()) {
      response->set_session_id(snap.id);
      response->set_session_generation(snap.generation);
    }
    FinishUnary(reactor, log, s);
  });
}

// --- WatchSession ---------------------------------------------------------------------------

// One WatchSession stream: a QueuedSubscriber of the hub whose transport is this reactor. It
// lives until OnDone (after Finish), which unsubscribes it.
class PlannerService::WatchReactor final : public grpc::ServerWriteReactor<pb::SessionEvent> {
 public:
  WatchReactor(PlannerService* service, grpc::CallbackServerContext* context,
               const pb::WatchSessionRequest* request)
      : service_(service), log_{"WatchSession", request->session_id(), SteadyClock::now()} {
    Result<std::string> tenant = service_->Authenticate(context);
    if (tenant.ok()) log_.tenant = *tenant;
    Result<SessionSnapshot> snap =
        tenant.ok() ? service_->RequireSession(log_.tenant, request->session_id())
                    : Result<SessionSnapshot>(tenant.status());
    if (!snap.ok()) {
      final_ = api::ToGrpcStatus(snap.status());
      Finish(final_);
      return;
    }
    sink_ = std::make_shared<Sink>(this, std::size_t(service_->config_.watch_queue_events));
    pb::SessionEvent current;
    if (request->send_current()) {
      pb::BeliefChanged* b = current.mutable_belief_changed();
      b->set_session_generation(snap->generation);
      api::FillBeliefInfo(*snap, false, b->mutable_belief());
    }
    if (!service_->hub_.Subscribe(log_.session, sink_,
                                  request->send_current() ? &current : nullptr)) {
      sink_->End(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down"),
                 nullptr, false);
      return;
    }
    // Deleted between the lookup and the subscription: end as a delete would have.
    if (!service_->store_->Get(log_.tenant, log_.session).ok())
      service_->hub_.Close(log_.session, pb::WATCH_END_REASON_SESSION_DELETED);
  }

  void OnWriteDone(bool ok) override { sink_->WriteDone(ok); }
  void OnCancel() override {
    if (sink_)
      sink_->End(grpc::Status(grpc::StatusCode::CANCELLED, "the client cancelled the watch"),
                 nullptr, false);
  }
  void OnDone() override {
    if (sink_) service_->hub_.Unsubscribe(log_.session, sink_.get());
    LogRpc(log_.method, log_.tenant, log_.session, final_, log_.start);
    delete this;
  }

 private:
  class Sink final : public QueuedSubscriber {
   public:
    Sink(WatchReactor* reactor, std::size_t bound) : QueuedSubscriber(bound), reactor_(reactor) {}

   protected:
    void DoWrite(const pb::SessionEvent& event) override { reactor_->StartWrite(&event); }
    void DoFinish(const grpc::Status& status) override {
      reactor_->final_ = status;
      reactor_->Finish(status);  // OnDone may follow at once: touch nothing after this.
    }

   private:
    WatchReactor* reactor_;
  };

  PlannerService* service_;
  CallLog log_;
  std::shared_ptr<Sink> sink_;
  grpc::Status final_;
};

grpc::ServerWriteReactor<pb::SessionEvent>* PlannerService::WatchSession(
    grpc::CallbackServerContext* context, const pb::WatchSessionRequest* request) {
  return new WatchReactor(this, context, request);
}

}  // namespace rescueplan::server
