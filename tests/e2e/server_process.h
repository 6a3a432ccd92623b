// ServerProcess: runs the real rescueplan-server binary for end-to-end tests, on 127.0.0.1:0 with
// --port-file, and stops it with a signal, returning its exit status. Every wait is bounded.
//
// Thread-safety: use from one test thread.
#pragma once

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace rescueplan::e2e {

class ServerProcess {
 public:
  ~ServerProcess() {
    if (pid_ > 0) Stop(SIGKILL);
  }

  // Starts `binary` with extra arguments; false (with *error) when it does not come up.
  bool Start(const std::string& binary, const std::vector<std::string>& extra, std::string* error) {
    char dir_template[] = "/tmp/rescueplan-e2e-XXXXXX";
    if (!mkdtemp(dir_template)) {
      *error = "mkdtemp failed";
      return false;
    }
    dir_ = dir_template;
    const std::string port_file = dir_ + "/port";
    log_file_ = dir_ + "/server.log";
    std::vector<std::string> args = {binary, "--listen", "127.0.0.1:0", "--port-file", port_file};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = fork();
    if (pid_ == 0) {
      FILE* log = std::freopen(log_file_.c_str(), "w", stderr);
      (void)log;
      dup2(fileno(stderr), fileno(stdout));
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    for (int i = 0; i < 600; ++i) {  // Up to 30 s (sanitizer builds start slowly).
      std::ifstream in(port_file);
      if (in >> port_ && port_ > 0) return true;
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        *error = "the server exited early; log:\n" + Log();
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    *error = "no port file after 30 s; log:\n" + Log();
    return false;
  }

  // Sends `sig` and waits (up to 60 s, then SIGKILL) for the exit. Returns the exit code, or
  // 128 + signal number when it died of a signal, or -1 when it had to be killed.
  int Stop(int sig = SIGTERM) {
    if (pid_ <= 0) return -1;
    kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 1200; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        if (WIFEXITED(status)) return WEXITSTATUS(status);
        if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return -1;
  }

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string Log() const {
    std::ifstream in(log_file_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string dir_;
  std::string log_file_;
};

}  // namespace rescueplan::e2e
