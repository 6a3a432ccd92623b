// PlannerService: the rescueplan.v1.PlannerService implementation, a `final` callback service in
// the style of gRPC's route_guide. Unary handlers use context->DefaultReactor() and Finish once;
// UploadHypotheses is a ServerReadReactor, WatchSession a ServerWriteReactor fed by the
// SessionEventHub. The mission RPCs (Observe, ResetBelief, WatchSession, SimulateMission, Plan
// under a belief) are in planner_service_mission.cpp; Plan and Observe under a belief share the
// ReplanCache.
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
#include "memory_budget.h"
#include "replan_cache.h"
#include "rescueplan/api/handlers.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "session_events.h"
#include "session_store.h"
#include "worker_pool.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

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
  grpc::ServerUnaryReactor* Observe(grpc::CallbackServerContext* context,
                                    const pb::ObserveRequest* request,
                                    pb::ObserveResponse* response) override;
  grpc::ServerUnaryReactor* ResetBelief(grpc::CallbackServerContext* context,
                                        const pb::ResetBeliefRequest* request,
                                        pb::ResetBeliefResponse* response) override;
  grpc::ServerWriteReactor<pb::SessionEvent>* WatchSession(
      grpc::CallbackServerContext* context, const pb::WatchSessionRequest* request) override;
  grpc::ServerUnaryReactor* SimulateMission(grpc::CallbackServerContext* context,
                                            const pb::SimulateMissionRequest* request,
                                            pb::SimulateMissionResponse* response) override;

  // Ends every WatchSession stream with UNAVAILABLE and refuses new ones. Call before
  // grpc::Server::Shutdown, so open streams do not hold the shutdown for its whole grace.
  void EndWatches();
  // Runs the queued jobs and joins the workers. Call after grpc::Server::Shutdown returned.
  void StopWorkers();

  SessionStore& store() { return *store_; }
  const api::Limits& limits() const { return config_.limits; }
  int workers() const { return pool_.threads(); }
  // The worker pool itself: tests queue their own jobs on it to hold the workers, so a call's
  // job deterministically waits (e.g. until the call was cancelled).
  WorkerPool& pool() { return pool_; }
  SessionEventHub& events() { return hub_; }
  ReplanCache& replan_cache() { return cache_; }
  MemoryBudget& memory_budget() { return budget_; }

  // A stop check for one call: DEADLINE_EXCEEDED once the sooner of the call's deadline and
  // `budget_ms` from now passed, CANCELLED once the client went away. Public for tests.
  static StopCheck MakeStopCheck(grpc::CallbackServerContext* context, std::int64_t budget_ms);

 private:
  class UploadReactor;
  friend class UploadReactor;
  class WatchReactor;
  friend class WatchReactor;
  // What one call logs when it finishes.
  struct CallLog {
    const char* method;
    std::string session;
    std::chrono::steady_clock::time_point start;
  };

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
  // Plan on a session with a belief (Plan's path when the session has one and !use_prior).
  grpc::ServerUnaryReactor* PlanOnBelief(grpc::CallbackServerContext* context,
                                         const pb::PlanRequest* request,
                                         pb::PlanResponse* response, const SessionSnapshot& session);
  // Observe's worker part: commit the belief, then plan when asked.
  Status ObserveOnWorker(const std::string& id, const api::ObserveCall& call,
                         const StopCheck& stop, std::chrono::steady_clock::time_point start,
                         pb::ObserveResponse* response);
  // Publishes a BeliefChanged event of the committed snapshot.
  void PublishBelief(const SessionSnapshot& committed, pb::BeliefChangeReason reason,
                     const Cell* robot, int changed_cells);
  // A new map set was committed: the belief restarts from the prior (event), cached fields go.
  void OnMapSetCommitted(const SessionSnapshot& committed);
  // The session is gone (deleted or expired): watchers end, cached fields go.
  void OnSessionGone(const std::string& id, pb::WatchEndReason reason);

  const ServerConfig config_;
  // Declared before the store: the store's expiry listener uses them.
  MemoryBudget budget_;
  SessionEventHub hub_;
  ReplanCache cache_;
  std::unique_ptr<SessionStore> store_;
  WorkerPool pool_;
};

// One line per RPC: "rpc Plan session=<id> status=OK 12.3 ms [message]".
void LogRpc(const char* method, const std::string& session, const grpc::Status& status,
            std::chrono::steady_clock::time_point start);

}  // namespace rescueplan::server
