// WorkerPool: a few threads that run the service's CPU-bound jobs (plans, evaluations,
// generation, upload commits) off gRPC's callback threads, so a long search never stalls the
// event engine. The queue is bounded: when it is full TrySubmit refuses and the caller answers
// RESOURCE_EXHAUSTED instead of piling up work.
//
// Thread-safety: TrySubmit may be called from any thread; Stop from one thread, once the gRPC
// server no longer accepts calls.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rescueplan::server {

class WorkerPool {
 public:
  // `threads` >= 1 workers, at most `max_queued` jobs waiting.
  WorkerPool(int threads, int max_queued);
  ~WorkerPool();  // Stop().
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues `job`; false when the queue is full or the pool stopped (the job is not run).
  bool TrySubmit(std::function<void()> job);

  // Runs the jobs already queued, then joins the threads. Idempotent.
  void Stop();

  int threads() const { return int(threads_.size()); }
  int max_queued() const { return max_queued_; }
  int queued();  // Jobs waiting for a worker now (tests use it to see a call's job arrive).
  // True on one of this pool's worker threads (inside a job).
  bool OnWorkerThread() const;

 private:
  void Run();

  const int max_queued_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace rescueplan::server
