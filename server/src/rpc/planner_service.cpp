// The PlannerService reactors. See planner_service.h for the threading model; the RPC bodies are
// in rescueplan_api (api/handlers.h).
#include "rescueplan/server/rpc/planner_service.h"

#include <spdlog/spdlog.h>

#include <exception>
#include <thread>

#include "rescueplan/api/grpc_status.h"
#include "rescueplan/api/memory_estimate.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {

namespace {

int WorkerCount(const ServerConfig& c) {
  if (c.workers > 0) return c.workers;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 2 : int(hw);
}

// Response fields only the server knows (the client's --local leaves them unset).
void StampServerTime(pb::PlanResponse* response, SteadyClock::time_point start) {
  response->set_server_seconds(SecondsSince(start));
}
void StampServerTime(pb::EvaluatePathResponse*, SteadyClock::time_point) {}

}  // namespace

double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

void LogRpc(const char* method, const std::string& tenant, const std::string& session,
            const grpc::Status& status, SteadyClock::time_point start) {
  const double ms = SecondsSince(start) * 1e3;
  const char* code = api::GrpcCodeName(status.error_code());
  // Tenants come from the tokens file (a checked character set); ids from the request.
  const std::string who = tenant.empty() ? "-" : tenant;
  const std::string sid = session.empty() ? "-" : api::Quoted(session);
  if (status.ok()) {
    spdlog::info("rpc {} tenant={} session={} status={} {:.3f} ms", method, who, sid, code, ms);
  } else if (status.error_code() == grpc::StatusCode::INTERNAL ||
             status.error_code() == grpc::StatusCode::UNKNOWN) {
    spdlog::error("rpc {} tenant={} session={} status={} {:.3f} ms: {}", method, who, sid, code, ms,
                  status.error_message());
  } else {
    spdlog::info("rpc {} tenant={} session={} status={} {:.3f} ms: {}", method, who, sid, code, ms,
                 status.error_message());
  }
}

void FinishUnary(grpc::ServerUnaryReactor* reactor, const PlannerService::CallLog& log,
                 const Status& status) {
  const grpc::Status st = api::ToGrpcStatus(status);
  LogRpc(log.method, log.tenant, log.session, st, log.start);
  reactor->Finish(st);
}

PlannerService::PlannerService(const ServerConfig& config, Authenticator auth,
                               const StoreMaker& make_store)
    : config_(config),
      auth_(std::move(auth)),
      budget_(config.limits.max_memory_bytes),
      cache_(&budget_, config.replan_cache_entries),
      store_(make_store ? make_store(&budget_) : nullptr),
      pool_(WorkerCount(config), config.max_queued_jobs) {
  if (store_) {
    store_->SetExpiryListener(
        [this](const std::string& id) { OnSessionGone(id, pb::WATCH_END_REASON_SESSION_EXPIRED); });
    // Replicas on one store share their events; a gap in that feed ends this process's watches
    // (UNAVAILABLE: watch again, with send_current), since they may have missed some.
    store_->SetBroadcastListener(
        [this](const std::string& id, const std::string& bytes) { OnReplicaEvent(id, bytes); },
        [this] {
          hub_.EndAll(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                   "the replicas' event feed through the session store was "
                                   "interrupted, so events may have been missed; watch again"));
        });
  }
}

PlannerService::~PlannerService() {
  EndWatches();
  StopWorkers();
}

void PlannerService::StopWorkers() { pool_.Stop(); }

StopCheck PlannerService::MakeStopCheck(grpc::CallbackServerContext* context,
                                        std::int64_t budget_ms, const char* budget_hint) {
  const auto steady_now = SteadyClock::now();
  const auto budget = std::chrono::milliseconds(budget_ms);
  SteadyClock::time_point deadline = steady_now + budget;
  bool by_call = false;
  // The call's deadline is a system_clock time (time_point::max() when none): compare before
  // subtracting so an infinite deadline cannot overflow.
  const auto sys_now = std::chrono::system_clock::now();
  const auto call_deadline = context->deadline();
  if (call_deadline < sys_now + budget) {
    deadline =
        steady_now + std::chrono::duration_cast<SteadyClock::duration>(call_deadline - sys_now);
    by_call = true;
  }
  return [context, deadline, by_call, budget_ms, budget_hint]() -> Status {
    if (SteadyClock::now() >= deadline) {
      if (by_call)
        return Status::DeadlineExceeded("the call's deadline passed; the search was stopped");
      return Status::DeadlineExceeded("the time budget of " + std::to_string(budget_ms) +
                                      " ms passed; the search was stopped (" +
                                      std::string(budget_hint) + ")");
    }
    if (context->IsCancelled())
      return Status::Cancelled("the client cancelled the call; the search was stopped");
    return Status::Ok();
  };
}

Result<std::string> PlannerService::Authenticate(grpc::CallbackServerContext* context) const {
  return auth_.Authenticate(context->client_metadata());
}

Result<SessionSnapshot> PlannerService::RequireSession(const std::string& tenant,
                                                       const std::string& id) {
  if (Status s = api::RequireSessionId(id); !s.ok()) return s;
  return store_->Get(tenant, id);
}

Result<SessionSnapshot> PlannerService::CallerSession(grpc::CallbackServerContext* context,
                                                      CallLog* log) {
  Result<std::string> tenant = Authenticate(context);
  if (!tenant.ok()) return tenant.status();
  log->tenant = *tenant;
  return RequireSession(log->tenant, log->session);
}

Status PlannerService::RequireMapSet(const Result<SessionSnapshot>& snap) {
  return snap.ok() ? api::RequireMaps(*snap) : snap.status();
}

grpc::ServerUnaryReactor* PlannerService::OffCallbackThread(
    grpc::CallbackServerContext* context, const char* method, const std::string& session,
    std::function<void(grpc::ServerUnaryReactor*)> serve) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (!store_->ReadsMayBlock()) {
    serve(reactor);
  } else {
    Submit(reactor, CallLog{method, session, SteadyClock::now()},
           [reactor, serve = std::move(serve)] { serve(reactor); });
  }
  return reactor;
}

void PlannerService::Submit(grpc::ServerUnaryReactor* reactor, const CallLog& log,
                            std::function<void()> job) {
  // Jobs finish their reactor as their last step, so an exception always comes before it.
  auto guarded = [reactor, log, job = std::move(job)] {
    try {
      job();
    } catch (const std::exception& e) {
      FinishUnary(reactor, log, Status::Internal(std::string("the server failed: ") + e.what()));
    } catch (...) {
      FinishUnary(reactor, log, Status::Internal("the server failed"));
    }
  };
  // Already on a worker (OffCallbackThread ran the whole RPC there): run here. A second hop
  // would queue the call again behind others, and could even find the queue full and refuse a
  // call that was already admitted. Every caller returns right after Submit, so nothing runs
  // after the job has finished the reactor.
  if (pool_.OnWorkerThread()) {
    guarded();
    return;
  }
  if (!pool_.TrySubmit(std::move(guarded))) FinishUnary(reactor, log, Busy());
}

Status PlannerService::Busy() const {
  return Status::ResourceExhausted(
      "the server is busy: " + std::to_string(pool_.threads()) + " workers are running and " +
      std::to_string(pool_.max_queued()) + " jobs are queued (--max-queued-jobs); retry later");
}

Result<std::shared_ptr<Reservation>> PlannerService::Charge(std::int64_t bytes,
                                                            const std::string& what) {
  Result<Reservation> r = budget_.Reserve(bytes, what);
  if (!r.ok()) return r.status();
  return std::make_shared<Reservation>(std::move(r).value());
}

Status PlannerService::CheckRowsFit(const api::SessionGeometry& g, int hypotheses) const {
  const std::int64_t bytes = api::EstimateRowsBytes(g.rows, g.cols, hypotheses);
  if (bytes <= config_.max_message_bytes) return Status::Ok();
  return Status::ResourceExhausted(
      "include_rows: the text rows of " + std::to_string(hypotheses) + " hypotheses of " +
      std::to_string(g.rows) + " x " + std::to_string(g.cols) + " cells make a response of about " +
      std::to_string(bytes) + " bytes, above the server's message limit of " +
      std::to_string(config_.max_message_bytes) +
      " bytes (--max-message-bytes); ask without include_rows");
}

// --- Sessions -------------------------------------------------------------------------------

void PlannerService::ServeCreateSession(grpc::ServerUnaryReactor* reactor,
                                        grpc::CallbackServerContext* context,
                                        const pb::CreateSessionRequest* request,
                                        pb::CreateSessionResponse* response) {
  CallLog log{"CreateSession", "", SteadyClock::now()};
  Result<std::string> tenant = Authenticate(context);
  if (!tenant.ok()) return FinishUnary(reactor, log, tenant.status());
  log.tenant = *tenant;
  Result<api::CreateSessionCall> call = api::PrepareCreateSession(*request, config_.limits);
  if (!call.ok()) return FinishUnary(reactor, log, call.status());
  Result<SessionSnapshot> snap =
      store_->Create(log.tenant, call->label, call->geometry, call->ttl_s, call->mismatch_factor);
  if (!snap.ok()) return FinishUnary(reactor, log, snap.status());
  log.session = snap->id;
  api::FillSessionInfo(*snap, false, response->mutable_session());
  FinishUnary(reactor, log, Status::Ok());
}

void PlannerService::ServeGetSession(grpc::ServerUnaryReactor* reactor,
                                     grpc::CallbackServerContext* context,
                                     const pb::GetSessionRequest* request,
                                     pb::GetSessionResponse* response) {
  CallLog log{"GetSession", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  if (!snap.ok()) return FinishUnary(reactor, log, snap.status());
  const bool rows = request->include_rows(), known_rows = request->include_known_rows();
  if (!(rows || known_rows) || !snap->maps) {  // O(hypotheses): the counts are kept.
    api::FillSessionInfo(*snap, false, response->mutable_session());
    return FinishUnary(reactor, log, Status::Ok());
  }
  // The rows are O(cells) to write out: check they fit one message, charge them, and let a
  // worker write them.
  if (rows) {
    if (Status s = CheckRowsFit(snap->geometry, snap->maps->size()); !s.ok())
      return FinishUnary(reactor, log, s);
  }
  Result<std::shared_ptr<Reservation>> charge = Charge(
      (rows ? api::EstimateRowsBytes(snap->geometry.rows, snap->geometry.cols, snap->maps->size())
            : 0) +
          (known_rows ? api::EstimateRowsBytes(snap->geometry.rows, snap->geometry.cols, 1) : 0),
      "the text rows of session " + api::Quoted(snap->id));
  if (!charge.ok()) return FinishUnary(reactor, log, charge.status());
  Submit(
      reactor, log, [reactor, log, response, rows, known_rows, snap = *snap, charge = *charge]() {
        api::FillSessionInfo(snap, rows, response->mutable_session());
        if (known_rows) {
          response->mutable_session()->clear_belief();
          api::FillBeliefInfo(snap, true, response->mutable_session()->mutable_belief());
        }
        charge
            ->Release();  // Before Finish: the client may look at the budget as soon as it answers.
        FinishUnary(reactor, log, Status::Ok());
      });
}

void PlannerService::ServeListSessions(grpc::ServerUnaryReactor* reactor,
                                       grpc::CallbackServerContext* context,
                                       const pb::ListSessionsRequest* request,
                                       pb::ListSessionsResponse* response) {
  CallLog log{"ListSessions", "", SteadyClock::now()};
  Result<std::string> tenant = Authenticate(context);
  if (!tenant.ok()) return FinishUnary(reactor, log, tenant.status());
  log.tenant = *tenant;
  Result<int> size = api::ToPageSize(*request);
  if (!size.ok()) return FinishUnary(reactor, log, size.status());
  if (Status s = api::ToPageToken(*request); !s.ok()) return FinishUnary(reactor, log, s);
  std::string next;
  Result<std::vector<SessionSnapshot>> page =
      store_->List(log.tenant, request->page_token(), *size, &next);
  if (!page.ok()) return FinishUnary(reactor, log, page.status());
  for (const SessionSnapshot& s : *page) api::FillSessionInfo(s, false, response->add_sessions());
  response->set_next_page_token(next);
  FinishUnary(reactor, log, Status::Ok());
}

void PlannerService::ServeDeleteSession(grpc::ServerUnaryReactor* reactor,
                                        grpc::CallbackServerContext* context,
                                        const pb::DeleteSessionRequest* request,
                                        pb::DeleteSessionResponse* response) {
  CallLog log{"DeleteSession", request->session_id(), SteadyClock::now()};
  Result<std::string> tenant = Authenticate(context);
  if (tenant.ok()) log.tenant = *tenant;
  Status s = tenant.ok() ? api::RequireSessionId(request->session_id()) : tenant.status();
  if (s.ok()) s = store_->Delete(log.tenant, request->session_id());
  if (s.ok()) {
    response->set_session_id(request->session_id());
    OnSessionGone(request->session_id(), pb::WATCH_END_REASON_SESSION_DELETED);
  }
  FinishUnary(reactor, log, s);
}

// --- Generate -------------------------------------------------------------------------------

void PlannerService::ServeGenerateHypotheses(grpc::ServerUnaryReactor* reactor,
                                             grpc::CallbackServerContext* context,
                                             const pb::GenerateHypothesesRequest* request,
                                             pb::GenerateHypothesesResponse* response) {
  CallLog log{"GenerateHypotheses", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  if (!snap.ok()) return FinishUnary(reactor, log, snap.status());
  Result<api::GenerateCall> call = api::PrepareGenerate(*request, snap->geometry, config_.limits);
  if (!call.ok()) return FinishUnary(reactor, log, call.status());
  if (request->include_rows())
    if (Status s = CheckRowsFit(snap->geometry, call->options.clusters); !s.ok())
      return FinishUnary(reactor, log, s);
  // The sample pool and the new map set, charged before the first draw.
  Result<std::shared_ptr<Reservation>> pool =
      Charge(api::EstimateGenerateBytes(*call),
             "GenerateHypotheses (" + std::to_string(call->options.samples) + " samples on a " +
                 std::to_string(snap->geometry.rows) + " x " + std::to_string(snap->geometry.cols) +
                 " grid)");
  if (!pool.ok())
    return FinishUnary(
        reactor, log,
        Status(pool.status().code(),
               pool.status().message() + "; draw fewer samples or cover fewer cells"));
  StopCheck stop =
      MakeStopCheck(context, call->budget_ms, "generation has the server's --default-plan-ms");
  Submit(reactor, log,
         [this, reactor, log, request, response, stop, pool = *pool,
          call = std::move(call).value()]() {
           // Generate first, then take the session's writer turn only for the swap.
           Result<MapSet> maps = api::RunGenerate(call, stop);
           if (!maps.ok()) return FinishUnary(reactor, log, maps.status());
           auto shared = std::make_shared<const MapSet>(std::move(maps).value());
           pool->Release();  // The store charges the map set itself at commit.
           Result<SessionSnapshot> done = store_->Update(
               log.tenant, log.session, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
                 api::SessionChange change = api::SessionChange::ReplaceMaps(shared);
                 change.on_commit = [this](const SessionSnapshot& c) { OnMapSetCommitted(c); };
                 return change;
               });
           if (done.ok())
             api::FillSessionInfo(*done, request->include_rows(), response->mutable_session());
           const Status st = done.status();
           done = Status::Cancelled(
               "released");  // The map set's last holder may be this job: not now.
           shared.reset();
           FinishUnary(reactor, log, st);
         });
}

// --- Plan and EvaluatePath ------------------------------------------------------------------

template <class Request, class Response, class Prepare, class Estimate, class Run>
void PlannerService::RunOnMaps(grpc::ServerUnaryReactor* reactor,
                               grpc::CallbackServerContext* context, const CallLog& log,
                               const Result<SessionSnapshot>& snap, const Request* request,
                               Response* response, Prepare prepare, Estimate estimate, Run run) {
  if (Status s = RequireMapSet(snap); !s.ok()) return FinishUnary(reactor, log, s);
  auto call = prepare(*request, *snap->maps, config_.limits);
  if (!call.ok()) return FinishUnary(reactor, log, call.status());
  // The searches' workspaces and distance fields, charged before the search starts.
  Result<std::shared_ptr<Reservation>> workspace =
      Charge(estimate(*call, *snap->maps), std::string(log.method) + " on session " +
                                               api::Quoted(snap->id) + " (search workspaces)");
  if (!workspace.ok()) return FinishUnary(reactor, log, workspace.status());
  StopCheck stop = MakeStopCheck(context, call->budget_ms);
  // The job runs on the snapshot's map set: uploads or deletes meanwhile do not disturb it (and
  // it stays charged to the budget while the job holds it).
  Submit(reactor, log,
         [reactor, log, request, response, stop, run, maps = snap->maps, workspace = *workspace,
          generation = snap->generation, call = std::move(call).value()]() {
           Status s = stop();
           if (s.ok()) s = run(call, *maps, request->omit_paths(), stop, response);
           if (s.ok()) {
             response->set_session_id(request->session_id());
             response->set_session_generation(generation);
             StampServerTime(response, log.start);
           }
           workspace->Release();  // Before Finish: the search is over.
           FinishUnary(reactor, log, s);
         });
}

void PlannerService::ServePlan(grpc::ServerUnaryReactor* reactor,
                               grpc::CallbackServerContext* context, const pb::PlanRequest* request,
                               pb::PlanResponse* response) {
  CallLog log{"Plan", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  // A session with a belief plans under it unless the request asks for the prior.
  if (snap.ok() && !request->use_prior() && snap->belief && snap->maps)
    return PlanOnBelief(reactor, context, request, response, *snap);
  RunOnMaps(reactor, context, log, snap, request, response, api::PreparePlan,
            api::EstimatePlanBytes, api::RunPlan);
}

void PlannerService::ServeEvaluatePath(grpc::ServerUnaryReactor* reactor,
                                       grpc::CallbackServerContext* context,
                                       const pb::EvaluatePathRequest* request,
                                       pb::EvaluatePathResponse* response) {
  CallLog log{"EvaluatePath", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = CallerSession(context, &log);
  RunOnMaps(reactor, context, log, snap, request, response, api::PrepareEvaluate,
            api::EstimateEvaluateBytes, api::RunEvaluate);
}

// --- The overrides: each runs its Serve<Rpc> through OffCallbackThread ----------------------

grpc::ServerUnaryReactor* PlannerService::CreateSession(grpc::CallbackServerContext* context,
                                                        const pb::CreateSessionRequest* request,
                                                        pb::CreateSessionResponse* response) {
  return OffCallbackThread(context, "CreateSession", "",
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeCreateSession(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::GenerateHypotheses(
    grpc::CallbackServerContext* context, const pb::GenerateHypothesesRequest* request,
    pb::GenerateHypothesesResponse* response) {
  return OffCallbackThread(context, "GenerateHypotheses", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeGenerateHypotheses(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::Plan(grpc::CallbackServerContext* context,
                                               const pb::PlanRequest* request,
                                               pb::PlanResponse* response) {
  return OffCallbackThread(context, "Plan", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServePlan(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::EvaluatePath(grpc::CallbackServerContext* context,
                                                       const pb::EvaluatePathRequest* request,
                                                       pb::EvaluatePathResponse* response) {
  return OffCallbackThread(context, "EvaluatePath", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeEvaluatePath(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::GetSession(grpc::CallbackServerContext* context,
                                                     const pb::GetSessionRequest* request,
                                                     pb::GetSessionResponse* response) {
  return OffCallbackThread(context, "GetSession", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeGetSession(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::ListSessions(grpc::CallbackServerContext* context,
                                                       const pb::ListSessionsRequest* request,
                                                       pb::ListSessionsResponse* response) {
  return OffCallbackThread(context, "ListSessions", "",
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeListSessions(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::DeleteSession(grpc::CallbackServerContext* context,
                                                        const pb::DeleteSessionRequest* request,
                                                        pb::DeleteSessionResponse* response) {
  return OffCallbackThread(context, "DeleteSession", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeDeleteSession(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::Observe(grpc::CallbackServerContext* context,
                                                  const pb::ObserveRequest* request,
                                                  pb::ObserveResponse* response) {
  return OffCallbackThread(context, "Observe", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeObserve(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::ResetBelief(grpc::CallbackServerContext* context,
                                                      const pb::ResetBeliefRequest* request,
                                                      pb::ResetBeliefResponse* response) {
  return OffCallbackThread(context, "ResetBelief", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeResetBelief(reactor, context, request, response);
                           });
}

grpc::ServerUnaryReactor* PlannerService::SimulateMission(grpc::CallbackServerContext* context,
                                                          const pb::SimulateMissionRequest* request,
                                                          pb::SimulateMissionResponse* response) {
  return OffCallbackThread(context, "SimulateMission", request->session_id(),
                           [=, this](grpc::ServerUnaryReactor* reactor) {
                             ServeSimulateMission(reactor, context, request, response);
                           });
}

}  // namespace rescueplan::server
