// Small helpers shared by the PlannerService reactor files (planner_service.cpp,
// planner_service_mission.cpp, upload_reactor.cpp): finishing a unary call with its log line,
// the time since a call started, and Submit (a job on the worker pool, or RESOURCE_EXHAUSTED
// when the pool is full; an exception escaping the job finishes the call with INTERNAL).
//
// Thread-safety: free functions; Submit is as safe as WorkerPool::TrySubmit.
#pragma once

#include <chrono>
#include <exception>
#include <string>
#include <utility>

#include <grpcpp/grpcpp.h>

#include "rescueplan/server/rpc/planner_service.h"
#include "rescueplan/api/grpc_status.h"
#include "rescueplan/server/rpc/worker_pool.h"

namespace rescueplan::server {

using SteadyClock = std::chrono::steady_clock;

inline void FinishUnary(grpc::ServerUnaryReactor* reactor, const PlannerService::CallLog& log,
                        const grpc::Status& st) {
  LogRpc(log.method, log.tenant, log.session, st, log.start);
  reactor->Finish(st);
}

inline double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

template <class Request, class Response>
grpc::ServerUnaryReactor* PlannerService::OffCallbackThread(const char* method,
                                                            ServeMethod<Request, Response> serve,
                                                            grpc::CallbackServerContext* context,
                                                            const Request* request,
                                                            Response* response) {
  auto* reactor = context->DefaultReactor();
  if (!store_->ReadsMayBlock()) return (this->*serve)(reactor, context, request, response);
  std::string session;
  if constexpr (requires { request->session_id(); }) session = request->session_id();
  Submit(reactor, CallLog{method, std::move(session), SteadyClock::now()},
         [this, serve, reactor, context, request, response] {
           (this->*serve)(reactor, context, request, response);
         });
  return reactor;
}

template <class Job>
void PlannerService::Submit(grpc::ServerUnaryReactor* reactor, const CallLog& log, Job job) {
  // Jobs finish their reactor as their last step, so an exception always comes before it.
  auto guarded = [reactor, log, job = std::move(job)]() mutable {
    try {
      job();
    } catch (const std::exception& e) {
      FinishUnary(
          reactor, log,
          api::ToGrpcStatus(Status::Internal(std::string("the server failed: ") + e.what())));
    } catch (...) {
      FinishUnary(reactor, log, api::ToGrpcStatus(Status::Internal("the server failed")));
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
  if (!pool_.TrySubmit(std::move(guarded))) FinishUnary(reactor, log, api::ToGrpcStatus(Busy()));
}

}  // namespace rescueplan::server
