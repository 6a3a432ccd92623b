#include "rescueplan/core/stop.h"

namespace rescueplan {

StopCheck NeverStop() {
  return [] { return Status::Ok(); };
}

const StopCheck& OrNeverStop(const StopCheck& stop) {
  static const StopCheck never = NeverStop();
  return stop ? stop : never;
}

StopCheck StopAtDeadline(std::chrono::steady_clock::time_point deadline) {
  return [deadline] {
    if (std::chrono::steady_clock::now() >= deadline)
      return Status::DeadlineExceeded("the plan ran past its deadline and was stopped");
    return Status::Ok();
  };
}

}  // namespace rescueplan
