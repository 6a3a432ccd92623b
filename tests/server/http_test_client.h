// A raw HTTP/1.1 client for the gateway tests: it sends bytes exactly as written (no Host or
// Content-Length added, headers in any order, a body trickled byte by byte) and reads one
// response at a time. Every wait is bounded by the timeout the caller gives.
//
// Thread-safety: one RawHttp per thread.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>
#include <map>
#include <string>

namespace rescueplan::server::testing {

class RawHttp {
 public:
  struct Response {
    bool complete = false;  // A whole response (status line, headers, body) arrived.
    int status = 0;
    std::map<std::string, std::string> headers;  // Names in lower case.
    std::string body;
    std::string header(const std::string& name) const {
      auto it = headers.find(name);
      return it == headers.end() ? "" : it->second;
    }
  };

  explicit RawHttp(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(std::uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    int yes = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL, 0) | O_NONBLOCK);
  }
  ~RawHttp() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawHttp(const RawHttp&) = delete;
  RawHttp& operator=(const RawHttp&) = delete;

  bool connected() const { return connected_; }

  // Sends all of `text` within `timeout`; false when the server closed or stopped reading.
  bool Send(const std::string& text,
            std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::size_t off = 0;
    while (off < text.size()) {
      const ssize_t n = ::send(fd_, text.data() + off, text.size() - off, MSG_NOSIGNAL);
      if (n > 0) {
        off += std::size_t(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
      if (!Wait(POLLOUT, end)) return false;
    }
    return true;
  }
  // Sends what the socket takes now (never waits); the bytes taken.
  std::size_t SendSome(const char* data, std::size_t size) {
    const ssize_t n = ::send(fd_, data, size, MSG_NOSIGNAL);
    return n > 0 ? std::size_t(n) : 0;
  }
  // True when a byte of a response (or the end of the connection) is there to read.
  bool Readable(std::chrono::milliseconds timeout) {
    if (!buffer_.empty()) return true;
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, int(timeout.count())) > 0;
  }

  // Reads one response (its body by Content-Length, or to the end of the connection).
  Response Read(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    Response r;
    std::size_t head_end;
    while ((head_end = buffer_.find("\r\n\r\n")) == std::string::npos)
      if (!Fill(end)) return r;
    const std::string head = buffer_.substr(0, head_end);
    buffer_.erase(0, head_end + 4);
    std::size_t eol = head.find("\r\n");
    const std::string status_line = head.substr(0, eol);
    if (status_line.size() < 12) return r;
    r.status = std::atoi(status_line.c_str() + 9);
    while (eol != std::string::npos) {
      const std::size_t next = head.find("\r\n", eol + 2);
      const std::string line =
          head.substr(eol + 2, next == std::string::npos ? std::string::npos : next - eol - 2);
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) {
        std::string name = line.substr(0, colon);
        for (char& ch : name) ch = char(std::tolower(static_cast<unsigned char>(ch)));
        std::string value = line.substr(colon + 1);
        value.erase(0, value.find_first_not_of(' '));
        r.headers[name] = value;
      }
      eol = next;
    }
    if (r.status == 100) {  // Interim: no body.
      r.complete = true;
      return r;
    }
    if (r.headers.count("content-length")) {
      const std::size_t length = std::stoul(r.headers["content-length"]);
      while (buffer_.size() < length)
        if (!Fill(end)) return r;
      r.body = buffer_.substr(0, length);
      buffer_.erase(0, length);
    } else {
      while (Fill(end)) {
      }
      r.body.swap(buffer_);
    }
    r.complete = true;
    return r;
  }

  // True when the server closes the connection within `timeout` (bytes before the end are
  // dropped).
  bool WaitClosed(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n == 0) return true;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return true;
      if (n > 0) continue;
      if (!Wait(POLLIN, end)) return false;
    }
  }

 private:
  bool Wait(short events, std::chrono::steady_clock::time_point end) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, events, 0};
    return ::poll(&p, 1, int(left.count())) > 0;
  }
  // Appends what arrives; false at the end of the connection or the deadline.
  bool Fill(std::chrono::steady_clock::time_point end) {
    for (;;) {
      char buf[16384];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n > 0) {
        buffer_.append(buf, std::size_t(n));
        return true;
      }
      if (n == 0) return false;
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
      if (!Wait(POLLIN, end)) return false;
    }
  }

  int fd_ = -1;
  bool connected_ = false;
  std::string buffer_;
};

}  // namespace rescueplan::server::testing
