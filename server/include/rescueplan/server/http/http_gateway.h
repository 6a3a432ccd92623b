// HttpGateway: the second listener of rescueplan-server (--http-listen). It serves the HTTP/JSON
// API (http_api.h: the same RPCs, reached through the gRPC server's in-process channel, so the
// same handlers, limits, tokens and error mapping apply), GET /healthz (grpc.health.v1 through
// the same channel), GET /v1/capabilities (the route list) and the browser console (GET / and
// /console/*, files compiled into the binary). Request parsing and response writing are
// cpp-httplib's (Debian's libcpp-httplib-dev); the connections under it (timeouts, keep-alive,
// the lanes that keep slow clients, event streams and health apart) are http_connections.h's.
// With a certificate and key it serves HTTPS.
//
// Before a route's handler runs (and before any body is read) every request passes the gate
// (docs/http.md, "Browser safety" and "Errors"), in this order:
//   1. Host: an IP literal of a wildcard listen, the listen host, localhost / 127.0.0.1 / [::1],
//      or a name of --http-allowed-hosts; else 403 (DNS rebinding).
//   2. Origin, on POST / PUT / PATCH / DELETE: absent (curl), this server's own origin, or one of
//      --http-allowed-origins; else 403 (cross-site requests).
//   3. The route: an unknown path is 404, a known path with another method 405 with Allow.
//   4. With tokens, on API routes: a valid `Authorization: Bearer <token>`, else 401 (and the
//      connection is closed without reading the body).
//   5. The body's framing: Content-Length or chunked (neither: no body), no Content-Encoding, a
//      JSON Content-Type when the body is not empty (else 415), at most max_body_bytes (413).
// `Expect: 100-continue` runs the same gate before the client sends its body.
//
// Every error, whoever finds it, is written by one function (JsonErrorBody in http_call.h):
// {"error":{"code":<HTTP status>,"status":"<gRPC code name>","message":"..."}}, keys in that order.
//
// Shutdown order matters: Shutdown the gateway before the gRPC server, so no call starts on the
// in-process channel once the server stops (gRPC 1.51 crashes on such a call).
//
// Thread-safety: Start, Shutdown and the destructor from one controlling thread; requests are
// served on the gateway's own threads.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "rescueplan/core/status.h"
#include "rescueplan/server/config.h"

namespace rescueplan::server {

struct HttpGatewayOptions {
  // host:port to listen on ("127.0.0.1:8080"; port 0 picks a free port, see HttpGateway::port).
  std::string listen;
  // PEM certificate chain and private key: both set means HTTPS, both empty plain HTTP.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Optional PEM CA bundle: when set (with TLS), clients must present a certificate it signed.
  std::string tls_client_ca_file;
  // Largest request body, bytes (larger: 413). The server's max message size.
  std::size_t max_body_bytes = std::size_t(64) << 20;
  // Largest message on the in-process channel, bytes (the server's max message size).
  int max_message_bytes = 64 << 20;
  // Threads serving API requests (each call in flight holds one). Default 8 (--http-threads).
  int threads = 8;
  // Most open event streams (GET /v1/sessions/{id}/events), each on a thread of its own, never a
  // request thread; one more is 429. Default 64 (--http-max-event-streams).
  int max_event_streams = 64;
  // Tokens file (--auth-tokens-file): when set, API routes refuse a request without a valid
  // token with 401 before reading its body. Empty: no tokens.
  std::string auth_tokens_file;
  // Host names the Host header may name besides the defaults (see above): "name" (any port) or
  // "name:port" (--http-allowed-hosts).
  std::vector<std::string> allowed_hosts;
  // Origins that may send state-changing requests besides the server's own, as browsers write
  // them: "https://console.example:8443" (--http-allowed-origins).
  std::vector<std::string> allowed_origins;
  // http_connections.h's limits (--http-header-timeout-ms, --http-body-timeout-ms,
  // --http-idle-timeout-ms, --http-keep-alive-requests, --http-max-connections).
  std::chrono::milliseconds header_timeout{10'000};
  std::chrono::milliseconds body_timeout{10'000};
  std::chrono::milliseconds idle_timeout{5'000};
  int keep_alive_requests = 100;
  int max_connections = 512;
};

// The gateway's options from the server's flags (listen address, TLS files, tokens file, message
// size and every --http-* flag).
HttpGatewayOptions HttpGatewayOptionsFrom(const ServerConfig& config);

class HttpGateway {
 public:
  // Binds and starts serving; `server` must outlive the gateway. kInvalidArgument for a bad
  // listen address, TLS setting, tokens file or allowlist entry (naming its flag),
  // kFailedPrecondition when the address cannot be bound.
  static Result<std::unique_ptr<HttpGateway>> Start(const HttpGatewayOptions& options,
                                                    grpc::Server& server);
  ~HttpGateway();  // Shuts down at once if Shutdown was not called.

  int port() const;
  // "127.0.0.1:8080": the listen host with the bound port.
  const std::string& address() const;
  // "http://127.0.0.1:8080/" (https with TLS): where the console is.
  std::string console_url() const;

  // Bytes read from HTTP clients so far, of those the ones discarded unseen (sent after a refusal,
  // see http_connections.h), and the connections open now (tests, diagnostics).
  std::uint64_t bytes_received() const;
  std::uint64_t bytes_discarded() const;
  int open_connections() const;

  // Refuses new requests (503 UNAVAILABLE), lets calls in flight run for up to `grace`, cancels
  // the rest, waits for them, then closes the listener. Idempotent.
  void Shutdown(std::chrono::milliseconds grace);

 private:
  struct Impl;
  explicit HttpGateway(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescueplan::server
