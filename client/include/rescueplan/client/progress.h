// Progress of long CLI commands on stderr, drawn only when stderr is a terminal (isatty), so piped
// or redirected output stays exactly what it was. Two shapes:
// - ProgressLine: "label: done/total unit, 12 s" redrawn in place with '\r' (counted work: the
//   experiment suites, the paper's tables, scen queries), at most ten redraws a second;
// - ElapsedTicker: "label: 3 s" redrawn once a second from a helper thread while one long call
//   runs (a SimulateMission), starting after the first second so short calls print nothing.
// Both end their line with '\n' when they printed anything.
//
// Thread-safety: ProgressLine::Update may be called from any thread (it locks); ElapsedTicker is
// owned by one thread.
#pragma once

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace rescueplan::client {

inline bool StderrIsTerminal() { return isatty(STDERR_FILENO) != 0; }

class ProgressLine {
 public:
  ProgressLine(std::string label, std::string unit, bool enabled = StderrIsTerminal())
      : label_(std::move(label)),
        unit_(std::move(unit)),
        enabled_(enabled),
        start_(std::chrono::steady_clock::now()) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { Finish(); }

  bool enabled() const { return enabled_; }

  // `done` of `total` finished; redraws at most every 100 ms, and always for the last.
  void Update(long long done, long long total) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (done < total && printed_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    printed_ = true;
    const double seconds = std::chrono::duration<double>(now - start_).count();
    std::fprintf(stderr, "\r%s: %lld/%lld %s, %.0f s", label_.c_str(), done, total, unit_.c_str(),
                 seconds);
    if (done > 0 && done < total)
      std::fprintf(stderr, " (about %.0f s left)   ",
                   seconds * double(total - done) / double(done));
    else std::fprintf(stderr, "                     ");
    std::fflush(stderr);
  }

  // Ends the line (once) when anything was drawn.
  void Finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (printed_ && !finished_) std::fputc('\n', stderr);
    finished_ = true;
  }

 private:
  const std::string label_, unit_;
  const bool enabled_;
  const std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_{};
  bool printed_ = false, finished_ = false;
  std::mutex mutex_;
};

class ElapsedTicker {
 public:
  explicit ElapsedTicker(std::string label, bool enabled = StderrIsTerminal())
      : label_(std::move(label)) {
    if (enabled) thread_ = std::thread([this] { Loop(); });
  }
  ElapsedTicker(const ElapsedTicker&) = delete;
  ElapsedTicker& operator=(const ElapsedTicker&) = delete;
  ~ElapsedTicker() { Stop(); }

  // Stops the ticker and ends its line; safe to call twice.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void Loop() {
    const auto start = std::chrono::steady_clock::now();
    bool printed = false;
    std::unique_lock<std::mutex> lock(mutex_);
    for (int second = 1;; ++second) {
      if (wake_.wait_until(lock, start + std::chrono::seconds(second), [this] { return stop_; }))
        break;
      std::fprintf(stderr, "\r%s: %d s", label_.c_str(), second);
      std::fflush(stderr);
      printed = true;
    }
    if (printed) std::fputc('\n', stderr);
  }

  const std::string label_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace rescueplan::client
