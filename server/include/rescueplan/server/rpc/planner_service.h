// PlannerService: the rescueplan.v1.PlannerService implementation, a `final` callback service in
// the style of gRPC's route_guide. Unary handlers use context->DefaultReactor() and Finish once;
// UploadHypotheses is a ServerReadReactor on raw bytes (upload_reactor.cpp), WatchSession a
// ServerWriteReactor fed by the SessionEventHub. The mission RPCs (Observe, ResetBelief,
// WatchSession, SimulateMission, Plan under a belief) are in planner_service_mission.cpp; Plan and
// Observe under a belief share the ReplanCache.
//
// The reactors are thin: find the session, call the RPC body in rescueplan_api (api/handlers.h:
// Prepare... on the callback thread, Run... on the WorkerPool), log one line, Finish. Fast calls
// (sessions) finish on the callback thread; CPU-bound or blocking work (plans, evaluations,
// generation, upload commits, GetSession with rows) runs on a bounded WorkerPool and finishes its
// reactor from there. Every search polls a StopCheck wired to the call's deadline, the request's
// time budget and context->IsCancelled(). Statuses are mapped in one place (api::ToGrpcStatus).
//
// Every RPC first authenticates the call (auth.h: its `authorization` metadata names the caller's
// tenant; UNAUTHENTICATED otherwise) and then sees only that tenant's sessions.
//
// Thread-safety: gRPC calls the handlers from many threads at once; all shared state lives in the
// SessionStore and the WorkerPool, which are thread-safe. Callback threads never block: they
// take only the store's short locks; SessionStore::Update (which waits for a session's other
// writer) runs on workers only.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/server/security/auth.h"
#include "rescueplan/server/config.h"
#include "rescueplan/server/memory_budget.h"
#include "rescueplan/server/rpc/replan_cache.h"
#include "rescueplan/api/handlers.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "rescueplan/server/rpc/session_events.h"
#include "rescueplan/server/store/session_store.h"
#include "rescueplan/server/rpc/worker_pool.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;
using SteadyClock = std::chrono::steady_clock;

class PlannerService final : public pb::PlannerService::WithRawCallbackMethod_UploadHypotheses<
                                 pb::PlannerService::CallbackService> {
 public:
  // Makes the session store around the service's memory budget, which the service owns (the
  // wiring decides which store: PlannerServer::Start asks MakeSessionStore for --store's).
  using StoreMaker = std::function<std::unique_ptr<SessionStore>(MemoryBudget*)>;
  // `auth`: the token table (Authenticator(): none, every caller is the anonymous tenant).
  // `make_store`: called once, here; when it returns null the service has no store
  // (PlannerServer::Start then fails before serving).
  PlannerService(const ServerConfig& config, Authenticator auth, const StoreMaker& make_store);
  ~PlannerService() override;

  grpc::ServerUnaryReactor* CreateSession(grpc::CallbackServerContext* context,
                                          const pb::CreateSessionRequest* request,
                                          pb::CreateSessionResponse* response) override;
  // Raw bytes (WithRawCallbackMethod): the reactor parses each message itself, so a message that
  // does not parse fails the stream instead of reading as its clean end (upload_reactor.cpp).
  grpc::ServerReadReactor<grpc::ByteBuffer>* UploadHypotheses(grpc::CallbackServerContext* context,
                                                              grpc::ByteBuffer* response) override;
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

  // What one call logs when it finishes.
  struct CallLog {
    const char* method;
    std::string session;  // As the request gave it (quoted and bounded when logged).
    SteadyClock::time_point start;
    std::string tenant = {};  // Set once the call is authenticated.
  };

  // A stop check for one call: DEADLINE_EXCEEDED once the sooner of the call's deadline and
  // `budget_ms` from now passed, CANCELLED once the client went away. `budget_hint` says how to
  // get a larger budget (default: the request's time_limit_ms). Public for tests.
  static StopCheck MakeStopCheck(
      grpc::CallbackServerContext* context, std::int64_t budget_ms,
      const char* budget_hint = "raise time_limit_ms, up to the server's --max-plan-ms");

  // The one count of the bytes requests make the server hold (--max-memory-bytes).
  MemoryBudget& budget() { return budget_; }

 private:
  class UploadReactor;
  friend class UploadReactor;
  class WatchReactor;
  friend class WatchReactor;

  // The caller's tenant (kUnauthenticated when the token is missing or wrong).
  Result<std::string> Authenticate(grpc::CallbackServerContext* context) const;
  // The session `id` of `tenant` (kInvalidArgument when malformed, kNotFound when unknown or
  // another tenant's).
  Result<SessionSnapshot> RequireSession(const std::string& tenant, const std::string& id);
  // Both for the call of `log`: authenticates, records the tenant in `log`, then returns the
  // session `log->session` of that tenant (Authenticate's and RequireSession's errors).
  Result<SessionSnapshot> CallerSession(grpc::CallbackServerContext* context, CallLog* log);
  // kFailedPrecondition when the session read has no map set yet (api::RequireMaps), else the
  // read's own error.
  static Status RequireMapSet(const Result<SessionSnapshot>& snap);
  // Plan and EvaluatePath on `snap`, the session CallerSession(context, &log) read (its error
  // ends the call): Prepare on this thread, the workspaces (Estimate) charged to the budget, Run
  // on a worker. The caller reads the session once, so Plan costs one store read, not two.
  // Left a template on purpose: the two RPCs differ only in their request and response types and
  // in the three api functions each caller names in its one call (api::PreparePlan,
  // api::EstimatePlanBytes, api::RunPlan). A struct of the prepared call would move Prepare back
  // into both callers, with the session and map set checks it needs first.
  template <class Request, class Response, class Prepare, class Estimate, class Run>
  void RunOnMaps(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                 const CallLog& log, const Result<SessionSnapshot>& snap, const Request* request,
                 Response* response, Prepare prepare, Estimate estimate, Run run);
  // Every unary RPC override: runs `serve` (the RPC's Serve<Rpc>, given the call's reactor) on
  // the gRPC callback thread when the store answers from memory, and on a worker when its reads
  // may block (SessionStore::ReadsMayBlock: a durable store does I/O and may decode a whole map
  // set), so the callback threads, which health answers on, never wait for a store. `method` and
  // the request's `session` id name the call if the pool is full. Returns the call's reactor.
  grpc::ServerUnaryReactor* OffCallbackThread(grpc::CallbackServerContext* context,
                                              const char* method, const std::string& session,
                                              std::function<void(grpc::ServerUnaryReactor*)> serve);
  // The bodies of the unary RPCs: find the session, Prepare, Run (on the pool), log, Finish.
  void ServeCreateSession(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                          const pb::CreateSessionRequest* request,
                          pb::CreateSessionResponse* response);
  void ServeGenerateHypotheses(grpc::ServerUnaryReactor* reactor,
                               grpc::CallbackServerContext* context,
                               const pb::GenerateHypothesesRequest* request,
                               pb::GenerateHypothesesResponse* response);
  void ServePlan(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                 const pb::PlanRequest* request, pb::PlanResponse* response);
  void ServeEvaluatePath(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                         const pb::EvaluatePathRequest* request,
                         pb::EvaluatePathResponse* response);
  void ServeGetSession(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                       const pb::GetSessionRequest* request, pb::GetSessionResponse* response);
  void ServeListSessions(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                         const pb::ListSessionsRequest* request,
                         pb::ListSessionsResponse* response);
  void ServeDeleteSession(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                          const pb::DeleteSessionRequest* request,
                          pb::DeleteSessionResponse* response);
  void ServeObserve(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                    const pb::ObserveRequest* request, pb::ObserveResponse* response);
  void ServeResetBelief(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                        const pb::ResetBeliefRequest* request, pb::ResetBeliefResponse* response);
  void ServeSimulateMission(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                            const pb::SimulateMissionRequest* request,
                            pb::SimulateMissionResponse* response);
  // Submits `job` to the pool, or finishes the call with RESOURCE_EXHAUSTED when it is full. An
  // exception escaping `job` finishes the call with INTERNAL (the process goes on). On a worker
  // already (OffCallbackThread ran the whole RPC there), runs `job` at once.
  void Submit(grpc::ServerUnaryReactor* reactor, const CallLog& log, std::function<void()> job);
  // RESOURCE_EXHAUSTED: the pool's queue is full.
  Status Busy() const;
  // Charges `bytes` for `what` to the budget, shared so that a copyable job can hold it.
  Result<std::shared_ptr<Reservation>> Charge(std::int64_t bytes, const std::string& what);
  // RESOURCE_EXHAUSTED when text rows of `hypotheses` grids would not fit in one message.
  Status CheckRowsFit(const api::SessionGeometry& geometry, int hypotheses) const;
  // Plan on a session with a belief (Plan's path when the session has one and !use_prior).
  void PlanOnBelief(grpc::ServerUnaryReactor* reactor, grpc::CallbackServerContext* context,
                    const pb::PlanRequest* request, pb::PlanResponse* response,
                    const SessionSnapshot& session);
  // Observe's worker part: commit the belief, then plan when asked.
  Status ObserveOnWorker(const std::string& tenant, const std::string& id,
                         const api::ObserveCall& call, const StopCheck& stop,
                         SteadyClock::time_point start, pb::ObserveResponse* response);
  // Publishes a BeliefChanged event of the committed snapshot.
  void PublishBelief(const SessionSnapshot& committed, pb::BeliefChangeReason reason,
                     const Cell* robot, int changed_cells);
  // A new map set was committed: the belief restarts from the prior (event), cached fields go.
  void OnMapSetCommitted(const SessionSnapshot& committed);
  // The session is gone (deleted or expired): watchers end, cached fields go; the other
  // replicas are told (SessionStore::Broadcast).
  void OnSessionGone(const std::string& id, pb::WatchEndReason reason);
  // Hands `event` to this process's watchers of `id` and to the other replicas'.
  void Announce(const std::string& id, pb::SessionEvent event);
  // An event another replica announced (SessionStore::SetBroadcastListener): delivered to this
  // process's watchers as if it had happened here.
  void OnReplicaEvent(const std::string& id, const std::string& bytes);

  const ServerConfig config_;
  const Authenticator auth_;
  // Before store_ and pool_: outlives every map set and job; the store's expiry listener uses
  // hub_ and cache_.
  MemoryBudget budget_;
  SessionEventHub hub_;
  ReplanCache cache_;
  std::unique_ptr<SessionStore> store_;
  WorkerPool pool_;
};

// One line per RPC: "rpc Plan tenant=<t> session='<id>' status=OK 12.3 ms [message]". The id is
// the request's, quoted and bounded (api::Quoted); the tenant is "-" when anonymous or unknown.
void LogRpc(const char* method, const std::string& tenant, const std::string& session,
            const grpc::Status& status, SteadyClock::time_point start);

// How every unary RPC ends: its LogRpc line for the call of `log`, then Finish with `status`
// mapped by api::ToGrpcStatus.
void FinishUnary(grpc::ServerUnaryReactor* reactor, const PlannerService::CallLog& log,
                 const Status& status);

// Seconds since `t` (the log line's time and the responses' server_seconds).
double SecondsSince(SteadyClock::time_point t);

}  // namespace rescueplan::server
