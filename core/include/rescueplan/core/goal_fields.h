// Goal distance fields for fast replanning (algorithms.md §7.1's d_i): exact per-cell distances
// to one goal that are repaired in place when a few cells change, instead of recomputed.
//
// A field stores for every cell the numbers a (straight) and b (diagonal) of steps of a shortest
// path to the goal, compared exactly as a + b sqrt(2) (algorithms.md §3; sqrt(2) is irrational, so
// the minimal pair is unique), and the value a + b * kSqrt2 rounded once. Any correct algorithm
// therefore yields the same bits, which is what makes "incremental == from scratch" exact.
// Values equal DistanceField's bit for bit (it computes the same exact minimum and rounds it the
// same way).
//
// BeliefFields keeps one such field per hypothesis on the belief's effective grids (each
// hypothesis with the known overlay applied) and updates only the hypotheses whose effective
// grid an observation changed, and only around the changed cells (docs/decisions.md, "Mission
// loop", for the repair rule).
//
// Thread-safety: values; const access is safe from many threads, Update needs exclusive access.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rescueplan/core/belief.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

class GoalField {
 public:
  GoalField() = default;

  // Dijkstra from `goal` over the free cells of `grid` (moves are symmetric). A blocked goal
  // gives a field that is +inf everywhere. kInvalidArgument when the goal is outside the grid;
  // stop-check statuses (polled before and every kStopPollInterval settled cells).
  static Result<GoalField> Compute(const Grid& grid, CellIndex goal, const SearchOptions& options,
                                   const StopCheck& stop = NeverStop());

  // Repairs the field for `grid`, the new grid, where `changed` lists every cell whose blocked
  // value differs from the grid the field was computed or last updated for (extra cells are
  // harmless; a missing one leaves the field wrong). The result equals Compute(grid, ...) bit for
  // bit. kInvalidArgument when the grid size differs or a changed cell is outside; stop-check
  // statuses leave the field invalid (recompute it).
  Status Update(const Grid& grid, const std::vector<CellIndex>& changed,
                const StopCheck& stop = NeverStop());

  // Distance to the goal per cell, cell units, +inf where unreachable or blocked.
  const std::vector<double>& distances() const { return dist_; }
  const std::vector<StepCount>& steps() const { return steps_; }
  CellIndex goal() const { return goal_; }
  const SearchOptions& options() const { return options_; }
  // Cells whose label the last Update rewrote (raised or lowered): the work it did.
  std::size_t last_update_relabelled() const { return relabelled_; }

 private:
  int rows_ = 0, cols_ = 0;
  CellIndex goal_ = 0;
  SearchOptions options_;
  std::vector<StepCount> steps_;
  std::vector<double> dist_;
  std::size_t relabelled_ = 0;

  void Set(CellIndex cell, StepCount s);
  Status RunFromScratch(const Grid& grid, const StopCheck& stop);
  // Update's phases (goal_fields.cpp): its argument checks, then raise the labels the change
  // left unsupported (collecting the seeds), then lower from the seeds. `work` counts the cells
  // both phases handle, for the stop check's poll interval.
  Status CheckUpdate(const Grid& grid, const std::vector<CellIndex>& changed) const;
  Status Raise(const Grid& grid, const std::vector<CellIndex>& changed, const StopCheck& check,
               std::vector<CellIndex>* seeds, std::size_t* work);
  Status Lower(const Grid& grid, const std::vector<CellIndex>& seeds, const StopCheck& check,
               std::size_t* work);
};

// Per-hypothesis fields on the belief's effective grids, for one goal and move model.
class BeliefFields {
 public:
  BeliefFields() = default;

  // Builds the effective grids and computes every field. kInvalidArgument for a goal outside the
  // grid; stop-check statuses.
  static Result<BeliefFields> Create(const Belief& belief, Cell goal, const SearchOptions& options,
                                     const StopCheck& stop = NeverStop());

  // Brings the grids and fields in step with `belief` after the Observe calls whose `changes`
  // are given (in order; several calls' changes may be concatenated; a change to kUnknown, as
  // after Reset, restores the hypothesis' own value). Only hypotheses whose
  // effective grid changed are repaired. kFailedPrecondition when `belief` is not the one these
  // fields follow (other map set size or hypothesis count); after a stop-check status, rebuild.
  Status Update(const Belief& belief, const std::vector<CellChange>& changes,
                const StopCheck& stop = NeverStop());

  int size() const { return int(fields_.size()); }
  CellIndex goal() const { return goal_; }
  const SearchOptions& options() const { return options_; }
  // Effective grid of hypothesis i: its own grid with every known cell as observed.
  const Grid& grid(int i) const { return grids_[i]; }
  const GoalField& field(int i) const { return fields_[i]; }
  // Hypotheses whose field the last Update repaired.
  int last_update_hypotheses() const { return repaired_; }

  // The map set of the effective grids of the hypotheses `source` (prior indices, increasing,
  // not empty) with `weights` (one per source, finite and > 0) divided by their sum, with the
  // names and geometry of `prior`: what MapSet::Create would build from them, bit for bit.
  // The last one is kept: while no one else holds it, the next call for the same hypotheses only
  // replaces its weights, and Update changes its cells with the grids', so a warm plan costs no
  // copy of N grids. A returned map set is never changed afterwards. Errors: MapSet::Create's.
  // Like Update, not to be called from two threads at once; copies of these fields do not share
  // the kept map set.
  Result<std::shared_ptr<const MapSet>> EffectiveMapSet(const MapSet& prior,
                                                        const std::vector<int>& source,
                                                        const std::vector<double>& weights) const;

  // Bytes EffectiveMapSet may keep beyond the grids and fields, for a map set like `prior`: its
  // own copy of the grids, mask, fixed and any-blocked layers (N + 10 bytes per cell).
  static std::int64_t EffectiveMapSetBytes(const MapSet& prior);

 private:
  // EffectiveMapSet's kept map set; a copy starts without one.
  struct Kept {
    std::vector<int> source;
    std::shared_ptr<MapSet> maps;
    Kept() = default;
    Kept(const Kept&) {}
    Kept& operator=(const Kept&) {
      source.clear();
      maps.reset();
      return *this;
    }
    Kept(Kept&&) = default;
    Kept& operator=(Kept&&) = default;
  };

  CellIndex goal_ = 0;
  SearchOptions options_;
  std::vector<Grid> grids_;
  std::vector<GoalField> fields_;
  int repaired_ = 0;
  mutable Kept kept_;
};

// The effective grid of hypothesis i under `belief` (its grid, known cells as observed).
Grid EffectiveGrid(const Belief& belief, int i);

}  // namespace rescueplan
