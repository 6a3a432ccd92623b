// ServerConfig: every setting of rescueplan-server, from command-line flags with a matching
// environment variable each (RESCUEPLAN_LISTEN for --listen, ...), for containers. A flag given
// on the command line wins over its environment variable. Bad values are rejected with a message
// naming the flag, never clamped.
//
// Thread-safety: a plain value, read-only once the server runs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/status.h"

namespace rescueplan::server {

struct ServerConfig {
  // host:port to listen on. Port 0 picks a free port (see port_file). Default 127.0.0.1:50051
  // (loopback only; pass 0.0.0.0:50051 to serve other machines, e.g. in a container).
  std::string listen = "127.0.0.1:50051";
  // When not empty, the bound port is written to this file (decimal, newline) once the server
  // listens: tests start the server on port 0 and read it back.
  std::string port_file;
  // host:port of the HTTP/JSON API and browser console (http_gateway.h). Empty (the default)
  // means off; scripts/serve.sh passes 127.0.0.1:8080. Port 0 picks a free port (see
  // http_port_file).
  std::string http_listen;
  // When not empty, the bound HTTP port is written to this file once the gateway listens.
  std::string http_port_file;

  // Most cells (rows * cols) of one session's grid. Default 4,194,304 (2048 x 2048).
  std::int64_t max_cells = 4'194'304;
  // Most hypotheses per session, 1 .. 64 (the core's limit). Default 64.
  int max_hypotheses = 64;
  // Most live sessions. Default 1000.
  int max_sessions = 1000;
  // Most bytes all sessions' map sets may hold together (MapSet::MemoryBytes). Default 1 GiB.
  std::int64_t max_memory_bytes = std::int64_t(1) << 30;
  // Largest gRPC message the server receives or sends, bytes. Default 64 MiB.
  int max_message_bytes = 64 << 20;
  // Plan / evaluate / generate time budget when the request gives none, milliseconds. Default 30 s.
  std::int64_t default_plan_ms = 30'000;
  // Largest time budget a request may ask for, milliseconds. Default 300 s.
  std::int64_t max_plan_ms = 300'000;
  // Largest exact_state_budget a request may ask for (states). Default 16,000,000.
  std::uint64_t max_exact_states = 16'000'000;
  // Idle time-to-live of a session when CreateSession gives none, seconds. Default 3600.
  std::int64_t session_ttl_s = 3600;
  // Largest TTL a session may ask for, seconds. Default 86400 (one day).
  std::int64_t max_session_ttl_s = 86'400;
  // Period of the sweep that deletes expired sessions, milliseconds (expiry is also checked
  // lazily on every access). Default 10,000.
  std::int64_t sweep_interval_ms = 10'000;
  // Threads that run CPU-bound work (plans, evaluations, generation, upload commits). 0 means one
  // per hardware thread. Default 0.
  int workers = 0;
  // Most jobs waiting for a worker; more fail with RESOURCE_EXHAUSTED. Default 256.
  int max_queued_jobs = 256;
  // On SIGTERM / SIGINT, how long in-flight calls may run before they are cancelled, seconds.
  // Default 10.
  double shutdown_grace_s = 10.0;
  // spdlog level: trace, debug, info, warn, error, critical, off. Default info.
  std::string log_level = "info";
};

// Parses argv (and the environment). On --help / --version, prints to stdout, sets *exit_now and
// returns OK. kInvalidArgument names the bad flag.
Status ParseConfig(int argc, const char* const* argv, ServerConfig* config, bool* exit_now,
                   int* exit_code);

// Checks the ranges of every field (kInvalidArgument naming the flag).
Status ValidateConfig(const ServerConfig& config);

}  // namespace rescueplan::server
