// Helpers of the mission-loop service tests (Observe, ResetBelief, WatchSession, SimulateMission)
// on top of ServiceFixture: request builders and one-line calls with deadlines.
//
// Thread-safety: as ServiceFixture.
#pragma once

#include <string>
#include <vector>

#include "service_fixture.h"

namespace rescueplan::server::testing {

class MissionFixture : public ServiceFixture {
 protected:
  // A session holding the default A/B world, optionally with a mismatch factor.
  std::string WorldSession(const double* eps = nullptr) {
    pb::CreateSessionRequest req;
    req.set_rows(10);
    req.set_cols(10);
    if (eps != nullptr) req.set_mismatch_factor(*eps);
    const std::string id = CreateSessionFrom(req);
    grpc::Status st = Upload(id, DefaultHypotheses());
    EXPECT_TRUE(st.ok()) << st.error_message();
    return id;
  }

  static pb::ObserveRequest ObserveAt(const std::string& id, int row, int col,
                                      std::vector<std::pair<int, int>> free_cells = {},
                                      std::vector<std::pair<int, int>> blocked_cells = {}) {
    pb::ObserveRequest req;
    req.set_session_id(id);
    *req.mutable_robot() = MakeCell(row, col);
    for (auto [r, c] : free_cells) *req.add_free_cells() = MakeCell(r, c);
    for (auto [r, c] : blocked_cells) *req.add_blocked_cells() = MakeCell(r, c);
    return req;
  }

  static void AskPlan(pb::ObserveRequest* req, int goal_row, int goal_col,
                      pb::Strategy strategy = pb::STRATEGY_EXACT) {
    *req->mutable_plan()->mutable_goal() = MakeCell(goal_row, goal_col);
    req->mutable_plan()->set_strategy(strategy);
  }

  grpc::Status Observe(const pb::ObserveRequest& req, pb::ObserveResponse* resp) {
    return UnaryCall(*stub_, &Stub::Observe, req, resp);
  }

  grpc::Status Reset(const std::string& id, const double* eps, pb::ResetBeliefResponse* resp) {
    pb::ResetBeliefRequest req;
    req.set_session_id(id);
    if (eps != nullptr) req.set_mismatch_factor(*eps);
    return UnaryCall(*stub_, &Stub::ResetBelief, req, resp);
  }

  grpc::Status Simulate(const pb::SimulateMissionRequest& req, pb::SimulateMissionResponse* resp) {
    return UnaryCall(*stub_, &Stub::SimulateMission, req, resp);
  }

  pb::BeliefInfo BeliefOf(const std::string& id) {
    pb::GetSessionResponse resp;
    grpc::Status st = Get(id, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp.session().belief();
  }
};

}  // namespace rescueplan::server::testing
