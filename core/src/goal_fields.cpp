#include "rescueplan/core/goal_fields.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include "step_cost.h"

namespace rescueplan {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The exact order and the one rounding are shared with A* and DistanceField (step_cost.h).
bool Reached(StepCount s) { return detail::StepsReached(s); }
bool Less(StepCount x, StepCount y) { return detail::StepsLess(x, y); }
bool Same(StepCount x, StepCount y) { return x.straight == y.straight && x.diagonal == y.diagonal; }
double Value(StepCount s) { return detail::StepsValue(s); }

StepCount Plus(StepCount s, bool diagonal) {
  return diagonal ? StepCount{s.straight, s.diagonal + 1} : StepCount{s.straight + 1, s.diagonal};
}

// floor(a + b sqrt(2)) exactly: 2b^2 < 2^53 is exact in a double and never a perfect square for
// b > 0, so the rounded square root cannot cross an integer.
std::size_t Bucket(StepCount s) {
  const double b = s.diagonal;
  return std::size_t(s.straight) + std::size_t(std::floor(std::sqrt(2.0 * b * b)));
}

// Calls f(v, diagonal) for every legal move u -> v of `grid` (symmetric, so also v -> u).
template <typename F>
inline void ForMoves(const Grid& grid, int u, const SearchOptions& o, F&& f) {
  const int cols = grid.cols();
  const int r = u / cols, c = u % cols;
  const int n = NeighbourCount(o.connectivity);
  for (int k = 0; k < n; ++k) {
    const Offset d = kNeighbourOffsets[k];
    if (grid.MoveLegal(r, c, d.dr, d.dc, o.allow_corner_cutting))
      f((r + d.dr) * cols + (c + d.dc), k >= 4);
  }
}

// The cell itself and its 8 neighbours inside the grid: where a changed cell can alter moves
// (as a move's target, or as the side cell of a diagonal).
template <typename F>
inline void ForNeighbourhood(int rows, int cols, int u, F&& f) {
  const int r = u / cols, c = u % cols;
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc)
      if (r + dr >= 0 && r + dr < rows && c + dc >= 0 && c + dc < cols)
        f((r + dr) * cols + (c + dc));
}

struct HeapItem {
  StepCount key;
  int cell;
};
struct HeapAfter {  // min-heap on the exact key, then the cell index
  bool operator()(const HeapItem& a, const HeapItem& b) const {
    if (Less(b.key, a.key)) return true;
    if (Less(a.key, b.key)) return false;
    return a.cell > b.cell;
  }
};

}  // namespace

void GoalField::Set(CellIndex cell, StepCount s) {
  steps_[cell] = s;
  dist_[cell] = Value(s);
}

// Dial's buckets of width 1: a step adds 1 or sqrt(2), so a cell of bucket k only relaxes into
// buckets k+1 and k+2 and every label of bucket k is final when the bucket is reached.
Status GoalField::RunFromScratch(const Grid& grid, const StopCheck& stop) {
  steps_.assign(grid.size(), StepCount{kUnreachedSteps, 0});
  dist_.assign(grid.size(), kInf);
  if (grid.Blocked(goal_)) return Status::Ok();
  std::vector<std::uint8_t> settled(grid.size(), 0);
  std::vector<int> ring[3];
  Set(goal_, StepCount{0, 0});
  ring[0].push_back(goal_);
  std::size_t pending = 1, settled_count = 0;
  for (std::size_t k = 0; pending > 0; ++k) {
    std::vector<int>& bucket = ring[k % 3];
    for (std::size_t i = 0; i < bucket.size(); ++i) {
      const int u = bucket[i];
      if (settled[u]) continue;
      settled[u] = 1;
      if (++settled_count % kStopPollInterval == 0) {
        if (Status s = stop(); !s.ok()) return s;
      }
      const StepCount su = steps_[u];
      ForMoves(grid, u, options_, [&](int v, bool diagonal) {
        const StepCount cand = Plus(su, diagonal);
        if (!settled[v] && Less(cand, steps_[v])) {
          Set(v, cand);
          ring[Bucket(cand) % 3].push_back(v);
          ++pending;
        }
      });
    }
    pending -= bucket.size();
    bucket.clear();
  }
  return Status::Ok();
}

Result<GoalField> GoalField::Compute(const Grid& grid, CellIndex goal, const SearchOptions& options,
                                     const StopCheck& stop) {
  if (goal < 0 || std::size_t(goal) >= grid.size())
    return Status::InvalidArgument("goal field: goal index " + std::to_string(goal) +
                                   " is outside the " + std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = check(); !s.ok()) return s;
  GoalField f;
  f.rows_ = grid.rows();
  f.cols_ = grid.cols();
  f.goal_ = goal;
  f.options_ = options;
  if (Status s = f.RunFromScratch(grid, check); !s.ok()) return s;
  return f;
}

// Two phases (docs/decisions.md, "Mission loop"), Raise then Lower. Every move whose legality
// changed has both ends among the seeds, so afterwards each legal move satisfies
// d(u) <= d(v) + step and the labels are the exact distances.
Status GoalField::Update(const Grid& grid, const std::vector<CellIndex>& changed,
                         const StopCheck& stop) {
  if (Status s = CheckUpdate(grid, changed); !s.ok()) return s;
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = check(); !s.ok()) return s;
  relabelled_ = 0;
  if (changed.empty()) return Status::Ok();
  if (grid.Blocked(goal_)) {  // nothing can reach a blocked goal
    for (std::size_t c = 0; c < steps_.size(); ++c)
      if (Reached(steps_[c])) ++relabelled_;
    steps_.assign(grid.size(), StepCount{kUnreachedSteps, 0});
    dist_.assign(grid.size(), kInf);
    return Status::Ok();
  }
  std::vector<CellIndex> seeds;
  std::size_t work = 0;  // cells handled by both phases, for the stop check's poll interval
  if (Status s = Raise(grid, changed, check, &seeds, &work); !s.ok()) return s;
  return Lower(grid, seeds, check, &work);
}

Status GoalField::CheckUpdate(const Grid& grid, const std::vector<CellIndex>& changed) const {
  if (grid.rows() != rows_ || grid.cols() != cols_)
    return Status::InvalidArgument("goal field update: grid is " + std::to_string(grid.rows()) +
                                   " x " + std::to_string(grid.cols()) + ", field is " +
                                   std::to_string(rows_) + " x " + std::to_string(cols_));
  for (CellIndex c : changed)
    if (c < 0 || std::size_t(c) >= grid.size())
      return Status::InvalidArgument("goal field update: changed cell " + std::to_string(c) +
                                     " is outside the grid");
  return Status::Ok();
}

// Phase 1: a reached cell is kept only while some legal move leads to a neighbour whose label
// plus the step equals its own (it is "supported"); otherwise it becomes unreached and its
// neighbours are checked again. Seeds: the changed cells and their neighbourhoods, plus every
// raised cell. Afterwards every label is the length of a real path in the new grid (an upper
// bound).
Status GoalField::Raise(const Grid& grid, const std::vector<CellIndex>& changed,
                        const StopCheck& check, std::vector<CellIndex>* seeds, std::size_t* work) {
  std::vector<int> stack;
  // Per-cell marks (0 unseen, 1 on the stack, 2 checked) in a scratch array reused on this
  // thread; only the cells marked here are cleared again, so an update costs nothing per cell
  // of the grid.
  thread_local std::vector<std::uint8_t> queued;
  thread_local std::vector<int> touched;
  if (queued.size() < grid.size()) queued.assign(grid.size(), 0);
  touched.clear();
  struct Clear {
    ~Clear() {
      for (int v : touched) queued[v] = 0;
    }
  } clear_on_exit;
  for (CellIndex c : changed)
    ForNeighbourhood(rows_, cols_, c, [&](int v) {
      if (queued[v] == 0) {
        queued[v] = 1;
        touched.push_back(v);
        seeds->push_back(v);
        stack.push_back(v);
      }
    });
  while (!stack.empty()) {
    const int u = stack.back();
    stack.pop_back();
    queued[u] = 2;  // seen (kept apart from "on the stack")
    if (++*work % kStopPollInterval == 0) {
      if (Status s = check(); !s.ok()) return s;
    }
    if (!Reached(steps_[u]) || u == goal_) continue;
    bool supported = false;
    if (!grid.Blocked(u)) {
      const StepCount su = steps_[u];
      ForMoves(grid, u, options_, [&](int v, bool diagonal) {
        if (!supported && Reached(steps_[v]) && Same(Plus(steps_[v], diagonal), su))
          supported = true;
      });
    }
    if (supported) continue;
    Set(u, StepCount{kUnreachedSteps, 0});
    ++relabelled_;
    seeds->push_back(u);
    // Cells that may have leaned on u: u's move-model neighbours (moves are symmetric).
    const int r = u / cols_, c = u % cols_;
    for (int k = 0; k < NeighbourCount(options_.connectivity); ++k) {
      const int vr = r + kNeighbourOffsets[k].dr, vc = c + kNeighbourOffsets[k].dc;
      if (vr < 0 || vc < 0 || vr >= rows_ || vc >= cols_) continue;
      const int v = vr * cols_ + vc;
      if (queued[v] != 1 && Reached(steps_[v])) {
        if (queued[v] == 0) touched.push_back(v);
        queued[v] = 1;
        stack.push_back(v);
      }
    }
  }
  return Status::Ok();
}

// Phase 2: every seed takes the best label its legal moves offer; those that improve start a
// Dijkstra (exact keys) that lowers labels outwards until nothing improves.
Status GoalField::Lower(const Grid& grid, const std::vector<CellIndex>& seeds,
                        const StopCheck& check, std::size_t* work) {
  std::priority_queue<HeapItem, std::vector<HeapItem>, HeapAfter> heap;
  if (!Same(steps_[goal_], StepCount{0, 0})) {
    Set(goal_, StepCount{0, 0});
    ++relabelled_;
    heap.push({steps_[goal_], goal_});
  }
  for (CellIndex u : seeds) {
    if (grid.Blocked(u)) continue;
    StepCount best = steps_[u];
    ForMoves(grid, u, options_, [&](int v, bool diagonal) {
      if (Reached(steps_[v]) && Less(Plus(steps_[v], diagonal), best))
        best = Plus(steps_[v], diagonal);
    });
    if (Less(best, steps_[u])) {
      Set(u, best);
      ++relabelled_;
      heap.push({best, u});
    }
  }
  while (!heap.empty()) {
    const HeapItem top = heap.top();
    heap.pop();
    if (!Same(top.key, steps_[top.cell])) continue;  // stale
    if (++*work % kStopPollInterval == 0) {
      if (Status s = check(); !s.ok()) return s;
    }
    ForMoves(grid, top.cell, options_, [&](int v, bool diagonal) {
      const StepCount cand = Plus(top.key, diagonal);
      if (Less(cand, steps_[v])) {
        Set(v, cand);
        ++relabelled_;
        heap.push({cand, v});
      }
    });
  }
  return Status::Ok();
}

Grid EffectiveGrid(const Belief& belief, int i) {
  Grid g = belief.prior().grid(i);
  const std::vector<std::int8_t>& overlay = belief.overlay();
  for (std::size_t c = 0; c < overlay.size(); ++c)
    if (overlay[c] != std::int8_t(CellKnowledge::kUnknown)) g.SetBlocked(int(c), overlay[c] == 1);
  return g;
}

Result<BeliefFields> BeliefFields::Create(const Belief& belief, Cell goal,
                                          const SearchOptions& options, const StopCheck& stop) {
  const MapSet& maps = belief.prior();
  if (goal.row < 0 || goal.col < 0 || goal.row >= maps.rows() || goal.col >= maps.cols())
    return Status::InvalidArgument("goal (" + std::to_string(goal.row) + ", " +
                                   std::to_string(goal.col) + ") is outside the " +
                                   std::to_string(maps.rows()) + " x " +
                                   std::to_string(maps.cols()) + " grid");
  BeliefFields out;
  out.goal_ = goal.row * maps.cols() + goal.col;
  out.options_ = options;
  for (int i = 0; i < maps.size(); ++i) {
    out.grids_.push_back(EffectiveGrid(belief, i));
    Result<GoalField> f = GoalField::Compute(out.grids_.back(), out.goal_, options, stop);
    if (!f.ok()) return f.status();
    out.fields_.push_back(std::move(f).value());
  }
  return out;
}

Status BeliefFields::Update(const Belief& belief, const std::vector<CellChange>& changes,
                            const StopCheck& stop) {
  const MapSet& maps = belief.prior();
  if (maps.size() != size() || (size() > 0 && maps.cells() != grids_[0].size()))
    return Status::FailedPrecondition("belief fields follow another map set");
  repaired_ = 0;
  // The kept effective map set follows the grids while it is ours alone; else it is dropped.
  if (kept_.maps && kept_.maps.use_count() > 1) kept_ = Kept();
  std::vector<int> kept_position(std::size_t(size()), -1);
  for (std::size_t k = 0; k < kept_.source.size(); ++k) kept_position[kept_.source[k]] = int(k);
  for (int i = 0; i < size(); ++i) {
    std::vector<CellIndex> changed;
    for (const CellChange& ch : changes) {
      // A cell that became unknown again (a reset followed) takes the hypothesis' own value.
      const bool now = ch.after == CellKnowledge::kUnknown ? maps.grid(i).Blocked(ch.index)
                                                           : ch.after == CellKnowledge::kBlocked;
      if (grids_[i].Blocked(ch.index) != now) {
        grids_[i].SetBlocked(ch.index, now);
        if (kept_position[i] >= 0) kept_.maps->SetCell(kept_position[i], ch.index, now);
        changed.push_back(ch.index);
      }
    }
    if (changed.empty()) continue;
    ++repaired_;
    if (Status s = fields_[i].Update(grids_[i], changed, stop); !s.ok()) {
      kept_ = Kept();
      return s;
    }
  }
  return Status::Ok();
}

Result<std::shared_ptr<const MapSet>> BeliefFields::EffectiveMapSet(
    const MapSet& prior, const std::vector<int>& source, const std::vector<double>& weights) const {
  if (source.size() != weights.size())
    return Status::InvalidArgument("effective map set: " + std::to_string(weights.size()) +
                                   " weights for " + std::to_string(source.size()) + " hypotheses");
  for (int i : source)
    if (i < 0 || i >= size() || i >= prior.size())
      return Status::InvalidArgument("effective map set: no hypothesis " + std::to_string(i));
  if (kept_.maps && kept_.source == source && kept_.maps.use_count() == 1) {
    if (Status s = kept_.maps->SetWeights(weights); !s.ok()) return s;
    return std::shared_ptr<const MapSet>(kept_.maps);
  }
  // Another subset: the kept map set's grids (equal to grids_, Update keeps them in step) are
  // moved into the new one instead of copied when no one else holds it.
  std::vector<Grid> reuse(static_cast<std::size_t>(size()));
  if (kept_.maps && kept_.maps.use_count() == 1) {
    std::vector<Hypothesis> old = kept_.maps->TakeHypotheses();
    for (std::size_t k = 0; k < old.size(); ++k) reuse[kept_.source[k]] = std::move(old[k].grid);
  }
  kept_ = Kept();
  MapSetInput in = InputLike(prior);
  for (std::size_t k = 0; k < source.size(); ++k) {
    Grid& g = reuse[source[k]];
    in.hypotheses.push_back({prior.hypothesis(source[k]).name, weights[k],
                             g.size() == 0 ? grids_[source[k]] : std::move(g)});
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  if (!m.ok()) return m.status();
  kept_.source = source;
  kept_.maps = std::make_shared<MapSet>(std::move(m).value());
  return std::shared_ptr<const MapSet>(kept_.maps);
}

std::int64_t BeliefFields::EffectiveMapSetBytes(const MapSet& prior) {
  return std::int64_t(prior.cells()) * (prior.size() + 10);
}

}  // namespace rescueplan
