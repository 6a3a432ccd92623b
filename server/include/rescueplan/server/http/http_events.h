// http_events: GET /v1/sessions/{id}/events, WatchSession as Server-Sent Events. The gateway's
// route table (http_api.cpp) opens the watch through the in-process channel; each SessionEvent
// becomes one SSE event whose `event:` names its kind (belief_changed, plan, ended) and whose
// single `data:` line is the event in protobuf JSON. A watch that ends with an error sends a last
// `event: error` with the API's JSON error body. Errors found before the first event (unknown
// session, missing token) are a normal JSON error reply with its HTTP status.
//
// Thread-safety: one stream is read by one HTTP thread (Next); a reader thread of its own moves
// the gRPC events into a bounded queue. The destructor cancels the call and joins that thread.
#pragma once

#include <string>

#include "rescueplan/server/http/http_call.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

// The opener of the events route. Query parameter send_current=true starts the stream with the
// session's current belief.
StreamOpener WatchEvents(pb::PlannerService::Stub* stub, CallGate* gate);

// One SessionEvent as SSE text: "event: <kind>\ndata: <protobuf JSON>\n\n".
std::string SessionEventText(const pb::SessionEvent& event);

}  // namespace rescueplan::server
