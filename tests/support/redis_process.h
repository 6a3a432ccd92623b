// RedisProcess: a private redis-server for tests, on a free loopback port, with no persistence
// (--save '' --appendonly no) in a temporary directory. redis-server cannot pick a free port by
// itself (--port 0 means "no TCP"), so a port is found by binding 127.0.0.1:0 and closing the
// socket, and the start is retried on a fresh port if another process took it meanwhile. Stop
// (or destruction) ends it; Restart brings it back on the same port (empty). Every wait is
// bounded.
//
// Thread-safety: use from one test thread.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace rescueplan::testing {

class RedisProcess {
 public:
  ~RedisProcess() {
    Stop();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  // Starts redis-server; false with *error when it does not come up after a few ports.
  bool Start(std::string* error) {
    char dir_template[] = "/tmp/rescueplan-redis-XXXXXX";
    if (!mkdtemp(dir_template)) {
      *error = "mkdtemp failed";
      return false;
    }
    dir_ = dir_template;
    for (int attempt = 0; attempt < 5; ++attempt) {
      port_ = FreePort();
      if (port_ > 0 && Launch(error)) return true;
    }
    return false;
  }

  // Starts it again on the same port (its data is gone: no persistence).
  bool Restart(std::string* error) { return Launch(error); }

  // SIGTERM, then SIGKILL after 10 s.
  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 200; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  int port() const { return port_; }
  // The redis-server's process id (-1 when stopped): tests stall it with SIGSTOP / SIGCONT.
  pid_t pid() const { return pid_; }
  std::string url() const { return "redis://127.0.0.1:" + std::to_string(port_); }

 private:
  static int FreePort() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    socklen_t len = sizeof addr;
    int port = -1;
    if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0)
      port = ntohs(addr.sin_port);
    close(fd);
    return port;
  }

  // Whether something answers PING with +PONG on the port.
  bool Answers() const {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return false;
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = htons(std::uint16_t(port_));
    timeval tv{1, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    bool ok = false;
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
        write(fd, "PING\r\n", 6) == 6) {
      char buf[16] = {};
      ok = read(fd, buf, sizeof buf - 1) >= 5 && std::string(buf).rfind("+PONG", 0) == 0;
    }
    close(fd);
    return ok;
  }

  bool Launch(std::string* error) {
    const std::string log = dir_ + "/redis.log";
    const std::string port = std::to_string(port_);
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // Never outlive a test that crashed.
      std::vector<std::string> args = {"redis-server",
                                       "--port",
                                       port,
                                       "--bind",
                                       "127.0.0.1",
                                       "--save",
                                       "",
                                       "--appendonly",
                                       "no",
                                       "--dir",
                                       dir_,
                                       "--logfile",
                                       log,
                                       "--daemonize",
                                       "no"};
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp("redis-server", argv.data());
      _exit(127);
    }
    for (int i = 0; i < 100; ++i) {  // Up to 5 s.
      int status = 0;
      const bool answers = Answers();
      // Answered while our process still runs: it is ours (one that lost the port exits).
      const pid_t exited = waitpid(pid_, &status, WNOHANG);
      if (answers && exited == 0) return true;
      if (exited == pid_) {
        pid_ = -1;
        *error = (WIFEXITED(status) && WEXITSTATUS(status) == 127)
                     ? "redis-server is not installed (scripts/setup.sh installs it)"
                     : "redis-server exited on port " + port + "; log:\n" + Log(log);
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    *error = "redis-server did not answer on port " + port + " within 5 s";
    Stop();
    return false;
  }

  static std::string Log(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  pid_t pid_ = -1;
  int port_ = 0;
  std::string dir_;
};

}  // namespace rescueplan::testing
