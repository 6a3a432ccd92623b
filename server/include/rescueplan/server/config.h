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

#include "rescueplan/api/limits.h"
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
  // The HTTP gateway's browser safety and connection limits (http_gateway.h, docs/http.md):
  // comma-separated host names the Host header may name besides the listen host and localhost
  // ("name" for any port, "name:port"), and origins ("https://console.example:8443") that may
  // send state-changing requests besides the gateway's own. Default empty.
  std::string http_allowed_hosts;
  std::string http_allowed_origins;
  // Threads for API requests; most open event streams (each on a thread of its own); most open
  // connections. Defaults 8, 64, 512.
  int http_threads = 8;
  int http_max_event_streams = 64;
  int http_max_connections = 512;
  // A request head must arrive within http_header_timeout_ms of its first byte; a body may pause
  // at most http_body_timeout_ms; an idle connection is closed after http_idle_timeout_ms; at
  // most http_keep_alive_requests requests per connection. Defaults 10000, 10000, 5000, 100.
  std::int64_t http_header_timeout_ms = 10'000;
  std::int64_t http_body_timeout_ms = 10'000;
  std::int64_t http_idle_timeout_ms = 5'000;
  int http_keep_alive_requests = 100;

  // Where sessions live: "memory" (the default; lost on exit), "sqlite:PATH" (one durable file,
  // one server) or "redis://HOST:PORT[/DB]" (shared by replicas). See store_factory.h.
  std::string store = "memory";
  // Period of the session-store health probe, milliseconds: the health service reports
  // NOT_SERVING while the store cannot be reached. Default 1,000.
  std::int64_t store_probe_interval_ms = 1'000;
  // Redis: the most one connect, one send and one reply wait may take, milliseconds; then the
  // call fails with UNAVAILABLE naming the store (and the probe reports NOT_SERVING). 1 ..
  // 600,000. Default 1,000.
  std::int64_t store_timeout_ms = 1'000;
  // SQLite: bytes of disk kept allocated in PATH-reserve and given back when a delete finds the
  // disk full, so deletes work on a full disk. 0: none. Default 64 MiB.
  std::int64_t sqlite_reserve_bytes = std::int64_t(64) << 20;
  // Per-tenant quotas: the most live sessions one tenant may have, and the most bytes its
  // sessions may hold together (the bytes --max-memory-bytes counts). 0 (the default) means half
  // of --max-sessions / --max-memory-bytes when tokens are configured (several tenants), and no
  // quota without tokens (one anonymous tenant). See EffectiveMaxSessionsPerTenant.
  int max_sessions_per_tenant = 0;
  std::int64_t max_memory_bytes_per_tenant = 0;

  // What requests may ask for: --max-cells, --max-hypotheses, --max-sessions,
  // --max-memory-bytes, --max-exact-states, --default-plan-ms, --max-plan-ms, --session-ttl-s
  // (limits.default_ttl_s), --max-session-ttl-s (limits.max_ttl_s) and --max-observed-cells.
  // The defaults are
  // api::Limits' (the one place they are defined).
  api::Limits limits;
  // Largest gRPC message the server receives or sends, bytes. Default 64 MiB.
  int max_message_bytes = 64 << 20;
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

  // Security (docs/deploy.md, "TLS and tokens"). Tokens file: one `SHA256_HEX TENANT` line per
  // token (see auth.h); empty: no tokens, one anonymous tenant. Default empty.
  std::string auth_tokens_file;
  // PEM server certificate chain and private key: both or neither; when set the server speaks
  // TLS only. Default empty (plaintext).
  std::string tls_cert_file;
  std::string tls_key_file;
  // PEM CA bundle: when set, clients must present a certificate it signed (mutual TLS). Needs
  // the two above. Default empty.
  std::string tls_client_ca_file;
  // Serve gRPC server reflection (grpcurl without the .proto). Default true.
  bool reflection = true;
  // Allow a non-loopback --listen without TLS and tokens (an exposed plaintext, unauthenticated
  // server). Default false: such a server refuses to start.
  bool allow_insecure = false;
  // Most events one WatchSession subscriber may have waiting; one more ends its stream with
  // RESOURCE_EXHAUSTED. Default 64.
  int watch_queue_events = 64;
  // Most entries of the fast-replanning cache (per session, goal and move model distance fields
  // under a belief; their bytes are also reserved from the memory budget). 0 turns it off.
  // Default 16.
  int replan_cache_entries = 16;
};

// The per-tenant quotas in force: the flag when set, else half of the server's limit (at least 1)
// with --auth-tokens-file, else 0 (no quota: a server without tokens has one tenant).
int EffectiveMaxSessionsPerTenant(const ServerConfig& config);
std::int64_t EffectiveMaxMemoryBytesPerTenant(const ServerConfig& config);

// True when `listen`'s host is a loopback address (127.0.0.0/8, ::1, localhost).
bool IsLoopbackListen(const std::string& listen);

// Parses argv (and the environment). On --help / --version, prints to stdout, sets *exit_now and
// returns OK. kInvalidArgument names the bad flag.
Status ParseConfig(int argc, const char* const* argv, ServerConfig* config, bool* exit_now,
                   int* exit_code);

// Checks the ranges of every field (kInvalidArgument naming the flag), then ValidateSecurity.
Status ValidateConfig(const ServerConfig& config);
// The TLS flags' pairing, and the safe default: a non-loopback --listen needs TLS and tokens
// unless --allow-insecure (the message names --allow-insecure). Files are read in Start.
Status ValidateSecurity(const ServerConfig& config);

}  // namespace rescueplan::server
