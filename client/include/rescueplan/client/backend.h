// Where a subcommand's plans run: on the server over gRPC (RemoteBackend) or in-process on the
// core (LocalBackend, `--local`). Both take and return the same rescueplan.v1 messages, and the
// local one runs the server's own RPC bodies (rescueplan_api's handlers, default api::Limits), so
// a report printed from either is the same apart from timings and the session id.
//
// Thread-safety: one backend per command run; not shared between threads.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/client/common.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::client {

class PlannerBackend {
 public:
  virtual ~PlannerBackend() = default;
  // The session the backend plans on ("local" in-process).
  virtual std::string session_id() const = 0;
  // request.session_id is filled in by the backend.
  virtual Outcome Plan(rescueplan::v1::PlanRequest request, rescueplan::v1::PlanResponse* out) = 0;
  virtual Outcome Evaluate(rescueplan::v1::EvaluatePathRequest request,
                           rescueplan::v1::EvaluatePathResponse* out) = 0;
  // The hypotheses planned on (the server's copy for a remote backend), for drawing.
  virtual Outcome Maps(std::shared_ptr<const MapSet>* out) = 0;
  // The session's belief (inactive for a local backend, which has no Observe history).
  virtual Outcome Belief(rescueplan::v1::BeliefInfo* out) = 0;
};

// In-process on `maps`.
std::unique_ptr<PlannerBackend> MakeLocalBackend(std::shared_ptr<const MapSet> maps);
// On the server's session `session_id`; every call gets `timeout_seconds` (<= 0: none).
std::unique_ptr<PlannerBackend> MakeRemoteBackend(std::shared_ptr<grpc::Channel> channel,
                                                  std::string session_id, double timeout_seconds);

// Builds a MapSet from a MapSetInput (errors as core statuses).
Outcome BuildMapSet(MapSetInput input, std::shared_ptr<const MapSet>* out);

}  // namespace rescueplan::client
