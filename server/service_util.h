// Small helpers shared by the PlannerService reactor files (planner_service.cpp and
// planner_service_mission.cpp): finishing a unary call with its log line, the busy status, and
// Submit (a job on the worker pool, or RESOURCE_EXHAUSTED when the pool is full).
//
// Thread-safety: free functions; Submit is as safe as WorkerPool::TrySubmit.
#pragma once

#include <chrono>
#include <string>
#include <utility>

#include <grpcpp/grpcpp.h>

#include "planner_service.h"
#include "rescueplan/api/grpc_status.h"
#include "worker_pool.h"

namespace rescueplan::server {

using SteadyClock = std::chrono::steady_clock;

inline void FinishUnary(grpc::ServerUnaryReactor* reactor, const std::string& session,
                        const char* method, SteadyClock::time_point start,
                        const grpc::Status& st) {
  LogRpc(method, session, st, start);
  reactor->Finish(st);
}

inline Status Busy(const WorkerPool& pool) {
  return Status::ResourceExhausted("the server is busy: " + std::to_string(pool.threads()) +
                                   " workers are running and " +
                                   std::to_string(pool.max_queued()) +
                                   " jobs are queued (--max-queued-jobs); retry later");
}

inline double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

template <class Job>
void PlannerService::Submit(grpc::ServerUnaryReactor* reactor, const CallLog& log, Job job) {
  if (!pool_.TrySubmit(std::move(job)))
    FinishUnary(reactor, log.session, log.method, log.start, api::ToGrpcStatus(Busy(pool_)));
}

}  // namespace rescueplan::server
