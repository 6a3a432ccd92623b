// Test fixture for the in-process service tests: starts PlannerServer on 127.0.0.1:0, talks to it
// through a stub on its in-process channel, and shuts it down (Shutdown, then Wait) in TearDown.
// Also the tests' small hand-built map set, whose figures are derived by hand below.
//
// Thread-safety: the stub may be used from many test threads; the fixture itself from one.
// Never start a call on the in-process channel after Shutdown: gRPC 1.51's in-process transport
// then crashes inside grpc_call_stack_init (a null filter), a gRPC limitation, not the
// service's; over TCP such a call fails cleanly with UNAVAILABLE.
#pragma once

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/v1/planner.grpc.pb.h"
#include "rescueplan/server/server.h"
#include "planner_rpc.h"

namespace rescueplan::server::testing {

namespace pb = ::rescueplan::v1;
// The generated client, for the methods UnaryCall takes (&Stub::Plan).
using Stub = pb::PlannerService::Stub;

// The 10 x 10 test world: column 5, rows 0..7, is a wall in every hypothesis (8 fixed cells);
// the way from the left half to the right half is through (8,5) or (9,5). Each flag blocks one of
// those two cells.
//
// Hand-derived figures, start (0,0), goal (0,9), 8-connected, no corner cutting:
// - only (9,5) open (the "A" world, block_8_5): down-right to (9,4) is 4 diagonals + 5 straight,
//   then (9,5), (9,6) (2), then up-right to (0,9) is 3 diagonals + 6 straight (no diagonal may
//   touch the wall's corner): L = 13 + 7 sqrt 2 = 22.8995 m.
// - (8,5) open (the "B" world, nothing extra blocked): 4 diag + 4 straight to (8,4), 2 through
//   the gap, 3 diag + 5 straight up: L = 11 + 7 sqrt 2 = 20.8995 m.
inline std::vector<std::string> WallRows(bool block_8_5, bool block_9_5) {
  std::vector<std::string> rows(10, std::string(10, '.'));
  for (int r = 0; r < 8; ++r) rows[r][5] = '#';
  if (block_8_5) rows[8][5] = '#';
  if (block_9_5) rows[9][5] = '#';
  return rows;
}
inline constexpr double kSqrt2Test = 1.41421356237309504880;
inline constexpr double kLengthA = 13 + 7 * kSqrt2Test;  // Only (9,5) open.
inline constexpr double kLengthB = 11 + 7 * kSqrt2Test;  // (8,5) open.

struct TestHypothesis {
  std::string name;
  double weight;
  std::vector<std::string> rows;
};

// The default pair: "A" (w 0.6, (8,5) blocked) and "B" (w 0.4).
inline std::vector<TestHypothesis> DefaultHypotheses() {
  return {{"A", 0.6, WallRows(true, false)}, {"B", 0.4, WallRows(false, false)}};
}

inline pb::Cell MakeCell(int row, int col) {
  pb::Cell c;
  c.set_row(row);
  c.set_col(col);
  return c;
}

inline pb::CellRectangle MakeRectangle(int row, int col, int height, int width) {
  pb::CellRectangle r;
  r.set_row(row);
  r.set_col(col);
  r.set_height(height);
  r.set_width(width);
  return r;
}

// A client context with a generous deadline, so a broken server fails a test instead of hanging;
// unary calls with one (planner_rpc.h).
using ::rescueplan::testing::SetDeadline;
using ::rescueplan::testing::UnaryCall;

class ServiceFixture : public ::testing::Test {
 protected:
  static ServerConfig TestConfig() {
    ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.workers = 2;
    c.log_level = "warn";
    return c;
  }

  void SetUp() override { StartServer(TestConfig()); }
  void TearDown() override { StopServer(); }

  void StartServer(const ServerConfig& config) {
    spdlog::set_level(spdlog::level::warn);
    auto started = PlannerServer::Start(config);
    ASSERT_TRUE(started.ok()) << started.status().ToString();
    server_ = std::move(started).value();
    channel_ = server_->InProcessChannel();
    stub_ = pb::PlannerService::NewStub(channel_);
  }

  void StopServer() {
    stub_.reset();
    channel_.reset();
    if (server_) server_->Shutdown(std::chrono::milliseconds(0));  // Shutdown, then Wait.
    server_.reset();
  }

  std::string CreateSession(int rows = 10, int cols = 10, std::uint32_t ttl_seconds = 0) {
    pb::CreateSessionRequest req;
    req.set_rows(rows);
    req.set_cols(cols);
    req.set_ttl_seconds(ttl_seconds);
    req.set_label("test");
    return CreateSessionFrom(req);
  }

  // The id of the session `req` creates ("" and a test failure when it fails).
  std::string CreateSessionFrom(const pb::CreateSessionRequest& req) {
    pb::CreateSessionResponse resp;
    grpc::Status st = UnaryCall(*stub_, &Stub::CreateSession, req, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp.session().session_id();
  }

  // One message per hypothesis (all its rows), the header in the first.
  static std::vector<pb::UploadHypothesesRequest> Messages(
      const std::string& id, const std::vector<TestHypothesis>& hyps,
      pb::UploadMode mode = pb::UPLOAD_MODE_REPLACE, bool normalise = false) {
    std::vector<pb::UploadHypothesesRequest> out;
    for (const TestHypothesis& h : hyps) {
      pb::UploadHypothesesRequest m;
      if (out.empty()) {
        m.set_session_id(id);
        m.set_mode(mode);
        m.set_normalise_weights(normalise);
      }
      m.mutable_hypothesis()->set_name(h.name);
      m.mutable_hypothesis()->set_weight(h.weight);
      for (const std::string& r : h.rows) m.mutable_hypothesis()->add_rows(r);
      out.push_back(std::move(m));
    }
    return out;
  }

  grpc::Status UploadMessages(const std::vector<pb::UploadHypothesesRequest>& messages,
                              pb::UploadHypothesesResponse* response = nullptr) {
    pb::UploadHypothesesResponse local;
    return ::rescueplan::testing::UploadStream(*stub_, messages, response ? response : &local);
  }

  grpc::Status Upload(const std::string& id, const std::vector<TestHypothesis>& hyps,
                      pb::UploadMode mode = pb::UPLOAD_MODE_REPLACE, bool normalise = false,
                      pb::UploadHypothesesResponse* response = nullptr) {
    return UploadMessages(Messages(id, hyps, mode, normalise), response);
  }

  static pb::PlanRequest PlanRequestFor(const std::string& id, int sr, int sc, int gr, int gc) {
    pb::PlanRequest req;
    req.set_session_id(id);
    *req.mutable_start() = MakeCell(sr, sc);
    *req.mutable_goal() = MakeCell(gr, gc);
    return req;
  }

  grpc::Status Plan(const pb::PlanRequest& req, pb::PlanResponse* resp,
                    std::chrono::milliseconds deadline = std::chrono::seconds(60)) {
    return UnaryCall(*stub_, &Stub::Plan, req, resp, deadline);
  }

  grpc::Status Get(const std::string& id, pb::GetSessionResponse* resp, bool rows = false) {
    pb::GetSessionRequest req;
    req.set_session_id(id);
    req.set_include_rows(rows);
    return UnaryCall(*stub_, &Stub::GetSession, req, resp);
  }

  grpc::Status Delete(const std::string& id) {
    pb::DeleteSessionRequest req;
    req.set_session_id(id);
    pb::DeleteSessionResponse resp;
    return UnaryCall(*stub_, &Stub::DeleteSession, req, &resp);
  }

  // The session's stored content, without the fields that move with time (expiry).
  std::string StoredState(const std::string& id) {
    pb::GetSessionResponse resp;
    grpc::Status st = Get(id, &resp, true);
    EXPECT_TRUE(st.ok()) << st.error_message();
    resp.mutable_session()->clear_expires_unix_ms();
    return resp.SerializeAsString();
  }

  std::unique_ptr<PlannerServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::PlannerService::Stub> stub_;
};

}  // namespace rescueplan::server::testing
