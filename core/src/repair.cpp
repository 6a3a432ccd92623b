// Repair of a planning path into obs_path_i (algorithms.md §5): the paper's local detour with loop
// cutting after the discovery point, or a full replan at the first conflict.
#include "rescueplan/core/repair.h"

#include <cmath>
#include <string>
#include <unordered_map>

#include "rescueplan/core/cell_text.h"

namespace rescueplan {
namespace {

bool StepLegal(const Grid& grid, CellIndex from, CellIndex to, bool allow_corner_cutting) {
  const Cell a = grid.CellOf(from), b = grid.CellOf(to);
  return grid.MoveLegal(a.row, a.col, b.row - a.row, b.col - a.col, allow_corner_cutting);
}

// The path must be inside the grid, start free, end free and be a chain of moves of the model.
// Anything else means a caller broke an invariant (the request checks of algorithms.md §2 guarantee
// a free start and goal, and every search returns chains), hence kInternal.
Status CheckPlanningPath(const Grid& grid, const Path& path, const SearchOptions& options) {
  if (path.empty()) return Status::Internal("repair: the planning path is empty");
  const std::size_t cells = grid.size();
  for (std::size_t j = 0; j < path.size(); ++j) {
    if (path[j] < 0 || std::size_t(path[j]) >= cells)
      return Status::Internal("repair: planning path cell " + std::to_string(j) + " (index " +
                              std::to_string(path[j]) + ") is outside the " +
                              std::to_string(grid.rows()) + "x" + std::to_string(grid.cols()) +
                              " grid");
  }
  if (grid.Blocked(path.front()))
    return Status::Internal("repair: the planning path starts at " +
                            FormatCellIndex(path.front(), grid.cols()) +
                            ", which is blocked in this hypothesis");
  if (grid.Blocked(path.back()))
    return Status::Internal("repair: the planning path ends at " +
                            FormatCellIndex(path.back(), grid.cols()) +
                            ", which is blocked in this hypothesis");
  for (std::size_t j = 1; j < path.size(); ++j) {
    const Cell a = grid.CellOf(path[j - 1]), b = grid.CellOf(path[j]);
    const int dr = b.row - a.row, dc = b.col - a.col;
    const bool unit = dr >= -1 && dr <= 1 && dc >= -1 && dc <= 1 && (dr != 0 || dc != 0);
    const bool allowed =
        unit && (options.connectivity == Connectivity::kEight || dr == 0 || dc == 0);
    if (!allowed)
      return Status::Internal("repair: planning path step " + std::to_string(j) + " from " +
                              FormatCellIndex(path[j - 1], grid.cols()) + " to " +
                              FormatCellIndex(path[j], grid.cols()) + " is not a move of the " +
                              ConnectivityName(options.connectivity) + "-connected model");
  }
  return Status::Ok();
}

// algorithms.md §5 loop cutting on path[from..]: scanning from `from`, when a cell appears again,
// everything after its first visit up to and including the repeat is dropped. path[0 .. from) is
// kept as it is, even where the rest goes back through it: the robot really drove that part.
void CutLoopsFrom(Path& path, std::size_t from) {
  std::unordered_map<CellIndex, std::size_t> first_visit;
  first_visit.reserve(path.size() - from);
  std::size_t out = from;  // compacting in place: path[from .. out) is the loop-free result
  for (std::size_t q = from; q < path.size(); ++q) {
    const int cell = path[q];
    auto it = first_visit.find(cell);
    if (it == first_visit.end()) {
      first_visit.emplace(cell, out);
      path[out++] = cell;
      continue;
    }
    const std::size_t keep = it->second;  // first visit stays, what follows it goes
    for (std::size_t k = keep + 1; k < out; ++k) first_visit.erase(path[k]);
    out = keep + 1;
  }
  path.resize(out);
}

// A* from `from` to `to`, or the one-cell path when they coincide.
Result<SearchResult> Detour(const Grid& grid, CellIndex from, CellIndex to,
                            const SearchOptions& options, AStar& workspace, const StopCheck& stop) {
  if (from == to) {
    SearchResult r;
    r.path = {from};
    return r;
  }
  return workspace.Search(grid, from, to, options, stop);
}

// Detour from `from` to the goal; kNotFound naming both cells when the goal is walled off from
// `from` in this hypothesis (other statuses, such as the stop check's, as they are).
Result<SearchResult> DetourToGoal(const Grid& grid, CellIndex from, CellIndex goal,
                                  const SearchOptions& options, AStar& workspace,
                                  const StopCheck& stop) {
  Result<SearchResult> detour = Detour(grid, from, goal, options, workspace, stop);
  if (detour.ok() || detour.status().code() != StatusCode::kNotFound) return detour;
  return Status::NotFound("repair: the goal " + FormatCellIndex(goal, grid.cols()) +
                          " cannot be reached from " + FormatCellIndex(from, grid.cols()) +
                          " in this hypothesis");
}

Result<RepairResult> RepairLocal(const Grid& grid, const Path& planning_path,
                                 const SearchOptions& options, AStar& workspace,
                                 const StopCheck& stop) {
  const bool cut = options.allow_corner_cutting;
  const int goal = planning_path.back();
  RepairResult result;
  Path cur = planning_path;
  // Each conflict consumes at least one cell of the not yet scanned tail of the planning path
  // (the detour ends at t = c_m, m >= j, or at the goal), so this bound is never reached unless
  // an invariant is broken.
  const int max_conflicts = int(planning_path.size()) + 1;
  std::size_t j = 1;
  while (j < cur.size()) {
    if (StepLegal(grid, cur[j - 1], cur[j], cut)) {
      ++j;
      continue;
    }
    if (++result.conflicts > max_conflicts)
      return Status::Internal("repair: more conflicts than planning path cells");
    if (result.first_conflict < 0) result.first_conflict = int(j);  // cur == planning path so far
    const std::size_t s_idx = j - 1;
    const int s = cur[s_idx];
    std::size_t t_idx = j;  // corner-only conflict: c_j itself is free, so t = c_j
    while (grid.Blocked(cur[t_idx])) ++t_idx;  // ends at the goal at the latest (checked free)
    Path next(cur.begin(), cur.begin() + s_idx);
    Result<SearchResult> detour = Detour(grid, s, cur[t_idx], options, workspace, stop);
    if (detour.ok()) {
      next.insert(next.end(), detour->path.begin(), detour->path.end());
      next.insert(next.end(), cur.begin() + t_idx + 1, cur.end());
    } else if (detour.status().code() == StatusCode::kNotFound) {
      // t is walled off from s in this hypothesis: go to the goal instead and drop the rest.
      Result<SearchResult> to_goal = DetourToGoal(grid, s, goal, options, workspace, stop);
      if (!to_goal.ok()) return to_goal.status();
      next.insert(next.end(), to_goal->path.begin(), to_goal->path.end());
    } else {
      return detour.status();
    }
    CutLoopsFrom(next, s_idx);
    cur.swap(next);
    j = s_idx + 1;  // go on scanning from s
  }
  result.obs_path = std::move(cur);
  result.length = PathLengthCells(result.obs_path, grid.cols());
  return result;
}

Result<RepairResult> RepairReplan(const Grid& grid, const Path& planning_path,
                                  const SearchOptions& options, AStar& workspace,
                                  const std::vector<double>* distance_to_goal,
                                  const StopCheck& stop) {
  const bool cut = options.allow_corner_cutting;
  const int goal = planning_path.back();
  RepairResult result;
  std::size_t j = 1;
  while (j < planning_path.size() && StepLegal(grid, planning_path[j - 1], planning_path[j], cut))
    ++j;
  if (j == planning_path.size()) {
    result.obs_path = planning_path;
    result.length = PathLengthCells(planning_path, grid.cols());
    return result;
  }
  result.conflicts = 1;
  result.first_conflict = int(j);
  const int s = planning_path[j - 1];
  // The driven part c_0 .. s, then the optimal way on from s (no loop cutting).
  Path driven(planning_path.begin(), planning_path.begin() + j);
  const double driven_length = PathLengthCells(driven, grid.cols());
  Result<SearchResult> rest = DetourToGoal(grid, s, goal, options, workspace, stop);
  if (!rest.ok()) return rest.status();
  const double rest_length = PathLengthCells(rest->path, grid.cols());
  double d_s = rest_length;
  if (distance_to_goal != nullptr) {
    d_s = (*distance_to_goal)[s];
    // Both are optimal lengths of the same query; they may differ only by rounding.
    if (!(std::fabs(d_s - rest_length) <= 1e-6 * (1.0 + rest_length)))
      return Status::Internal("repair: distance_to_goal at " + FormatCellIndex(s, grid.cols()) +
                              " is " + std::to_string(d_s) + " but A* found " +
                              std::to_string(rest_length));
  }
  driven.insert(driven.end(), rest->path.begin() + 1, rest->path.end());
  result.obs_path = std::move(driven);
  result.length = driven_length + d_s;  // L = len_i + d_i(s)
  return result;
}

}  // namespace

Result<RepairResult> RepairPath(const Grid& grid, const Path& planning_path, RepairRule rule,
                                const SearchOptions& options, AStar& workspace,
                                const std::vector<double>* distance_to_goal,
                                const StopCheck& stop) {
  if (rule != RepairRule::kLocal && rule != RepairRule::kReplan)
    return Status::InvalidArgument("repair rule has an unknown value");
  if (distance_to_goal != nullptr && distance_to_goal->size() != grid.size())
    return Status::InvalidArgument(
        "distance_to_goal has " + std::to_string(distance_to_goal->size()) +
        " entries but the grid has " + std::to_string(grid.size()) + " cells");
  if (Status s = CheckPlanningPath(grid, planning_path, options); !s.ok()) return s;
  if (stop) {  // an empty stop check never stops; the A* calls below treat it so too
    if (Status s = stop(); !s.ok()) return s;
  }
  if (rule == RepairRule::kLocal) return RepairLocal(grid, planning_path, options, workspace, stop);
  return RepairReplan(grid, planning_path, options, workspace, distance_to_goal, stop);
}

}  // namespace rescueplan
