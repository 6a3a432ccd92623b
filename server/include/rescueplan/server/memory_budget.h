// MemoryBudget: the one count of the bytes that requests make the server hold, against one limit
// (--max-memory-bytes). Everything a request can make the server keep or build charges it before
// allocating: stored map sets (for as long as anything, a running plan included, still holds
// them), upload buffers, generation sample pools, plan workspaces and distance fields, replanning
// caches. A charge that would pass the limit fails up front with kResourceExhausted naming the
// limit and what asked, so a refused request never allocates its bulk.
//
// A charge is a Reservation: a move-only handle that gives its bytes back when destroyed. Attach
// ties a reservation to a shared object, so the bytes stay counted until its last reference dies
// (a map set replaced by an upload while a plan still runs on it stays counted until the plan
// ends).
//
// Thread-safety: every method is safe from any thread (one atomic counter; no lock).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string_view>
#include <utility>

#include "rescueplan/core/status.h"

namespace rescueplan::server {

class MemoryBudget;

// Bytes held against a MemoryBudget; released on destruction (or Release()).
class Reservation {
 public:
  Reservation() = default;
  Reservation(Reservation&& other) noexcept { *this = std::move(other); }
  Reservation& operator=(Reservation&& other) noexcept;
  Reservation(const Reservation&) = delete;
  Reservation& operator=(const Reservation&) = delete;
  ~Reservation() { Release(); }

  std::int64_t bytes() const { return bytes_; }
  // Gives the bytes back now (idempotent).
  void Release();
  // Grows (delta > 0, may fail like MemoryBudget::Reserve) or shrinks (delta < 0) this
  // reservation in place; on failure nothing changes.
  [[nodiscard]] Status Resize(std::int64_t new_bytes, std::string_view what);

 private:
  friend class MemoryBudget;
  Reservation(MemoryBudget* budget, std::int64_t bytes) : budget_(budget), bytes_(bytes) {}
  MemoryBudget* budget_ = nullptr;
  std::int64_t bytes_ = 0;
};

class MemoryBudget {
 public:
  // `limit_bytes` > 0: the most bytes all reservations together may hold.
  explicit MemoryBudget(std::int64_t limit_bytes) : limit_(limit_bytes) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  // Reserves `bytes` (>= 0) for `what` (e.g. "the upload of session 3f2a..."), or fails with
  // kResourceExhausted: "<what> needs N bytes but only M of the server's memory budget of L
  // bytes (--max-memory-bytes) are free".
  [[nodiscard]] Result<Reservation> Reserve(std::int64_t bytes, std::string_view what);

  std::int64_t used() const { return used_.load(std::memory_order_relaxed); }
  std::int64_t limit() const { return limit_; }

 private:
  friend class Reservation;
  [[nodiscard]] Status Take(std::int64_t bytes, std::string_view what);
  void Give(std::int64_t bytes) { used_.fetch_sub(bytes, std::memory_order_relaxed); }

  const std::int64_t limit_;
  std::atomic<std::int64_t> used_{0};
};

// `object` with `reservation` kept alive beside it: the bytes are released when the last copy of
// the returned pointer is gone.
template <typename T>
std::shared_ptr<const T> Attach(std::shared_ptr<const T> object, Reservation reservation) {
  struct Holder {
    std::shared_ptr<const T> object;
    Reservation reservation;
  };
  auto holder = std::make_shared<Holder>(Holder{std::move(object), std::move(reservation)});
  const T* raw = holder->object.get();
  return std::shared_ptr<const T>(std::move(holder), raw);
}

}  // namespace rescueplan::server
