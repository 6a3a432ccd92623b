// The in-process PlannerServer of the service benchmarks (service_bench, store_bench,
// mission_bench). Header-only, bench code.
#pragma once

#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <utility>

#include "rescueplan/server/server.h"

namespace rescueplan::bench {

// Starts a server with `config`, but on 127.0.0.1:0 (a free port: see PlannerServer::address)
// and logging warnings only, so the log does not weigh on the figures. Null, after printing
// why, when it cannot start.
inline std::unique_ptr<server::PlannerServer> StartBenchServer(server::ServerConfig config) {
  spdlog::set_level(spdlog::level::warn);
  config.listen = "127.0.0.1:0";
  config.log_level = "warn";
  Result<std::unique_ptr<server::PlannerServer>> started = server::PlannerServer::Start(config);
  if (!started.ok()) {
    std::fprintf(stderr, "%s\n", started.status().ToString().c_str());
    return nullptr;
  }
  return std::move(started).value();
}

}  // namespace rescueplan::bench
