// The PlannerService handlers. See planner_service.h for the threading model.
#include "planner_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <thread>

#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/strategies.h"
#include "upload_assembler.h"

namespace rescueplan::server {
namespace {

using SteadyClock = std::chrono::steady_clock;

// What one call logs when it finishes.
struct CallLog {
  const char* method;
  std::string session;
  SteadyClock::time_point start;
};

void FinishUnary(grpc::ServerUnaryReactor* reactor, const CallLog& log, const grpc::Status& st) {
  LogRpc(log.method, log.session, st, log.start);
  reactor->Finish(st);
}

Status NoHypotheses(const std::string& id) {
  return Status::FailedPrecondition("session '" + id +
                                    "' has no hypotheses yet: upload some (UploadHypotheses) or "
                                    "generate them (GenerateHypotheses) first");
}

Status Busy(const WorkerPool& pool) {
  return Status::ResourceExhausted("the server is busy: " + std::to_string(pool.threads()) +
                                   " workers are running and " +
                                   std::to_string(pool.max_queued()) +
                                   " jobs are queued (--max-queued-jobs); retry later");
}

double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

ConvertLimits LimitsOf(const ServerConfig& c) {
  ConvertLimits l;
  l.max_cells = c.max_cells;
  l.max_hypotheses = c.max_hypotheses;
  l.max_exact_states = c.max_exact_states;
  l.default_plan_ms = c.default_plan_ms;
  l.max_plan_ms = c.max_plan_ms;
  l.default_ttl_s = c.session_ttl_s;
  l.max_ttl_s = c.max_session_ttl_s;
  return l;
}

int WorkerCount(const ServerConfig& c) {
  if (c.workers > 0) return c.workers;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 2 : int(hw);
}

}  // namespace

void LogRpc(const char* method, const std::string& session, const grpc::Status& status,
            SteadyClock::time_point start) {
  const double ms = SecondsSince(start) * 1e3;
  const char* code = GrpcCodeName(status.error_code());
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
      limits_(LimitsOf(config)),
      store_(SessionLimits{config.max_sessions, config.max_memory_bytes}),
      pool_(WorkerCount(config), config.max_queued_jobs) {
  store_.StartSweeper(std::chrono::milliseconds(config.sweep_interval_ms));
}

PlannerService::~PlannerService() { StopWorkers(); }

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
  if (id.empty()) return Status::InvalidArgument("session_id is required");
  return store_.Get(id);
}

// --- Sessions -------------------------------------------------------------------------------

grpc::ServerUnaryReactor* PlannerService::CreateSession(grpc::CallbackServerContext* context,
                                                        const pb::CreateSessionRequest* request,
                                                        pb::CreateSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"CreateSession", "", SteadyClock::now()};
  SessionGeometry geometry;
  std::int64_t ttl = 0;
  if (Status s = ToSessionGeometry(*request, limits_, &geometry, &ttl); !s.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(s));
    return reactor;
  }
  Result<SessionSnapshot> snap = store_.Create(request->label(), geometry, ttl);
  if (!snap.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(snap.status()));
    return reactor;
  }
  log.session = snap->id;
  FillSessionInfo(*snap, false, response->mutable_session());
  FinishUnary(reactor, log, grpc::Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::GetSession(grpc::CallbackServerContext* context,
                                                     const pb::GetSessionRequest* request,
                                                     pb::GetSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"GetSession", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(snap.status()));
    return reactor;
  }
  FillSessionInfo(*snap, request->include_rows(), response->mutable_session());
  FinishUnary(reactor, log, grpc::Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::ListSessions(grpc::CallbackServerContext* context,
                                                       const pb::ListSessionsRequest* request,
                                                       pb::ListSessionsResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"ListSessions", "", SteadyClock::now()};
  const int size = request->page_size() == 0 ? 100 : request->page_size();
  if (size < 0 || size > 1000) {
    FinishUnary(reactor, log,
                ToGrpcStatus(Status::InvalidArgument("page_size must be in 0..1000, got " +
                                                     std::to_string(request->page_size()))));
    return reactor;
  }
  std::string next;
  for (const SessionSnapshot& s : store_.List(request->page_token(), size, &next))
    FillSessionInfo(s, false, response->add_sessions());
  response->set_next_page_token(next);
  FinishUnary(reactor, log, grpc::Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::DeleteSession(grpc::CallbackServerContext* context,
                                                        const pb::DeleteSessionRequest* request,
                                                        pb::DeleteSessionResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"DeleteSession", request->session_id(), SteadyClock::now()};
  Status s = request->session_id().empty() ? Status::InvalidArgument("session_id is required")
                                           : store_.Delete(request->session_id());
  if (s.ok()) response->set_session_id(request->session_id());
  FinishUnary(reactor, log, ToGrpcStatus(s));
  return reactor;
}

// --- Upload ---------------------------------------------------------------------------------

// Reads the stream message by message into an UploadAssembler; at the end of the stream the
// commit (MapSet::Create and the swap) runs on a worker. On any error it finishes at once; the
// session is untouched because nothing was committed.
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
      if (context_->IsCancelled()) {
        Fail(Status::Cancelled("the client cancelled the upload; the session is unchanged"));
        return;
      }
      if (!upload_) {
        Fail(Status::InvalidArgument("the upload stream was empty (the first message must carry "
                                     "session_id)"));
        return;
      }
      if (Status s = upload_->Finish(); !s.ok()) {
        Fail(s);
        return;
      }
      if (!service_->pool_.TrySubmit([this] { Commit(); })) Fail(Busy(service_->pool_));
      return;
    }
    if (!upload_) {
      log_.session = message_.session_id();
      Result<SessionSnapshot> snap = service_->RequireSession(message_.session_id());
      if (!snap.ok()) {
        Fail(snap.status());
        return;
      }
      std::int64_t max_bytes = service_->config_.max_memory_bytes;
      upload_.emplace(snap->id, snap->geometry, service_->limits_.max_hypotheses, max_bytes);
    }
    if (Status s = upload_->Add(message_); !s.ok()) {
      Fail(s);
      return;
    }
    StartRead(&message_);
  }

  void OnDone() override { delete this; }

 private:
  void Commit() {
    Result<SessionSnapshot> snap = service_->CommitUpload(log_.session, *upload_);
    if (!snap.ok()) {
      Fail(snap.status());
      return;
    }
    FillSessionInfo(*snap, false, response_->mutable_session());
    response_->set_hypotheses_received(upload_->hypothesis_count());
    response_->set_messages_received(upload_->messages());
    Done(grpc::Status::OK);
  }
  void Fail(const Status& s) { Done(ToGrpcStatus(s)); }
  void Done(const grpc::Status& st) {
    LogRpc(log_.method, log_.session, st, log_.start);
    Finish(st);  // OnDone (and delete) may follow at once: touch nothing after this.
  }

  PlannerService* service_;
  grpc::CallbackServerContext* context_;
  pb::UploadHypothesesResponse* response_;
  CallLog log_;
  pb::UploadHypothesesRequest message_;
  std::optional<UploadAssembler> upload_;
};

grpc::ServerReadReactor<pb::UploadHypothesesRequest>* PlannerService::UploadHypotheses(
    grpc::CallbackServerContext* context, pb::UploadHypothesesResponse* response) {
  return new UploadReactor(this, context, response);
}

Result<SessionSnapshot> PlannerService::CommitUpload(const std::string& id, UploadAssembler& upload) {
  Result<SessionSnapshot> first = store_.Get(id);
  if (!first.ok()) return first.status();
  // Writers of one session take turns, so an append extends the latest map set and the
  // generation cannot move between the read below and the commit.
  std::lock_guard<std::mutex> writer(*first->writer);
  Result<SessionSnapshot> cur = store_.Get(id);
  if (!cur.ok()) return cur.status();
  const bool append = upload.mode() == pb::UPLOAD_MODE_APPEND;
  MapSetInput in;
  in.rows = cur->geometry.rows;
  in.cols = cur->geometry.cols;
  in.resolution = cur->geometry.resolution;
  in.origin_x = cur->geometry.origin_x;
  in.origin_y = cur->geometry.origin_y;
  in.normalise_weights = upload.normalise_weights();
  int existing = 0;
  if (append && cur->maps) {
    in.hypotheses = cur->maps->hypotheses();  // Their grids already hold the old fixed layer.
    existing = int(in.hypotheses.size());
  }
  const int total = existing + upload.hypothesis_count();
  if (total > limits_.max_hypotheses)
    return Status::ResourceExhausted("the session would hold " + std::to_string(total) +
                                     " hypotheses (" + std::to_string(existing) + " + " +
                                     std::to_string(upload.hypothesis_count()) +
                                     " uploaded), above the server's limit of " +
                                     std::to_string(limits_.max_hypotheses) +
                                     " (--max-hypotheses); the session is unchanged");
  for (Hypothesis& h : upload.hypotheses()) in.hypotheses.push_back(h);
  if (upload.has_fixed_layer()) in.fixed_layer = upload.fixed_layer();
  Result<MapSet> maps = MapSet::Create(std::move(in));
  if (!maps.ok()) {
    std::string msg = maps.status().message();
    if (existing > 0)
      msg += " (append mode: hypotheses 0.." + std::to_string(existing - 1) +
             " are the session's, uploaded ones follow)";
    return Status(maps.status().code(), msg + "; the session is unchanged");
  }
  return store_.Commit(id, cur->generation,
                       std::make_shared<const MapSet>(std::move(maps).value()));
}

// --- Generate -------------------------------------------------------------------------------

grpc::ServerUnaryReactor* PlannerService::GenerateHypotheses(
    grpc::CallbackServerContext* context, const pb::GenerateHypothesesRequest* request,
    pb::GenerateHypothesesResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"GenerateHypotheses", request->session_id(), SteadyClock::now()};
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(snap.status()));
    return reactor;
  }
  Result<HypothesisPrior> prior = ToPrior(*request, snap->geometry);
  if (!prior.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(prior.status()));
    return reactor;
  }
  Result<GeneratorOptions> options = ToGeneratorOptions(*request, limits_);
  if (!options.ok()) {
    FinishUnary(reactor, log, ToGrpcStatus(options.status()));
    return reactor;
  }
  StopCheck stop = MakeStopCheck(context, limits_.default_plan_ms);
  auto job = [this, reactor, log, request, response, stop, prior = std::move(prior).value(),
              options = *options]() {
    Result<MapSet> maps = rescueplan::GenerateHypotheses(prior, options, stop);
    if (!maps.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(maps.status()));
      return;
    }
    Result<SessionSnapshot> first = store_.Get(request->session_id());
    if (!first.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(first.status()));
      return;
    }
    Result<SessionSnapshot> done = Status::Internal("unset");
    {
      std::lock_guard<std::mutex> writer(*first->writer);
      Result<SessionSnapshot> cur = store_.Get(request->session_id());
      done = cur.ok() ? store_.Commit(cur->id, cur->generation,
                                      std::make_shared<const MapSet>(std::move(maps).value()))
                      : cur;
    }
    if (!done.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(done.status()));
      return;
    }
    FillSessionInfo(*done, request->include_rows(), response->mutable_session());
    FinishUnary(reactor, log, grpc::Status::OK);
  };
  if (!pool_.TrySubmit(std::move(job))) FinishUnary(reactor, log, ToGrpcStatus(Busy(pool_)));
  return reactor;
}

// --- Plan and EvaluatePath ------------------------------------------------------------------

grpc::ServerUnaryReactor* PlannerService::Plan(grpc::CallbackServerContext* context,
                                               const pb::PlanRequest* request,
                                               pb::PlanResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"Plan", request->session_id(), SteadyClock::now()};
  auto fail = [&](const Status& s) {
    FinishUnary(reactor, log, ToGrpcStatus(s));
    return reactor;
  };
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) return fail(snap.status());
  if (!snap->maps) return fail(NoHypotheses(snap->id));
  Result<PlanRequest> plan = ToPlanRequest(*request, *snap->maps, limits_);
  if (!plan.ok()) return fail(plan.status());
  std::int64_t budget_ms = 0;
  if (Status s = ToTimeBudget(request->time_limit_ms(), limits_, &budget_ms); !s.ok())
    return fail(s);
  StopCheck stop = MakeStopCheck(context, budget_ms);
  // The plan runs on the snapshot's map set: uploads or deletes meanwhile do not disturb it.
  auto job = [reactor, log, request, response, stop, maps = snap->maps,
              generation = snap->generation, plan = *plan]() {
    if (Status s = stop(); !s.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(s));
      return;
    }
    Result<PlanReport> report = rescueplan::Plan(*maps, plan, stop);
    if (!report.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(report.status()));
      return;
    }
    response->set_session_id(request->session_id());
    response->set_session_generation(generation);
    *response->mutable_start() = ToProtoCell(plan.start);
    *response->mutable_goal() = ToProtoCell(plan.goal);
    FillPlanResponse(*report, *maps, request->omit_paths(), response);
    response->set_server_seconds(SecondsSince(log.start));
    FinishUnary(reactor, log, grpc::Status::OK);
  };
  if (!pool_.TrySubmit(std::move(job))) return fail(Busy(pool_));
  return reactor;
}

grpc::ServerUnaryReactor* PlannerService::EvaluatePath(grpc::CallbackServerContext* context,
                                                       const pb::EvaluatePathRequest* request,
                                                       pb::EvaluatePathResponse* response) {
  auto* reactor = context->DefaultReactor();
  CallLog log{"EvaluatePath", request->session_id(), SteadyClock::now()};
  auto fail = [&](const Status& s) {
    FinishUnary(reactor, log, ToGrpcStatus(s));
    return reactor;
  };
  Result<SessionSnapshot> snap = RequireSession(request->session_id());
  if (!snap.ok()) return fail(snap.status());
  if (!snap->maps) return fail(NoHypotheses(snap->id));
  Result<Path> path = ToPath(request->path(), *snap->maps, "path");
  if (!path.ok()) return fail(path.status());
  Result<PlanOptions> options = ToPlanOptions(request->options(), limits_);
  if (!options.ok()) return fail(options.status());
  std::int64_t budget_ms = 0;
  if (Status s = ToTimeBudget(request->time_limit_ms(), limits_, &budget_ms); !s.ok())
    return fail(s);
  StopCheck stop = MakeStopCheck(context, budget_ms);
  auto job = [reactor, log, request, response, stop, maps = snap->maps,
              generation = snap->generation, path = std::move(path).value(),
              options = *options]() {
    if (Status s = stop(); !s.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(s));
      return;
    }
    Result<StrategyResult> result = rescueplan::EvaluatePath(*maps, path, options, stop);
    if (!result.ok()) {
      FinishUnary(reactor, log, ToGrpcStatus(result.status()));
      return;
    }
    response->set_session_id(request->session_id());
    response->set_session_generation(generation);
    // B from the per-hypothesis figures: C_i = L(obs_i) - L(opt_i), so L(opt_i) = L(obs_i) - C_i.
    double bound = 0;
    for (std::size_t i = 0; i < result->per_hypothesis.size() && int(i) < maps->size(); ++i) {
      const HypothesisOutcome& o = result->per_hypothesis[i];
      bound += maps->weight(int(i)) * (o.obs_length - o.closeness.c);
    }
    FillStrategyReport(*result, *maps, {}, bound, request->omit_paths(),
                       response->mutable_evaluation());
    response->set_seconds(result->seconds);
    FinishUnary(reactor, log, grpc::Status::OK);
  };
  if (!pool_.TrySubmit(std::move(job))) return fail(Busy(pool_));
  return reactor;
}

}  // namespace rescueplan::server
