// Where the mission subcommands (`simulate`, `observe`) run: on the server over gRPC
// (SimulateMission and Observe RPCs), or in-process (`--local`) through the server's own RPC
// bodies (rescueplan_api's mission handlers, default api::Limits), so a local answer is what a
// default server would send apart from timings and the session id.
//
// A local backend holds one in-memory session ("local") for the life of the command: its belief
// starts at the prior, so a local Observe scores one observation against the prior.
// Thread-safety: one backend per command run; not shared between threads.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/client/common.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::client {

class MissionBackend {
 public:
  virtual ~MissionBackend() = default;
  virtual std::string session_id() const = 0;
  // request.session_id is filled in by the backend.
  virtual Outcome Simulate(rescueplan::v1::SimulateMissionRequest request,
                           rescueplan::v1::SimulateMissionResponse* out) = 0;
  virtual Outcome Observe(rescueplan::v1::ObserveRequest request,
                          rescueplan::v1::ObserveResponse* out) = 0;
};

// In-process on `maps` (a fresh session with the default mismatch factor).
std::unique_ptr<MissionBackend> MakeLocalMissionBackend(std::shared_ptr<const MapSet> maps);
// On the server's session `session_id`; every call gets `timeout_seconds` (<= 0: none).
std::unique_ptr<MissionBackend> MakeRemoteMissionBackend(std::shared_ptr<grpc::Channel> channel,
                                                         std::string session_id,
                                                         double timeout_seconds);

}  // namespace rescueplan::client
