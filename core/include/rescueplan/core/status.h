// Status and Result: how the core reports failure. Nothing in core/ throws across its API;
// every fallible call returns a Status (or a Result<T>) whose code classifies the failure and
// whose message names the bad field, hypothesis or cell. The service maps codes to gRPC status
// codes in exactly one place (api/: api::ToGrpcStatus).
//
// Both are [[nodiscard]]: a dropped Status is a dropped error. Reading the value of a Result
// that holds an error is a bug; it prints the status to stderr and aborts in every build type
// (never undefined behaviour), and a Result built from an OK Status (no value) holds an
// kInternal error instead of pretending to succeed.
//
// Thread-safety: plain values; safe to copy between threads.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace rescueplan {

enum class StatusCode {
  kOk = 0,              // Success.
  kInvalidArgument,     // Malformed input: sizes differ, bad weight, start == goal, bad option.
  kFailedPrecondition,  // Well-formed but unplannable here: start/goal blocked or goal
                        // unreachable in some hypothesis, or no hypotheses at all.
  kNotFound,  // The search finished and found no path (e.g. fused search, algorithms.md §4.5).
  kResourceExhausted,  // A limit was hit (state budget of the exact search, sizes).
  kDeadlineExceeded,   // The stop check reported that the deadline passed.
  kCancelled,          // The stop check reported that the caller went away.
  kInternal,           // A bug: an invariant of the core does not hold.
  kUnauthenticated,    // The caller gave no valid credentials (the service's token check;
                       // the core itself never returns it).
  kUnavailable,        // A service the caller depends on (the session store) is unreachable.
};

// Short upper-case name of a code, e.g. "INVALID_ARGUMENT".
const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK.
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string m) {
    return {StatusCode::kInvalidArgument, std::move(m)};
  }
  static Status FailedPrecondition(std::string m) {
    return {StatusCode::kFailedPrecondition, std::move(m)};
  }
  static Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status ResourceExhausted(std::string m) {
    return {StatusCode::kResourceExhausted, std::move(m)};
  }
  static Status DeadlineExceeded(std::string m) {
    return {StatusCode::kDeadlineExceeded, std::move(m)};
  }
  static Status Cancelled(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }
  static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
  static Status Unauthenticated(std::string m) {
    return {StatusCode::kUnauthenticated, std::move(m)};
  }
  static Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: weight of hypothesis 2 ..." or "OK".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

namespace internal {
// Prints "Result::value() called on an error: <status>" to stderr and aborts.
[[noreturn]] void DieOnResultWithoutValue(const Status& status);
// The status a Result holds when it was built from an OK Status, which carries no value.
Status OkStatusWithoutValue();
}  // namespace internal

// A value or a non-OK status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit on purpose
  // An OK `status` is a caller's bug (there is no value): the Result then holds kInternal.
  Result(Status status)  // NOLINT: implicit on purpose
      : status_(status.ok() ? internal::OkStatusWithoutValue() : std::move(status)) {}

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return Checked(); }
  const T& value() const& { return Checked(); }
  T&& value() && { return std::move(Checked()); }
  T* operator->() { return &Checked(); }
  const T* operator->() const { return &Checked(); }
  T& operator*() & { return Checked(); }
  const T& operator*() const& { return Checked(); }
  T&& operator*() && { return std::move(Checked()); }

 private:
  T& Checked() {
    if (!value_.has_value()) internal::DieOnResultWithoutValue(status_);
    return *value_;
  }
  const T& Checked() const {
    if (!value_.has_value()) internal::DieOnResultWithoutValue(status_);
    return *value_;
  }

  Status status_;
  std::optional<T> value_;
};

}  // namespace rescueplan
