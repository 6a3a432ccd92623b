// The one mapping from core Status codes to gRPC status codes, and gRPC code names. Nothing else
// in the server or the client builds a non-OK grpc::Status from a core status.
//
// Thread-safety: free functions on values; safe from any thread.
#pragma once

#include <grpcpp/support/status.h>

#include "rescueplan/core/status.h"

namespace rescueplan::api {

// THE status mapping (STYLE: nav2 createPlan classifies failures in one place):
//   kInvalidArgument -> INVALID_ARGUMENT (malformed input, start == goal)
//   kFailedPrecondition -> FAILED_PRECONDITION (start/goal blocked, goal unreachable in some
//                          hypothesis, session without hypotheses)
//   kNotFound -> NOT_FOUND (unknown session; no path, with a message saying so)
//   kResourceExhausted -> RESOURCE_EXHAUSTED (limits)
//   kDeadlineExceeded -> DEADLINE_EXCEEDED, kCancelled -> CANCELLED, kInternal -> INTERNAL,
//   kUnauthenticated -> UNAUTHENTICATED (missing or wrong token),
//   kUnavailable -> UNAVAILABLE (the session store is unreachable; retry later).
grpc::Status ToGrpcStatus(const Status& status);
// Upper-case name of a gRPC code ("INVALID_ARGUMENT"), for logs and the client's error line.
const char* GrpcCodeName(grpc::StatusCode code);

}  // namespace rescueplan::api
