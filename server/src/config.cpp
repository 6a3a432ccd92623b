// Flags and environment variables of rescueplan-server (CLI11; every option has an envname).
#include "rescueplan/server/config.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "rescueplan/core/map_set.h"
#include "rescueplan/server/store/store_factory.h"

namespace rescueplan::server {

namespace {

// ParseConfig's flags in groups, in --help order.

// Where the server listens and reports its ports.
void AddNetworkFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--listen", c.listen, "host:port to listen on (port 0: pick a free port)")
      ->envname("RESCUEPLAN_LISTEN")
      ->capture_default_str();
  app.add_option("--port-file", c.port_file, "write the bound port to this file once listening")
      ->envname("RESCUEPLAN_PORT_FILE");
  app.add_option("--http-listen", c.http_listen,
                 "host:port of the HTTP/JSON API and browser console (empty: off)")
      ->envname("RESCUEPLAN_HTTP_LISTEN");
  app.add_option("--http-port-file", c.http_port_file,
                 "write the bound HTTP port to this file once listening")
      ->envname("RESCUEPLAN_HTTP_PORT_FILE");
}

// The HTTP gateway's browser safety and connection limits (docs/http.md).
void AddHttpFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--http-allowed-hosts", c.http_allowed_hosts,
                 "comma-separated names the Host header may name besides the listen host and "
                 "localhost (name or name:port)")
      ->envname("RESCUEPLAN_HTTP_ALLOWED_HOSTS");
  app.add_option("--http-allowed-origins", c.http_allowed_origins,
                 "comma-separated origins (scheme://host[:port]) that may send POST/DELETE "
                 "requests besides the gateway's own")
      ->envname("RESCUEPLAN_HTTP_ALLOWED_ORIGINS");
  app.add_option("--http-threads", c.http_threads, "threads serving HTTP API requests")
      ->envname("RESCUEPLAN_HTTP_THREADS")
      ->capture_default_str();
  app.add_option("--http-max-event-streams", c.http_max_event_streams,
                 "most open HTTP event streams (each on a thread of its own)")
      ->envname("RESCUEPLAN_HTTP_MAX_EVENT_STREAMS")
      ->capture_default_str();
  app.add_option("--http-max-connections", c.http_max_connections, "most open HTTP connections")
      ->envname("RESCUEPLAN_HTTP_MAX_CONNECTIONS")
      ->capture_default_str();
  app.add_option("--http-header-timeout-ms", c.http_header_timeout_ms,
                 "a request head must arrive within this time of its first byte (else 408)")
      ->envname("RESCUEPLAN_HTTP_HEADER_TIMEOUT_MS")
      ->capture_default_str();
  app.add_option("--http-body-timeout-ms", c.http_body_timeout_ms,
                 "longest pause within a request body (else 408)")
      ->envname("RESCUEPLAN_HTTP_BODY_TIMEOUT_MS")
      ->capture_default_str();
  app.add_option("--http-idle-timeout-ms", c.http_idle_timeout_ms,
                 "an HTTP connection without a request is closed after this time")
      ->envname("RESCUEPLAN_HTTP_IDLE_TIMEOUT_MS")
      ->capture_default_str();
  app.add_option("--http-keep-alive-requests", c.http_keep_alive_requests,
                 "most requests on one HTTP connection")
      ->envname("RESCUEPLAN_HTTP_KEEP_ALIVE_REQUESTS")
      ->capture_default_str();
}

// Where sessions live.
void AddStoreFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--store", c.store,
                 "where sessions live: memory, sqlite:PATH or redis://HOST:PORT[/DB]")
      ->envname("RESCUEPLAN_STORE")
      ->capture_default_str();
  app.add_option("--store-probe-interval-ms", c.store_probe_interval_ms,
                 "period of the session-store health probe, milliseconds")
      ->envname("RESCUEPLAN_STORE_PROBE_INTERVAL_MS")
      ->capture_default_str();
  app.add_option("--store-timeout-ms", c.store_timeout_ms,
                 "Redis: most milliseconds one connect, send or reply may wait (then UNAVAILABLE)")
      ->envname("RESCUEPLAN_STORE_TIMEOUT_MS")
      ->capture_default_str();
  app.add_option("--sqlite-reserve-bytes", c.sqlite_reserve_bytes,
                 "SQLite: disk bytes kept in PATH-reserve so deletes work on a full disk (0: none)")
      ->envname("RESCUEPLAN_SQLITE_RESERVE_BYTES")
      ->capture_default_str();
}

// What one request or session may ask for (api::Limits) and the gRPC message size.
void AddLimitFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--max-cells", c.limits.max_cells,
                 "most cells (rows * cols) of one session's grid")
      ->envname("RESCUEPLAN_MAX_CELLS")
      ->capture_default_str();
  app.add_option("--max-hypotheses", c.limits.max_hypotheses, "most hypotheses per session (1..64)")
      ->envname("RESCUEPLAN_MAX_HYPOTHESES")
      ->capture_default_str();
  app.add_option("--max-sessions", c.limits.max_sessions, "most live sessions")
      ->envname("RESCUEPLAN_MAX_SESSIONS")
      ->capture_default_str();
  app.add_option("--max-sessions-per-tenant", c.max_sessions_per_tenant,
                 "most live sessions of one tenant (0: half of --max-sessions with "
                 "--auth-tokens-file, no quota without)")
      ->envname("RESCUEPLAN_MAX_SESSIONS_PER_TENANT")
      ->capture_default_str();
  app.add_option("--max-memory-bytes-per-tenant", c.max_memory_bytes_per_tenant,
                 "most bytes one tenant's sessions may hold (0: half of --max-memory-bytes with "
                 "--auth-tokens-file, no quota without)")
      ->envname("RESCUEPLAN_MAX_MEMORY_BYTES_PER_TENANT")
      ->capture_default_str();
  app.add_option("--max-memory-bytes", c.limits.max_memory_bytes,
                 "most bytes all sessions' map sets may hold together")
      ->envname("RESCUEPLAN_MAX_MEMORY_BYTES")
      ->capture_default_str();
  app.add_option("--max-message-bytes", c.max_message_bytes,
                 "largest gRPC message received or sent, bytes")
      ->envname("RESCUEPLAN_MAX_MESSAGE_BYTES")
      ->capture_default_str();
  app.add_option("--default-plan-ms", c.limits.default_plan_ms,
                 "time budget of a plan / evaluation / generation when the request gives none")
      ->envname("RESCUEPLAN_DEFAULT_PLAN_MS")
      ->capture_default_str();
  app.add_option("--max-plan-ms", c.limits.max_plan_ms, "largest time budget a request may ask for")
      ->envname("RESCUEPLAN_MAX_PLAN_MS")
      ->capture_default_str();
  app.add_option("--max-exact-states", c.limits.max_exact_states,
                 "largest exact_state_budget a request may ask for")
      ->envname("RESCUEPLAN_MAX_EXACT_STATES")
      ->capture_default_str();
  app.add_option("--session-ttl-s", c.limits.default_ttl_s,
                 "idle time-to-live of a session when CreateSession gives none, seconds")
      ->envname("RESCUEPLAN_SESSION_TTL_S")
      ->capture_default_str();
  app.add_option("--max-session-ttl-s", c.limits.max_ttl_s, "largest TTL a session may ask for")
      ->envname("RESCUEPLAN_MAX_SESSION_TTL_S")
      ->capture_default_str();
}

// Background sweeps, the worker pool and shutdown.
void AddWorkerFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--sweep-interval-ms", c.sweep_interval_ms,
                 "period of the expired-session sweep, milliseconds")
      ->envname("RESCUEPLAN_SWEEP_INTERVAL_MS")
      ->capture_default_str();
  app.add_option("--workers", c.workers,
                 "threads for plans and other CPU-bound work (0: one per hardware thread)")
      ->envname("RESCUEPLAN_WORKERS")
      ->capture_default_str();
  app.add_option("--max-queued-jobs", c.max_queued_jobs,
                 "most jobs waiting for a worker (more: RESOURCE_EXHAUSTED)")
      ->envname("RESCUEPLAN_MAX_QUEUED_JOBS")
      ->capture_default_str();
  app.add_option("--shutdown-grace-s", c.shutdown_grace_s,
                 "on SIGTERM/SIGINT, seconds in-flight calls may run before they are cancelled")
      ->envname("RESCUEPLAN_SHUTDOWN_GRACE_S")
      ->capture_default_str();
}

// The mission loop: the belief, WatchSession and the replanning cache.
void AddMissionFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--max-observed-cells", c.limits.max_observed_cells,
                 "most cells one session's belief may know (Observe past it: RESOURCE_EXHAUSTED)")
      ->envname("RESCUEPLAN_MAX_OBSERVED_CELLS")
      ->capture_default_str();
  app.add_option("--watch-queue-events", c.watch_queue_events,
                 "most events a WatchSession subscriber may have waiting before it is ended")
      ->envname("RESCUEPLAN_WATCH_QUEUE_EVENTS")
      ->capture_default_str();
  app.add_option("--replan-cache-entries", c.replan_cache_entries,
                 "most entries of the fast-replanning cache (0: off)")
      ->envname("RESCUEPLAN_REPLAN_CACHE_ENTRIES")
      ->capture_default_str();
}

// Logging.
void AddLogFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--log-level", c.log_level, "trace, debug, info, warn, error, critical or off")
      ->envname("RESCUEPLAN_LOG_LEVEL")
      ->capture_default_str();
}

// Tokens, TLS, reflection and the insecure-listen override (ValidateSecurity).
void AddSecurityFlags(CLI::App& app, ServerConfig& c) {
  app.add_option("--auth-tokens-file", c.auth_tokens_file,
                 "lines 'SHA256_HEX TENANT': calls need 'authorization: Bearer <token>'")
      ->envname("RESCUEPLAN_AUTH_TOKENS_FILE");
  app.add_option("--tls-cert-file", c.tls_cert_file, "PEM server certificate chain (enables TLS)")
      ->envname("RESCUEPLAN_TLS_CERT_FILE");
  app.add_option("--tls-key-file", c.tls_key_file, "PEM private key of --tls-cert-file")
      ->envname("RESCUEPLAN_TLS_KEY_FILE");
  app.add_option("--tls-client-ca-file", c.tls_client_ca_file,
                 "PEM CA bundle: clients must present a certificate it signed (mutual TLS)")
      ->envname("RESCUEPLAN_TLS_CLIENT_CA_FILE");
  app.add_option("--reflection", c.reflection, "serve gRPC server reflection (true/false)")
      ->envname("RESCUEPLAN_REFLECTION")
      ->capture_default_str();
  app.add_flag("--allow-insecure", c.allow_insecure,
               "allow a non-loopback --listen without TLS and tokens")
      ->envname("RESCUEPLAN_ALLOW_INSECURE");
}

}  // namespace

Status ParseConfig(int argc, const char* const* argv, ServerConfig* config, bool* exit_now,
                   int* exit_code) {
  *exit_now = false;
  *exit_code = 0;
  ServerConfig& c = *config;
  CLI::App app{
      "rescueplan-server: the multi-map planning service (gRPC, package rescueplan.v1).\n"
      "Every flag can also be set by the environment variable shown after it; a flag on the\n"
      "command line wins. Sessions live in memory unless --store names SQLite or Redis.",
      "rescueplan-server"};
  app.set_version_flag("--version", "rescueplan-server " RESCUEPLAN_VERSION);
  AddNetworkFlags(app, c);
  AddHttpFlags(app, c);
  AddStoreFlags(app, c);
  AddLimitFlags(app, c);
  AddWorkerFlags(app, c);
  AddMissionFlags(app, c);
  AddLogFlags(app, c);
  AddSecurityFlags(app, c);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    *exit_now = true;
    *exit_code = app.exit(e);
    return Status::Ok();
  } catch (const CLI::CallForVersion& e) {
    *exit_now = true;
    *exit_code = app.exit(e);
    return Status::Ok();
  } catch (const CLI::ParseError& e) {
    return Status::InvalidArgument(e.what());
  }
  return ValidateConfig(c);
}

Status ValidateConfig(const ServerConfig& c) {
  auto bad = [](const std::string& flag, const std::string& rule, auto value) {
    std::ostringstream os;
    os << flag << " must be " << rule << ", got " << value;
    return Status::InvalidArgument(os.str());
  };
  if (c.listen.empty() || c.listen.find(':') == std::string::npos)
    return bad("--listen", "host:port", "'" + c.listen + "'");
  if (!c.http_listen.empty() && c.http_listen.find(':') == std::string::npos)
    return bad("--http-listen", "host:port or empty", "'" + c.http_listen + "'");
  if (c.http_threads < 1) return bad("--http-threads", ">= 1", c.http_threads);
  if (c.http_max_event_streams < 1)
    return bad("--http-max-event-streams", ">= 1", c.http_max_event_streams);
  if (c.http_max_connections < 1)
    return bad("--http-max-connections", ">= 1", c.http_max_connections);
  if (c.http_header_timeout_ms < 1)
    return bad("--http-header-timeout-ms", ">= 1", c.http_header_timeout_ms);
  if (c.http_body_timeout_ms < 1)
    return bad("--http-body-timeout-ms", ">= 1", c.http_body_timeout_ms);
  if (c.http_idle_timeout_ms < 1)
    return bad("--http-idle-timeout-ms", ">= 1", c.http_idle_timeout_ms);
  if (c.http_keep_alive_requests < 1)
    return bad("--http-keep-alive-requests", ">= 1", c.http_keep_alive_requests);
  if (Result<StoreSpec> store = ParseStoreSpec(c.store); !store.ok()) return store.status();
  if (c.store_probe_interval_ms < 1)
    return bad("--store-probe-interval-ms", ">= 1", c.store_probe_interval_ms);
  if (c.store_timeout_ms < 1 || c.store_timeout_ms > 600'000)
    return bad("--store-timeout-ms", "in 1..600000", c.store_timeout_ms);
  if (c.sqlite_reserve_bytes < 0)
    return bad("--sqlite-reserve-bytes", ">= 0", c.sqlite_reserve_bytes);
  if (c.limits.max_cells < 1 || c.limits.max_cells > api::kMaxAddressableCells)
    return bad("--max-cells",
               "in 1.." + std::to_string(api::kMaxAddressableCells) +
                   " (a cell index is a 32-bit int, so no grid may have more cells)",
               c.limits.max_cells);
  if (c.limits.max_hypotheses < 1 || c.limits.max_hypotheses > kMaxHypotheses)
    return bad("--max-hypotheses", "in 1..64", c.limits.max_hypotheses);
  if (c.limits.max_sessions < 1) return bad("--max-sessions", ">= 1", c.limits.max_sessions);
  if (c.limits.max_memory_bytes < 1)
    return bad("--max-memory-bytes", ">= 1", c.limits.max_memory_bytes);
  if (c.max_sessions_per_tenant < 0 || c.max_sessions_per_tenant > c.limits.max_sessions)
    return bad("--max-sessions-per-tenant", "in 0..--max-sessions (0: the default)",
               c.max_sessions_per_tenant);
  if (c.max_memory_bytes_per_tenant < 0 ||
      c.max_memory_bytes_per_tenant > c.limits.max_memory_bytes)
    return bad("--max-memory-bytes-per-tenant", "in 0..--max-memory-bytes (0: the default)",
               c.max_memory_bytes_per_tenant);
  if (c.max_message_bytes < 1024) return bad("--max-message-bytes", ">= 1024", c.max_message_bytes);
  if (c.limits.default_plan_ms < 1)
    return bad("--default-plan-ms", ">= 1", c.limits.default_plan_ms);
  if (c.limits.max_plan_ms < c.limits.default_plan_ms)
    return bad("--max-plan-ms", ">= --default-plan-ms", c.limits.max_plan_ms);
  if (c.limits.max_exact_states < 1)
    return bad("--max-exact-states", ">= 1", c.limits.max_exact_states);
  if (c.limits.default_ttl_s < 1) return bad("--session-ttl-s", ">= 1", c.limits.default_ttl_s);
  if (c.limits.max_ttl_s < c.limits.default_ttl_s)
    return bad("--max-session-ttl-s", ">= --session-ttl-s", c.limits.max_ttl_s);
  if (c.sweep_interval_ms < 1) return bad("--sweep-interval-ms", ">= 1", c.sweep_interval_ms);
  if (c.workers < 0) return bad("--workers", ">= 0", c.workers);
  if (c.max_queued_jobs < 1) return bad("--max-queued-jobs", ">= 1", c.max_queued_jobs);
  if (!std::isfinite(c.shutdown_grace_s) || c.shutdown_grace_s < 0)
    return bad("--shutdown-grace-s", "finite and >= 0", c.shutdown_grace_s);
  if (c.limits.max_observed_cells < 1)
    return bad("--max-observed-cells", ">= 1", c.limits.max_observed_cells);
  if (c.watch_queue_events < 1) return bad("--watch-queue-events", ">= 1", c.watch_queue_events);
  if (c.replan_cache_entries < 0)
    return bad("--replan-cache-entries", ">= 0", c.replan_cache_entries);
  static const char* kLevels[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
  bool known = false;
  for (const char* l : kLevels) known = known || c.log_level == l;
  if (!known)
    return bad("--log-level", "one of trace/debug/info/warn/error/critical/off",
               "'" + c.log_level + "'");
  return ValidateSecurity(c);
}

int EffectiveMaxSessionsPerTenant(const ServerConfig& c) {
  if (c.max_sessions_per_tenant > 0) return c.max_sessions_per_tenant;
  return c.auth_tokens_file.empty() ? 0 : std::max(1, c.limits.max_sessions / 2);
}

std::int64_t EffectiveMaxMemoryBytesPerTenant(const ServerConfig& c) {
  if (c.max_memory_bytes_per_tenant > 0) return c.max_memory_bytes_per_tenant;
  return c.auth_tokens_file.empty() ? 0 : std::max<std::int64_t>(1, c.limits.max_memory_bytes / 2);
}

bool IsLoopbackListen(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8, written as a dotted quad.
  unsigned a = 0, b = 0, c = 0, d = 0;
  char tail = 0;
  if (std::sscanf(host.c_str(), "%u.%u.%u.%u%c", &a, &b, &c, &d, &tail) == 4)
    return a == 127 && b < 256 && c < 256 && d < 256;
  return false;
}

Status ValidateSecurity(const ServerConfig& c) {
  if (c.tls_cert_file.empty() != c.tls_key_file.empty())
    return Status::InvalidArgument(
        "--tls-cert-file and --tls-key-file go together: give both or "
        "neither");
  const bool tls = !c.tls_cert_file.empty();
  if (!c.tls_client_ca_file.empty() && !tls)
    return Status::InvalidArgument("--tls-client-ca-file needs --tls-cert-file and --tls-key-file");
  const bool tokens = !c.auth_tokens_file.empty();
  if (!IsLoopbackListen(c.listen) && !(tls && tokens) && !c.allow_insecure)
    return Status::InvalidArgument(
        "--listen " + c.listen + " is not a loopback address, and the server would run " +
        std::string(tls ? "" : "without TLS (--tls-cert-file, --tls-key-file)") +
        (tls || tokens ? "" : " and ") +
        std::string(tokens ? "" : "without tokens (--auth-tokens-file)") +
        ": anyone who reaches the port could read and change every session. Configure both, "
        "or pass --allow-insecure to accept that");
  // The HTTP gateway reaches the same sessions, so the same rule holds for --http-listen.
  if (!c.http_listen.empty() && !IsLoopbackListen(c.http_listen) && !(tls && tokens) &&
      !c.allow_insecure)
    return Status::InvalidArgument(
        "--http-listen " + c.http_listen + " is not a loopback address, and the HTTP API would " +
        "run without TLS and tokens (--tls-cert-file, --tls-key-file, --auth-tokens-file): " +
        "anyone who reaches the port could read and change every session. Configure them, or " +
        "pass --allow-insecure to accept that");
  return Status::Ok();
}

}  // namespace rescueplan::server
