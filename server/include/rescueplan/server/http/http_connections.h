// HttpTransport: the connections under the HTTP gateway. cpp-httplib still parses every request
// and writes every response (Server::process_request), but it no longer gives each connection a
// thread of its own for as long as the connection lives, which let 8 slow or idle clients block
// every route. Instead:
//
// - One accept thread (httplib's listen loop) hands each new socket to the hub.
// - The hub (one thread, epoll, non-blocking sockets) does the TLS handshake and reads the request
//   head (request line and headers) into a buffer of at most max_head_bytes, with deadlines: the
//   head must be complete within header_timeout of its first byte (else 408), a connection idle
//   between requests is closed after idle_timeout, a head larger than the buffer is 431. Waiting
//   connections hold no thread, only their buffer.
// - Once a head is complete the connection goes to one of three lanes (thread pools), chosen from
//   the request line by `lane_of`: requests (request_threads), event streams (stream_threads, so
//   open streams never take a request worker) and health (health_threads, so /healthz answers
//   while both others are busy). The lane thread runs httplib's process_request on a stream that
//   first yields the buffered bytes; body reads wait at most body_timeout each, and a body must
//   keep an average of kMinBodyBytesPerSecond after its first body_timeout.
// - After the response the connection goes back to the hub (keep-alive, at most
//   keep_alive_requests requests), or is closed. A request refused before its body was read
//   (HttpConnection::CloseAfterResponse) is half-closed and what the client still sends is read
//   and discarded (never kept) for at most kLingerTime and linger_bytes, so that the client reads
//   the refusal instead of a connection reset; then it is closed.
// - At most max_connections are open; one more evicts the connection that has waited longest for
//   its next request head, or, when every connection is busy, is answered 503 and closed.
//
// Thread-safety: Listen, Stop and the destructor from one controlling thread; handlers run on the
// lane threads; HttpConnection::Current is per thread; the counters are atomic.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "rescueplan/core/status.h"

namespace httplib {
class Server;
}

namespace rescueplan::server {

// The pool of threads that serves a request.
enum class HttpLane { kRequest = 0, kStream = 1, kHealth = 2 };

// A body slower than this on average (after its first body_timeout) is cut off with 408.
inline constexpr std::size_t kMinBodyBytesPerSecond = 64 << 10;
// How long a connection refused before its body was read may still send (discarded) before it
// is closed.
inline constexpr std::chrono::milliseconds kLingerTime{2000};

struct HttpTransportOptions {
  // PEM certificate chain and key: both set means HTTPS (TLS 1.2 or later), both empty plain HTTP.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Optional PEM CA bundle: clients must present a certificate it signed (mutual TLS).
  std::string tls_client_ca_file;
  // The request head (and the TLS handshake) must arrive within this time of its first byte.
  std::chrono::milliseconds header_timeout{10'000};
  // Longest wait for the next bytes of a body.
  std::chrono::milliseconds body_timeout{10'000};
  // A connection without a request in progress is closed after this long.
  std::chrono::milliseconds idle_timeout{5'000};
  // Longest wait for the client to take the next bytes of a response.
  std::chrono::milliseconds write_timeout{10'000};
  // Most requests on one connection.
  int keep_alive_requests = 100;
  // Most open connections.
  int max_connections = 512;
  // Threads of each lane (started as needed, up to these counts).
  int request_threads = 8;
  int stream_threads = 64;
  int health_threads = 2;
  // Largest request head; the hub reads at most this many bytes (head and the start of a body)
  // before a lane takes over.
  std::size_t max_head_bytes = 32 << 10;
  // Most bytes discarded from one refused connection before it is closed (the gateway passes its
  // largest body).
  std::size_t linger_bytes = std::size_t(64) << 20;
  // The lane of a request, from its method and its target exactly as on the request line.
  std::function<HttpLane(const std::string& method, const std::string& target)> lane_of;
};

// The connection of the request the calling thread serves (only on a lane thread, while httplib
// runs one of the gateway's handlers).
class HttpConnection {
 public:
  // nullptr when the calling thread serves no request.
  static HttpConnection* Current();
  // The connection is closed after this response (lingering briefly first): for requests refused
  // before their body was read, whose unread bytes must not be taken for the next request.
  void CloseAfterResponse() { close_after_ = true; }
  bool close_after_response() const { return close_after_; }
  // True once a read of this request's body timed out (see body_timeout).
  bool read_timed_out() const { return read_timed_out_; }
  HttpLane lane() const { return lane_; }
  bool tls() const { return tls_; }

 private:
  friend class HttpTransport;
  friend class HttpConnectionStream;
  HttpConnection(HttpLane lane, bool tls) : lane_(lane), tls_(tls) {}
  HttpLane lane_;
  bool tls_;
  bool close_after_ = false;
  bool read_timed_out_ = false;
};

class HttpTransport {
 public:
  // The httplib server (HTTPS when the options name a certificate), not yet listening.
  // kInvalidArgument for unreadable TLS files or bad limits.
  static Result<std::unique_ptr<HttpTransport>> Create(const HttpTransportOptions& options);
  ~HttpTransport();  // Stop.

  // Where the gateway registers its handlers (before Listen).
  httplib::Server& server();
  // Binds host:port (port 0: any free port) and starts serving. The bound port, or
  // kFailedPrecondition when the address cannot be bound.
  Result<int> Listen(const std::string& host, int port);
  // Stops accepting, closes every connection waiting for a request, drops the requests not yet
  // started, waits for those being served (each bounded by the timeouts above) and joins every
  // thread. Idempotent.
  void Stop();

  // Bytes read from clients so far (heads, bodies and discarded lingering bytes), and of those
  // the ones discarded unseen. received - discarded is what requests were made of.
  std::uint64_t bytes_received() const;
  std::uint64_t bytes_discarded() const;
  // Connections open now.
  int open_connections() const;

  struct Impl;

 private:
  explicit HttpTransport(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescueplan::server
