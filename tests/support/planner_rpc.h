// PlannerService calls in one line, for the tests that talk to a server (in process or a real
// binary over TCP): every call gets a fresh client context whose deadline is `timeout` from now,
// so a broken server fails a test instead of hanging it.
//
// Thread-safety: each function may run on many threads over one stub.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <vector>

#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::testing {

inline void SetDeadline(grpc::ClientContext* ctx,
                        std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  ctx->set_deadline(std::chrono::system_clock::now() + timeout);
}

// The unary RPC `method` of `stub`, e.g. UnaryCall(stub, &PlannerService::Stub::Plan, req, &resp).
template <class Stub, class Request, class Response>
grpc::Status UnaryCall(Stub& stub,
                       grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                    Response*),
                       const Request& request, Response* response,
                       std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, timeout);
  return (stub.*method)(&ctx, request, response);
}

// UploadHypotheses with `messages` as one client stream. Writing stops when the server has
// finished early (an error); the call's status is returned either way.
inline grpc::Status UploadStream(v1::PlannerService::Stub& stub,
                                 const std::vector<v1::UploadHypothesesRequest>& messages,
                                 v1::UploadHypothesesResponse* response,
                                 std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, timeout);
  auto writer = stub.UploadHypotheses(&ctx, response);
  for (const auto& m : messages)
    if (!writer->Write(m)) break;
  writer->WritesDone();
  return writer->Finish();
}

}  // namespace rescueplan::testing
