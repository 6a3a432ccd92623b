// rescueplan-mission-bench: the replanning targets of docs/performance.md, in-process (no network):
// Observe + replan under a belief with a warm replanning cache, and Plan under a belief with a warm
// cache, on a generated R x C x N map set (default 1024 x 1024 x 16).
//
// The hypotheses share a scattering of fixed blocks and each has its own random blocks; the TRUE
// world is another such draw. A robot starts near one corner with a goal near the other, and at
// every step observes the square of radius --radius around itself in the truth, asks Observe for
// a plan (--strategy, default exact) and moves one cell along it. The first Observe builds the
// cache (cold); the next --steps are warm. Then --plans Plan calls from the robot's cell reuse the
// cache. Prints p50 / p90 / max of each phase; records nothing (figures belong in
// docs/performance.md, taken on a quiet machine).
//
// Usage: rescueplan-mission-bench [--rows R] [--cols C] [--hypotheses N] [--steps S]
//        [--plans P] [--radius K] [--strategy exact|fused|auto|most_likely|freespace] [--seed X]
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "bench_server.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace pb = ::rescueplan::v1;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  int rows = 1024, cols = 1024, hypotheses = 16, steps = 30, plans = 30, radius = 4;
  unsigned seed = 1;
  pb::Strategy strategy = pb::STRATEGY_EXACT;
};

bool Parse(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--rows" && has) o->rows = std::atoi(argv[++i]);
    else if (a == "--cols" && has) o->cols = std::atoi(argv[++i]);
    else if (a == "--hypotheses" && has) o->hypotheses = std::atoi(argv[++i]);
    else if (a == "--steps" && has) o->steps = std::atoi(argv[++i]);
    else if (a == "--plans" && has) o->plans = std::atoi(argv[++i]);
    else if (a == "--radius" && has) o->radius = std::atoi(argv[++i]);
    else if (a == "--seed" && has) o->seed = unsigned(std::atoi(argv[++i]));
    else if (a == "--strategy" && has) {
      const std::string s = argv[++i];
      if (s == "exact") o->strategy = pb::STRATEGY_EXACT;
      else if (s == "fused") o->strategy = pb::STRATEGY_FUSED;
      else if (s == "auto") o->strategy = pb::STRATEGY_AUTO;
      else if (s == "most_likely") o->strategy = pb::STRATEGY_MOST_LIKELY;
      else if (s == "freespace") o->strategy = pb::STRATEGY_FREESPACE;
      else return false;
    } else {
      return false;
    }
  }
  return o->rows >= 16 && o->cols >= 16 && o->hypotheses >= 1 && o->hypotheses <= 64 &&
         o->steps >= 0 && o->plans >= 0 && o->radius >= 1;
}

// One occupancy layer: the shared fixed blocks, plus random 3 x 3 blocks of its own. The start
// and goal corners stay free.
std::string Layer(const Options& o, const std::vector<int>& fixed, std::mt19937& rng) {
  std::string cells(std::size_t(o.rows) * std::size_t(o.cols), '\0');
  auto block = [&](int top, int left) {
    for (int r = top; r < std::min(o.rows, top + 3); ++r)
      for (int c = left; c < std::min(o.cols, left + 3); ++c)
        cells[std::size_t(r) * std::size_t(o.cols) + std::size_t(c)] = 1;
  };
  for (std::size_t k = 0; k + 1 < fixed.size(); k += 2) block(fixed[k], fixed[k + 1]);
  std::uniform_int_distribution<int> row(0, o.rows - 1), col(0, o.cols - 1);
  const int own = o.rows * o.cols / 200;
  for (int k = 0; k < own; ++k) block(row(rng), col(rng));
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      cells[std::size_t(r) * std::size_t(o.cols) + std::size_t(c)] = 0;
      cells[std::size_t(o.rows - 1 - r) * std::size_t(o.cols) + std::size_t(o.cols - 1 - c)] = 0;
    }
  return cells;
}

void Report(const char* what, std::vector<double> ms) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) {
    return ms[std::min(ms.size() - 1, std::size_t(q * double(ms.size())))];
  };
  std::printf("%-28s n=%-4zu p50 %9.3f ms  p90 %9.3f ms  max %9.3f ms\n", what, ms.size(), at(0.5),
              at(0.9), ms.back());
}

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

void SetDeadline(grpc::ClientContext* ctx) {
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(10));
}

// The session under test and the TRUE world the robot observes.
struct Mission {
  std::string session_id;
  std::string truth;  // rows x cols bytes, non-zero blocked
  int goal_r = 0, goal_c = 0;
};

// What the phases measured.
struct Timings {
  double cold_observe = -1;
  std::vector<double> warm_observe, warm_plan;
};

// The session and its hypotheses, then the truth (drawn in this order from `rng`). False after
// printing the failed call.
bool CreateMission(pb::PlannerService::Stub& stub, const Options& o, std::mt19937& rng,
                   Mission* mission) {
  std::vector<int> fixed;
  std::uniform_int_distribution<int> row(0, o.rows - 1), col(0, o.cols - 1);
  for (int k = 0; k < o.rows * o.cols / 400; ++k) {
    fixed.push_back(row(rng));
    fixed.push_back(col(rng));
  }
  pb::CreateSessionRequest create;
  create.set_rows(o.rows);
  create.set_cols(o.cols);
  create.set_label("mission-bench");
  pb::CreateSessionResponse created;
  {
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    grpc::Status st = stub.CreateSession(&ctx, create, &created);
    if (!st.ok())
      return std::fprintf(stderr, "CreateSession: %s\n", st.error_message().c_str()), false;
  }
  const std::string id = created.session().session_id();
  {
    pb::UploadHypothesesResponse up;
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    auto writer = stub.UploadHypotheses(&ctx, &up);
    for (int i = 0; i < o.hypotheses; ++i) {
      pb::UploadHypothesesRequest m;
      if (i == 0) m.set_session_id(id);
      m.mutable_hypothesis()->set_weight(1.0 / o.hypotheses);
      m.mutable_hypothesis()->set_cells(Layer(o, fixed, rng));
      m.set_normalise_weights(true);
      if (!writer->Write(m)) break;
    }
    writer->WritesDone();
    grpc::Status st = writer->Finish();
    if (!st.ok()) return std::fprintf(stderr, "Upload: %s\n", st.error_message().c_str()), false;
  }
  mission->session_id = id;
  mission->truth = Layer(o, fixed, rng);
  mission->goal_r = o.rows - 2;
  mission->goal_c = o.cols - 2;
  return true;
}

// An Observe of the square of radius o.radius around the robot in the truth, asking for a plan.
pb::ObserveRequest ObserveAround(const Options& o, const Mission& mission, int robot_r,
                                 int robot_c) {
  auto truth_at = [&](int r, int c) {
    return mission.truth[std::size_t(r) * std::size_t(o.cols) + std::size_t(c)] != 0;
  };
  pb::ObserveRequest req;
  req.set_session_id(mission.session_id);
  *req.mutable_robot() = [&] {
    pb::Cell c;
    c.set_row(robot_r);
    c.set_col(robot_c);
    return c;
  }();
  pb::ObservedPatch* patch = req.add_patches();
  const int top = std::max(0, robot_r - o.radius), left = std::max(0, robot_c - o.radius);
  patch->mutable_top_left()->set_row(top);
  patch->mutable_top_left()->set_col(left);
  for (int r = top; r <= std::min(o.rows - 1, robot_r + o.radius); ++r) {
    std::string line;
    for (int c = left; c <= std::min(o.cols - 1, robot_c + o.radius); ++c)
      line += truth_at(r, c) ? '#' : '.';
    patch->add_rows(line);
  }
  req.mutable_plan()->mutable_goal()->set_row(mission.goal_r);
  req.mutable_plan()->mutable_goal()->set_col(mission.goal_c);
  req.mutable_plan()->set_strategy(o.strategy);
  req.mutable_plan()->set_omit_paths(false);
  return req;
}

// The mission: observe a square around the robot, replan, move one cell; --steps warm steps
// after the cold one, or until the goal. Leaves the robot's cell in *robot_r, *robot_c.
bool RunMission(pb::PlannerService::Stub& stub, const Options& o, const Mission& mission,
                int* robot_r, int* robot_c, Timings* timings) {
  for (int step = 0; step <= o.steps; ++step) {
    const pb::ObserveRequest req = ObserveAround(o, mission, *robot_r, *robot_c);
    pb::ObserveResponse resp;
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    const auto t = Clock::now();
    grpc::Status st = stub.Observe(&ctx, req, &resp);
    const double ms = MsSince(t);
    if (!st.ok()) return std::fprintf(stderr, "Observe: %s\n", st.error_message().c_str()), false;
    if (step == 0) timings->cold_observe = ms;
    else timings->warm_observe.push_back(ms);
    const auto& path = resp.plan().primary().planning_path();
    if (path.size() < 2) break;  // At the goal.
    *robot_r = path[1].row();
    *robot_c = path[1].col();
  }
  return true;
}

// --plans Plan calls from the robot's cell under the warm cache.
bool RunPlans(pb::PlannerService::Stub& stub, const Options& o, const Mission& mission, int robot_r,
              int robot_c, Timings* timings) {
  for (int k = 0; k < o.plans; ++k) {
    pb::PlanRequest req;
    req.set_session_id(mission.session_id);
    req.mutable_start()->set_row(robot_r);
    req.mutable_start()->set_col(robot_c);
    req.mutable_goal()->set_row(mission.goal_r);
    req.mutable_goal()->set_col(mission.goal_c);
    req.set_strategy(o.strategy);
    req.set_omit_paths(true);
    pb::PlanResponse resp;
    grpc::ClientContext ctx;
    SetDeadline(&ctx);
    const auto t = Clock::now();
    grpc::Status st = stub.Plan(&ctx, req, &resp);
    if (!st.ok()) return std::fprintf(stderr, "Plan: %s\n", st.error_message().c_str()), false;
    timings->warm_plan.push_back(MsSince(t));
  }
  return true;
}

void PrintReport(const Options& o, const Timings& timings,
                 rescueplan::server::PlannerServer& server) {
  const auto stats = server.service().replan_cache().stats();
  std::printf("%d x %d x %d, radius %d, strategy %s, seed %u\n", o.rows, o.cols, o.hypotheses,
              o.radius, pb::Strategy_Name(o.strategy).c_str(), o.seed);
  std::printf("%-28s %9.3f ms\n", "Observe + replan (cold)", timings.cold_observe);
  Report("Observe + replan (warm)", timings.warm_observe);
  Report("Plan under belief (warm)", timings.warm_plan);
  std::printf("cache: %llu hits, %llu misses, %llu repairs, %llu evictions, %llu refused\n",
              (unsigned long long)stats.hits, (unsigned long long)stats.misses,
              (unsigned long long)stats.repairs, (unsigned long long)stats.evictions,
              (unsigned long long)stats.refused);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!Parse(argc, argv, &o)) {
    std::fprintf(stderr,
                 "usage: %s [--rows R] [--cols C] [--hypotheses N] [--steps S] [--plans P] "
                 "[--radius K] [--strategy exact|fused|auto|most_likely|freespace] [--seed X]\n",
                 argv[0]);
    return 2;
  }
  rescueplan::server::ServerConfig config;
  config.limits.max_memory_bytes = std::int64_t(4) << 30;
  config.max_message_bytes = 256 << 20;
  auto server = rescueplan::bench::StartBenchServer(config);
  if (!server) return 1;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(config.max_message_bytes);
  args.SetMaxSendMessageSize(config.max_message_bytes);
  auto stub = pb::PlannerService::NewStub(server->grpc_server().InProcessChannel(args));

  std::mt19937 rng(o.seed);
  Mission mission;
  if (!CreateMission(*stub, o, rng, &mission)) return 1;
  int robot_r = 1, robot_c = 1;
  Timings timings;
  if (!RunMission(*stub, o, mission, &robot_r, &robot_c, &timings)) return 1;
  if (!RunPlans(*stub, o, mission, robot_r, robot_c, &timings)) return 1;
  PrintReport(o, timings, *server);
  server->Shutdown(std::chrono::milliseconds(0));
  return 0;
}
