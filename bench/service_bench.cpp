// rescueplan-service-bench: plans per second through the whole service over loopback TCP.
// Starts PlannerServer in-process on 127.0.0.1:0, uploads one scenario (MovingAI maps given on
// the command line, e.g. the paper's base scenario in scenarios/base/), then sends Plan calls
// from C client threads for a fixed count and prints throughput and latency percentiles.
//
// Usage: rescueplan-service-bench [--clients C] [--plans N] [--baselines] MAP1 MAP2 ... --
//        (weights equal unless --weights w1,w2,...; start/goal default (44,4) -> (5,48)).
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_server.h"
#include "rescueplan/core/movingai.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace pb = ::rescueplan::v1;

namespace {

struct BenchOptions {
  int clients = 1, plans = 200, sr = 44, sc = 4, gr = 5, gc = 48;
  bool baselines = false;
  std::vector<double> weights;
  std::vector<std::string> maps;
};

// Phase 1: the command line. False on a usage error.
bool ParseArgs(int argc, char** argv, BenchOptions* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--clients" && i + 1 < argc) o->clients = std::atoi(argv[++i]);
    else if (a == "--plans" && i + 1 < argc) o->plans = std::atoi(argv[++i]);
    else if (a == "--baselines") o->baselines = true;
    else if (a == "--start" && i + 2 < argc) {
      o->sr = std::atoi(argv[++i]);
      o->sc = std::atoi(argv[++i]);
    } else if (a == "--goal" && i + 2 < argc) {
      o->gr = std::atoi(argv[++i]);
      o->gc = std::atoi(argv[++i]);
    } else if (a == "--weights" && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      for (std::string w; std::getline(ss, w, ',');) o->weights.push_back(std::atof(w.c_str()));
    } else o->maps.push_back(a);
  }
  return !o->maps.empty() && o->clients >= 1 && o->plans >= 1;
}

// Phase 2: the maps, as one session on the server. Returns the session id ("" on failure).
std::string UploadSession(pb::PlannerService::Stub& stub, const BenchOptions& o,
                          std::vector<rescueplan::Grid>* grids) {
  for (const auto& m : o.maps) {
    auto g = rescueplan::ReadMovingAiMap(m);
    if (!g.ok()) {
      std::fprintf(stderr, "%s\n", g.status().ToString().c_str());
      return "";
    }
    grids->push_back(*g);
  }
  std::vector<double> weights = o.weights;
  if (weights.empty()) weights.assign(grids->size(), 1.0 / double(grids->size()));
  pb::CreateSessionRequest create;
  create.set_rows((*grids)[0].rows());
  create.set_cols((*grids)[0].cols());
  pb::CreateSessionResponse created;
  {
    grpc::ClientContext ctx;
    if (!stub.CreateSession(&ctx, create, &created).ok()) return "";
  }
  const std::string id = created.session().session_id();
  grpc::ClientContext ctx;
  pb::UploadHypothesesResponse resp;
  auto w = stub.UploadHypotheses(&ctx, &resp);
  for (std::size_t k = 0; k < grids->size(); ++k) {
    pb::UploadHypothesesRequest m;
    if (k == 0) m.set_session_id(id);
    m.mutable_hypothesis()->set_name("map" + std::to_string(k + 1));
    m.mutable_hypothesis()->set_weight(weights[k]);
    const auto& data = (*grids)[k].data();
    m.mutable_hypothesis()->set_cells(std::string(data.begin(), data.end()));
    w->Write(m);
  }
  w->WritesDone();
  grpc::Status st = w->Finish();
  if (!st.ok()) {
    std::fprintf(stderr, "upload: %s\n", st.error_message().c_str());
    return "";
  }
  return id;
}

struct BenchResult {
  std::vector<double> latencies_ms;  // Sorted.
  double wall_seconds = 0;
  double core_seconds = 0;  // Sum of the responses' core Plan seconds.
  int failures = 0;
};

// Phase 3: `plans` Plan calls from `clients` threads, each with its own channel.
BenchResult RunClients(const std::string& address, const pb::PlanRequest& req, int clients,
                       int plans) {
  std::atomic<int> next{0}, failures{0};
  std::vector<std::vector<double>> latencies(static_cast<std::size_t>(clients));
  double core_seconds_sum = 0;
  std::mutex mu;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      auto own = pb::PlannerService::NewStub(
          grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
      double core = 0;
      while (next.fetch_add(1) < plans) {
        grpc::ClientContext ctx;
        pb::PlanResponse resp;
        const auto s = std::chrono::steady_clock::now();
        grpc::Status st = own->Plan(&ctx, req, &resp);
        latencies[std::size_t(c)].push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s)
                .count());
        if (!st.ok()) failures++;
        core += resp.seconds();
      }
      std::lock_guard<std::mutex> lock(mu);
      core_seconds_sum += core;
    });
  for (auto& t : threads) t.join();
  BenchResult r;
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (auto& l : latencies) r.latencies_ms.insert(r.latencies_ms.end(), l.begin(), l.end());
  std::sort(r.latencies_ms.begin(), r.latencies_ms.end());
  r.core_seconds = core_seconds_sum;
  r.failures = failures.load();
  return r;
}

// Phase 4: throughput and latency percentiles.
void PrintResult(const BenchOptions& o, std::size_t maps, int workers, const BenchResult& r) {
  const auto& all = r.latencies_ms;
  auto pct = [&](double p) { return all[std::min(all.size() - 1, std::size_t(p * all.size()))]; };
  std::printf("maps=%zu clients=%d plans=%d baselines=%d workers=%d failures=%d\n", maps, o.clients,
              o.plans, o.baselines ? 1 : 0, workers, r.failures);
  std::printf(
      "throughput %.1f plans/s; latency ms p50 %.3f p90 %.3f p99 %.3f; core Plan mean %.3f ms\n",
      double(o.plans) / r.wall_seconds, pct(0.5), pct(0.9), pct(0.99),
      r.core_seconds / double(o.plans) * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  BenchOptions o;
  if (!ParseArgs(argc, argv, &o)) {
    std::fprintf(stderr,
                 "usage: %s [--clients C] [--plans N] [--baselines] [--weights w,..] "
                 "[--start r c] [--goal r c] MAP...\n",
                 argv[0]);
    return 2;
  }
  auto server = rescueplan::bench::StartBenchServer(rescueplan::server::ServerConfig());
  if (!server) return 1;
  auto stub = pb::PlannerService::NewStub(
      grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  std::vector<rescueplan::Grid> grids;
  const std::string id = UploadSession(*stub, o, &grids);
  if (id.empty()) return 1;
  pb::PlanRequest req;
  req.set_session_id(id);
  req.mutable_start()->set_row(o.sr);
  req.mutable_start()->set_col(o.sc);
  req.mutable_goal()->set_row(o.gr);
  req.mutable_goal()->set_col(o.gc);
  req.set_include_baselines(o.baselines);
  const BenchResult r = RunClients(server->address(), req, o.clients, o.plans);
  PrintResult(o, grids.size(), server->service().workers(), r);
  server->Shutdown(std::chrono::milliseconds(0));
  return r.failures == 0 ? 0 : 1;
}
