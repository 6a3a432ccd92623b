// PlannerService: the rescueplan.v1.PlannerService implementation, a `final` callback service in
// the style of gRPC's route_guide. Unary handlers use context->DefaultReactor() and Finish once;
// UploadHypotheses is a ServerReadReactor.
//
// The reactors are thin: find the session, call the RPC body in rescueplan_api (api/handlers.h:
// Prepare... on the callback thread, Run... on the WorkerPool), log one line, Finish. Fast calls
// (sessions) finish on the callback thread; CPU-bound or blocking work (plans, evaluations,
// generation, upload commits, GetSession with rows) runs on a bounded WorkerPool and finishes its
// reactor from there. Every search polls a StopCheck wired to the call's deadline, the request's
// time budget and context->IsCancelled(). Statuses are mapped in one place (api::ToGrpcStatus).
//
// Thread-safety: gRPC calls the handlers from many threads at once; all shared state lives in the
// SessionStore and the WorkerPool, which are thread-safe. Callback threads never block: they
// take only the store's short locks; SessionStore::Update (which waits for a session's other
// writer) runs on workers only.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "config.h"
#include "rescueplan/api/handlers.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "session_store.h"
#include "worker_pool.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

class PlannerService final : public pb::PlannerService::CallbackService {
 public:
  // Serves sessions from `store` (see MakeSessionStore).
  PlannerService(const ServerConfig& config, std::unique_ptr<SessionStore> store);
  ~PlannerService() override;

  grpc::ServerUnaryReactor* CreateSession(grpc::CallbackServerContext* context,
                                          const pb::CreateSessionRequest* request,
                                          pb::CreateSessionResponse* response) override;
  grpc::ServerReadReactor<pb::UploadHypothesesRequest>* UploadHypotheses(
      grpc::CallbackServerContext* context, pb::UploadHypothesesResponse* response) override;
  grpc::ServerUnaryReactor* GenerateHypotheses(grpc::CallbackServerContext* context,
                                               const pb::GenerateHypothesesRequest* request,
                                               pb::GenerateHypothesesResponse* response) override;
  grpc::ServerUnaryReactor* Plan(grpc::CallbackServerContext* context,
                                 const pb::PlanRequest* request,
                                 pb::PlanResponse* response) override;
  grpc::ServerUnaryReactor* EvaluatePath(grpc::CallbackServerContext* context,
                                         const pb::EvaluatePathRequest* request,
                                         pb::EvaluatePathResponse* response) override;
  grpc::ServerUnaryReactor* GetSession(grpc::CallbackServerContext* context,
                                       const pb::GetSessionRequest* request,
                                       pb::GetSessionResponse* response) override;
  grpc::ServerUnaryReactor* ListSessions(grpc::CallbackServerContext* context,
                                         const pb::ListSessionsRequest* request,
                                         pb::ListSessionsResponse* response) override;
  grpc::ServerUnaryReactor* DeleteSession(grpc::CallbackServerContext* context,
                                          const pb::DeleteSessionRequest* request,
                                          pb::DeleteSessionResponse* response) override;

  // Runs the queued jobs and joins the workers. Call after grpc::Server::Shutdown returned.
  void StopWorkers();

  SessionStore& store() { return *store_; }
  const api::Limits& limits() const { return config_.limits; }
  int workers() const { return pool_.threads(); }

  // A stop check for one call: DEADLINE_EXCEEDED once the sooner of the call's deadline and
  // `budget_ms` from now passed, CANCELLED once the client went away. Public for tests.
  static StopCheck MakeStopCheck(grpc::CallbackServerContext* context, std::int64_t budget_ms);

 private:
  class UploadReactor;
  friend class UploadReactor;
  struct CallLog;

  // The session for `id` (kInvalidArgument when empty, kNotFound when unknown).
  Result<SessionSnapshot> RequireSession(const std::string& id);
  // Plan and EvaluatePath: the session's map set, Prepare on this thread, Run on a worker.
  template <class Request, class Response, class Prepare, class Run>
  grpc::ServerUnaryReactor* RunOnMaps(const char* method, grpc::CallbackServerContext* context,
                                      const Request* request, Response* response,
                                      Prepare prepare, Run run);
  // Submits `job` to the pool, or finishes the call with RESOURCE_EXHAUSTED when it is full.
  template <class Job>
  void Submit(grpc::ServerUnaryReactor* reactor, const CallLog& log, Job job);

  const ServerConfig config_;
  std::unique_ptr<SessionStore> store_;
  WorkerPool pool_;
};

// One line per RPC: "rpc Plan session=<id> status=OK 12.3 ms [message]".
void LogRpc(const char* method, const std::string& session, const grpc::Status& status,
            std::chrono::steady_clock::time_point start);

}  // namespace rescueplan::server
