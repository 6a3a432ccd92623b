// rescueplan-server: parses flags / environment, starts the service, waits for SIGTERM or SIGINT,
// then shuts down gracefully and exits 0.
//
// Signals are blocked in every thread (the mask is set before any thread starts) and taken by
// sigwait in main, so no work happens inside a signal handler.
#include <signal.h>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "rescueplan/server/config.h"
#include "rescueplan/server/http/http_gateway.h"
#include "rescueplan/server/server.h"

namespace {

bool WritePortFile(const std::string& path, int port) {
  // Write then rename, so a reader never sees a half-written file.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return false;
    out << port << "\n";
    if (!out) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  rescueplan::server::ServerConfig config;
  bool exit_now = false;
  int exit_code = 0;
  rescueplan::Status parsed =
      rescueplan::server::ParseConfig(argc, argv, &config, &exit_now, &exit_code);
  if (!parsed.ok()) {
    std::cerr << "rescueplan-server: " << parsed.message() << "\n(see --help)\n";
    return 2;
  }
  if (exit_now) return exit_code;

  auto logger = spdlog::stderr_color_mt("rescueplan");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  auto server = rescueplan::server::PlannerServer::Start(config);
  if (!server.ok()) {
    spdlog::critical("{}", server.status().message());
    return 1;
  }
  spdlog::info("rescueplan-server listening on {}", (*server)->address());
  spdlog::info(
      "limits: max_cells={} max_hypotheses={} max_sessions={} max_memory_bytes={} "
      "max_message_bytes={} plan_ms default={} max={} session_ttl_s={} workers={}",
      config.limits.max_cells, config.limits.max_hypotheses, config.limits.max_sessions,
      config.limits.max_memory_bytes, config.max_message_bytes, config.limits.default_plan_ms,
      config.limits.max_plan_ms, config.limits.default_ttl_s, (*server)->service().workers());
  if (!config.port_file.empty() && !WritePortFile(config.port_file, (*server)->port())) {
    spdlog::critical("could not write the port file '{}'", config.port_file);
    (*server)->Shutdown(std::chrono::milliseconds(0));
    return 1;
  }
  // --- HTTP gateway: started after, and stopped before, the gRPC server. ---
  std::unique_ptr<rescueplan::server::HttpGateway> http;
  if (!config.http_listen.empty()) {
    // The server's certificate, key, client CA, tokens file, message size and --http-* flags.
    const auto options = rescueplan::server::HttpGatewayOptionsFrom(config);
    auto started = rescueplan::server::HttpGateway::Start(options, (*server)->grpc_server());
    if (!started.ok()) {
      spdlog::critical("{}", started.status().message());
      (*server)->Shutdown(std::chrono::milliseconds(0));
      return 1;
    }
    http = std::move(started).value();
    if (!config.http_port_file.empty() && !WritePortFile(config.http_port_file, http->port())) {
      spdlog::critical("could not write the HTTP port file '{}'", config.http_port_file);
      http->Shutdown(std::chrono::milliseconds(0));
      (*server)->Shutdown(std::chrono::milliseconds(0));
      return 1;
    }
    spdlog::info("HTTP API on {}; console: {}", http->address(), http->console_url());
  }
  // --- end HTTP gateway ---

  int sig = 0;
  sigwait(&signals, &sig);
  const auto grace = std::chrono::milliseconds(std::llround(config.shutdown_grace_s * 1000));
  spdlog::info("received {}; no new calls, in-flight calls have {} ms to finish",
               sig == SIGTERM ? "SIGTERM" : "SIGINT", grace.count());
  // The gateway first, so no call starts on the in-process channel later; both share the grace.
  const auto grace_end = std::chrono::steady_clock::now() + grace;
  if (http) http->Shutdown(grace);
  (*server)->Shutdown(
      std::max(std::chrono::milliseconds(0), std::chrono::duration_cast<std::chrono::milliseconds>(
                                                 grace_end - std::chrono::steady_clock::now())));
  spdlog::info("rescueplan-server stopped");
  return 0;
}
