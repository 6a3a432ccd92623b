#include "rescueplan/core/options.h"

#include <cmath>
#include <string>

namespace rescueplan {

// Enums are checked by their integer value: a caller converting from a wire format can hand us
// any value, and a switch over the named values alone would let an out-of-range one through.
Status ValidateOptions(const PlanOptions& options) {
  const int connectivity = static_cast<int>(options.search.connectivity);
  if (connectivity != static_cast<int>(Connectivity::kEight) &&
      connectivity != static_cast<int>(Connectivity::kFour)) {
    return Status::InvalidArgument("search.connectivity must be eight (0) or four (1), got " +
                                   std::to_string(connectivity));
  }
  const int heuristic = static_cast<int>(options.search.heuristic);
  if (heuristic != static_cast<int>(Heuristic::kMoveModel) &&
      heuristic != static_cast<int>(Heuristic::kEuclidean)) {
    return Status::InvalidArgument(
        "search.heuristic must be move_model (0) or euclidean (1), got " +
        std::to_string(heuristic));
  }
  if (!std::isfinite(options.gamma) || options.gamma < 1.0) {
    return Status::InvalidArgument("gamma must be finite and >= 1, got " +
                                   std::to_string(options.gamma));
  }
  const int repair = static_cast<int>(options.repair);
  if (repair != static_cast<int>(RepairRule::kLocal) &&
      repair != static_cast<int>(RepairRule::kReplan)) {
    return Status::InvalidArgument("repair must be local (0) or replan (1), got " +
                                   std::to_string(repair));
  }
  if (options.exact_state_budget < 1) {
    return Status::InvalidArgument("exact_state_budget must be >= 1, got " +
                                   std::to_string(options.exact_state_budget));
  }
  return Status::Ok();
}

const char* ConnectivityName(Connectivity c) {
  switch (c) {
    case Connectivity::kEight: return "eight";
    case Connectivity::kFour: return "four";
  }
  return "unknown";
}

const char* HeuristicName(Heuristic h) {
  switch (h) {
    case Heuristic::kMoveModel: return "move_model";
    case Heuristic::kEuclidean: return "euclidean";
  }
  return "unknown";
}

const char* RepairRuleName(RepairRule r) {
  switch (r) {
    case RepairRule::kLocal: return "local";
    case RepairRule::kReplan: return "replan";
  }
  return "unknown";
}

}  // namespace rescueplan
