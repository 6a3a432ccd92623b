// A table of bad requests over every RPC: each must fail with the right code and a
// message naming the field at fault, and leave the stored session exactly as it was (generation,
// hypotheses, weights, rows, fixed layer). The session holds two hypotheses and an explicit fixed
// cell, so an append that dropped the fixed layer or a half-committed upload would show.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "generic_call.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;
using Code = grpc::StatusCode;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

struct BadCase {
  std::string name;
  Code code;
  std::string field;  // A substring of the message naming the field or limit at fault.
  std::function<grpc::Status()> call;
};

class BadInputTest : public ServiceFixture {
 protected:
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.limits.max_hypotheses = 4;
    c.limits.max_cells = 10'000;
    c.limits.max_memory_bytes = 8 << 20;
    StartServer(c);
    id_ = CreateSession();
    auto msgs = Messages(id_, DefaultHypotheses());
    pb::UploadHypothesesRequest fixed;
    *fixed.mutable_fixed_layer()->add_blocked_cells() = MakeCell(9, 9);
    msgs.push_back(fixed);
    pb::UploadHypothesesResponse resp;
    ASSERT_TRUE(UploadMessages(msgs, &resp).ok());
    ASSERT_EQ(resp.session().fixed_cells(), 9);  // The wall's 8 cells and (9,9).
  }

  // Runs the case on a fresh context with the default deadline.
  template <class Request, class Response>
  grpc::Status Call(grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Response*),
                    const Request& request) {
    Response response;
    return UnaryCall(*stub_, method, request, &response);
  }

  grpc::Status CreateWith(const std::function<void(pb::CreateSessionRequest*)>& edit) {
    pb::CreateSessionRequest r;
    r.set_rows(10);
    r.set_cols(10);
    edit(&r);
    return Call(&Stub::CreateSession, r);
  }
  grpc::Status GetWith(const std::string& id) {
    pb::GetSessionRequest r;
    r.set_session_id(id);
    return Call(&Stub::GetSession, r);
  }
  grpc::Status DeleteWith(const std::string& id) {
    pb::DeleteSessionRequest r;
    r.set_session_id(id);
    return Call(&Stub::DeleteSession, r);
  }
  grpc::Status ListWith(int size, const std::string& token) {
    pb::ListSessionsRequest r;
    r.set_page_size(size);
    r.set_page_token(token);
    return Call(&Stub::ListSessions, r);
  }
  grpc::Status PlanWith(const std::function<void(pb::PlanRequest*)>& edit) {
    pb::PlanRequest r = PlanRequestFor(id_, 0, 0, 0, 9);
    edit(&r);
    return Call(&Stub::Plan, r);
  }
  grpc::Status EvaluateWith(const std::function<void(pb::EvaluatePathRequest*)>& edit) {
    pb::EvaluatePathRequest r;
    r.set_session_id(id_);
    for (int c = 0; c < 5; ++c) *r.add_path() = MakeCell(9, c);  // A legal straight path.
    edit(&r);
    return Call(&Stub::EvaluatePath, r);
  }
  grpc::Status GenerateWith(const std::function<void(pb::GenerateHypothesesRequest*)>& edit) {
    pb::GenerateHypothesesRequest r;
    r.set_session_id(id_);
    pb::UncertainObstacle* o = r.add_obstacles();
    o->set_probability(0.5);
    *o->add_cells() = MakeCell(8, 5);
    edit(&r);
    return Call(&Stub::GenerateHypotheses, r);
  }
  // A one-hypothesis upload whose messages `edit` changes (edit may add messages).
  grpc::Status UploadWith(
      const std::function<void(std::vector<pb::UploadHypothesesRequest>*)>& edit,
      pb::UploadMode mode = pb::UPLOAD_MODE_REPLACE) {
    auto msgs = Messages(id_, {{"N", 1.0, WallRows(false, false)}}, mode, true);
    edit(&msgs);
    return UploadMessages(msgs);
  }

  // That upload with its hypothesis chunk changed by `edit`.
  grpc::Status UploadHypothesisWith(const std::function<void(pb::HypothesisChunk*)>& edit) {
    return UploadWith(
        [&](std::vector<pb::UploadHypothesesRequest>* m) { edit((*m)[0].mutable_hypothesis()); });
  }
  // That upload without its rows: `edit` gives the cells instead.
  grpc::Status UploadCellsWith(const std::function<void(pb::HypothesisChunk*)>& edit) {
    return UploadHypothesisWith([&](pb::HypothesisChunk* h) {
      h->clear_rows();
      edit(h);
    });
  }
  // That upload with its last row moved to a continuation chunk, which `edit` changes.
  grpc::Status UploadSplitWith(const std::function<void(pb::HypothesisChunk*)>& edit) {
    return UploadWith([&](std::vector<pb::UploadHypothesesRequest>* m) {
      (*m)[0].mutable_hypothesis()->mutable_rows()->RemoveLast();
      pb::UploadHypothesesRequest c;
      c.mutable_hypothesis()->set_continuation(true);
      edit(c.mutable_hypothesis());
      c.mutable_hypothesis()->add_rows("..........");
      m->push_back(c);
    });
  }
  // That upload followed by `copies` fixed-layer messages that `edit` fills.
  grpc::Status UploadFixedLayerWith(const std::function<void(pb::FixedLayerChunk*)>& edit,
                                    int copies = 1) {
    return UploadWith([&](std::vector<pb::UploadHypothesesRequest>* m) {
      pb::UploadHypothesesRequest f;
      edit(f.mutable_fixed_layer());
      for (int i = 0; i < copies; ++i) m->push_back(f);
    });
  }

  std::vector<BadCase> Cases();
  std::string id_;
};

std::vector<BadCase> BadInputTest::Cases() {
  using R = pb::CreateSessionRequest;
  using P = pb::PlanRequest;
  using E = pb::EvaluatePathRequest;
  using G = pb::GenerateHypothesesRequest;
  using M = std::vector<pb::UploadHypothesesRequest>;
  using H = pb::HypothesisChunk;
  using F = pb::FixedLayerChunk;
  const std::string huge_id(10 << 20, 'a');
  const std::string other = "0123456789abcdef0123456789abcdef";  // Valid, but nobody's.
  const auto rows = WallRows(false, false);
  std::vector<BadCase> t = {
      // CreateSession.
      {"rows 0", Code::INVALID_ARGUMENT, "rows",
       [=, this] { return CreateWith([](R* r) { r->set_rows(0); }); }},
      {"rows -3", Code::INVALID_ARGUMENT, "rows",
       [=, this] { return CreateWith([](R* r) { r->set_rows(-3); }); }},
      {"cols 0", Code::INVALID_ARGUMENT, "cols",
       [=, this] { return CreateWith([](R* r) { r->set_cols(0); }); }},
      {"too many cells", Code::RESOURCE_EXHAUSTED, "--max-cells",
       [=, this] {
         return CreateWith([](R* r) {
           r->set_rows(1000);
           r->set_cols(1000);
         });
       }},
      {"origin_x NaN", Code::INVALID_ARGUMENT, "origin_x",
       [=, this] { return CreateWith([](R* r) { r->set_origin_x(kNaN); }); }},
      {"origin_x 2e9", Code::INVALID_ARGUMENT, "origin_x",
       [=, this] { return CreateWith([](R* r) { r->set_origin_x(2e9); }); }},
      {"origin_y -2e9", Code::INVALID_ARGUMENT, "origin_y",
       [=, this] { return CreateWith([](R* r) { r->set_origin_y(-2e9); }); }},
      {"label 300 bytes", Code::INVALID_ARGUMENT, "label",
       [=, this] { return CreateWith([](R* r) { r->set_label(std::string(300, 'x')); }); }},
      {"ttl above max", Code::INVALID_ARGUMENT, "ttl_seconds",
       [=, this] { return CreateWith([](R* r) { r->set_ttl_seconds(10'000'000); }); }},
      // GetSession, DeleteSession, ListSessions.
      {"get empty id", Code::INVALID_ARGUMENT, "session_id", [=, this] { return GetWith(""); }},
      {"get short id", Code::INVALID_ARGUMENT, "session_id", [=, this] { return GetWith("abc"); }},
      {"get upper-case id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return GetWith("0123456789ABCDEF0123456789ABCDEF"); }},
      {"get id with newline", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return GetWith(id_.substr(0, 31) + "\n"); }},
      {"get 10 MiB id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return GetWith(huge_id); }},
      {"get unknown id", Code::NOT_FOUND, "unknown session", [=, this] { return GetWith(other); }},
      {"delete empty id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return DeleteWith(""); }},
      {"delete bad id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return DeleteWith(id_ + "0"); }},
      {"delete unknown id", Code::NOT_FOUND, "unknown session",
       [=, this] { return DeleteWith(other); }},
      {"list page_size -1", Code::INVALID_ARGUMENT, "page_size",
       [=, this] { return ListWith(-1, ""); }},
      {"list page_size 1001", Code::INVALID_ARGUMENT, "page_size",
       [=, this] { return ListWith(1001, ""); }},
      {"list page_token garbage", Code::INVALID_ARGUMENT, "page_token",
       [=, this] { return ListWith(10, "garbage"); }},
      {"list page_token control", Code::INVALID_ARGUMENT, "page_token",
       [=, this] { return ListWith(10, std::string("\x01\x02", 2)); }},
      // UploadHypotheses.
      {"upload no session_id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return UploadWith([](M* m) { (*m)[0].clear_session_id(); }); }},
      {"upload bad session_id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return UploadWith([](M* m) { (*m)[0].set_session_id("xyz"); }); }},
      {"upload unknown session", Code::NOT_FOUND, "unknown session",
       [=, this] { return UploadWith([=, this](M* m) { (*m)[0].set_session_id(other); }); }},
      {"upload mode 99", Code::INVALID_ARGUMENT, "mode",
       [=, this] { return UploadWith([](M* m) { (*m)[0].set_mode(pb::UploadMode(99)); }); }},
      {"upload weights sum 0.9", Code::INVALID_ARGUMENT, "sum",
       [=, this] {
         return UploadWith([](M* m) {
           (*m)[0].set_normalise_weights(false);
           (*m)[0].mutable_hypothesis()->set_weight(0.9);
         });
       }},
      {"upload name 65 bytes", Code::INVALID_ARGUMENT, "name",
       [=, this] { return UploadHypothesisWith([](H* h) { h->set_name(std::string(65, 'n')); }); }},
      {"upload name newline", Code::INVALID_ARGUMENT, "name",
       [=, this] { return UploadHypothesisWith([](H* h) { h->set_name("a\nINFO forged"); }); }},
      {"upload too few rows", Code::INVALID_ARGUMENT, "rows received",
       [=, this] { return UploadHypothesisWith([](H* h) { h->mutable_rows()->RemoveLast(); }); }},
      {"upload row too long", Code::INVALID_ARGUMENT, "row 0",
       [=, this] { return UploadHypothesisWith([](H* h) { h->set_rows(0, "..........."); }); }},
      {"upload bad character", Code::INVALID_ARGUMENT, "unknown character",
       [=, this] { return UploadHypothesisWith([](H* h) { h->set_rows(2, "..x......."); }); }},
      {"upload control character", Code::INVALID_ARGUMENT, "\\x07",
       [=, this] {
         return UploadHypothesisWith([](H* h) { h->set_rows(2, std::string("..\a.......")); });
       }},
      {"upload rows and cells", Code::INVALID_ARGUMENT, "rows or cells",
       [=, this] {
         return UploadHypothesisWith([](H* h) { h->set_cells(std::string(100, '\0')); });
       }},
      {"upload cells not whole rows", Code::INVALID_ARGUMENT, "cells has",
       [=, this] { return UploadCellsWith([](H* h) { h->set_cells(std::string(15, '\0')); }); }},
      {"upload too many cells", Code::INVALID_ARGUMENT, "cells bring",
       [=, this] { return UploadCellsWith([](H* h) { h->set_cells(std::string(110, '\0')); }); }},
      {"upload blocked cell outside", Code::INVALID_ARGUMENT, "blocked_cells[0]",
       [=, this] {
         return UploadCellsWith([](H* h) { *h->add_blocked_cells() = MakeCell(10, 0); });
       }},
      {"upload dense then sparse", Code::INVALID_ARGUMENT, "mixes",
       [=, this] {
         return UploadWith([](M* m) {
           pb::UploadHypothesesRequest c;
           c.mutable_hypothesis()->set_continuation(true);
           *c.mutable_hypothesis()->add_blocked_cells() = MakeCell(1, 1);
           m->push_back(c);
         });
       }},
      {"upload continuation first", Code::INVALID_ARGUMENT, "continuation",
       [=, this] { return UploadHypothesisWith([](H* h) { h->set_continuation(true); }); }},
      {"upload continuation weight", Code::INVALID_ARGUMENT, "different weight",
       [=, this] { return UploadSplitWith([](H* c) { c->set_weight(0.5); }); }},
      {"upload continuation name", Code::INVALID_ARGUMENT, "continuation chunk names",
       [=, this] { return UploadSplitWith([](H* c) { c->set_name("other"); }); }},
      {"upload two fixed layers", Code::INVALID_ARGUMENT, "second fixed layer",
       [=, this] {
         return UploadFixedLayerWith([](F* f) { *f->add_blocked_cells() = MakeCell(1, 1); }, 2);
       }},
      {"upload fixed continuation alone", Code::INVALID_ARGUMENT, "fixed_layer continuation",
       [=, this] { return UploadFixedLayerWith([](F* f) { f->set_continuation(true); }); }},
      {"upload fixed short", Code::INVALID_ARGUMENT, "fixed_layer",
       [=, this] { return UploadFixedLayerWith([](F* f) { f->add_rows(".........."); }); }},
      {"upload later session_id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] {
         return UploadWith([=, this](M* m) {
           auto more = Messages(id_, {{"O", 1.0, rows}});
           more[0].set_session_id(other);
           more[0].clear_mode();
           m->push_back(more[0]);
         });
       }},
      {"upload later mode", Code::INVALID_ARGUMENT, "mode differs",
       [=, this] {
         return UploadWith([=, this](M* m) {
           auto more = Messages("", {{"O", 1.0, rows}});
           more[0].set_mode(pb::UPLOAD_MODE_APPEND);
           m->push_back(more[0]);
         });
       }},
      {"upload no hypothesis", Code::INVALID_ARGUMENT, "no hypothesis",
       [=, this] { return UploadWith([](M* m) { (*m)[0].clear_hypothesis(); }); }},
      {"upload too many hypotheses", Code::RESOURCE_EXHAUSTED, "--max-hypotheses",
       [=, this] {
         return UploadWith([=, this](M* m) {
           for (int i = 0; i < 4; ++i) m->push_back(Messages("", {{"X", 1.0, rows}})[0]);
         });
       }},
      {"append past max hypotheses", Code::RESOURCE_EXHAUSTED, "--max-hypotheses",
       [=, this] {
         return UploadWith(
             [=, this](M* m) {
               for (int i = 0; i < 2; ++i) {
                 auto x = Messages("", {{"X", 1.0, rows}})[0];
                 x.clear_mode();
                 m->push_back(x);
               }
             },
             pb::UPLOAD_MODE_APPEND);
       }},
      {"upload unparsable message", Code::INVALID_ARGUMENT, "upload message 1",
       [=, this] {
         auto msgs = Messages(id_, {{"a", 0.5, rows}, {"b", 0.5, rows}}, pb::UPLOAD_MODE_REPLACE);
         std::string response;
         return RawStream(channel_, "/rescueplan.v1.PlannerService/UploadHypotheses",
                          {msgs[0].SerializeAsString(), std::string("\xff\xff\xff", 3),
                           msgs[1].SerializeAsString()},
                          &response);
       }},
      {"upload empty stream", Code::INVALID_ARGUMENT, "empty",
       [=, this] { return UploadMessages({}); }},
      // GenerateHypotheses.
      {"generate bad id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return GenerateWith([](G* r) { r->set_session_id("nope"); }); }},
      {"generate unknown id", Code::NOT_FOUND, "unknown session",
       [=, this] { return GenerateWith([=, this](G* r) { r->set_session_id(other); }); }},
      {"generate samples -1", Code::INVALID_ARGUMENT, "samples",
       [=, this] { return GenerateWith([](G* r) { r->set_samples(-1); }); }},
      {"generate samples 100001", Code::INVALID_ARGUMENT, "samples",
       [=, this] { return GenerateWith([](G* r) { r->set_samples(100'001); }); }},
      {"generate clusters -1", Code::INVALID_ARGUMENT, "clusters",
       [=, this] { return GenerateWith([](G* r) { r->set_clusters(-1); }); }},
      {"generate clusters 65", Code::INVALID_ARGUMENT, "clusters",
       [=, this] { return GenerateWith([](G* r) { r->set_clusters(65); }); }},
      {"generate clusters above limit", Code::RESOURCE_EXHAUSTED, "--max-hypotheses",
       [=, this] { return GenerateWith([](G* r) { r->set_clusters(5); }); }},
      {"generate max_iterations -1", Code::INVALID_ARGUMENT, "max_iterations",
       [=, this] { return GenerateWith([](G* r) { r->set_max_iterations(-1); }); }},
      {"generate max_iterations 10001", Code::INVALID_ARGUMENT, "max_iterations",
       [=, this] { return GenerateWith([](G* r) { r->set_max_iterations(10'001); }); }},
      {"generate probability 1.5", Code::INVALID_ARGUMENT, "probability",
       [=, this] {
         return GenerateWith([](G* r) { r->mutable_obstacles(0)->set_probability(1.5); });
       }},
      {"generate probability NaN", Code::INVALID_ARGUMENT, "probability",
       [=, this] {
         return GenerateWith([](G* r) { r->mutable_obstacles(0)->set_probability(kNaN); });
       }},
      {"generate obstacle without cells", Code::INVALID_ARGUMENT, "covers no cell",
       [=, this] { return GenerateWith([](G* r) { r->mutable_obstacles(0)->clear_cells(); }); }},
      {"generate rectangle outside", Code::INVALID_ARGUMENT, "rectangles[0]",
       [=, this] {
         return GenerateWith(
             [](G* r) { *r->mutable_obstacles(0)->add_rectangles() = MakeRectangle(8, 8, 3, 1); });
       }},
      {"generate empty rectangle", Code::INVALID_ARGUMENT, "rectangles[0]",
       [=, this] {
         return GenerateWith(
             [](G* r) { *r->mutable_obstacles(0)->add_rectangles() = MakeRectangle(0, 0, 0, 1); });
       }},
      {"generate cell outside", Code::INVALID_ARGUMENT, "cells[1]",
       [=, this] {
         return GenerateWith([](G* r) { *r->mutable_obstacles(0)->add_cells() = MakeCell(0, -1); });
       }},
      {"generate obstacle name newline", Code::INVALID_ARGUMENT, "name",
       [=, this] { return GenerateWith([](G* r) { r->mutable_obstacles(0)->set_name("x\ny"); }); }},
      {"generate fixed rows count", Code::INVALID_ARGUMENT, "fixed",
       [=, this] {
         return GenerateWith([](G* r) { r->mutable_fixed()->add_rows(".........."); });
       }},
      {"generate fixed bad char", Code::INVALID_ARGUMENT, "fixed row 3",
       [=, this] {
         return GenerateWith([](G* r) {
           for (int i = 0; i < 10; ++i)
             r->mutable_fixed()->add_rows(i == 3 ? "...?......" : "..........");
         });
       }},
      {"generate fixed cells size", Code::INVALID_ARGUMENT, "fixed.cells",
       [=, this] {
         return GenerateWith([](G* r) { r->mutable_fixed()->set_cells(std::string(99, '\0')); });
       }},
      {"generate fixed two encodings", Code::INVALID_ARGUMENT, "fixed",
       [=, this] {
         return GenerateWith([](G* r) {
           r->mutable_fixed()->set_cells(std::string(100, '\0'));
           *r->mutable_fixed()->add_blocked_cells() = MakeCell(0, 0);
         });
       }},
      {"generate fixed blocked outside", Code::INVALID_ARGUMENT, "fixed.blocked_cells[0]",
       [=, this] {
         return GenerateWith(
             [](G* r) { *r->mutable_fixed()->add_blocked_cells() = MakeCell(0, 10); });
       }},
      {"generate sample pool over budget", Code::RESOURCE_EXHAUSTED, "--max-memory-bytes",
       [=, this] {
         return GenerateWith([](G* r) {
           r->clear_obstacles();
           for (int k = 0; k < 60; ++k) {
             auto* o = r->add_obstacles();
             o->set_probability(0.5);
             *o->add_cells() = MakeCell(k / 10, k % 10);
           }
           r->set_samples(100'000);
         });
       }},
      // Plan.
      {"plan bad id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return PlanWith([](P* r) { r->set_session_id(std::string(40, 'z')); }); }},
      {"plan unknown id", Code::NOT_FOUND, "unknown session",
       [=, this] { return PlanWith([=, this](P* r) { r->set_session_id(other); }); }},
      {"plan no start", Code::INVALID_ARGUMENT, "start is required",
       [=, this] { return PlanWith([](P* r) { r->clear_start(); }); }},
      {"plan no goal", Code::INVALID_ARGUMENT, "goal is required",
       [=, this] { return PlanWith([](P* r) { r->clear_goal(); }); }},
      {"plan start outside", Code::INVALID_ARGUMENT, "start (row 10, col 0)",
       [=, this] { return PlanWith([](P* r) { *r->mutable_start() = MakeCell(10, 0); }); }},
      {"plan goal negative", Code::INVALID_ARGUMENT, "goal (row -1, col 9)",
       [=, this] { return PlanWith([](P* r) { *r->mutable_goal() = MakeCell(-1, 9); }); }},
      {"plan start_world NaN", Code::INVALID_ARGUMENT, "start_world",
       [=, this] { return PlanWith([](P* r) { r->mutable_start_world()->set_x(kNaN); }); }},
      {"plan start_world 1e300", Code::INVALID_ARGUMENT, "start_world",
       [=, this] { return PlanWith([](P* r) { r->mutable_start_world()->set_y(1e300); }); }},
      {"plan goal_world outside", Code::INVALID_ARGUMENT, "goal_world",
       [=, this] {
         return PlanWith([](P* r) {
           r->mutable_goal_world()->set_x(50);
           r->mutable_goal_world()->set_y(5);
         });
       }},
      {"plan connectivity 9", Code::INVALID_ARGUMENT, "options.connectivity",
       [=, this] {
         return PlanWith([](P* r) { r->mutable_options()->set_connectivity(pb::Connectivity(9)); });
       }},
      {"plan heuristic 9", Code::INVALID_ARGUMENT, "options.heuristic",
       [=, this] {
         return PlanWith([](P* r) { r->mutable_options()->set_heuristic(pb::Heuristic(9)); });
       }},
      {"plan repair 9", Code::INVALID_ARGUMENT, "options.repair",
       [=, this] {
         return PlanWith([](P* r) { r->mutable_options()->set_repair(pb::RepairRule(9)); });
       }},
      {"plan exact budget above max", Code::INVALID_ARGUMENT, "exact_state_budget",
       [=, this] {
         return PlanWith([](P* r) { r->mutable_options()->set_exact_state_budget(1ull << 40); });
       }},
      {"plan strategy 42", Code::INVALID_ARGUMENT, "strategy",
       [=, this] { return PlanWith([](P* r) { r->set_strategy(pb::Strategy(42)); }); }},
      {"plan strategy evaluated", Code::INVALID_ARGUMENT, "STRATEGY_EVALUATED",
       [=, this] { return PlanWith([](P* r) { r->set_strategy(pb::STRATEGY_EVALUATED); }); }},
      {"plan map_index out of range", Code::INVALID_ARGUMENT, "map_index",
       [=, this] {
         return PlanWith([](P* r) {
           r->set_strategy(pb::STRATEGY_MAP_K);
           r->set_map_index(2);
         });
       }},
      {"plan map_index without map_k", Code::INVALID_ARGUMENT, "map_index",
       [=, this] { return PlanWith([](P* r) { r->set_map_index(1); }); }},
      {"plan time_limit above max", Code::INVALID_ARGUMENT, "time_limit_ms",
       [=, this] { return PlanWith([](P* r) { r->set_time_limit_ms(400'000); }); }},
      {"plan start on the wall", Code::FAILED_PRECONDITION, "start",
       [=, this] { return PlanWith([](P* r) { *r->mutable_start() = MakeCell(3, 5); }); }},
      {"plan goal on the fixed cell", Code::FAILED_PRECONDITION, "goal",
       [=, this] { return PlanWith([](P* r) { *r->mutable_goal() = MakeCell(9, 9); }); }},
      // EvaluatePath.
      {"evaluate bad id", Code::INVALID_ARGUMENT, "session_id",
       [=, this] { return EvaluateWith([](E* r) { r->set_session_id("\x1b[31m"); }); }},
      {"evaluate unknown id", Code::NOT_FOUND, "unknown session",
       [=, this] { return EvaluateWith([=, this](E* r) { r->set_session_id(other); }); }},
      {"evaluate one cell", Code::INVALID_ARGUMENT, "path needs at least 2",
       [=, this] { return EvaluateWith([](E* r) { r->mutable_path()->DeleteSubrange(1, 4); }); }},
      {"evaluate cell outside", Code::INVALID_ARGUMENT, "path[5]",
       [=, this] { return EvaluateWith([](E* r) { *r->add_path() = MakeCell(9, 10); }); }},
      {"evaluate jump", Code::INVALID_ARGUMENT, "path",
       [=, this] { return EvaluateWith([](E* r) { *r->add_path() = MakeCell(9, 7); }); }},
      {"evaluate path longer than the grid", Code::INVALID_ARGUMENT, "path has 101 cells",
       [=, this] {
         return EvaluateWith([](E* r) {
           r->clear_path();
           for (int i = 0; i < 101; ++i) *r->add_path() = MakeCell(9, i % 2);
         });
       }},
      {"evaluate gamma 0.5", Code::INVALID_ARGUMENT, "options.gamma",
       [=, this] { return EvaluateWith([](E* r) { r->mutable_options()->set_gamma(0.5); }); }},
      {"evaluate repair 7", Code::INVALID_ARGUMENT, "options.repair",
       [=, this] {
         return EvaluateWith([](E* r) { r->mutable_options()->set_repair(pb::RepairRule(7)); });
       }},
      {"evaluate time_limit above max", Code::INVALID_ARGUMENT, "time_limit_ms",
       [=, this] { return EvaluateWith([](E* r) { r->set_time_limit_ms(400'000); }); }},
  };
  // One field, several bad values each.
  const std::pair<const char*, double> resolutions[] = {
      {"-1", -1}, {"1e308", 1e308}, {"5e-324", 5e-324}, {"NaN", kNaN}, {"inf", kInf}};
  for (const auto& [label, v] : resolutions)
    t.push_back({std::string("resolution ") + label, Code::INVALID_ARGUMENT, "resolution",
                 [=, this] { return CreateWith([v](R* r) { r->set_resolution(v); }); }});
  const std::pair<const char*, double> weights[] = {
      {"0", 0}, {"-1", -1}, {"NaN", kNaN}, {"inf", kInf}, {"1e7", 1e7}};
  for (const auto& [label, v] : weights)
    t.push_back({std::string("upload weight ") + label, Code::INVALID_ARGUMENT, "weight",
                 [=, this] { return UploadHypothesisWith([v](H* h) { h->set_weight(v); }); }});
  const std::pair<const char*, double> gammas[] = {{"0.5", 0.5}, {"NaN", kNaN}, {"2000", 2000}};
  for (const auto& [label, v] : gammas)
    t.push_back(
        {std::string("plan gamma ") + label, Code::INVALID_ARGUMENT, "options.gamma",
         [=, this] { return PlanWith([v](P* r) { r->mutable_options()->set_gamma(v); }); }});
  return t;
}

TEST_F(BadInputTest, EveryBadRequestFailsNamingTheFieldAndChangesNothing) {
  const std::string before = StoredState(id_);
  const int sessions = server_->service().store().session_count();
  const std::int64_t bytes = server_->service().store().memory_bytes();
  const std::vector<BadCase> cases = Cases();
  ASSERT_GE(cases.size(), 80u);
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    grpc::Status st = c.call();
    EXPECT_EQ(st.error_code(), c.code) << st.error_message();
    EXPECT_THAT(st.error_message(), HasSubstr(c.field));
    // Bounded however long the input was, and never a raw control character.
    EXPECT_LT(st.error_message().size(), 600u);
    for (char ch : st.error_message()) EXPECT_GE(static_cast<unsigned char>(ch), 0x20);
    EXPECT_EQ(StoredState(id_), before);
    EXPECT_EQ(server_->service().store().session_count(), sessions);
    EXPECT_EQ(server_->service().store().memory_bytes(), bytes);
    // Nothing stays charged to the memory budget but the stored map set.
    EXPECT_EQ(server_->service().budget().used(), bytes);
  }
}

TEST_F(BadInputTest, AppendKeepsTheFixedLayerInTheAppendedHypotheses) {
  pb::UploadHypothesesResponse resp;
  grpc::Status st =
      Upload(id_, {{"C", 1.0, WallRows(false, false)}}, pb::UPLOAD_MODE_APPEND, true, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(resp.session().hypotheses_size(), 3);
  EXPECT_EQ(resp.session().fixed_cells(), 9);
  // The appended hypothesis carries the fixed cell (9,9) although its rows left it free.
  pb::GetSessionResponse got;
  ASSERT_TRUE(Get(id_, &got, true).ok());
  EXPECT_EQ(got.session().hypotheses(2).rows(9)[9], '#');
}

TEST_F(BadInputTest, AnUnparsableMessageCommitsNothingEvenWithValidOnesAround) {
  // [hypothesis a, 3 unparsable bytes, hypothesis b]: once the typed reader took the bad bytes
  // for the end of the stream and committed `a` alone with its weight renormalised.
  const std::string before = StoredState(id_);
  auto msgs = Messages(id_, {{"a", 1.0, WallRows(false, false)}, {"b", 1.0, WallRows(false, true)}},
                       pb::UPLOAD_MODE_REPLACE, true);
  std::string response;
  grpc::Status st = RawStream(
      channel_, "/rescueplan.v1.PlannerService/UploadHypotheses",
      {msgs[0].SerializeAsString(), std::string("\x0a\xff\xff", 3), msgs[1].SerializeAsString()},
      &response);
  EXPECT_EQ(st.error_code(), Code::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("not a valid UploadHypothesesRequest"));
  EXPECT_EQ(StoredState(id_), before);
  // The same stream without the bad bytes commits both (the raw path itself works).
  st = RawStream(channel_, "/rescueplan.v1.PlannerService/UploadHypotheses",
                 {msgs[0].SerializeAsString(), msgs[1].SerializeAsString()}, &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  pb::UploadHypothesesResponse parsed;
  ASSERT_TRUE(parsed.ParseFromString(response));
  EXPECT_EQ(parsed.hypotheses_received(), 2);
  EXPECT_EQ(parsed.session().hypotheses_size(), 2);
}

TEST_F(BadInputTest, RowsOverTheMessageLimitAreRefusedUpFront) {
  StopServer();
  ServerConfig c = TestConfig();
  c.max_message_bytes = 4096;
  StartServer(c);
  const std::string id = CreateSession(60, 60);
  std::vector<std::string> rows(60, std::string(60, '.'));
  ASSERT_TRUE(Upload(id, {{"a", 0.5, rows}, {"b", 0.5, rows}}).ok());
  pb::GetSessionResponse got;
  grpc::Status st = Get(id, &got, true);
  EXPECT_EQ(st.error_code(), Code::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-message-bytes"));
  EXPECT_THAT(st.error_message(), HasSubstr("include_rows"));
  EXPECT_TRUE(Get(id, &got, false).ok());
}

TEST_F(BadInputTest, RandomBytesAsAUnaryRequestGetGrpcsOwnAnswer) {
  // docs/api.md's status table says what gRPC C++ answers before any service code runs.
  const std::string before = StoredState(id_);
  std::string response;
  grpc::Status st = RawUnary(channel_, "/rescueplan.v1.PlannerService/Plan",
                             std::string("\xff\xfe\x01\x02\x03", 5), &response);
  EXPECT_EQ(st.error_code(), Code::UNIMPLEMENTED) << st.error_message();
  EXPECT_EQ(StoredState(id_), before);
}

TEST_F(BadInputTest, EvaluatedPathsAreNotLabelledAsAFusedSearch) {
  pb::EvaluatePathRequest r;
  r.set_session_id(id_);
  for (int c = 0; c < 5; ++c) *r.add_path() = MakeCell(9, c);
  pb::EvaluatePathResponse resp;
  ASSERT_TRUE(UnaryCall(*stub_, &Stub::EvaluatePath, r, &resp).ok());
  EXPECT_EQ(resp.evaluation().strategy(), pb::STRATEGY_EVALUATED);
  EXPECT_EQ(resp.evaluation().gamma(), 0.0);
  EXPECT_EQ(resp.evaluation().label(), "evaluated");
}

}  // namespace
}  // namespace rescueplan::server::testing
