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

#include "rescueplan/core/cell_text.h"
#include "search_heap.h"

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

// The closed marker in CellState::pos (a heap never holds 2^32 - 1 entries: cells <= 2^26).
constexpr std::uint32_t kClosed = 0xFFFFFFFFu;

using detail::CellEntry;
using detail::CostKey;

// An empty StopCheck means "never stop"; binding to this avoids copying a std::function.
const StopCheck kNeverStop = [] { return Status::Ok(); };

// The constants of one search, specialised on the move model and heuristic.
template <bool kEight, bool kEuclid>
struct SearchConstants {
  static constexpr Connectivity kConn = kEight ? Connectivity::kEight : Connectivity::kFour;
  int n = 0, rows = 0, cols = 0, goal_r = 0, goal_c = 0;
  const std::uint64_t* mask = nullptr;
  std::uint64_t all = 0;
  std::uint32_t gen = 0;
  double gamma = 1;
  double rep_dist[8][5] = {};  // D(p, r) of every replacement offset, for this move model

  SearchConstants(const MapSet& maps, CellIndex goal, double gamma_in, std::uint32_t generation)
      : n(maps.size()), rows(maps.rows()), cols(maps.cols()), goal_r(goal / cols),
        goal_c(goal % cols), mask(maps.blocked_mask().data()), all(maps.all_mask()),
        gen(generation), gamma(gamma_in) {
    for (int k = 0; k < 8; ++k)
      for (int j = 0; j < kReplacement[k].count; ++j)
        rep_dist[k][j] = MoveDistance(kReplacement[k].offset[j].dr, kReplacement[k].offset[j].dc,
                                      kConn);
  }
  bool Inside(int r, int c) const { return r >= 0 && c >= 0 && r < rows && c < cols; }
  // h exactly as HeuristicDistance computes it, so f values match the other searches bit for bit.
  double H(int r, int c) const {
    const int dr = goal_r - r, dc = goal_c - c;
    if constexpr (kEuclid) return std::sqrt(double(dr) * dr + double(dc) * dc);
    return MoveDistance(dr, dc, kConn);
  }
};

}  // namespace

// Per-cell state, slot pool, open list and scratch of one FusedAStar.
struct FusedAStar::Workspace {
  // `reached` is a generation stamp (== generation: this search reached the cell, `pos`, `slot`,
  // `parent` are valid), so a new search resets nothing per cell. `pos` is the cell's place in
  // the heap (for decrease-key) or kClosed. One 16-byte record keeps a neighbour check on one
  // cache line.
  struct CellState {
    std::uint32_t reached = 0;
    std::uint32_t pos = 0;
    std::uint32_t slot = 0;    // row of g / eg for this cell
    std::int32_t parent = -1;  // parent cell index, -1 for the start
  };
  std::vector<CellState> cells;
  // Slot pool: only reached cells own a g vector, stored contiguously at g[slot * N + i].
  std::vector<double> g;
  std::vector<double> eg;       // E_g per slot
  std::uint32_t next_slot = 0;  // slots handed out in this search
  std::uint32_t generation = 0;
  detail::SearchHeap<CellEntry> heap;  // decrease-key through CellState::pos: no stale entries
  // Per-search scratch of N entries each (sized once per N, reused).
  std::vector<double> w;     // weights
  std::vector<double> cand;  // candidate g vector of the move being evaluated
  std::vector<double> add;   // per-hypothesis step cost added to g_i(p)

  void Prepare(std::size_t cell_count, int n);
  std::uint32_t NewSlot(int n);
  std::size_t Bytes() const;
  static bool Closed(const CellState& c, std::uint32_t gen) {
    return c.reached == gen && c.pos == kClosed;
  }
  auto Track() {
    return [cells = cells.data()](std::uint32_t node, std::uint32_t slot) {
      cells[node].pos = slot;
    };
  }

  template <bool kEight, bool kCut, bool kEuclid>
  Status Run(const MapSet& maps, CellIndex start, CellIndex goal, double gamma,
             const StopCheck& stop, std::uint64_t* expansions);
  // Both are forced inline into Run's loop (as the code was when it was one function), so the
  // search constants stay in registers.
  template <bool kEight, bool kCut, bool kEuclid>
  __attribute__((always_inline)) void RelaxMove(const SearchConstants<kEight, kEuclid>& sc,
                                                CellIndex p, int pr, int pc,
                                                std::size_t p_slot, int k);
  template <bool kEight, bool kEuclid>
  __attribute__((always_inline)) bool AssignReplacements(
      const SearchConstants<kEight, kEuclid>& sc, int pr, int pc, int k, std::uint64_t replace);
};

FusedAStar::FusedAStar() : ws_(std::make_unique<Workspace>()) {}
FusedAStar::~FusedAStar() = default;
FusedAStar::FusedAStar(FusedAStar&&) noexcept = default;
FusedAStar& FusedAStar::operator=(FusedAStar&&) noexcept = default;

void FusedAStar::Workspace::Prepare(std::size_t cell_count, int n) {
  if (cells.size() != cell_count) {
    cells.assign(cell_count, CellState{});
    generation = 0;
  }
  if (++generation == 0) {  // stamps wrapped: forget every old stamp once
    for (CellState& c : cells) c.reached = 0;
    generation = 1;
  }
  next_slot = 0;
  heap.Clear();
  w.resize(n);
  cand.resize(n);
  add.resize(n);
}

std::uint32_t FusedAStar::Workspace::NewSlot(int n) {
  const std::uint32_t slot = next_slot++;
  const std::size_t need = (std::size_t(slot) + 1) * std::size_t(n);
  // Doubling growth: the pool is kept across searches, so a warm workspace never grows again.
  if (g.size() < need) g.resize(std::max(need, g.size() * 2));
  if (eg.size() < std::size_t(slot) + 1)
    eg.resize(std::max<std::size_t>(slot + 1, eg.size() * 2));
  return slot;
}

std::size_t FusedAStar::Workspace::Bytes() const {
  return cells.capacity() * sizeof(CellState) + g.capacity() * sizeof(double) +
         eg.capacity() * sizeof(double) + heap.CapacityBytes() +
         (w.capacity() + cand.capacity() + add.capacity()) * sizeof(double);
}

std::size_t FusedAStar::WorkspaceBytes() const { return ws_->Bytes(); }

// The replacement rule (SPEC 4), once for all hypotheses in `replace` of the move p -> p +
// kNeighbourOffsets[k]: the candidate cells r (inside, not closed) are visited in (h(r), index)
// order and each is given to the hypotheses still unassigned in which it is free; add[i] receives
// D(p, r_i). False when some hypothesis has no replacement cell: its cand_i, and so E, is +inf.
template <bool kEight, bool kEuclid>
inline bool FusedAStar::Workspace::AssignReplacements(const SearchConstants<kEight, kEuclid>& sc, int pr,
                                               int pc, int k, std::uint64_t replace) {
  const ReplacementOffsets& ro = kReplacement[k];
  CellIndex order_cell[5];
  double order_h[5], order_d[5];
  int count = 0;
  for (int j = 0; j < ro.count; ++j) {
    const int rr = pr + ro.offset[j].dr, rc = pc + ro.offset[j].dc;
    if (!sc.Inside(rr, rc)) continue;
    const CellIndex r = rr * sc.cols + rc;
    if (Closed(cells[r], sc.gen)) continue;
    const double hr = sc.H(rr, rc);
    int at = count++;  // insertion sort by (h, index): at most 5 entries
    while (at > 0 &&
           (order_h[at - 1] > hr || (order_h[at - 1] == hr && order_cell[at - 1] > r))) {
      order_h[at] = order_h[at - 1];
      order_cell[at] = order_cell[at - 1];
      order_d[at] = order_d[at - 1];
      --at;
    }
    order_h[at] = hr;
    order_cell[at] = r;
    order_d[at] = sc.rep_dist[k][j];
  }
  std::uint64_t unassigned = replace;
  for (int j = 0; j < count && unassigned != 0; ++j) {
    std::uint64_t take = unassigned & ~sc.mask[order_cell[j]];
    unassigned &= ~take;
    while (take != 0) {
      add[std::countr_zero(take)] = order_d[j];
      take &= take - 1;
    }
  }
  return unassigned == 0;
}

// Evaluates the move p -> q = p + kNeighbourOffsets[k] for every hypothesis at once and, when its
// E_g improves q's (SPEC 3 replace rule), records q's new g vector, parent and heap entry.
template <bool kEight, bool kCut, bool kEuclid>
inline void FusedAStar::Workspace::RelaxMove(const SearchConstants<kEight, kEuclid>& sc,
                                             CellIndex p, int pr, int pc, std::size_t p_slot,
                                             int k) {
  const int n = sc.n, cols = sc.cols;
  const Offset m = kNeighbourOffsets[k];
  const int nr = pr + m.dr, nc = pc + m.dc;
  if (!sc.Inside(nr, nc)) return;
  const CellIndex q = nr * cols + nc;
  if (Closed(cells[q], sc.gen)) return;
  const std::uint64_t all = sc.all, mn = sc.mask[q];
  const bool diagonal = kEight && k >= 4;
  // Hypotheses in which the move is legal and, for a diagonal under the corner rule, those in
  // which q is free and exactly one side cell is (the fused corner case).
  std::uint64_t legal = ~mn & all, corner = 0;
  if (diagonal) {
    const std::uint64_t s1 = sc.mask[p + m.dr * cols];  // (pr + dr, pc)
    const std::uint64_t s2 = sc.mask[p + m.dc];         // (pr, pc + dc)
    legal &= CornerRulePasses(all, ~s1, ~s2, kCut);
    if constexpr (!kCut) corner = ~mn & (s1 ^ s2) & all;
  }
  if (legal == 0) return;  // blocked in every hypothesis (e.g. a fixed obstacle)
  const double d = diagonal ? kSqrt2 : 1.0;
  const double* gp = &g[p_slot * n];
  double* c = cand.data();
  if (legal == all) {
    for (int i = 0; i < n; ++i) c[i] = gp[i] + d;
  } else {
    const std::uint64_t replace = all & ~legal & ~corner;
    if (replace != 0 && !AssignReplacements(sc, pr, pc, k, replace)) return;
    for (int i = 0; i < n; ++i) {
      const std::uint64_t bit = std::uint64_t(1) << i;
      const bool is_legal = (legal & bit) != 0;
      const bool is_corner = (corner & bit) != 0;
      // Legal: g + d. Corner only: gamma * (g + d(p,s) + d(s,n)) = gamma * (g + 2).
      // Replacement: gamma * (g + D(p, r_i)), D stored in add above.
      const double step = is_legal ? d : (is_corner ? 2.0 : add[i]);
      const double mul = is_legal ? 1.0 : sc.gamma;
      c[i] = mul * (gp[i] + step);
    }
  }

  const double e = WeightedSum(w.data(), c, n);
  if (!std::isfinite(e)) return;
  CellState& qs = cells[q];
  const bool reached = qs.reached == sc.gen;
  if (reached && !(e < eg[qs.slot] - kCostEpsilon)) return;  // SPEC 3 replace rule
  if (!reached) {
    qs.reached = sc.gen;
    qs.slot = NewSlot(n);  // may move g; gp is not used below
  }
  std::copy_n(c, n, g.begin() + std::size_t(qs.slot) * n);
  eg[qs.slot] = e;
  qs.parent = p;
  const double h = sc.H(nr, nc);
  const CellEntry entry{CostKey(e + h), CostKey(h), std::uint32_t(q)};
  if (reached) {
    heap.DecreaseKey(qs.pos, entry, Track());  // f only went down
  } else {
    heap.Push(entry, Track());
  }
}

template <bool kEight, bool kCut, bool kEuclid>
Status FusedAStar::Workspace::Run(const MapSet& maps, CellIndex start, CellIndex goal,
                                  double gamma, const StopCheck& stop,
                                  std::uint64_t* expansions_out) {
  constexpr int kMoves = kEight ? 8 : 4;
  const SearchConstants<kEight, kEuclid> sc(maps, goal, gamma, generation);
  const int n = sc.n, cols = sc.cols;
  {
    CellState& s = cells[start];
    s.reached = sc.gen;
    s.slot = NewSlot(n);
    s.parent = -1;
    std::fill_n(g.begin() + std::size_t(s.slot) * n, n, 0.0);
    eg[s.slot] = 0.0;
    const double h = sc.H(start / cols, start % cols);
    heap.Push({CostKey(h), CostKey(h), std::uint32_t(start)}, Track());
  }

  std::uint64_t expansions = 0;
  while (!heap.Empty()) {
    const CellIndex p = CellIndex(heap.Pop(Track()).node);
    cells[p].pos = kClosed;
    ++expansions;
    if (p == goal) {
      *expansions_out = expansions;
      return Status::Ok();
    }
    if (expansions % kStopPollInterval == 0) {
      if (Status s = stop(); !s.ok()) {
        *expansions_out = expansions;
        return s;
      }
    }
    const int pr = p / cols, pc = p - pr * cols;
    const std::size_t p_slot = cells[p].slot;
    for (int k = 0; k < kMoves; ++k) RelaxMove<kEight, kCut, kEuclid>(sc, p, pr, pc, p_slot, k);
  }
  *expansions_out = expansions;
  return Status::NotFound("open list empty");
}

Result<FusedResult> FusedAStar::Search(const MapSet& maps, CellIndex start, CellIndex goal,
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
  const StopCheck& check = stop ? stop : kNeverStop;
  if (Status s = check(); !s.ok()) return s;

  Workspace& ws = *ws_;
  ws.Prepare(cells, n_hyp);
  for (int i = 0; i < n_hyp; ++i) ws.w[i] = maps.weight(i);
  std::uint64_t expansions = 0;
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  if (eight) {
    if (cut) {
      status = euclid ? ws.Run<true, true, true>(maps, start, goal, gamma, check, &expansions)
                      : ws.Run<true, true, false>(maps, start, goal, gamma, check, &expansions);
    } else {
      status = euclid ? ws.Run<true, false, true>(maps, start, goal, gamma, check, &expansions)
                      : ws.Run<true, false, false>(maps, start, goal, gamma, check, &expansions);
    }
  } else {  // no diagonals, so corner cutting does not matter
    status = euclid ? ws.Run<false, false, true>(maps, start, goal, gamma, check, &expansions)
                    : ws.Run<false, false, false>(maps, start, goal, gamma, check, &expansions);
  }
  if (status.code() == StatusCode::kNotFound) {
    return Status::NotFound(
        "there is no fused planning path from " + FormatCellIndex(start, cols) + " to " +
        FormatCellIndex(goal, cols) + ": the fused search (SPEC 4) ran out of cells after " +
        std::to_string(expansions) +
        " expansions; a random obstacle two or more cells thick in one hypothesis is impassable "
        "for it even when every hypothesis has a path");
  }
  if (!status.ok()) return status;

  const int n = n_hyp;
  FusedResult result;
  result.expansions = expansions;
  const Workspace::CellState& gs = ws.cells[goal];
  result.expected_g = ws.eg[gs.slot];
  result.g.assign(ws.g.begin() + std::size_t(gs.slot) * n,
                  ws.g.begin() + std::size_t(gs.slot + 1) * n);
  // Parents form a tree rooted at start; the bound only guards against a corrupted workspace.
  for (CellIndex c = goal, steps = 0; c != -1; c = ws.cells[c].parent) {
    if (++steps > int(ws.next_slot) + 1)
      return Status::Internal("fused search parent chain from the goal does not reach the start");
    result.planning_path.push_back(c);
  }
  std::reverse(result.planning_path.begin(), result.planning_path.end());
  return result;
}

}  // namespace rescueplan
