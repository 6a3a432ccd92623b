// StopCheck: how callers bound the work of a long search (deadline, cancellation), in the spirit
// of nav2's cancel_checker and OMPL's PlannerTerminationCondition. Searches poll it every
// kStopPollInterval expansions (and once before they start); when it returns a non-OK status the
// search stops at once and returns that status (kDeadlineExceeded or kCancelled).
//
// Thread-safety: the callable is invoked from the searching thread only; it may read atomics
// written by other threads.
#pragma once

#include <chrono>
#include <functional>

#include "rescueplan/core/status.h"

namespace rescueplan {

// Returns OK to continue, or the status to stop with.
using StopCheck = std::function<Status()>;

// How many node expansions pass between two polls of the stop check.
inline constexpr int kStopPollInterval = 4096;

// A stop check that never stops.
StopCheck NeverStop();

// `stop`, or a never-stopping check when `stop` is empty: what a search polls. The latter is one
// shared object, so a search that was given no check copies no std::function.
const StopCheck& OrNeverStop(const StopCheck& stop);

// A stop check that returns kDeadlineExceeded once `deadline` has passed.
StopCheck StopAtDeadline(std::chrono::steady_clock::time_point deadline);

}  // namespace rescueplan
