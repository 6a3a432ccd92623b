// The HTTP gateway's connections: accept thread, hub, lanes (see http_connections.h).
#include "rescueplan/server/http/http_connections.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rescueplan/server/http/http_call.h"

namespace rescueplan::server {

using TransportClock = std::chrono::steady_clock;

// Internal names in a namespace of their own (the server library is built in unity batches).
namespace http_transport {

thread_local HttpConnection* tl_current = nullptr;

// One client connection. Exactly one owner at a time: the hub, a lane's queue or a lane thread.
struct Conn {
  enum class State { kHandshake, kHead, kLinger };

  int fd = -1;
  SSL* ssl = nullptr;
  bool handshake_done = true;
  bool is_new = true;    // Not yet seen by the hub.
  bool graceful = true;  // Send TLS close_notify when closing.
  State state = State::kHead;
  std::string buf;                        // Bytes read and not yet consumed by a request.
  std::size_t scanned = 0;                // How much of buf was searched for the end of the head.
  int served = 0;                         // Requests answered on this connection.
  TransportClock::time_point since;       // Start of the state (accept, idle, linger).
  TransportClock::time_point first_byte;  // First byte of the head being read (buf not empty).
  std::size_t lingered = 0;               // Bytes discarded while lingering.
  std::uint32_t interest = 0;             // Registered epoll events (0: not registered).
  std::string remote_ip, local_ip;
  int remote_port = -1, local_port = -1;
  std::atomic<int>* open = nullptr;  // The transport's count of open connections.

  Conn() = default;
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;
  ~Conn() {
    if (ssl != nullptr) {
      if (graceful && handshake_done) {
        ERR_clear_error();
        SSL_shutdown(ssl);  // close_notify, once, without waiting for the peer's.
      }
      SSL_free(ssl);
    }
    if (fd >= 0) ::close(fd);
    if (open != nullptr) open->fetch_sub(1);
  }
};

enum class Io { kData, kEof, kWantRead, kWantWrite, kError };

Io Recv(Conn& c, char* p, std::size_t n, std::size_t* got) {
  if (c.ssl != nullptr) {
    ERR_clear_error();
    const int r = SSL_read(c.ssl, p, int(std::min<std::size_t>(n, INT_MAX)));
    if (r > 0) {
      *got = std::size_t(r);
      return Io::kData;
    }
    switch (SSL_get_error(c.ssl, r)) {
      case SSL_ERROR_WANT_READ: return Io::kWantRead;
      case SSL_ERROR_WANT_WRITE: return Io::kWantWrite;
      case SSL_ERROR_ZERO_RETURN: return Io::kEof;
      default: c.graceful = false; return Io::kError;
    }
  }
  for (;;) {
    const ssize_t r = ::recv(c.fd, p, n, 0);
    if (r > 0) {
      *got = std::size_t(r);
      return Io::kData;
    }
    if (r == 0) return Io::kEof;
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return Io::kWantRead;
    return Io::kError;
  }
}

Io Send(Conn& c, const char* p, std::size_t n, std::size_t* sent) {
  if (c.ssl != nullptr) {
    ERR_clear_error();
    const int r = SSL_write(c.ssl, p, int(std::min<std::size_t>(n, INT_MAX)));
    if (r > 0) {
      *sent = std::size_t(r);
      return Io::kData;
    }
    switch (SSL_get_error(c.ssl, r)) {
      case SSL_ERROR_WANT_READ: return Io::kWantRead;
      case SSL_ERROR_WANT_WRITE: return Io::kWantWrite;
      default: c.graceful = false; return Io::kError;
    }
  }
  for (;;) {
    const ssize_t r = ::send(c.fd, p, n, MSG_NOSIGNAL);
    if (r >= 0) {
      *sent = std::size_t(r);
      return Io::kData;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return Io::kWantWrite;
    return Io::kError;
  }
}

// poll() on one descriptor: > 0 ready, 0 timed out, < 0 error.
int WaitFd(int fd, short events, std::chrono::milliseconds timeout) {
  pollfd p{fd, events, 0};
  const long long ms = std::clamp<long long>(timeout.count(), 0, INT_MAX);
  for (;;) {
    const int r = ::poll(&p, 1, int(ms));
    if (r < 0 && errno == EINTR) continue;
    return r;
  }
}

// SIGPIPE from a write to a closed connection (OpenSSL writes with write(2)) stays pending on
// the thread that caused it instead of ending the process.
void BlockSigpipe() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void AddressOf(int fd, bool peer, std::string* ip, int* port) {
  sockaddr_storage a{};
  socklen_t len = sizeof(a);
  auto* sa = reinterpret_cast<sockaddr*>(&a);
  if ((peer ? ::getpeername(fd, sa, &len) : ::getsockname(fd, sa, &len)) != 0) return;
  char text[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    const auto* s = reinterpret_cast<const sockaddr_in*>(&a);
    ::inet_ntop(AF_INET, &s->sin_addr, text, sizeof(text));
    *port = ntohs(s->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* s = reinterpret_cast<const sockaddr_in6*>(&a);
    ::inet_ntop(AF_INET6, &s->sin6_addr, text, sizeof(text));
    *port = ntohs(s->sin6_port);
  }
  *ip = text;
}

// A response the hub writes itself (it never waits for the client): best effort, then close.
void SendRawError(Conn& c, int status, const char* reason, grpc::StatusCode code,
                  const std::string& message) {
  const std::string body = JsonErrorBody(status, code, message);
  const std::string text =
      "HTTP/1.1 " + std::to_string(status) + " " + reason +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\nConnection: close\r\n\r\n" + body;
  std::size_t off = 0;
  while (off < text.size()) {
    std::size_t sent = 0;
    if (Send(c, text.data() + off, text.size() - off, &sent) != Io::kData) break;
    off += sent;
  }
}

// The request line's method and target ("" when it is not one).
void RequestLine(const std::string& head, std::string* method, std::string* target) {
  const std::size_t eol = head.find("\r\n");
  const std::string line = head.substr(0, eol);
  const std::size_t sp1 = line.find(' ');
  if (sp1 == std::string::npos) return;
  const std::size_t sp2 = line.find(' ', sp1 + 1);
  if (sp2 == std::string::npos) return;
  *method = line.substr(0, sp1);
  *target = line.substr(sp1 + 1, sp2 - sp1 - 1);
}

// Makes httplib's accept loop hand each socket over at once (Adopt) instead of to a thread pool.
class InlineTaskQueue final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};

// What the transport needs of the httplib server, whichever its base (plain or TLS).
class RequestProcessor {
 public:
  virtual ~RequestProcessor() = default;
  virtual bool Process(httplib::Stream& stream, bool close_connection, bool& connection_closed,
                       SSL* ssl) = 0;
  virtual int ListenSocket() const = 0;
};

}  // namespace http_transport

using http_transport::Conn;
using http_transport::Io;

// The stream httplib parses a request from and writes its response to: first the bytes the hub
// buffered, then the socket, each wait bounded (see http_connections.h).
class HttpConnectionStream final : public httplib::Stream {
 public:
  HttpConnectionStream(Conn& c, HttpConnection& ctx, const HttpTransportOptions& o,
                       std::atomic<std::uint64_t>& rx)
      : c_(c), ctx_(ctx), o_(o), rx_(rx), start_(TransportClock::now()) {}

  bool is_readable() const override {
    if (off_ < c_.buf.size()) return true;
    if (c_.ssl != nullptr && SSL_pending(c_.ssl) > 0) return true;
    return http_transport::WaitFd(c_.fd, POLLIN, o_.body_timeout) > 0;
  }
  bool is_writable() const override {
    return http_transport::WaitFd(c_.fd, POLLOUT, o_.write_timeout) > 0;
  }

  ssize_t read(char* ptr, size_t size) override {
    if (size == 0) return 0;
    if (off_ < c_.buf.size()) {
      const std::size_t n = std::min(size, c_.buf.size() - off_);
      std::memcpy(ptr, c_.buf.data() + off_, n);
      off_ += n;
      return ssize_t(n);
    }
    for (;;) {
      // Each wait at most body_timeout, and the whole body at kMinBodyBytesPerSecond on average
      // once body_timeout has passed.
      const auto now = TransportClock::now();
      const auto allowed = std::chrono::duration_cast<std::chrono::milliseconds>(
          o_.body_timeout + std::chrono::milliseconds(body_bytes_ * 1000 / kMinBodyBytesPerSecond));
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(start_ + allowed - now);
      if (left.count() <= 0) return TimedOut();
      std::size_t got = 0;
      const Io io = http_transport::Recv(c_, ptr, size, &got);
      if (io == Io::kData) {
        body_bytes_ += got;
        rx_.fetch_add(got);
        return ssize_t(got);
      }
      if (io == Io::kEof) return 0;
      if (io == Io::kError) return -1;
      const int ready = http_transport::WaitFd(c_.fd, io == Io::kWantRead ? POLLIN : POLLOUT,
                                               std::min(o_.body_timeout, left));
      if (ready == 0) return TimedOut();
      if (ready < 0) return -1;
    }
  }

  ssize_t write(const char* ptr, size_t size) override {
    for (;;) {
      std::size_t sent = 0;
      const Io io = http_transport::Send(c_, ptr, size, &sent);
      if (io == Io::kData) return ssize_t(sent);
      if (io == Io::kError || io == Io::kEof) return -1;
      if (http_transport::WaitFd(c_.fd, io == Io::kWantWrite ? POLLOUT : POLLIN,
                                 o_.write_timeout) <= 0)
        return -1;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.remote_ip;
    port = c_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.local_ip;
    port = c_.local_port;
  }
  // httplib refuses descriptors >= FD_SETSIZE because its own streams select() on them; this
  // stream only poll()s, so such a descriptor is reported as none.
  socket_t socket() const override { return c_.fd < FD_SETSIZE ? c_.fd : -1; }

  // Bytes of the hub's buffer the request consumed.
  std::size_t consumed() const { return off_; }

 private:
  ssize_t TimedOut() {
    ctx_.read_timed_out_ = true;
    return -1;
  }

  Conn& c_;
  HttpConnection& ctx_;
  const HttpTransportOptions& o_;
  std::atomic<std::uint64_t>& rx_;
  const TransportClock::time_point start_;
  std::size_t off_ = 0;
  std::uint64_t body_bytes_ = 0;
};

HttpConnection* HttpConnection::Current() { return http_transport::tl_current; }

namespace http_transport {

// A pool of threads, started as requests come, up to `max` (they then stay).
class LanePool {
 public:
  void Configure(HttpTransport::Impl* transport, HttpLane lane, int max_threads) {
    transport_ = transport;
    lane_ = lane;
    max_ = max_threads;
  }
  void Push(std::unique_ptr<Conn> c) {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) return;  // Closed.
    queue_.push_back(std::move(c));
    if (waiting_ < int(queue_.size()) && int(threads_.size()) < max_)
      threads_.emplace_back([this] { Run(); });
    changed_.notify_one();
  }
  // Drops (closes) the connections not yet started and joins the threads.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
      queue_.clear();
    }
    changed_.notify_all();
    for (std::thread& t : threads_) t.join();
    threads_.clear();
  }

 private:
  void Run();

  HttpTransport::Impl* transport_ = nullptr;
  HttpLane lane_ = HttpLane::kRequest;
  int max_ = 1;
  std::mutex mu_;
  std::condition_variable changed_;
  std::deque<std::unique_ptr<Conn>> queue_;
  std::vector<std::thread> threads_;
  int waiting_ = 0;
  bool stop_ = false;
};

// The hub: one epoll thread that owns every connection waiting for a request head (or
// lingering), reads without blocking and hands complete heads to the lanes.
class Hub {
 public:
  explicit Hub(HttpTransport::Impl& t) : t_(t) {}
  ~Hub() { Stop(); }
  Status Start();
  // From any thread: a new, returning (keep-alive) or lingering connection.
  void Push(std::unique_ptr<Conn> c);
  // Closes every connection it holds and joins its thread. Idempotent.
  void Stop();

 private:
  void Loop();
  void Take(std::unique_ptr<Conn> c);
  void Advance(int fd);
  void Dispatch(int fd);
  void Close(int fd);
  void SetInterest(Conn& c, std::uint32_t events);
  bool EvictOldest(int except_fd);
  // Closes what is past its deadline; the time until the next deadline.
  std::chrono::milliseconds Expire(TransportClock::time_point now);

  HttpTransport::Impl& t_;
  int epoll_ = -1;
  int wake_ = -1;
  std::thread thread_;
  std::mutex mu_;
  std::vector<std::unique_ptr<Conn>> inbox_;
  bool stop_ = false;
  bool started_ = false;
  std::unordered_map<int, std::unique_ptr<Conn>> conns_;  // Hub thread only.
};

}  // namespace http_transport

struct HttpTransport::Impl {
  explicit Impl(const HttpTransportOptions& o) : options(o), hub(*this) {}

  void Adopt(int fd);
  void Serve(HttpLane lane, std::unique_ptr<Conn> c);
  http_transport::LanePool& LaneFor(HttpLane lane) { return lanes[int(lane)]; }

  HttpTransportOptions options;
  std::unique_ptr<httplib::Server> server;
  http_transport::RequestProcessor* processor = nullptr;
  SSL_CTX* ssl_ctx = nullptr;  // Owned by the server (httplib::SSLServer).
  std::atomic<std::uint64_t> rx{0};
  std::atomic<std::uint64_t> discarded{0};
  std::atomic<int> open{0};
  std::atomic<bool> stopping{false};
  std::thread accept_thread;
  bool listening = false;
  bool stopped = false;
  http_transport::Hub hub;
  http_transport::LanePool lanes[3];
};

namespace http_transport {

template <class Base>
class HubServer final : public Base, public RequestProcessor {
 public:
  template <class... Args>
  explicit HubServer(HttpTransport::Impl* transport, Args&&... args)
      : Base(std::forward<Args>(args)...), transport_(transport) {
    this->new_task_queue = [] { return new InlineTaskQueue; };
  }
  bool Process(httplib::Stream& stream, bool close_connection, bool& connection_closed,
               SSL* ssl) override {
    return this->process_request(stream, close_connection, connection_closed,
                                 [ssl](httplib::Request& req) { req.ssl = ssl; });
  }
  int ListenSocket() const override { return this->svr_sock_.load(); }

 private:
  // Called by httplib's accept loop (through InlineTaskQueue) for each accepted socket.
  bool process_and_close_socket(socket_t sock) override {
    transport_->Adopt(sock);
    return true;
  }
  HttpTransport::Impl* transport_;
};

void LanePool::Run() {
  BlockSigpipe();
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    ++waiting_;
    changed_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    --waiting_;
    if (stop_) return;
    std::unique_ptr<Conn> c = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    transport_->Serve(lane_, std::move(c));
    lock.lock();
  }
}

Status Hub::Start() {
  epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
  wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_ < 0 || wake_ < 0)
    return Status::FailedPrecondition(std::string("HTTP gateway: epoll / eventfd failed: ") +
                                      std::strerror(errno));
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.fd = wake_;
  ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &ev);
  started_ = true;
  thread_ = std::thread([this] { Loop(); });
  return Status::Ok();
}

void Hub::Push(std::unique_ptr<Conn> c) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stop_ || !started_) return;  // Closed.
  inbox_.push_back(std::move(c));
  const std::uint64_t one = 1;
  (void)!::write(wake_, &one, sizeof(one));
}

void Hub::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) return;
    stop_ = true;
    if (started_) {
      const std::uint64_t one = 1;
      (void)!::write(wake_, &one, sizeof(one));
    }
  }
  if (thread_.joinable()) thread_.join();
  conns_.clear();
  inbox_.clear();
  if (epoll_ >= 0) ::close(epoll_);
  if (wake_ >= 0) ::close(wake_);
  epoll_ = wake_ = -1;
}

void Hub::Loop() {
  BlockSigpipe();
  std::vector<epoll_event> events(64);
  std::chrono::milliseconds wait(1000);
  for (;;) {
    const int n = ::epoll_wait(epoll_, events.data(), int(events.size()), int(wait.count()));
    std::vector<std::unique_ptr<Conn>> arrived;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stop_) return;
      arrived.swap(inbox_);
    }
    for (int i = 0; i < n; ++i) {
      if (events[i].data.fd == wake_) {
        std::uint64_t count = 0;
        (void)!::read(wake_, &count, sizeof(count));
        continue;
      }
      Advance(events[i].data.fd);
    }
    for (auto& c : arrived) Take(std::move(c));
    wait = Expire(TransportClock::now());
  }
}

void Hub::Take(std::unique_ptr<Conn> c) {
  const auto now = TransportClock::now();
  const int fd = c->fd;
  if (c->is_new) {
    c->is_new = false;
    c->since = now;
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL, 0) | O_NONBLOCK);
    if (t_.open.load() > t_.options.max_connections && !EvictOldest(fd)) {
      if (t_.ssl_ctx == nullptr)
        SendRawError(*c, 503, "Service Unavailable", grpc::StatusCode::UNAVAILABLE,
                     "too many open connections (--http-max-connections " +
                         std::to_string(t_.options.max_connections) + "); retry later");
      return;  // Closed.
    }
    if (t_.ssl_ctx != nullptr) {
      c->ssl = SSL_new(t_.ssl_ctx);
      if (c->ssl == nullptr) return;
      SSL_set_fd(c->ssl, fd);
      SSL_set_accept_state(c->ssl);
      SSL_set_mode(c->ssl, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
      c->handshake_done = false;
      c->state = Conn::State::kHandshake;
    } else {
      c->state = Conn::State::kHead;
    }
  }
  c->interest = 0;  // Not registered with epoll while a lane had it.
  conns_[fd] = std::move(c);
  Advance(fd);
}

void Hub::SetInterest(Conn& c, std::uint32_t events) {
  if (c.interest == events) return;
  epoll_event ev{};
  ev.events = events;
  ev.data.fd = c.fd;
  ::epoll_ctl(epoll_, c.interest == 0 ? EPOLL_CTL_ADD : EPOLL_CTL_MOD, c.fd, &ev);
  c.interest = events;
}

void Hub::Close(int fd) {
  auto it = conns_.find(fd);
  if (it == conns_.end()) return;
  if (it->second->interest != 0) ::epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
  conns_.erase(it);  // Closes it.
}

bool Hub::EvictOldest(int except_fd) {
  int oldest = -1;
  TransportClock::time_point when = TransportClock::time_point::max();
  for (const auto& [fd, c] : conns_)
    if (fd != except_fd && c->since < when) {
      when = c->since;
      oldest = fd;
    }
  if (oldest < 0) return false;
  Close(oldest);
  return true;
}

void Hub::Advance(int fd) {
  auto it = conns_.find(fd);
  if (it == conns_.end()) return;
  Conn& c = *it->second;
  const auto now = TransportClock::now();
  char chunk[16 << 10];
  if (c.state == Conn::State::kLinger) {
    // At most 4 chunks per wake-up, so a fast sender cannot keep the hub from the others.
    for (int k = 0; k < 4; ++k) {
      const ssize_t r = ::recv(fd, chunk, sizeof(chunk), 0);
      if (r > 0) {
        t_.rx.fetch_add(std::uint64_t(r));
        t_.discarded.fetch_add(std::uint64_t(r));
        c.lingered += std::size_t(r);
        if (c.lingered >= t_.options.linger_bytes) return Close(fd);
        continue;
      }
      if (r < 0 && errno == EINTR) continue;
      if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return SetInterest(c, EPOLLIN);
      return Close(fd);  // The client closed too (or failed).
    }
    return SetInterest(c, EPOLLIN);
  }
  if (c.state == Conn::State::kHandshake) {
    ERR_clear_error();
    const int r = SSL_do_handshake(c.ssl);
    if (r != 1) {
      const int e = SSL_get_error(c.ssl, r);
      if (e == SSL_ERROR_WANT_READ) return SetInterest(c, EPOLLIN);
      if (e == SSL_ERROR_WANT_WRITE) return SetInterest(c, EPOLLOUT);
      c.graceful = false;
      return Close(fd);
    }
    c.handshake_done = true;
    c.state = Conn::State::kHead;
    c.since = now;
  }
  for (;;) {
    const std::size_t from = c.scanned >= 3 ? c.scanned - 3 : 0;
    const bool complete = c.buf.find("\r\n\r\n", from) != std::string::npos;
    c.scanned = c.buf.size();
    if (complete) return Dispatch(fd);
    if (c.buf.size() >= t_.options.max_head_bytes) {
      SendRawError(c, 431, "Request Header Fields Too Large", grpc::StatusCode::INVALID_ARGUMENT,
                   "the request head (request line and headers) is larger than " +
                       std::to_string(t_.options.max_head_bytes) + " bytes");
      return Close(fd);
    }
    std::size_t got = 0;
    const std::size_t want = std::min(sizeof(chunk), t_.options.max_head_bytes - c.buf.size());
    const Io io = Recv(c, chunk, want, &got);
    if (io == Io::kData) {
      if (c.buf.empty()) c.first_byte = now;
      c.buf.append(chunk, got);
      t_.rx.fetch_add(got);
      continue;
    }
    if (io == Io::kWantRead) return SetInterest(c, EPOLLIN);
    if (io == Io::kWantWrite) return SetInterest(c, EPOLLOUT);
    return Close(fd);  // The client closed the connection (or it failed).
  }
}

void Hub::Dispatch(int fd) {
  auto it = conns_.find(fd);
  std::unique_ptr<Conn> c = std::move(it->second);
  conns_.erase(it);
  if (c->interest != 0) ::epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
  c->interest = 0;
  std::string method, target;
  RequestLine(c->buf, &method, &target);
  HttpLane lane = HttpLane::kRequest;
  if (!method.empty() && t_.options.lane_of) lane = t_.options.lane_of(method, target);
  t_.LaneFor(lane).Push(std::move(c));
}

std::chrono::milliseconds Hub::Expire(TransportClock::time_point now) {
  const HttpTransportOptions& o = t_.options;
  auto next = now + std::chrono::milliseconds(1000);
  std::vector<int> idle, late;
  for (const auto& [fd, c] : conns_) {
    TransportClock::time_point deadline;
    bool answer = false;  // 408 before closing.
    switch (c->state) {
      case Conn::State::kHandshake: deadline = c->since + o.header_timeout; break;
      case Conn::State::kLinger: deadline = c->since + kLingerTime; break;
      case Conn::State::kHead:
        if (c->buf.empty()) {
          deadline = c->since + o.idle_timeout;
        } else {
          deadline = c->first_byte + o.header_timeout;
          answer = true;
        }
        break;
    }
    if (deadline <= now) (answer ? late : idle).push_back(fd);
    else next = std::min(next, deadline);
  }
  for (int fd : late) {
    SendRawError(*conns_[fd], 408, "Request Timeout", grpc::StatusCode::DEADLINE_EXCEEDED,
                 "the request head did not arrive within " +
                     std::to_string(o.header_timeout.count()) +
                     " ms of its first byte (--http-header-timeout-ms)");
    Close(fd);
  }
  for (int fd : idle) Close(fd);
  return std::max(std::chrono::milliseconds(1),
                  std::chrono::duration_cast<std::chrono::milliseconds>(next - now) +
                      std::chrono::milliseconds(1));
}

}  // namespace http_transport

void HttpTransport::Impl::Adopt(int fd) {
  auto c = std::make_unique<Conn>();
  c->fd = fd;
  c->open = &open;
  open.fetch_add(1);
  http_transport::AddressOf(fd, true, &c->remote_ip, &c->remote_port);
  http_transport::AddressOf(fd, false, &c->local_ip, &c->local_port);
  hub.Push(std::move(c));
}

void HttpTransport::Impl::Serve(HttpLane lane, std::unique_ptr<Conn> c) {
  HttpConnection ctx(lane, c->ssl != nullptr);
  const bool close_connection = stopping.load() || c->served + 1 >= options.keep_alive_requests;
  bool closed = false;
  bool ok = false;
  {
    HttpConnectionStream stream(*c, ctx, options, rx);
    http_transport::tl_current = &ctx;
    ok = processor->Process(stream, close_connection, closed, c->ssl);
    http_transport::tl_current = nullptr;
    c->buf.erase(0, stream.consumed());
    if (c->buf.empty()) c->buf.shrink_to_fit();  // An idle connection keeps no buffer.
  }
  ++c->served;
  c->scanned = 0;
  const auto now = TransportClock::now();
  if (ok && ctx.close_after_response() && !stopping.load()) {
    // The body was not read: half-close, then discard what the client still sends for a moment,
    // so that it reads the answer instead of a connection reset.
    if (c->ssl != nullptr) {
      ERR_clear_error();
      SSL_shutdown(c->ssl);
    }
    c->graceful = false;
    ::shutdown(c->fd, SHUT_WR);
    c->state = Conn::State::kLinger;
    c->since = now;
    c->buf.clear();
    hub.Push(std::move(c));
  } else if (ok && !closed && !close_connection && !ctx.close_after_response() &&
             !stopping.load()) {
    c->state = Conn::State::kHead;
    c->since = now;
    c->first_byte = now;
    hub.Push(std::move(c));
  }
  // Otherwise `c` is closed here.
}

HttpTransport::HttpTransport(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpTransport::~HttpTransport() { Stop(); }

Result<std::unique_ptr<HttpTransport>> HttpTransport::Create(const HttpTransportOptions& o) {
  if (o.request_threads < 1 || o.stream_threads < 1 || o.health_threads < 1)
    return Status::InvalidArgument("the HTTP gateway needs >= 1 thread per lane");
  if (o.max_connections < 1) return Status::InvalidArgument("--http-max-connections must be >= 1");
  if (o.keep_alive_requests < 1)
    return Status::InvalidArgument("--http-keep-alive-requests must be >= 1");
  if (o.header_timeout.count() < 1 || o.body_timeout.count() < 1 || o.idle_timeout.count() < 1 ||
      o.write_timeout.count() < 1)
    return Status::InvalidArgument("the HTTP gateway's timeouts must be >= 1 ms");
  if (o.max_head_bytes < 1024)
    return Status::InvalidArgument("the HTTP gateway's head buffer must be >= 1024 bytes");
  if (o.tls_cert_file.empty() != o.tls_key_file.empty())
    return Status::InvalidArgument("HTTPS needs both a certificate and a key file");
  auto impl = std::make_unique<Impl>(o);
  if (!o.tls_cert_file.empty()) {
    const char* ca = o.tls_client_ca_file.empty() ? nullptr : o.tls_client_ca_file.c_str();
    auto s = std::make_unique<http_transport::HubServer<httplib::SSLServer>>(
        impl.get(), o.tls_cert_file.c_str(), o.tls_key_file.c_str(), ca);
    if (!s->is_valid())
      return Status::InvalidArgument("cannot load the HTTPS certificate / key ('" +
                                     o.tls_cert_file + "', '" + o.tls_key_file + "')");
    impl->ssl_ctx = s->ssl_context();
    SSL_CTX_set_min_proto_version(impl->ssl_ctx, TLS1_2_VERSION);
    impl->processor = s.get();
    impl->server = std::move(s);
  } else {
    auto s = std::make_unique<http_transport::HubServer<httplib::Server>>(impl.get());
    impl->processor = s.get();
    impl->server = std::move(s);
  }
  // SO_REUSEADDR only: unlike httplib's default (which adds SO_REUSEPORT), a second server on a
  // port in use fails to bind instead of silently sharing it.
  impl->server->set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // Only for the Keep-Alive header httplib writes; the hub enforces both.
  impl->server->set_keep_alive_max_count(std::size_t(o.keep_alive_requests));
  impl->server->set_keep_alive_timeout(std::max<time_t>(1, time_t(o.idle_timeout.count() / 1000)));
  impl->lanes[int(HttpLane::kRequest)].Configure(impl.get(), HttpLane::kRequest, o.request_threads);
  impl->lanes[int(HttpLane::kStream)].Configure(impl.get(), HttpLane::kStream, o.stream_threads);
  impl->lanes[int(HttpLane::kHealth)].Configure(impl.get(), HttpLane::kHealth, o.health_threads);
  return std::unique_ptr<HttpTransport>(new HttpTransport(std::move(impl)));
}

httplib::Server& HttpTransport::server() { return *impl_->server; }

Result<int> HttpTransport::Listen(const std::string& host, int port) {
  Impl& t = *impl_;
  int bound = 0;
  if (port == 0) {
    bound = t.server->bind_to_any_port(host);
  } else if (t.server->bind_to_port(host, port)) {
    bound = port;
  }
  if (bound <= 0)
    return Status::FailedPrecondition("could not listen for HTTP on '" + host + ":" +
                                      std::to_string(port) +
                                      "' (address in use, or a bad host:port?)");
  // httplib's backlog is 5: a burst of connections would wait for SYN retries.
  ::listen(t.processor->ListenSocket(), 128);
  if (Status s = t.hub.Start(); !s.ok()) return s;
  t.listening = true;
  t.accept_thread = std::thread([server = t.server.get()] {
    http_transport::BlockSigpipe();
    server->listen_after_bind();
  });
  // httplib's stop() does nothing until the listen loop runs: wait (bounded) for it.
  for (int i = 0; i < 5000 && !t.server->is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return bound;
}

void HttpTransport::Stop() {
  Impl& t = *impl_;
  if (t.stopped) return;
  t.stopped = true;
  t.stopping = true;
  if (t.listening) {
    t.server->stop();
    if (t.accept_thread.joinable()) t.accept_thread.join();
  }
  t.hub.Stop();
  for (auto& lane : t.lanes) lane.Stop();
}

std::uint64_t HttpTransport::bytes_received() const { return impl_->rx.load(); }
std::uint64_t HttpTransport::bytes_discarded() const { return impl_->discarded.load(); }
int HttpTransport::open_connections() const { return impl_->open.load(); }

}  // namespace rescueplan::server
