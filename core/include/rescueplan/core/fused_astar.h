// Improved (fused) multi-map A* (SPEC 4, paper sections 2.3-2.4): one planning_path for the whole
// map set, ordered by f = E_g + h with E_g = sum_i w_i g_i (paper Formulas 4-6), with the
// corner rule, the random-obstacle replacement rule and the penalty factor gamma.
//
// The per-cell g vectors are evaluated for all hypotheses at once from the map set's per-cell
// blocked masks, so N hypotheses cost far less than N searches. FusedAStar is a reusable
// workspace (generation stamps, no allocation per node once warm); one per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct FusedResult {
  Path planning_path;            // start .. goal; may cross random obstacles.
  double expected_g = 0;         // E_g(goal) in cell units.
  std::vector<double> g;         // g_i(goal) per hypothesis, cell units.
  std::uint64_t expansions = 0;  // Cells popped and closed.
};

class FusedAStar {
 public:
  // kNotFound when the open list empties first (SPEC 4.5: possible although every hypothesis has
  // a path); kInvalidArgument for gamma < 1 or not finite; stop-check statuses.
  Result<FusedResult> Search(const MapSet& maps, int start, int goal, const SearchOptions& options,
                             double gamma, const StopCheck& stop = NeverStop());

 // Bytes currently held by the workspace vectors (per-cell state, g-vector slot pool, open list,
  // scratch), counted by capacity. The slot pool grows with the number of reached cells, so this
  // is the peak for the largest search run so far on this workspace.
  std::size_t WorkspaceBytes() const;

 private:
  // Per-cell state. `reached` is a generation stamp (== generation_: this search reached the
  // cell, `pos`, `slot`, `parent` are valid), so a new search resets nothing per cell. `pos` is
  // the cell's place in the heap (for decrease-key) or kClosed. One 16-byte record keeps a
  // neighbour check on one cache line.
  struct CellState {
    std::uint32_t reached = 0;
    std::uint32_t pos = 0;
    std::uint32_t slot = 0;     // row of g_ / eg_ for this cell
    std::int32_t parent = -1;   // parent cell index, -1 for the start
  };
  // Open-list entry: f and h as the bit patterns of non-negative doubles (they order as the
  // doubles do), then the cell index: SPEC 3's order (f, smaller h, lower index).
  struct HeapEntry {
    std::uint64_t f;
    std::uint64_t h;
    std::uint32_t node;
  };
  std::vector<CellState> cells_;
  // Slot pool: only reached cells own a g vector, stored contiguously at g_[slot * N + i].
  std::vector<double> g_;
  std::vector<double> eg_;       // E_g per slot
  std::uint32_t next_slot_ = 0;  // slots handed out in this search
  std::uint32_t generation_ = 0;
  // 4-ary heap with decrease-key (positions in CellState::pos): no stale entries.
  std::vector<HeapEntry> heap_;
  // Per-search scratch of N entries each (sized once per N, reused).
  std::vector<double> w_;        // weights
  std::vector<double> cand_;     // candidate g vector of the move being evaluated
  std::vector<double> add_;      // per-hypothesis step cost added to g_i(p)

  void Prepare(std::size_t cells, int n);
  std::uint32_t NewSlot(int n);
  void SiftUp(std::size_t i, const HeapEntry& e);
  void Push(const HeapEntry& e);
  HeapEntry Pop();
  // The search proper, specialised on the move model and heuristic (no option tests inside).
  template <bool kEight, bool kCut, bool kEuclid>
  Status Run(const MapSet& maps, int start, int goal, double gamma, const StopCheck& stop,
             std::uint64_t* expansions);
};

}  // namespace rescueplan
