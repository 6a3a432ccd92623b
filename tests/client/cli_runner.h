// Test helpers: run the built `rescueplan` binary as a subprocess (capturing exit code, stdout
// and stderr), and start a real `rescueplan-server` on 127.0.0.1:0, reading its port from
// --port-file. Every wait is bounded.
//
// Thread-safety: used from one test thread.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace rescueplan::client::testing {

struct RunResult {
  int exit_code = -1;  // -1: did not exit normally (signal or timeout).
  std::string out;
  std::string err;
};

inline std::string TempDir() {
  const char* t = std::getenv("TMPDIR");
  std::string base = (t && *t) ? t : "/tmp";
  std::string templ = base + "/rescueplan_client_test_XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  const char* made = mkdtemp(buf.data());
  return made ? std::string(made) : base;
}

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << contents;
}

// Runs `argv` (argv[0] is the program path), waiting at most `timeout_s`.
inline RunResult Run(std::vector<std::string> argv, double timeout_s = 120,
                     const std::vector<std::string>& extra_env = {}) {
  static int counter = 0;
  const std::string dir = TempDir();
  const std::string out_path = dir + "/out" + std::to_string(counter),
                    err_path = dir + "/err" + std::to_string(counter);
  ++counter;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::vector<std::string> env_store;
  for (char** e = environ; *e; ++e) {
    std::string kv = *e;
    // The tests choose the address themselves.
    if (kv.rfind("RESCUEPLAN_ADDRESS=", 0) == 0) continue;
    env_store.push_back(kv);
  }
  for (const std::string& kv : extra_env) env_store.push_back(kv);
  std::vector<char*> envp;
  for (std::string& kv : env_store) envp.push_back(kv.data());
  envp.push_back(nullptr);
  pid_t pid = 0;
  RunResult result;
  if (posix_spawn(&pid, args[0], &actions, nullptr, args.data(), envp.data()) != 0) {
    posix_spawn_file_actions_destroy(&actions);
    result.err = "spawn failed";
    return result;
  }
  posix_spawn_file_actions_destroy(&actions);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(std::int64_t(timeout_s * 1000));
  int status = 0;
  for (;;) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      result.out = Slurp(out_path);
      result.err = Slurp(err_path) + "\n[timed out]";
      return result;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  result.out = Slurp(out_path);
  result.err = Slurp(err_path);
  return result;
}

// Number of '\n'-terminated lines in s (a last line without '\n' counts too).
inline int LineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

// A real rescueplan-server on 127.0.0.1:0; killed with SIGTERM in the destructor.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& binary) {
    dir_ = TempDir();
    const std::string port_file = dir_ + "/port";
    const std::string log = dir_ + "/server.log";
    std::vector<std::string> argv{binary, "--listen", "127.0.0.1:0", "--port-file", port_file};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ) != 0) pid_ = 0;
    posix_spawn_file_actions_destroy(&actions);
    // Wait (bounded, 60 s under a loaded machine) for the port file.
    for (int i = 0; i < 6000 && pid_ != 0; ++i) {
      const std::string text = Slurp(port_file);
      if (!text.empty() && text.back() == '\n') {
        port_ = std::atoi(text.c_str());
        break;
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~ServerProcess() {
    if (pid_ == 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 1000; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
  }
  bool ok() const { return pid_ != 0 && port_ > 0; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const { return Slurp(dir_ + "/server.log"); }

 private:
  pid_t pid_ = 0;
  int port_ = 0;
  std::string dir_;
};

}  // namespace rescueplan::client::testing
