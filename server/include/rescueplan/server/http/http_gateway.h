// HttpGateway: the second listener of rescueplan-server (--http-listen). It serves the HTTP/JSON
// API (http_api.h: the same RPCs, reached through the gRPC server's in-process channel, so the
// same handlers, limits, tokens and error mapping apply), GET /healthz (grpc.health.v1 through
// the same channel), GET /v1/capabilities (the route list) and the browser console (GET / and
// /console/*, files compiled into the binary). HTTP framing is cpp-httplib's (Debian's
// libcpp-httplib-dev), never hand-written. With a certificate and key it serves HTTPS.
//
// Shutdown order matters: Shutdown the gateway before the gRPC server, so no call starts on the
// in-process channel once the server stops (gRPC 1.51 crashes on such a call).
//
// Thread-safety: Start, Shutdown and the destructor from one controlling thread; requests are
// served on the gateway's own thread pool.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/core/status.h"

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
  // Threads serving HTTP connections; each call in flight holds one. Default 8.
  int threads = 8;
};

class HttpGateway {
 public:
  // Binds and starts serving; `server` must outlive the gateway. kInvalidArgument for a bad
  // listen address or TLS setting, kFailedPrecondition when the address cannot be bound.
  static Result<std::unique_ptr<HttpGateway>> Start(const HttpGatewayOptions& options,
                                                    grpc::Server& server);
  ~HttpGateway();  // Shuts down at once if Shutdown was not called.

  int port() const;
  // "127.0.0.1:8080": the listen host with the bound port.
  const std::string& address() const;
  // "http://127.0.0.1:8080/" (https with TLS): where the console is.
  std::string console_url() const;

  // Refuses new requests (503 UNAVAILABLE), lets calls in flight run for up to `grace`, cancels
  // the rest, waits for them, then closes the listener. Idempotent.
  void Shutdown(std::chrono::milliseconds grace);

 private:
  struct Impl;
  explicit HttpGateway(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescueplan::server
