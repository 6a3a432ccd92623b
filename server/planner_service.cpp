// The PlannerService reactors. See planner_service.h for the threading model; the RPC bodies are
// in rescueplan_api (api/handlers.h).
#include "planner_service.h"

#include <spdlog/spdlog.h>

#include <optional>
#include <thread>

#include "memory_session_store.h"
#include "rescueplan/api/grpc_status.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/api/upload_assembler.h"
#include "service_util.h"

namespace rescueplan::server {

namespace {

int WorkerCount(const ServerConfig& c) {
  if (c.workers > 0) return c.workers;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 2 : int(hw);
}

std::unique_ptr<SessionStore> MakeStore(const ServerConfig& c,
                                        std::function<void(const std::string&)> on_expired) {
  auto store = std::make_unique<MemorySessionStore>(c.limits);
  store->SetExpiryListener(std::move(on_expired));
  store->StartSweeper(std::chrono::milliseconds(c.sweep_interval_ms));
  return store;
}

// Response fields only the server knows (the client's --local leaves them unset).
void StampServerTime(pb::PlanResponse* response, SteadyClock::time_point start) {
  response->set_server_seconds(SecondsSince(start));
}
void StampServerTime(pb::EvaluatePathResponse*, SteadyClock::time_point) {}

}  // namespace

void LogRpc(const char* method, const std::string& session, const grpc::Status& status,
            SteadyClock::time_point start) {
  const double ms = SecondsSince(start) * 1e3;
  const char* code = api::GrpcCodeName(status.error_code());
  const std::string sid = session.empty() ? "-" : session;
  if (status.ok()) {
    spdlog::info("rpc {} session={} status={} {:.3f} ms", method, sid, code, ms);
  } else if (status.error_code() == grpc::StatusCode::INTERNAL ||
             status.error_code() == grpc::StatusCode::UNKNOWN) {
    spdlog::error("rpc {} session={} status={} {:.3f} ms: {}", method, sid, code, ms,
                  status.error_message());
  } else {
    spdlog::info("rpc {} session={} status={} {:.3f} ms: {}", method, sid, code, ms,
                 status.error_message());
  }
}

PlannerService::PlannerService(const ServerConfig& config)
    : config_(config),
      budget_(config.limits.max_memory_bytes),
      cache_(&budget_, config.replan_cache_entries),
      store_(MakeStore(config,
                       [this](const std::string& id) {
                         OnSessionGone(id, pb::WATCH_END_REASON_SESSION_EXPIRED);
                       })),
      pool_(WorkerCount(config), config.max_queued_jobs) {}

PlannerService::~PlannerService() {
  EndWatches();
  StopWorkers();
}

void PlannerService::StopWorkers() { pool_.Stop(); }

StopCheck PlannerService::MakeStopCheck(grpc::CallbackServerContext* context,
                                        std::int64_t budget_ms) {
  const auto steady_now = SteadyClock::now();
  const auto budget = std::chrono::milliseconds(budget_ms);
  SteadyClock::time_point deadline = steady_now + budget;
  bool by_call = false;
  // The call's deadline is a system_clock time (time_point::max() when none): compare before
  // subtracting so an infinite deadline cannot overflow.
  const auto sys_now = std::chrono::system_clock::now();
  const auto call_deadline = context->deadline();
  if (call_deadline < sys_now + budget) {
    deadline = steady_now + std::chrono::duration_cast<SteadyClock::duration>(call_deadline - sys_now);
    by_call = true;
  }
  return [context, deadline, by_call, budget_ms]() -> Status {
    if (SteadyClock::now() >= deadline) {
      if (by_call)
        return Status::DeadlineExceeded("the call's deadline passed; the search was stopped");
      return Status::DeadlineExceeded("the time budget of " + std::to_string(budget_ms) +
                                      " ms passed; the search was stopped (raise time_limit_ms, "
                                      "up to the server's --max-plan-ms)");
    }
    if (context->IsCancelled())
      return Status::Cancelled("the client cancelled the call; the search was stopped");
    return Status::Ok();
  };
}

Result<SessionSnapshot> PlannerService::RequireSession(const std::string& id) {
  if (Status s = api::RequireSessionId(id); !s.ok()) return s;
  return store_->Get(id);
}

// --- Sessions -------------------------------------------------------------------------------

grpc::ServerUnaryReactor* PlannerService::CreateSession(grpc::CallbackServerContext* context,
                                                        const pb::CreateSessionRequest* request,
                                                        pb::CreateSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"CreateSession", "", SteadyClock::now()};
  auto finish = [&](const Status& s) {
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(s));
    return reactor;
  };
  Result<api::CreateSessionCall> call = api::PrepareCreateSession(*request, config_.limits);
  if (!call.ok()) return finish(call.status());
  Result<SessionSnapshot> snap =
      store_->Create(call->label, call->geometry, call->ttl_s, call->mismatch_factor);
  if (!snap.ok()) return finish(snap.status());
  log.session = snap->id;
  api::FillSessionInfo(*snap, false, response->mutable_session());
  return finish(Status::Ok());
}

grpc::ServerUnaryReactor* PlannerService::GetSession(grpc::CallbackServerContext* context,
                                                     const pb::GetSessionRequest* request,
                                                     pb::GetSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"GetSession", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  const bool rows = request->include_rows(), known_rows = request->include_known_rows();
  if (!snap.ok() || !(rows || known_rows) || !snap->maps) {
    if (snap.ok()) api::FillSessionInfo(*snap, false, response->mutable_session());
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(snap.status()));
    return reactor;
  }
  // The rows are O(cells) to write out: a worker does it.
  Submit(reactor, log, [reactor, log, response, rows, known_rows, snap = *snap]() {
    api::FillSessionInfo(snap, rows, response->mutable_session());
    if (known_rows) {
      response->mutable_session()->clear_belief();
      api::FillBeliefInfo(snap, true, response->mutable_session()->mutable_belief());
    }
    FinishUnary(reactor, log.session, log.method, log.start, grpc::Status::OK);
  });
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::ListSessions(grpc::CallbackServerContext* context,
                                                       const pb::ListSessionsRequest* request,
                                                       pb::ListSessionsResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"ListSessions", "", SteadyClock::now()};
  Result<int> size = api::ToPageSize(*request);
  if (size.ok()) {
    std::string next;
    for (const SessionSnapshot& s : store_->List(request->page_token(), *size, &next))
      api::FillSessionInfo(s, false, response->add_sessions());
    response->set_next_page_token(next);
  }
  FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(size.status()));
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::DeleteSession(grpc::CallbackServerContext* context,
                                                        const pb::DeleteSessionRequest* request,
                                                        pb::DeleteSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"DeleteSession", request->session_id(), SteadyClock::now()};
  Status s = api::RequireSessionId(request->session_id());
  if (s.ok()) s = store_->Delete(request->session_id());
  if (s.ok()) {
    response->set_session_id(request->session_id());
    OnSessionGone(request->session_id(), pb::WATCH_END_REASON_SESSION_DELETED);
  }
  FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(s));
  return reactor;
}

// --- Upload ---------------------------------------------------------------------------------

// Reads the stream message by message into an api::UploadAssembler; at the end of the stream the
// commit (api::BuildUploadedMapSet inside SessionStore::Update) runs on a worker. On any error it
// finishes at once; the session is untouched because nothing was committed.
class PlannerService::UploadReactor final
    : public grpc::ServerReadReactor<pb::UploadHypothesesRequest> {
 public:
  UploadReactor(PlannerService* service, grpc::CallbackServerContext* context,
                pb::UploadHypothesesResponse* response)
      : service_(service), context_(context), response_(response),
        log_{"UploadHypotheses", "", SteadyClock::now()} {
    StartRead(&message_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // End of stream, or the call broke.
      EndOfStream();
      return;
    }
    if (!upload_) {
      log_.session = message_.session_id();
      Result<SessionSnapshot> snap = service_->RequireSession(message_.session_id());
      if (!snap.ok()) return Fail(snap.status());
      upload_.emplace(snap->id, snap->geometry, service_->config_.limits.max_hypotheses,
                      service_->config_.limits.max_memory_bytes);
    }
    if (Status s = upload_->Add(message_); !s.ok()) return Fail(s);
    StartRead(&message_);
  }

  void OnDone() override { delete this; }

 private:
  void EndOfStream() {
    if (context_->IsCancelled())
      return Fail(Status::Cancelled("the client cancelled the upload; the session is unchanged"));
    if (!upload_)
      return Fail(Status::InvalidArgument("the upload stream was empty (the first message must "
                                          "carry session_id)"));
    if (Status s = upload_->Finish(); !s.ok()) return Fail(s);
    if (!service_->pool_.TrySubmit([this] { Commit(); })) Fail(Busy(service_->pool_));
  }

  void Commit() {
    const api::Limits& limits = service_->config_.limits;
    Result<SessionSnapshot> snap = service_->store_->Update(
        log_.session, [&](const SessionSnapshot& current) -> Result<api::SessionChange> {
          Result<MapSet> maps = api::BuildUploadedMapSet(*upload_, current, limits);
          if (!maps.ok()) return maps.status();
          api::SessionChange change =
              api::SessionChange::ReplaceMaps(std::make_shared<const MapSet>(std::move(maps).value()));
          change.on_commit = [this](const SessionSnapshot& c) { service_->OnMapSetCommitted(c); };
          return change;
        });
    if (!snap.ok()) return Fail(snap.status());
    api::FillSessionInfo(*snap, false, response_->mutable_session());
    response_->set_hypotheses_received(upload_->hypothesis_count());
    response_->set_messages_received(upload_->messages());
    Done(grpc::Status::OK);
  }
  void Fail(const Status& s) { Done(api::ToGrpcStatus(s)); }
  void Done(const grpc::Status& st) {
    LogRpc(log_.method, log_.session, st, log_.start);
    Finish(st);  // OnDone (and delete) may follow at once: touch nothing after this.
  }

  PlannerService* service_;
  grpc::CallbackServerContext* context_;
  pb::UploadHypothesesResponse* response_;
  CallLog log_;
  pb::UploadHypothesesRequest message_;
  std::optional<api::UploadAssembler> upload_;
};

grpc::ServerReadReactor<pb::UploadHypothesesRequest>* PlannerService::UploadHypotheses(
    grpc::CallbackServerContext* context, pb::UploadHypothesesResponse* response) {
  return new UploadReactor(this, context, response);
}

// --- Generate -------------------------------------------------------------------------------

grpc::ServerUnaryReactor* PlannerService::GenerateHypotheses(
    grpc::CallbackServerContext* context, const pb::GenerateHypothesesRequest* request,
    pb::GenerateHypothesesResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"GenerateHypotheses", request->session_id(), SteadyClock::now()};
  auto fail = [&](const Status& s) {
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(s));
    return reactor;
  };
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) return fail(snap.status());
  Result<api::GenerateCall> call = api::PrepareGenerate(*request, snap->geometry, config_.limits);
  if (!call.ok()) return fail(call.status());
  StopCheck stop = MakeStopCheck(context, call->budget_ms);
  Submit(reactor, log, [this, reactor, log, request, response, stop,
                        call = std::move(call).value()]() {
    // Generate first, then take the session's writer turn only for the swap.
    Result<MapSet> maps = api::RunGenerate(call, stop);
    if (!maps.ok())
      return FinishUnary(reactor, log.session, log.method, log.start,
                         api::ToGrpcStatus(maps.status()));
    auto shared = std::make_shared<const MapSet>(std::move(maps).value());
    Result<SessionSnapshot> done =
        store_->Update(log.session, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
          api::SessionChange change = api::SessionChange::ReplaceMaps(shared);
          change.on_commit = [this](const SessionSnapshot& c) { OnMapSetCommitted(c); };
          return change;
        });
    if (done.ok()) api::FillSessionInfo(*done, request->include_rows(), response->mutable_session());
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(done.status()));
  });
  return reactor;
}

// --- Plan and EvaluatePath ------------------------------------------------------------------

template <class Request, class Response, class Prepare, class Run>
grpc::ServerUnaryReactor* PlannerService::RunOnMaps(const char* method,
                                                    grpc::CallbackServerContext* context,
                                                    const Request* request, Response* response,
                                                    Prepare prepare, Run run) {
  auto* reactor = context->DefaultReactor();
  CallLog log{method, request->session_id(), SteadyClock::now()};
  auto fail = [&](const Status& s) {
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(s));
    return reactor;
  };
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) return fail(snap.status());
  if (Status s = api::RequireMaps(*snap); !s.ok()) return fail(s);
  auto call = prepare(*request, *snap->maps, config_.limits);
  if (!call.ok()) return fail(call.status());
  StopCheck stop = MakeStopCheck(context, call->budget_ms);
  // The job runs on the snapshot's map set: uploads or deletes meanwhile do not disturb it.
  Submit(reactor, log, [reactor, log, request, response, stop, run, maps = snap->maps,
                        generation = snap->generation, call = std::move(call).value()]() {
    Status s = stop();
    if (s.ok()) s = run(call, *maps, request->omit_paths(), stop, response);
    if (s.ok()) {
      response->set_session_id(request->session_id());
      response->set_session_generation(generation);
      StampServerTime(response, log.start);
    }
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(s));
  });
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::Plan(grpc::CallbackServerContext* context,
                                               const pb::PlanRequest* request,
                                               pb::PlanResponse* response) {
  // A session with a belief plans under it unless the request asks for the prior.
  if (!request->use_prior()) {
    Result<SessionSnapshot> snap = RequireSession(request->session_id());
    if (snap.ok() && snap->belief && snap->maps)
      return PlanOnBelief(context, request, response, *snap);
  }
  return RunOnMaps("Plan", context, request, response, api::PreparePlan, api::RunPlan);
}

grpc::ServerUnaryReactor* PlannerService::EvaluatePath(grpc::CallbackServerContext* context,
                                                       const pb::EvaluatePathRequest* request,
                                                       pb::EvaluatePathResponse* response) {
  return RunOnMaps("EvaluatePath", context, request, response, api::PrepareEvaluate,
                   api::RunEvaluate);
}

}  // namespace rescueplan::server
