// Improved (fused) multi-map A* (SPEC 4).
//
// Vectorisation over hypotheses: for a move p -> n the map set's blocked masks of n and of the two
// side cells give, with a few bit operations, the set of hypotheses in which the move is legal,
// the set in which it only cuts a blocked corner, and the set that needs the replacement rule.
// The replacement rule is evaluated once per move for all hypotheses of that set: the candidate
// cells r are visited once in (h, index) order and each is given to the hypotheses that are still
// unassigned and in which r is free. Only then is the g vector touched, in a loop over i without
// branches on the hypothesis, so 8 hypotheses cost little more than one.
#include "rescueplan/core/fused_astar.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace rescueplan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Candidate replacement cells of the move p -> p + kNeighbourOffsets[k], as offsets from p: the 8
// neighbours of n that are neither p nor in p's 8-neighbourhood, i.e. at Chebyshev distance 2 from
// p. There are 3 of them for a straight move and 5 for a diagonal one. Which of them are inside,
// not closed and free is decided per move.
struct ReplacementOffsets {
  int count = 0;
  Offset offset[5] = {};
};

constexpr int AbsInt(int v) { return v < 0 ? -v : v; }
constexpr int Chebyshev(int dr, int dc) { return AbsInt(dr) > AbsInt(dc) ? AbsInt(dr) : AbsInt(dc); }

constexpr std::array<ReplacementOffsets, 8> MakeReplacementTable() {
  std::array<ReplacementOffsets, 8> table{};
  for (int k = 0; k < 8; ++k) {
    const Offset m = kNeighbourOffsets[k];
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int rr = m.dr + dr, rc = m.dc + dc;
        if (Chebyshev(rr, rc) != 2) continue;
        table[k].offset[table[k].count++] = {rr, rc};
      }
    }
  }
  return table;
}
constexpr std::array<ReplacementOffsets, 8> kReplacement = MakeReplacementTable();
static_assert(kReplacement[0].count == 3 && kReplacement[4].count == 5);

// sum_i w_i x_i with four partial sums: a fixed summation order (so results are deterministic
// for a given N) that the compiler can keep in vector registers without -ffast-math.
inline double WeightedSum(const double* w, const double* x, int n) {
  double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    a0 += w[i] * x[i];
    a1 += w[i + 1] * x[i + 1];
    a2 += w[i + 2] * x[i + 2];
    a3 += w[i + 3] * x[i + 3];
  }
  for (; i < n; ++i) a0 += w[i] * x[i];
  return (a0 + a1) + (a2 + a3);
}

std::string CellText(int index, int cols) {
  // Appending (rather than "(" + to_string(...)) avoids a GCC 12 -Wrestrict false positive.
  std::string text = "(";
  text += std::to_string(index / cols);
  text += ", ";
  text += std::to_string(index % cols);
  text += ")";
  return text;
}

}  // namespace

void FusedAStar::Prepare(std::size_t cells, int n) {
  if (cells_.size() != cells) {
    cells_.assign(cells, CellState{});
    generation_ = 0;
  }
  if (++generation_ == 0) {  // stamps wrapped: forget every old stamp once
    for (CellState& c : cells_) c.reached = c.closed = 0;
    generation_ = 1;
  }
  next_slot_ = 0;
  open_.Clear();
  w_.resize(n);
  cand_.resize(n);
  add_.resize(n);
  mul_.resize(n);
}

std::uint32_t FusedAStar::NewSlot(int n) {
  const std::uint32_t slot = next_slot_++;
  const std::size_t need = (std::size_t(slot) + 1) * std::size_t(n);
  // Doubling growth: the pool is kept across searches, so a warm workspace never grows again.
  if (g_.size() < need) g_.resize(std::max(need, g_.size() * 2));
  if (eg_.size() < std::size_t(slot) + 1) eg_.resize(std::max<std::size_t>(slot + 1, eg_.size() * 2));
  return slot;
}

std::size_t FusedAStar::WorkspaceBytes() const {
  return cells_.capacity() * sizeof(CellState) + g_.capacity() * sizeof(double) +
         eg_.capacity() * sizeof(double) + peak_open_ * sizeof(OpenEntry) +
         (w_.capacity() + cand_.capacity() + add_.capacity() + mul_.capacity()) * sizeof(double);
}

Result<FusedResult> FusedAStar::Search(const MapSet& maps, int start, int goal,
                                       const SearchOptions& options, double gamma,
                                       const StopCheck& stop) {
  if (!std::isfinite(gamma) || gamma < 1.0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", gamma);
    return Status::InvalidArgument(std::string("gamma must be finite and >= 1, got ") + buf);
  }
  const int n_hyp = maps.size();
  if (n_hyp < 1 || n_hyp > kMaxHypotheses)
    return Status::FailedPrecondition("the map set holds " + std::to_string(n_hyp) +
                                      " hypotheses; the fused search needs 1 to " +
                                      std::to_string(kMaxHypotheses));
  if (options.connectivity != Connectivity::kEight && options.connectivity != Connectivity::kFour)
    return Status::InvalidArgument("search.connectivity has an unknown value");
  if (options.heuristic != Heuristic::kMoveModel && options.heuristic != Heuristic::kEuclidean)
    return Status::InvalidArgument("search.heuristic has an unknown value");
  const int rows = maps.rows(), cols = maps.cols();
  const std::size_t cells = maps.cells();
  const std::string grid_text = std::to_string(rows) + "x" + std::to_string(cols);
  if (start < 0 || std::size_t(start) >= cells)
    return Status::InvalidArgument("start cell index " + std::to_string(start) +
                                   " is outside the " + grid_text + " grid");
  if (goal < 0 || std::size_t(goal) >= cells)
    return Status::InvalidArgument("goal cell index " + std::to_string(goal) + " is outside the " +
                                   grid_text + " grid");
  const std::vector<std::uint64_t>& mask = maps.blocked_mask();
  if (mask.size() != cells)
    return Status::Internal("the map set's blocked mask has " + std::to_string(mask.size()) +
                            " cells, expected " + std::to_string(cells));
  if (Status s = stop(); !s.ok()) return s;

  Prepare(cells, n_hyp);
  const int n = n_hyp;
  for (int i = 0; i < n; ++i) w_[i] = maps.weight(i);
  const std::uint64_t all = maps.all_mask();
  const int moves = NeighbourCount(options.connectivity);
  const bool cut = options.allow_corner_cutting;
  const int goal_r = goal / cols, goal_c = goal % cols;
  const std::uint32_t gen = generation_;
  auto h_of = [&](int r, int c) { return HeuristicDistance(goal_r - r, goal_c - c, options); };

  // D(p, r) of every replacement offset, for this search's move model.
  double rep_dist[8][5];
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < kReplacement[k].count; ++j)
      rep_dist[k][j] = MoveDistance(kReplacement[k].offset[j].dr, kReplacement[k].offset[j].dc,
                                    options.connectivity);

  {
    CellState& s = cells_[start];
    s.reached = gen;
    s.slot = NewSlot(n);
    s.parent = -1;
    std::fill_n(g_.begin() + std::size_t(s.slot) * n, n, 0.0);
    eg_[s.slot] = 0.0;
    const double h = h_of(start / cols, start % cols);
    open_.Push({h, h, std::uint64_t(start), std::uint32_t(start)});
  }
  peak_open_ = std::max<std::size_t>(peak_open_, 1);

  std::uint64_t expansions = 0;
  bool found = false;
  while (!open_.Empty()) {
    const OpenEntry top = open_.Pop();
    const int p = int(top.node);
    CellState& ps = cells_[p];
    if (ps.closed == gen) continue;  // stale entry (lazy deletion)
    ps.closed = gen;
    ++expansions;
    if (expansions % kStopPollInterval == 0) {
      if (Status s = stop(); !s.ok()) return s;
    }
    if (p == goal) {
      found = true;
      break;
    }
    const int pr = p / cols, pc = p % cols;
    const std::size_t p_slot = ps.slot;

    for (int k = 0; k < moves; ++k) {
      const Offset m = kNeighbourOffsets[k];
      const int nr = pr + m.dr, nc = pc + m.dc;
      if (nr < 0 || nc < 0 || nr >= rows || nc >= cols) continue;
      const int q = nr * cols + nc;
      if (cells_[q].closed == gen) continue;
      const std::uint64_t mn = mask[q];
      const bool diagonal = k >= 4;
      std::uint64_t legal, corner = 0;
      if (!diagonal || cut) {
        legal = ~mn & all;
      } else {
        const std::uint64_t s1 = mask[p + m.dr * cols];  // (pr + dr, pc)
        const std::uint64_t s2 = mask[p + m.dc];         // (pr, pc + dc)
        legal = ~(mn | s1 | s2) & all;
        corner = ~mn & (s1 ^ s2) & all;  // n free, exactly one side cell free
      }
      if (legal == 0) continue;  // blocked in every hypothesis (e.g. a fixed obstacle)
      const double d = diagonal ? kSqrt2 : 1.0;
      const double* gp = &g_[p_slot * n];
      double* cand = cand_.data();

      if (legal == all) {
        for (int i = 0; i < n; ++i) cand[i] = gp[i] + d;
      } else {
        const std::uint64_t replace = all & ~legal & ~corner;
        if (replace != 0) {
          // Replacement rule, once for all hypotheses in `replace`: candidate cells r sorted by
          // (h(r), index), each assigned to the unassigned hypotheses in which it is free.
          const ReplacementOffsets& ro = kReplacement[k];
          int order_cell[5];
          double order_h[5], order_d[5];
          int count = 0;
          for (int j = 0; j < ro.count; ++j) {
            const int rr = pr + ro.offset[j].dr, rc = pc + ro.offset[j].dc;
            if (rr < 0 || rc < 0 || rr >= rows || rc >= cols) continue;
            const int r = rr * cols + rc;
            if (cells_[r].closed == gen) continue;
            const double hr = h_of(rr, rc);
            int at = count++;  // insertion sort by (h, index): at most 5 entries
            while (at > 0 && (order_h[at - 1] > hr ||
                              (order_h[at - 1] == hr && order_cell[at - 1] > r))) {
              order_h[at] = order_h[at - 1];
              order_cell[at] = order_cell[at - 1];
              order_d[at] = order_d[at - 1];
              --at;
            }
            order_h[at] = hr;
            order_cell[at] = r;
            order_d[at] = rep_dist[k][j];
          }
          std::uint64_t unassigned = replace;
          for (int j = 0; j < count && unassigned != 0; ++j) {
            std::uint64_t take = unassigned & ~mask[order_cell[j]];
            unassigned &= ~take;
            while (take != 0) {
              add_[std::countr_zero(take)] = order_d[j];
              take &= take - 1;
            }
          }
          // A hypothesis without a replacement cell makes cand_i, and so E, +inf: no update.
          if (unassigned != 0) continue;
        }
        for (int i = 0; i < n; ++i) {
          const std::uint64_t bit = std::uint64_t(1) << i;
          const bool is_legal = (legal & bit) != 0;
          const bool is_corner = (corner & bit) != 0;
          // Legal: g + d. Corner only: gamma * (g + d(p,s) + d(s,n)) = gamma * (g + 2).
          // Replacement: gamma * (g + D(p, r_i)), D stored in add_ above.
          const double add = is_legal ? d : (is_corner ? 2.0 : add_[i]);
          const double mul = is_legal ? 1.0 : gamma;
          cand[i] = mul * (gp[i] + add);
        }
      }

      const double e = WeightedSum(w_.data(), cand, n);
      if (!std::isfinite(e)) continue;
      CellState& qs = cells_[q];
      if (qs.reached == gen) {
        if (!(e < eg_[qs.slot] - kCostEpsilon)) continue;  // SPEC 3 replace rule
      } else {
        qs.reached = gen;
        qs.slot = NewSlot(n);
        // NewSlot may have moved g_; gp is not used below.
      }
      std::copy_n(cand, n, g_.begin() + std::size_t(qs.slot) * n);
      eg_[qs.slot] = e;
      qs.parent = p;
      const double h = h_of(nr, nc);
      open_.Push({e + h, h, std::uint64_t(q), std::uint32_t(q)});
    }
    peak_open_ = std::max(peak_open_, open_.Size());
  }

  if (!found) {
    return Status::NotFound(
        "there is no fused planning path from " + CellText(start, cols) + " to " +
        CellText(goal, cols) + ": the fused search (SPEC 4) ran out of cells after " +
        std::to_string(expansions) +
        " expansions; a random obstacle two or more cells thick in one hypothesis is impassable "
        "for it even when every hypothesis has a path");
  }

  FusedResult result;
  result.expansions = expansions;
  const CellState& gs = cells_[goal];
  result.expected_g = eg_[gs.slot];
  result.g.assign(g_.begin() + std::size_t(gs.slot) * n, g_.begin() + std::size_t(gs.slot + 1) * n);
  // Parents form a tree rooted at start; the bound only guards against a corrupted workspace.
  for (int c = goal, steps = 0; c != -1; c = cells_[c].parent) {
    if (++steps > int(next_slot_) + 1)
      return Status::Internal("fused search parent chain from the goal does not reach the start");
    result.planning_path.push_back(c);
  }
  std::reverse(result.planning_path.begin(), result.planning_path.end());
  return result;
}

}  // namespace rescueplan
