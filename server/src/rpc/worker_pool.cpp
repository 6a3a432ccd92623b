// Bounded worker pool for CPU-bound service work.
#include "rescueplan/server/rpc/worker_pool.h"

#include <spdlog/spdlog.h>

#include <exception>

namespace rescueplan::server {

namespace {
thread_local const WorkerPool* current_pool = nullptr;  // The pool whose worker this thread is.
}  // namespace

WorkerPool::WorkerPool(int threads, int max_queued) : max_queued_(max_queued) {
  if (threads < 1) threads = 1;
  threads_.reserve(std::size_t(threads));
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Run(); });
}

WorkerPool::~WorkerPool() { Stop(); }

bool WorkerPool::TrySubmit(std::function<void()> job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || int(queue_.size()) >= max_queued_) return false;
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
  return true;
}

bool WorkerPool::OnWorkerThread() const { return current_pool == this; }

int WorkerPool::queued() {
  std::lock_guard<std::mutex> lock(mu_);
  return int(queue_.size());
}

void WorkerPool::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
}

void WorkerPool::Run() {
  current_pool = this;
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // Stopping and drained.
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    // The service's jobs catch their own exceptions and fail their call; this is the last guard
    // so that a job that does not can never end the process.
    try {
      job();
    } catch (const std::exception& e) {
      spdlog::error("a worker job threw: {}", e.what());
    } catch (...) {
      spdlog::error("a worker job threw a non-standard exception");
    }
  }
}

}  // namespace rescueplan::server
