// rescueplan-store-bench: what a session store costs through the whole service (loopback TCP).
// Starts R PlannerServer replicas in this process on one --store, then measures
//   1. uploads: U times, create a session and upload the scenario (one message per hypothesis,
//      one byte per cell): per-upload latency;
//   2. the first Plan on a replica that has not decoded the map set yet (with --replicas 2 the
//      upload goes through replica 1 and this plan through replica 2; with SQLite/Redis on one
//      replica it is the plan right after the upload, which hits the cache);
//   3. per-Plan latency: P plans from one client on replica 1;
//   4. throughput: C clients, client c on replica c % R, P plans in all.
// Scenarios: "base" (scenarios/base: the paper's three 50 x 50 maps, start (44,4), goal (5,48))
// and "big" (1024 x 1024 x 8 random maps with ~20 % blocked cells, row 0 and column 0 free,
// start (0,1023), goal (1023,0)).
//
// Usage: rescueplan-store-bench [--store memory|sqlite:PATH|redis://HOST:PORT[/DB]]
//          [--replicas 1|2] [--scenario base|big] [--scenario-dir DIR] [--uploads U]
//          [--plans P] [--clients C]
// Redis must already run (e.g. redis-server --port 6390 --save '' --appendonly no). A SQLite
// file serves one replica only.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench_server.h"
#include "rescueplan/core/movingai.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace pb = ::rescueplan::v1;
using Clock = std::chrono::steady_clock;

namespace {

struct Scenario {
  std::vector<rescueplan::Grid> grids;
  std::vector<double> weights;
  int sr = 0, sc = 0, gr = 0, gc = 0;
};

bool LoadScenario(const std::string& name, const std::string& dir, Scenario* s) {
  if (name == "big") {
    std::mt19937 rng(12);
    for (int k = 0; k < 8; ++k) {
      rescueplan::Grid g(1024, 1024);
      for (int r = 1; r < 1024; ++r)
        for (int c = 1; c < 1024; ++c) g.SetBlocked(r, c, rng() % 5 == 0);
      s->grids.push_back(std::move(g));
      s->weights.push_back(1.0 / 8);
    }
    s->sr = 0, s->sc = 1023, s->gr = 1023, s->gc = 0;
    return true;
  }
  const double w[3] = {0.4, 0.3, 0.3};
  for (int k = 0; k < 3; ++k) {
    auto g = rescueplan::ReadMovingAiMap(dir + "/map" + std::to_string(k + 1) + ".map");
    if (!g.ok()) {
      std::fprintf(stderr, "%s\n", g.status().ToString().c_str());
      return false;
    }
    s->grids.push_back(*g);
    s->weights.push_back(w[k]);
  }
  s->sr = 44, s->sc = 4, s->gr = 5, s->gc = 48;
  return true;
}

double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// "p50 a p90 b max c ms" of a sample.
std::string Summary(std::vector<double> v) {
  if (v.empty()) return "-";
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) { return v[std::min(v.size() - 1, std::size_t(p * double(v.size())))]; };
  char buf[128];
  std::snprintf(buf, sizeof buf, "p50 %.3f p90 %.3f max %.3f ms (n=%zu)", pct(0.5), pct(0.9),
                v.back(), v.size());
  return buf;
}

// Creates a session and uploads the scenario; the session id, or empty on failure.
std::string Upload(pb::PlannerService::Stub* stub, const Scenario& s) {
  pb::CreateSessionRequest create;
  create.set_rows(s.grids[0].rows());
  create.set_cols(s.grids[0].cols());
  pb::CreateSessionResponse created;
  grpc::ClientContext cctx;
  if (grpc::Status st = stub->CreateSession(&cctx, create, &created); !st.ok()) {
    std::fprintf(stderr, "create: %s\n", st.error_message().c_str());
    return "";
  }
  const std::string id = created.session().session_id();
  grpc::ClientContext ctx;
  pb::UploadHypothesesResponse resp;
  auto w = stub->UploadHypotheses(&ctx, &resp);
  for (std::size_t k = 0; k < s.grids.size(); ++k) {
    pb::UploadHypothesesRequest m;
    if (k == 0) m.set_session_id(id);
    m.mutable_hypothesis()->set_name("map" + std::to_string(k + 1));
    m.mutable_hypothesis()->set_weight(s.weights[k]);
    m.mutable_hypothesis()->set_cells(
        std::string(s.grids[k].data().begin(), s.grids[k].data().end()));
    w->Write(m);
  }
  w->WritesDone();
  if (grpc::Status st = w->Finish(); !st.ok()) {
    std::fprintf(stderr, "upload: %s\n", st.error_message().c_str());
    return "";
  }
  return id;
}

bool Plan(pb::PlannerService::Stub* stub, const std::string& id, const Scenario& s) {
  pb::PlanRequest req;
  req.set_session_id(id);
  req.mutable_start()->set_row(s.sr);
  req.mutable_start()->set_col(s.sc);
  req.mutable_goal()->set_row(s.gr);
  req.mutable_goal()->set_col(s.gc);
  req.set_omit_paths(true);
  grpc::ClientContext ctx;
  pb::PlanResponse resp;
  grpc::Status st = stub->Plan(&ctx, req, &resp);
  if (!st.ok()) std::fprintf(stderr, "plan: %s\n", st.error_message().c_str());
  return st.ok();
}

}  // namespace

int main(int argc, char** argv) {
  std::string store = "memory", scenario = "base", dir = "scenarios/base";
  int replicas = 1, uploads = 5, plans = 50, clients = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--store") store = v;
    else if (a == "--scenario") scenario = v;
    else if (a == "--scenario-dir") dir = v;
    else if (a == "--replicas") replicas = std::atoi(v.c_str());
    else if (a == "--uploads") uploads = std::atoi(v.c_str());
    else if (a == "--plans") plans = std::atoi(v.c_str());
    else if (a == "--clients") clients = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s (see the comment at the top of store_bench.cpp)\n",
                   a.c_str());
      return 2;
    }
  }
  if (replicas < 1 || replicas > 2 || uploads < 1 || plans < 1 || clients < 1 ||
      (scenario != "base" && scenario != "big") ||
      (replicas > 1 && store.rfind("redis://", 0) != 0)) {
    std::fprintf(stderr,
                 "bad options: --replicas 1..2 (2 only with redis://), --scenario base|big, "
                 "counts >= 1\n");
    return 2;
  }
  Scenario s;
  if (!LoadScenario(scenario, dir, &s)) return 1;
  std::vector<std::unique_ptr<rescueplan::server::PlannerServer>> servers;
  std::vector<std::unique_ptr<pb::PlannerService::Stub>> stubs;
  for (int r = 0; r < replicas; ++r) {
    rescueplan::server::ServerConfig config;
    config.store = store;
    auto server = rescueplan::bench::StartBenchServer(config);
    if (!server) return 1;
    stubs.push_back(pb::PlannerService::NewStub(
        grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials())));
    servers.push_back(std::move(server));
  }

  std::vector<double> upload_ms, cold_ms, plan_ms;
  std::string id;
  for (int u = 0; u < uploads; ++u) {
    const auto t0 = Clock::now();
    id = Upload(stubs[0].get(), s);
    if (id.empty()) return 1;
    upload_ms.push_back(Ms(t0));
    const auto t1 = Clock::now();
    if (!Plan(stubs[std::size_t(replicas - 1)].get(), id, s)) return 1;
    cold_ms.push_back(Ms(t1));
  }
  for (int p = 0; p < plans; ++p) {
    const auto t0 = Clock::now();
    if (!Plan(stubs[0].get(), id, s)) return 1;
    plan_ms.push_back(Ms(t0));
  }
  std::atomic<int> next{0}, failures{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      pb::PlannerService::Stub* stub = stubs[std::size_t(c % replicas)].get();
      while (next.fetch_add(1) < plans)
        if (!Plan(stub, id, s)) ++failures;
    });
  for (auto& t : threads) t.join();
  const double wall_s = Ms(t0) / 1e3;

  std::printf("store=%s replicas=%d scenario=%s (%dx%dx%zu) hardware_threads=%u\n", store.c_str(),
              replicas, scenario.c_str(), s.grids[0].rows(), s.grids[0].cols(), s.grids.size(),
              std::thread::hardware_concurrency());
  std::printf("upload (create + stream + commit): %s\n", Summary(upload_ms).c_str());
  std::printf("first plan on replica %d after the upload: %s\n", replicas,
              Summary(cold_ms).c_str());
  std::printf("plan (one client, warm): %s\n", Summary(plan_ms).c_str());
  std::printf("throughput: %.1f plans/s with %d clients over %d replica(s), failures %d\n",
              double(plans) / wall_s, clients, replicas, failures.load());
  for (auto& server : servers) server->Shutdown(std::chrono::milliseconds(0));
  return failures.load() == 0 ? 0 : 1;
}
