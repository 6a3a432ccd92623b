// DistanceField and DistanceFields (declared in astar.h): Dijkstra from the goal on exact step
// keys (step_cost.h), as a bucket queue. algorithms.md §2's moves; algorithms.md §7.1's d_i.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "step_cost.h"

namespace rescueplan {

namespace {

using detail::kDiagonalKey;
using detail::kStraightKey;

// One 64-bit label per cell of the padded grid, (rows + 2) x (cols + 2): the grid inside a border
// of blocked cells, so no move needs a bounds test. The label also says whether the cell is
// blocked, so a relaxation reads one word per neighbour and nothing else:
// - kBlockedLabel (0): blocked, or the border. It is below every candidate, so no relaxation
//   ever enters the cell, and a side cell is free exactly when its label is not 0.
// - kUnreachedLabel: free and not reached (yet). It is above every candidate.
// - otherwise 1 + the exact cost to the goal as a StepKey. Costs on a Grid stay below 1.4e19
//   (step_cost.h), so 1 + cost + one step never reaches kUnreachedLabel.
constexpr std::uint64_t kBlockedLabel = 0;
constexpr std::uint64_t kUnreachedLabel = ~std::uint64_t(0);

// Bucket k holds the cells whose cost lies in [k 2^31, (k+1) 2^31). A straight step adds
// kStraightKey > 2^31, so relaxing from bucket k always lands in a later bucket, and every
// label of bucket k is final when the bucket is reached. A diagonal adds kDiagonalKey < 3 * 2^31,
// so only buckets k+1 .. k+3 receive entries and a ring of four buffers suffices.
constexpr int kBucketShift = 31;
static_assert(kStraightKey > (std::uint64_t(1) << kBucketShift) &&
              kDiagonalKey < (std::uint64_t(3) << kBucketShift));
inline std::uint64_t BucketOf(std::uint64_t label) { return (label - 1) >> kBucketShift; }

// Reused scratch of the distance fields on this thread, so repeated fields allocate nothing once
// warm. ring[j]'s vector is only storage: its live entries are the first len[j] (RunDial), so a
// bucket is emptied without touching the vector.
struct FieldScratch {
  std::vector<std::uint64_t> labels;
  std::vector<std::uint32_t> ring[4];
};

// Labels of the padded grid before the search: the border and blocked cells kBlockedLabel,
// every free cell kUnreachedLabel.
void InitLabels(const Grid& grid, std::vector<std::uint64_t>& labels) {
  const int rows = grid.rows(), cols = grid.cols();
  const std::size_t w = std::size_t(cols) + 2;
  labels.resize(std::size_t(rows + 2) * w);
  std::uint64_t* l = labels.data();
  std::fill_n(l, w, kBlockedLabel);
  std::fill_n(l + std::size_t(rows + 1) * w, w, kBlockedLabel);
  for (int r = 0; r < rows; ++r) {
    std::uint64_t* row = l + std::size_t(r + 1) * w;
    const std::uint8_t* blocked = grid.data().data() + std::size_t(r) * cols;
    row[0] = row[cols + 1] = kBlockedLabel;
    for (int c = 0; c < cols; ++c) row[c + 1] = blocked[c] ? kBlockedLabel : kUnreachedLabel;
  }
}

// Dial's algorithm from the goal over the free cells. Moves are symmetric between free cells
// (the side cells of a diagonal are the same two cells in both directions), so expanding u -> v
// with the forward rule gives the distance from v to the goal.
//
// Costs are exact (straight, diagonal) step counts, compared as StepKey values, and a label is
// replaced only when strictly smaller, so the field is the unique exact minimum whatever the
// processing order. A cell improved within the bucket it is queued in is not queued again; one
// improved into an earlier bucket is queued there, and the entry it leaves behind is skipped
// (its label no longer lies in that bucket). So every cell is expanded once.
//
// Measured on the MovingAI maps of tests/data against a branch-free relaxation (label stored
// back and the cell written into its bucket's next slot either way): branch-free was 1.1-2.3x
// slower, so the relaxation branches.
template <bool kEight, bool kCut>
Status RunDial(const Grid& grid, CellIndex goal, const StopCheck& stop, FieldScratch& s) {
  const std::size_t w = std::size_t(grid.cols()) + 2;
  InitLabels(grid, s.labels);
  std::uint64_t* labels = s.labels.data();
  std::uint32_t* buf[4];
  std::size_t len[4] = {0, 0, 0, 0};
  auto room = [&](int j, std::size_t need) {
    if (s.ring[j].size() < need) s.ring[j].resize(std::max(need, 2 * s.ring[j].size()));
    buf[j] = s.ring[j].data();
  };
  for (int j = 0; j < 4; ++j) room(j, 64);

  const std::uint32_t g = std::uint32_t((goal / grid.cols() + 1) * w + goal % grid.cols() + 1);
  labels[g] = 1;  // cost 0
  buf[0][0] = g;
  len[0] = 1;
  std::size_t pending = 1;
  std::uint64_t expanded = 0;
  for (std::uint64_t k = 0; pending > 0; ++k) {
    const int j = int(k & 3);
    const std::size_t n = len[j];
    for (std::size_t i = 0; i < n; ++i) {
      // Relaxations append to the other three buffers only (a step lands 1 to 3 buckets on).
      const std::uint32_t u = buf[j][i];
      const std::uint64_t lu = labels[u];
      if (BucketOf(lu) != k) continue;  // improved into an earlier bucket since queued
      if (++expanded % kStopPollInterval == 0) {
        if (Status st = stop(); !st.ok()) return st;
      }
      auto relax = [&](std::uint32_t v, std::uint64_t cand, std::uint64_t lv)
          __attribute__((always_inline)) {
        if (cand < lv) {
          labels[v] = cand;
          // Still queued in the candidate's bucket (not yet scanned: a candidate lies beyond
          // bucket k) when its old label was there too; the entry reads the new label.
          const std::uint64_t bucket = BucketOf(cand);
          if (bucket == BucketOf(lv)) return;
          const int b = int(bucket & 3);
          if (len[b] == s.ring[b].size()) room(b, len[b] + 1);
          buf[b][len[b]++] = v;
          ++pending;
        }
      };
      const std::uint64_t ln = labels[u - w], lw = labels[u - 1];
      const std::uint64_t le = labels[u + 1], ls = labels[u + w];
      const std::uint64_t straight = lu + kStraightKey;
      relax(u - std::uint32_t(w), straight, ln);
      relax(u - 1, straight, lw);
      relax(u + 1, straight, le);
      relax(u + std::uint32_t(w), straight, ls);
      if constexpr (kEight) {
        // As in A*: the corner rule on the side cells, then the target (a blocked target's
        // label is 0). Border cells are blocked, so a diagonal out of the grid is never legal
        // (with cutting, its target is a border cell).
        const bool fn = ln != kBlockedLabel, fw = lw != kBlockedLabel;
        const bool fe = le != kBlockedLabel, fs = ls != kBlockedLabel;
        const std::uint64_t diagonal = lu + kDiagonalKey;
        auto cand = [diagonal](bool legal) { return legal ? diagonal : kUnreachedLabel; };
        const std::uint32_t nw = u - std::uint32_t(w) - 1, ne = u - std::uint32_t(w) + 1;
        const std::uint32_t sw = u + std::uint32_t(w) - 1, se = u + std::uint32_t(w) + 1;
        relax(nw, cand(CornerRulePasses(true, fn, fw, kCut)), labels[nw]);
        relax(ne, cand(CornerRulePasses(true, fn, fe, kCut)), labels[ne]);
        relax(sw, cand(CornerRulePasses(true, fs, fw, kCut)), labels[sw]);
        relax(se, cand(CornerRulePasses(true, fs, fe, kCut)), labels[se]);
      }
    }
    pending -= n;
    len[j] = 0;
  }
  return Status::Ok();
}

// dist (unpadded) from the labels: the one rounding a + b * kSqrt2, as GoalField; +inf for
// blocked and unreached cells. Writes every cell.
void WriteValues(const FieldScratch& s, int rows, int cols, double* dist) {
  const std::size_t w = std::size_t(cols) + 2;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows; ++r) {
    const std::uint64_t* row = s.labels.data() + std::size_t(r + 1) * w + 1;
    double* out = dist + std::size_t(r) * cols;
    for (int c = 0; c < cols; ++c) {
      const std::uint64_t l = row[c];
      out[c] = l == kBlockedLabel || l == kUnreachedLabel
                   ? kInf
                   : detail::StepsValue(detail::StepsOfKey(l - 1));
    }
  }
}

Status FieldInto(const Grid& grid, CellIndex goal, const SearchOptions& options,
                 const StopCheck& stop, FieldScratch& scratch, std::vector<double>& dist) {
  // A blocked goal cannot be entered, so nothing reaches it: every distance is +inf.
  if (grid.Blocked(goal)) {
    dist.assign(grid.size(), std::numeric_limits<double>::infinity());
    return Status::Ok();
  }
  Status status;
  if (options.connectivity == Connectivity::kEight) {
    status = options.allow_corner_cutting ? RunDial<true, true>(grid, goal, stop, scratch)
                                          : RunDial<true, false>(grid, goal, stop, scratch);
  } else {
    status = RunDial<false, false>(grid, goal, stop, scratch);
  }
  if (!status.ok()) return status;
  dist.resize(grid.size());
  WriteValues(scratch, grid.rows(), grid.cols(), dist.data());
  return Status::Ok();
}

Status CheckFieldGoal(const Grid& grid, CellIndex goal) {
  if (goal < 0 || std::size_t(goal) >= grid.size())
    return Status::InvalidArgument("distance field goal index " + std::to_string(goal) +
                                   " is outside the " + std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  return Status::Ok();
}

}  // namespace

Result<std::vector<double>> DistanceField(const Grid& grid, CellIndex goal,
                                          const SearchOptions& options, const StopCheck& stop) {
  if (Status s = CheckFieldGoal(grid, goal); !s.ok()) return s;
  if (stop) {
    if (Status s = stop(); !s.ok()) return s;
  }
  thread_local FieldScratch scratch;
  std::vector<double> dist;
  if (Status s = FieldInto(grid, goal, options, OrNeverStop(stop), scratch, dist); !s.ok())
    return s;
  return dist;
}

Result<std::vector<std::vector<double>>> DistanceFields(const std::vector<const Grid*>& grids,
                                                        CellIndex goal,
                                                        const SearchOptions& options,
                                                        const StopCheck& stop) {
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (grids[i]->rows() != grids[0]->rows() || grids[i]->cols() != grids[0]->cols())
      return Status::InvalidArgument(
          "distance fields: grid " + std::to_string(i) + " is " + std::to_string(grids[i]->rows()) +
          " x " + std::to_string(grids[i]->cols()) + ", grid 0 is " +
          std::to_string(grids[0]->rows()) + " x " + std::to_string(grids[0]->cols()));
    if (Status s = CheckFieldGoal(*grids[i], goal); !s.ok()) return s;
  }
  if (stop) {
    if (Status s = stop(); !s.ok()) return s;
  }
  thread_local FieldScratch scratch;
  std::vector<std::vector<double>> fields(grids.size());
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (Status s = FieldInto(*grids[i], goal, options, OrNeverStop(stop), scratch, fields[i]);
        !s.ok())
      return s;
  }
  return fields;
}

}  // namespace rescueplan
