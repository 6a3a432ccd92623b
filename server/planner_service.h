// PlannerService: the rescueplan.v1.PlannerService implementation, a `final` callback service in
// the style of gRPC's route_guide. Unary handlers use context->DefaultReactor() and Finish once;
// UploadHypotheses is a ServerReadReactor. Fast calls (sessions) finish on the callback thread;
// CPU-bound work (plans, evaluations, generation, upload commits) runs on a bounded WorkerPool
// and finishes its reactor from there. Every search polls a StopCheck wired to the call's
// deadline, the request's time budget and context->IsCancelled().
//
// The service adds no planning logic: it converts (proto_convert), calls the core, converts back,
// and maps statuses in one place (ToGrpcStatus). One log line per RPC: method, session, status
// code, duration.
//
// Thread-safety: gRPC calls the handlers from many threads at once; all shared state lives in the
// SessionStore and the WorkerPool, which are thread-safe.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "config.h"
#include "proto_convert.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "session_store.h"
#include "worker_pool.h"

namespace rescueplan::server {

class PlannerService final : public pb::PlannerService::CallbackService {
 public:
  explicit PlannerService(const ServerConfig& config);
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

  SessionStore& store() { return store_; }
  const ConvertLimits& limits() const { return limits_; }
  int workers() const { return pool_.threads(); }
  // The worker pool itself: tests queue their own jobs on it to hold the workers, so a call's
  // job deterministically waits (e.g. until the call was cancelled).
  WorkerPool& pool() { return pool_; }

  // A stop check for one call: DEADLINE_EXCEEDED once the sooner of the call's deadline and
  // `budget_ms` from now passed, CANCELLED once the client went away. Public for tests.
  static StopCheck MakeStopCheck(grpc::CallbackServerContext* context, std::int64_t budget_ms);

 private:
  class UploadReactor;
  friend class UploadReactor;

  // The session for `id` (kInvalidArgument when empty, kNotFound when unknown).
  Result<SessionSnapshot> RequireSession(const std::string& id);
  // Builds the new map set from an upload and commits it (on a worker; holds the writer mutex).
  Result<SessionSnapshot> CommitUpload(const std::string& id, class UploadAssembler& upload);

  const ServerConfig config_;
  const ConvertLimits limits_;
  SessionStore store_;
  WorkerPool pool_;
};

// One line per RPC: "rpc Plan session=<id> status=OK 12.3 ms [message]".
void LogRpc(const char* method, const std::string& session, const grpc::Status& status,
            std::chrono::steady_clock::time_point start);

}  // namespace rescueplan::server
