#include "rescueplan/server/memory_budget.h"

#include <string>

namespace rescueplan::server {

Reservation& Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void Reservation::Release() {
  if (budget_ != nullptr && bytes_ > 0) budget_->Give(bytes_);
  budget_ = nullptr;
  bytes_ = 0;
}

Status Reservation::Resize(std::int64_t new_bytes, std::string_view what) {
  if (budget_ == nullptr) return Status::Internal("Resize of an empty reservation");
  if (new_bytes < 0) return Status::Internal("Resize to a negative size");
  if (new_bytes > bytes_) {
    Status taken = budget_->Take(new_bytes - bytes_, what);
    if (!taken.ok()) return taken;
  } else {
    budget_->Give(bytes_ - new_bytes);
  }
  bytes_ = new_bytes;
  return Status::Ok();
}

Status MemoryBudget::Take(std::int64_t bytes, std::string_view what) {
  std::int64_t used = used_.load(std::memory_order_relaxed);
  // Compare-and-swap so that two concurrent reservations can never both pass the limit.
  while (true) {
    if (bytes > limit_ - used) {
      const std::int64_t free_bytes = used < limit_ ? limit_ - used : 0;
      return Status::ResourceExhausted(
          std::string(what) + " needs " + std::to_string(bytes) + " bytes but only " +
          std::to_string(free_bytes) + " of the server's memory budget of " +
          std::to_string(limit_) + " bytes (--max-memory-bytes) are free");
    }
    if (used_.compare_exchange_weak(used, used + bytes, std::memory_order_relaxed)) {
      return Status::Ok();
    }
  }
}

Result<Reservation> MemoryBudget::Reserve(std::int64_t bytes, std::string_view what) {
  if (bytes < 0) return Status::Internal("negative memory reservation for " + std::string(what));
  Status taken = Take(bytes, what);
  if (!taken.ok()) return taken;
  return Reservation(this, bytes);
}

}  // namespace rescueplan::server
