// Improved (fused) multi-map A* (algorithms.md §4).
//
// Vectorisation over hypotheses: for a move p -> n the map set's blocked masks of n and of the two
// side cells give, with a few bit operations, the set of hypotheses in which the move is legal,
// the set in which it only cuts a blocked corner, and the set that needs the replacement rule.
// The replacement rule is evaluated once per move for all hypotheses of that set: the candidate
// cells r are visited once in (h, index) order and each is given to the hypotheses that are still
// unassigned and in which r is free. Only then is the g vector touched: one pass g_i + d over all
// i, then the corner and replacement hypotheses by their bits, then E in the fixed order.
//
// Per expansion (layout like A*'s): bounds once from p's row and column, the four side masks
// loaded once, and per move only the 16-byte record of n is read (closed? E_g to beat?) before
// an exact lower bound on E may skip the N-wide sum (Fused exact skip, docs/decisions.md). A move
// legal in every hypothesis writes no g row: the row is written when the cell is expanded.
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
constexpr int Chebyshev(int dr, int dc) {
  return AbsInt(dr) > AbsInt(dc) ? AbsInt(dr) : AbsInt(dc);
}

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

// The loops over the N hypotheses get an AVX2 clone on x86-64 (the build targets the baseline
// ISA). AVX2 brings no FMA, so every product and sum is rounded exactly as in the baseline code:
// the results are bit-identical on every machine. (An FMA clone would change them.)
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
#define RESCUEPLAN_SIMD_CLONES __attribute__((noinline, target_clones("avx2", "default")))
#else
#define RESCUEPLAN_SIMD_CLONES __attribute__((noinline))
#endif

// E = sum_i w_i x_i in the project's fixed order (docs/decisions.md, "Fused search"): four
// partial sums a_j over i = j mod 4 for the leading multiple of four, the remaining terms added
// to a0 in order, then (a0 + a1) + (a2 + a3). No -ffast-math, so the compiler keeps this order
// (vector registers hold the four partial sums).
RESCUEPLAN_SIMD_CLONES double WeightedSum(const double* w, const double* x, int n) {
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

// The same sum for x_i = g_i + d (each x_i rounded exactly as if stored first), without storing
// the x_i: a move legal in every hypothesis.
RESCUEPLAN_SIMD_CLONES double WeightedSumPlus(const double* w, const double* g, double d, int n) {
  double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    a0 += w[i] * (g[i] + d);
    a1 += w[i + 1] * (g[i + 1] + d);
    a2 += w[i + 2] * (g[i + 2] + d);
    a3 += w[i + 3] * (g[i + 3] + d);
  }
  for (; i < n; ++i) a0 += w[i] * (g[i] + d);
  return (a0 + a1) + (a2 + a3);
}

// out_i = g_i + d (out and g do not overlap).
RESCUEPLAN_SIMD_CLONES void AddTo(double* __restrict out, const double* __restrict g, double d,
                                  int n) {
  for (int i = 0; i < n; ++i) out[i] = g[i] + d;
}

using detail::CellEntry;
using detail::CostKey;

// FusedAStar slot value of a cell whose g row is its parent's plus one step (not yet written).
constexpr std::uint32_t kLazyRow = 0xFFFFFFFFu;

// The constants of one search, specialised on the move model and heuristic.
template <bool kEight, bool kEuclid>
struct SearchConstants {
  static constexpr Connectivity kConn = kEight ? Connectivity::kEight : Connectivity::kFour;
  int n = 0, rows = 0, cols = 0, goal_r = 0, goal_c = 0;
  const std::uint64_t* mask = nullptr;
  std::uint64_t all = 0;
  std::uint32_t open_stamp = 0, closed_stamp = 0;  // CellState::tag without the direction
  double gamma = 1;
  // For the exact skip test of RelaxMove: the weights' sum and 1 - 8 (N + 8) u (u = 2^-53).
  double weight_sum = 0, low_factor = 1;
  double rep_dist[8][5] = {};  // D(p, r) of every replacement offset, for this move model

  // `active`: the hypotheses that take part (the others have weight 0 in `w` and never veto).
  SearchConstants(const MapSet& maps, CellIndex goal, double gamma_in, std::uint32_t generation,
                  std::uint64_t active, const double* w)
      : n(maps.size()),
        rows(maps.rows()),
        cols(maps.cols()),
        goal_r(goal / cols),
        goal_c(goal % cols),
        mask(maps.blocked_mask().data()),
        all(maps.all_mask() & active),
        open_stamp(generation << 3),
        closed_stamp((generation + 1) << 3),
        gamma(gamma_in),
        low_factor(1.0 - double(maps.size() + 8) * 0x1.0p-50) {
    for (int i = 0; i < n; ++i) weight_sum += w[i];
    for (int k = 0; k < 8; ++k)
      for (int j = 0; j < kReplacement[k].count; ++j)
        rep_dist[k][j] =
            MoveDistance(kReplacement[k].offset[j].dr, kReplacement[k].offset[j].dc, kConn);
  }
  bool Inside(int r, int c) const { return r >= 0 && c >= 0 && r < rows && c < cols; }
  // h exactly as HeuristicDistance computes it, so f values match the other searches bit for bit.
  double H(int r, int c) const {
    const int dr = goal_r - r, dc = goal_c - c;
    if constexpr (kEuclid) return std::sqrt(double(dr) * dr + double(dc) * dc);
    return MoveDistance(dr, dc, kConn);
  }
};

// What one expansion of p passes to its moves.
struct Expansion {
  CellIndex p;
  int pr, pc;
  std::uint32_t p_slot;
  double eg_p;            // E_g(p)
  std::uint64_t side[4];  // blocked masks of p's N, W, E, S neighbours (0 when outside)
};

}  // namespace

// Per-cell state, slot pool, open list and scratch of one FusedAStar.
struct FusedAStar::Workspace {
  // The 16-byte record a move reads: E_g, the stamp (<< 3) with the direction (0..7,
  // kNeighbourOffsets) of the move from the parent, and the heap position while open. The stamp
  // is open_stamp or closed_stamp of this search, else the record is stale (unreached); every
  // search advances the generation by 2, so nothing is cleared between searches.
  struct CellState {
    double eg = 0;
    std::uint32_t tag = 0;
    std::uint32_t pos = 0;
  };
  std::vector<CellState> cells;
  // Only reached cells own a g vector, at g[slot[c] * N + i]; slot is read when a cell is
  // expanded or improved, never by the closed / E_g tests. With one hypothesis g is indexed by
  // cell instead and slot is not allocated.
  std::vector<std::uint32_t> slot;
  std::vector<double> g;
  std::uint32_t next_slot = 0;  // slots handed out in this search
  // The row a move's candidate g vector is written to; on improvement it becomes the cell's row
  // (and the cell's old row, if any, the spare), so no vector is copied.
  std::uint32_t spare = 0;
  std::vector<std::uint32_t> free_rows;  // rows given up by improved cells, reused first
  std::uint32_t generation = 0;
  detail::SearchHeap<CellEntry> heap;  // decrease-key through CellState::pos: no stale entries
  // Per-search scratch of N entries each (sized once per N, reused).
  std::vector<double> w;     // weights
  std::vector<double> add;   // per-hypothesis replacement distance D(p, r_i)
  std::uint64_t active = 0;  // hypotheses taking part (FusedAStar::Search's weight cut)

  void Prepare(std::size_t cell_count, int n);
  std::uint32_t NewSlot(int n);
  std::size_t Bytes() const;
  auto Track() {
    return [cells = cells.data()](std::uint32_t node, std::uint32_t pos) { cells[node].pos = pos; };
  }

  template <bool kEight>
  std::uint32_t Materialise(CellIndex p, int n, int cols);
  template <bool kOne>
  Status Dispatch(bool eight, bool cut, bool euclid, const MapSet& maps, CellIndex start,
                  CellIndex goal, double gamma, const StopCheck& stop, std::uint64_t* expansions);
  template <bool kEight, bool kCut, bool kEuclid, bool kOne>
  Status Run(const MapSet& maps, CellIndex start, CellIndex goal, double gamma,
             const StopCheck& stop, std::uint64_t* expansions);
  // Forced inline into Run's loop, so the search constants stay in registers.
  template <bool kEight, bool kCut, bool kEuclid, bool kOne>
  __attribute__((always_inline)) void RelaxMove(const SearchConstants<kEight, kEuclid>& sc,
                                                const Expansion& x, int k);
  template <bool kEight, bool kEuclid>
  __attribute__((always_inline)) double MixedCandidates(const SearchConstants<kEight, kEuclid>& sc,
                                                        const Expansion& x, int k,
                                                        std::uint64_t legal, std::uint64_t corner);
  template <bool kEight, bool kEuclid>
  bool AssignReplacements(const SearchConstants<kEight, kEuclid>& sc, int pr, int pc, int k,
                          std::uint64_t replace);
};

FusedAStar::FusedAStar() : ws_(std::make_unique<Workspace>()) {}
FusedAStar::~FusedAStar() = default;
FusedAStar::FusedAStar(FusedAStar&&) noexcept = default;
FusedAStar& FusedAStar::operator=(FusedAStar&&) noexcept = default;

void FusedAStar::Workspace::Prepare(std::size_t cell_count, int n) {
  if (cells.size() != cell_count) {
    cells.assign(cell_count, CellState{});
    slot.clear();
    generation = 0;
  }
  if (n > 1 && slot.size() != cell_count) slot.assign(cell_count, 0);
  // Stamps 0 and 1 are never current, so fresh records read as unreached. The stamp has 29
  // bits; before it would wrap, the records are cleared once instead of ever being misread.
  if (generation >= (1u << 29) - 3) {
    for (CellState& c : cells) c.tag = 0;
    generation = 0;
  }
  generation += 2;
  next_slot = 0;
  free_rows.clear();
  heap.Clear();
  w.resize(n);
  add.resize(n);
}

std::uint32_t FusedAStar::Workspace::NewSlot(int n) {
  if (!free_rows.empty()) {
    const std::uint32_t s = free_rows.back();
    free_rows.pop_back();
    return s;
  }
  const std::uint32_t s = next_slot++;
  const std::size_t need = (std::size_t(s) + 1) * std::size_t(n);
  // Doubling growth: the pool is kept across searches, so a warm workspace never grows again.
  if (g.size() < need) g.resize(std::max(need, g.size() * 2));
  return s;
}

std::size_t FusedAStar::Workspace::Bytes() const {
  return cells.capacity() * sizeof(CellState) + slot.capacity() * sizeof(std::uint32_t) +
         g.capacity() * sizeof(double) + heap.CapacityBytes() +
         (w.capacity() + add.capacity()) * sizeof(double) +
         free_rows.capacity() * sizeof(std::uint32_t);
}

std::size_t FusedAStar::WorkspaceBytes() const { return ws_->Bytes(); }

// The replacement rule (algorithms.md §4), once for all hypotheses in `replace` of the move p -> p
// + kNeighbourOffsets[k]: the candidate cells r (inside, not closed) are visited in (h(r), index)
// order and each is given to the hypotheses still unassigned in which it is free; add[i] receives
// D(p, r_i). False when some hypothesis has no replacement cell: its cand_i, and so E, is +inf.
template <bool kEight, bool kEuclid>
bool FusedAStar::Workspace::AssignReplacements(const SearchConstants<kEight, kEuclid>& sc, int pr,
                                               int pc, int k, std::uint64_t replace) {
  const ReplacementOffsets& ro = kReplacement[k];
  CellIndex order_cell[5];
  double order_h[5], order_d[5];
  int count = 0;
  for (int j = 0; j < ro.count; ++j) {
    const int rr = pr + ro.offset[j].dr, rc = pc + ro.offset[j].dc;
    if (!sc.Inside(rr, rc)) continue;
    const CellIndex r = rr * sc.cols + rc;
    if ((cells[r].tag & ~7u) == sc.closed_stamp) continue;
    const double hr = sc.H(rr, rc);
    int at = count++;  // insertion sort by (h, index): at most 5 entries
    while (at > 0 && (order_h[at - 1] > hr || (order_h[at - 1] == hr && order_cell[at - 1] > r))) {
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

// The candidate vector of a move legal in some hypotheses only, into the spare row; returns E (+inf
// when some hypothesis has no replacement cell). Legal in i: g_i + d. Otherwise gamma * (g_i +
// step) with step 2 for a blocked corner (d(p, s) + d(s, n)) and D(p, r_i) for a replacement; only
// the hypotheses of ~legal are visited, by their bits.
template <bool kEight, bool kEuclid>
inline double FusedAStar::Workspace::MixedCandidates(const SearchConstants<kEight, kEuclid>& sc,
                                                     const Expansion& x, int k, std::uint64_t legal,
                                                     std::uint64_t corner) {
  const int n = sc.n;
  const std::uint64_t replace = sc.all & ~legal & ~corner;
  if (replace != 0 && !AssignReplacements(sc, x.pr, x.pc, k, replace)) return kInf;
  const double d = kEight && k >= 4 ? kSqrt2 : 1.0;
  const double* gp = &g[std::size_t(x.p_slot) * n];
  double* c = &g[std::size_t(spare) * n];
  AddTo(c, gp, d, n);
  for (std::uint64_t b = corner; b != 0; b &= b - 1) {
    const int i = std::countr_zero(b);
    c[i] = sc.gamma * (gp[i] + 2.0);
  }
  for (std::uint64_t b = replace; b != 0; b &= b - 1) {
    const int i = std::countr_zero(b);
    c[i] = sc.gamma * (gp[i] + add[i]);
  }
  return WeightedSum(w.data(), c, n);
}

// Evaluates the move p -> q = p + kNeighbourOffsets[k] (q inside the grid) for every hypothesis
// at once and, when its E_g improves q's (algorithms.md §3 replace rule), records q's new g vector,
// parent direction and heap entry. kOne: the map set has one hypothesis, so E = w_0 * (g_0 + d)
// (what WeightedSum gives for n = 1) and a move is legal in all hypotheses or in none.
template <bool kEight, bool kCut, bool kEuclid, bool kOne>
inline void FusedAStar::Workspace::RelaxMove(const SearchConstants<kEight, kEuclid>& sc,
                                             const Expansion& x, int k) {
  const int cols = sc.cols;
  const Offset m = kNeighbourOffsets[k];
  const CellIndex q = x.p + m.dr * cols + m.dc;
  const std::uint64_t all = sc.all, mq = sc.mask[q];
  const bool diagonal = kEight && k >= 4;
  // Hypotheses in which the move is legal and, for a diagonal under the corner rule, those in
  // which q is free and exactly one side cell is (the fused corner case).
  std::uint64_t legal = ~mq & all, corner = 0;
  if (diagonal) {
    const std::uint64_t s1 = x.side[m.dr < 0 ? 0 : 3];  // (pr + dr, pc)
    const std::uint64_t s2 = x.side[m.dc < 0 ? 1 : 2];  // (pr, pc + dc)
    legal &= CornerRulePasses(all, ~s1, ~s2, kCut);
    if constexpr (!kCut) corner = ~mq & (s1 ^ s2) & all;
  }
  if (legal == 0) return;  // blocked in every hypothesis (e.g. a fixed obstacle)
  CellState& qs = cells[q];
  const std::uint32_t stamp = qs.tag & ~7u;
  if (stamp == sc.closed_stamp) return;
  const int n = sc.n;
  const double d = diagonal ? kSqrt2 : 1.0;
  double e;
  bool mixed = false;
  if constexpr (kOne) {
    e = w[0] * (g[x.p_slot] + d);
  } else if (stamp == sc.open_stamp &&
             (x.eg_p + d * sc.weight_sum) * sc.low_factor >= qs.eg - kCostEpsilon) {
    // Exact skip. Every candidate is at least g_i + d (a corner adds 2, a replacement
    // D(p, r) >= 2, both times gamma >= 1), so E >= (E_g(p) + d sum_i w_i) (1 - (2N + 8) u)
    // by the standard bounds on rounded sums of non-negative terms (u = 2^-53), and
    // low_factor is below that with room for rounding this product. When the bound already
    // fails the replace rule, the exact E fails it too: the result is that of computing E.
    return;
  } else if (legal == all) {
    e = WeightedSumPlus(w.data(), &g[std::size_t(x.p_slot) * n], d, n);
  } else {
    mixed = true;
    e = MixedCandidates(sc, x, k, legal, corner);
    if (!std::isfinite(e)) return;
  }
  const bool reached = stamp == sc.open_stamp;
  if (reached && !(e < qs.eg - kCostEpsilon)) return;  // algorithms.md §3 replace rule
  if constexpr (kOne) {
    g[q] = g[x.p_slot] + d;  // one hypothesis: g is indexed by cell
    if (!reached) ++next_slot;
  } else if (!mixed) {
    // g(q) = g(p) + d, written only if q is expanded (Materialise): p is closed, its row final.
    if (reached && slot[q] != kLazyRow) free_rows.push_back(slot[q]);
    slot[q] = kLazyRow;
  } else if (reached && slot[q] != kLazyRow) {
    std::swap(slot[q], spare);  // the candidate row becomes q's; q's old row the spare
  } else {
    slot[q] = spare;
    spare = NewSlot(n);  // may move g; no row pointer is held across it
  }
  qs.eg = e;
  qs.tag = sc.open_stamp | std::uint32_t(k);
  const double h = sc.H(x.pr + m.dr, x.pc + m.dc);
  const CellEntry entry{CostKey(e + h), CostKey(h), std::uint32_t(q)};
  if (reached) {
    heap.DecreaseKey(qs.pos, entry, Track());  // f only went down
  } else {
    heap.Push(entry, Track());
  }
}

// The row of g(p) for the expanded cell p, written now if p was last improved by a move legal
// in every hypothesis: g_i(p) = g_i(parent) + d, rounded exactly as when its E was summed.
template <bool kEight>
inline std::uint32_t FusedAStar::Workspace::Materialise(CellIndex p, int n, int cols) {
  if (slot[p] != kLazyRow) return slot[p];
  const std::uint32_t dir = cells[p].tag & 7u;
  const Offset o = kNeighbourOffsets[dir];
  const CellIndex parent = p - (o.dr * cols + o.dc);
  const double d = kEight && dir >= 4 ? kSqrt2 : 1.0;
  const std::uint32_t s = NewSlot(n);  // before taking row pointers: it may move g
  AddTo(&g[std::size_t(s) * n], &g[std::size_t(slot[parent]) * n], d, n);
  slot[p] = s;
  return s;
}

template <bool kEight, bool kCut, bool kEuclid, bool kOne>
Status FusedAStar::Workspace::Run(const MapSet& maps, CellIndex start, CellIndex goal, double gamma,
                                  const StopCheck& stop, std::uint64_t* expansions_out) {
  const SearchConstants<kEight, kEuclid> sc(maps, goal, gamma, generation, active, w.data());
  const int n = sc.n, rows = sc.rows, cols = sc.cols;
  {
    CellState& s = cells[start];
    s.tag = sc.open_stamp;
    s.eg = 0.0;
    if constexpr (kOne) {
      if (g.size() < cells.size()) g.resize(cells.size());
      ++next_slot;
      g[start] = 0.0;
    } else {
      slot[start] = NewSlot(n);
      std::fill_n(g.begin() + std::size_t(slot[start]) * n, n, 0.0);
      spare = NewSlot(n);
    }
    const double h = sc.H(start / cols, start % cols);
    heap.Push({CostKey(h), CostKey(h), std::uint32_t(start)}, Track());
  }

  std::uint64_t expansions = 0;
  while (!heap.Empty()) {
    const CellIndex p = CellIndex(heap.Pop(Track()).node);
    CellState& ps = cells[p];
    ps.tag = sc.closed_stamp | (ps.tag & 7u);  // keep the parent direction
    ++expansions;
    if (p == goal) {
      if constexpr (!kOne) Materialise<kEight>(p, n, cols);  // the result reads its row
      *expansions_out = expansions;
      return Status::Ok();
    }
    if (expansions % kStopPollInterval == 0) {
      if (Status s = stop(); !s.ok()) {
        *expansions_out = expansions;
        return s;
      }
    }
    Expansion x;
    x.p = p;
    x.pr = p / cols;
    x.pc = p - x.pr * cols;
    if constexpr (kOne) {
      x.p_slot = std::uint32_t(p);
    } else {
      x.p_slot = Materialise<kEight>(p, n, cols);
    }
    x.eg_p = ps.eg;
    // Bounds once per expansion (as in A*): a diagonal is inside when both its straight
    // directions are. Outside neighbours read as blocked in every hypothesis.
    const bool has_n = x.pr > 0, has_w = x.pc > 0, has_e = x.pc < cols - 1, has_s = x.pr < rows - 1;
    x.side[0] = has_n ? sc.mask[p - cols] : sc.all;
    x.side[1] = has_w ? sc.mask[p - 1] : sc.all;
    x.side[2] = has_e ? sc.mask[p + 1] : sc.all;
    x.side[3] = has_s ? sc.mask[p + cols] : sc.all;
    if (has_n) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 0);
    if (has_w) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 1);
    if (has_e) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 2);
    if (has_s) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 3);
    if constexpr (kEight) {
      if (has_n && has_w) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 4);
      if (has_n && has_e) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 5);
      if (has_s && has_w) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 6);
      if (has_s && has_e) RelaxMove<kEight, kCut, kEuclid, kOne>(sc, x, 7);
    }
  }
  *expansions_out = expansions;
  return Status::NotFound("open list empty");
}

template <bool kOne>
Status FusedAStar::Workspace::Dispatch(bool eight, bool cut, bool euclid, const MapSet& maps,
                                       CellIndex start, CellIndex goal, double gamma,
                                       const StopCheck& stop, std::uint64_t* expansions) {
  if (eight) {
    if (cut) {
      return euclid ? Run<true, true, true, kOne>(maps, start, goal, gamma, stop, expansions)
                    : Run<true, true, false, kOne>(maps, start, goal, gamma, stop, expansions);
    }
    return euclid ? Run<true, false, true, kOne>(maps, start, goal, gamma, stop, expansions)
                  : Run<true, false, false, kOne>(maps, start, goal, gamma, stop, expansions);
  }
  // No diagonals, so corner cutting does not matter.
  return euclid ? Run<false, false, true, kOne>(maps, start, goal, gamma, stop, expansions)
                : Run<false, false, false, kOne>(maps, start, goal, gamma, stop, expansions);
}

Result<FusedResult> FusedAStar::Search(const MapSet& maps, CellIndex start, CellIndex goal,
                                       const SearchOptions& options, double gamma,
                                       const StopCheck& stop, double min_relative_weight) {
  if (!std::isfinite(gamma) || gamma < 1.0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", gamma);
    return Status::InvalidArgument(std::string("gamma must be finite and >= 1, got ") + buf);
  }
  if (!(min_relative_weight >= 0 && min_relative_weight <= 1)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", min_relative_weight);
    return Status::InvalidArgument(std::string("min_relative_weight must be in [0, 1], got ") +
                                   buf);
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
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = check(); !s.ok()) return s;

  Workspace& ws = *ws_;
  ws.Prepare(cells, n_hyp);
  // The weight cut (docs/decisions.md, "Fused search under a belief: the near-dead cut"): a
  // hypothesis lighter than min_relative_weight x the heaviest takes no part, and the others'
  // weights are renormalised. Without a cut the weights are the map set's, bit for bit.
  double heaviest = 0;
  for (int i = 0; i < n_hyp; ++i) heaviest = std::max(heaviest, maps.weight(i));
  ws.active = 0;
  double active_sum = 0;
  for (int i = 0; i < n_hyp; ++i) {
    if (maps.weight(i) >= min_relative_weight * heaviest) {
      ws.active |= std::uint64_t(1) << i;
      active_sum += maps.weight(i);
    }
  }
  const bool cut = ws.active != maps.all_mask();
  for (int i = 0; i < n_hyp; ++i)
    ws.w[i] = !(ws.active >> i & 1) ? 0.0 : cut ? maps.weight(i) / active_sum : maps.weight(i);
  std::uint64_t expansions = 0;
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool corner_cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  if (n_hyp == 1) {
    status =
        ws.Dispatch<true>(eight, corner_cut, euclid, maps, start, goal, gamma, check, &expansions);
  } else {
    status =
        ws.Dispatch<false>(eight, corner_cut, euclid, maps, start, goal, gamma, check, &expansions);
  }
  if (status.code() == StatusCode::kNotFound) {
    return Status::NotFound(
        "there is no fused planning path from " + FormatCellIndex(start, cols) + " to " +
        FormatCellIndex(goal, cols) +
        ": the fused search (algorithms.md §4) ran out of cells after " +
        std::to_string(expansions) +
        " expansions; a random obstacle two or more cells thick in one hypothesis is impassable "
        "for it even when every hypothesis has a path");
  }
  if (!status.ok()) return status;

  const int n = n_hyp;
  FusedResult result;
  result.expansions = expansions;
  const std::size_t goal_slot = n == 1 ? std::size_t(goal) : ws.slot[goal];
  result.expected_g = ws.cells[goal].eg;
  result.g.assign(ws.g.begin() + goal_slot * n, ws.g.begin() + (goal_slot + 1) * n);
  for (int i = 0; i < n; ++i)
    if (!(ws.active >> i & 1)) result.g[i] = std::numeric_limits<double>::quiet_NaN();
  // Parents (by direction) form a tree rooted at start; the bound only guards against a
  // corrupted workspace.
  for (CellIndex c = goal, steps = 0;;) {
    if (++steps > int(ws.next_slot) + 1)
      return Status::Internal("fused search parent chain from the goal does not reach the start");
    result.planning_path.push_back(c);
    if (c == start) break;
    const Offset o = kNeighbourOffsets[ws.cells[c].tag & 7u];
    c -= o.dr * cols + o.dc;
  }
  std::reverse(result.planning_path.begin(), result.planning_path.end());
  return result;
}

}  // namespace rescueplan
