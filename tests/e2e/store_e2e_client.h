// A small client for the store end-to-end tests: create / upload / get / list / plan / delete
// over a channel, random map sets that always have a path, and the health check by raw bytes
// (HealthCheckRequest{service=""} is the empty message; the response's field 1 is the status).
//
// Thread-safety: the free functions may run on many threads over one stub.
#pragma once

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/v1/planner.grpc.pb.h"
#include "planner_rpc.h"

namespace rescueplan::e2e {

namespace pb = ::rescueplan::v1;

struct TextHypothesis {
  std::string name;
  double weight = 0;
  std::vector<std::string> rows;
};

inline void SetDeadline(grpc::ClientContext* ctx, int seconds = 30) {
  rescueplan::testing::SetDeadline(ctx, std::chrono::seconds(seconds));
}

using rescueplan::testing::UnaryCall;
// The deadline of each call below.
inline constexpr std::chrono::seconds kCallTimeout{30};

// `n` hypotheses of rows x cols with ~25 % blocked cells, row 0 and column 0 always free, so
// (0, cols-1) -> (rows-1, 0) has a path in each.
inline std::vector<TextHypothesis> RandomMaps(int rows, int cols, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<TextHypothesis> out;
  for (int k = 0; k < n; ++k) {
    TextHypothesis h{"m" + std::to_string(k), 1.0 / n, {}};
    for (int r = 0; r < rows; ++r) {
      std::string row(std::size_t(cols), '.');
      for (int c = 1; c < cols && r > 0; ++c)
        if (rng() % 4 == 0) row[std::size_t(c)] = '#';
      h.rows.push_back(row);
    }
    out.push_back(h);
  }
  return out;
}

inline grpc::Status CreateSession(pb::PlannerService::Stub* stub, int rows, int cols,
                                  const std::string& label, std::string* id) {
  pb::CreateSessionRequest req;
  req.set_rows(rows);
  req.set_cols(cols);
  req.set_label(label);
  pb::CreateSessionResponse resp;
  grpc::Status st =
      UnaryCall(*stub, &pb::PlannerService::Stub::CreateSession, req, &resp, kCallTimeout);
  if (st.ok()) *id = resp.session().session_id();
  return st;
}

// One message per hypothesis; `append` adds to the stored hypotheses instead of replacing them
// (with normalise_weights, so the combined weights need not sum to 1).
inline grpc::Status Upload(pb::PlannerService::Stub* stub, const std::string& id,
                           const std::vector<TextHypothesis>& maps, bool append,
                           std::uint64_t* generation = nullptr) {
  std::vector<pb::UploadHypothesesRequest> messages;
  for (std::size_t i = 0; i < maps.size(); ++i) {
    pb::UploadHypothesesRequest m;
    if (i == 0) {
      m.set_session_id(id);
      m.set_mode(append ? pb::UPLOAD_MODE_APPEND : pb::UPLOAD_MODE_REPLACE);
      m.set_normalise_weights(append);
    }
    m.mutable_hypothesis()->set_name(maps[i].name);
    m.mutable_hypothesis()->set_weight(maps[i].weight);
    for (const std::string& r : maps[i].rows) m.mutable_hypothesis()->add_rows(r);
    messages.push_back(std::move(m));
  }
  pb::UploadHypothesesResponse resp;
  grpc::Status st = rescueplan::testing::UploadStream(*stub, messages, &resp, kCallTimeout);
  if (st.ok() && generation) *generation = resp.session().generation();
  return st;
}

inline grpc::Status GetSession(pb::PlannerService::Stub* stub, const std::string& id,
                               pb::SessionInfo* out) {
  pb::GetSessionRequest req;
  req.set_session_id(id);
  req.set_include_rows(true);
  pb::GetSessionResponse resp;
  grpc::Status st =
      UnaryCall(*stub, &pb::PlannerService::Stub::GetSession, req, &resp, kCallTimeout);
  if (st.ok()) *out = resp.session();
  return st;
}

// Every session, page by page (at most 100 pages).
inline grpc::Status ListAll(pb::PlannerService::Stub* stub, std::vector<pb::SessionInfo>* out) {
  std::string token;
  for (int page = 0; page < 100; ++page) {
    pb::ListSessionsRequest req;
    req.set_page_size(50);
    req.set_page_token(token);
    pb::ListSessionsResponse resp;
    grpc::Status st =
        UnaryCall(*stub, &pb::PlannerService::Stub::ListSessions, req, &resp, kCallTimeout);
    if (!st.ok()) return st;
    for (const auto& s : resp.sessions()) out->push_back(s);
    token = resp.next_page_token();
    if (token.empty()) break;
  }
  return grpc::Status::OK;
}

inline grpc::Status PlanCorners(pb::PlannerService::Stub* stub, const std::string& id, int rows,
                                int cols, pb::PlanResponse* out) {
  pb::PlanRequest req;
  req.set_session_id(id);
  req.mutable_start()->set_row(0);
  req.mutable_start()->set_col(cols - 1);
  req.mutable_goal()->set_row(rows - 1);
  req.mutable_goal()->set_col(0);
  return UnaryCall(*stub, &pb::PlannerService::Stub::Plan, req, out, kCallTimeout);
}

// The hypotheses' text rows of a GetSession answer, in order.
inline std::vector<std::vector<std::string>> RowsOf(const pb::SessionInfo& s) {
  std::vector<std::vector<std::string>> out;
  for (const auto& h : s.hypotheses()) out.emplace_back(h.rows().begin(), h.rows().end());
  return out;
}
inline std::vector<std::vector<std::string>> RowsOf(const std::vector<TextHypothesis>& maps) {
  std::vector<std::vector<std::string>> out;
  for (const auto& h : maps) out.push_back(h.rows);
  return out;
}

// grpc.health.v1.Health/Check for service "": 1 SERVING, 2 NOT_SERVING, -1 when the call failed.
inline int HealthStatus(const std::shared_ptr<grpc::Channel>& channel) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  SetDeadline(&ctx, 5);
  grpc::Slice empty("");
  grpc::ByteBuffer request(&empty, 1);  // The empty message (a default ByteBuffer is invalid).
  auto call = stub.PrepareUnaryCall(&ctx, "/grpc.health.v1.Health/Check", request, &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  if (!status.ok()) return -1;
  std::vector<grpc::Slice> slices;
  response.Dump(&slices);
  std::string bytes;
  for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // Field 1, varint: 0x08 then the value (a missing field is 0, UNKNOWN).
  if (bytes.size() >= 2 && bytes[0] == 0x08) return int(std::uint8_t(bytes[1]));
  return 0;
}

}  // namespace rescueplan::e2e
