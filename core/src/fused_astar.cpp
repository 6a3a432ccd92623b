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

// Costs are non-negative and never NaN, so their bit patterns order as the doubles do; two
// integer keys combine into one 128-bit compare, without the parity tests of double compares.
inline std::uint64_t Key(double v) { return std::bit_cast<std::uint64_t>(v); }

// 4-ary heap: half the depth of a binary one, and a node's four 24-byte children span two cache
// lines. Flag arithmetic instead of short-circuit operators: the sift compares are unpredictable.
constexpr std::size_t kArity = 4;

}  // namespace

void FusedAStar::Prepare(std::size_t cells, int n) {
  if (cells_.size() != cells) {
    cells_.assign(cells, CellState{});
    generation_ = 0;
  }
  if (++generation_ == 0) {  // stamps wrapped: forget every old stamp once
    for (CellState& c : cells_) c.reached = 0;
    generation_ = 1;
  }
  next_slot_ = 0;
  heap_.clear();
  w_.resize(n);
  cand_.resize(n);
  add_.resize(n);
}

namespace {
template <typename E>
inline bool Less(const E& a, const E& b) {
  __extension__ typedef unsigned __int128 U;  // GCC/Clang
  const U ka = (U(a.f) << 64) | a.h, kb = (U(b.f) << 64) | b.h;
  return (ka < kb) | ((ka == kb) & (a.node < b.node));
}
}  // namespace

void FusedAStar::SiftUp(std::size_t i, const HeapEntry& e) {
  HeapEntry* h = heap_.data();
  CellState* cells = cells_.data();
  while (i > 0) {
    const std::size_t parent = (i - 1) / kArity;
    if (!Less(e, h[parent])) break;
    h[i] = h[parent];
    cells[h[i].node].pos = std::uint32_t(i);
    i = parent;
  }
  h[i] = e;
  cells[e.node].pos = std::uint32_t(i);
}

void FusedAStar::Push(const HeapEntry& e) {
  heap_.push_back(e);
  SiftUp(heap_.size() - 1, e);
}

// Floyd's bottom-up pop: move the hole from the root down along the least children to a leaf,
// then sift the former last entry up from there (it usually belongs near the bottom).
FusedAStar::HeapEntry FusedAStar::Pop() {
  HeapEntry* h = heap_.data();
  CellState* cells = cells_.data();
  const HeapEntry top = h[0];
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  const std::size_t n = heap_.size();
  if (n == 0) return top;
  std::size_t i = 0;
  for (;;) {
    const std::size_t c = kArity * i + 1;
    std::size_t m;
    if (c + kArity <= n) {
      const std::size_t a = c + std::size_t(Less(h[c + 1], h[c]));
      const std::size_t b = c + 2 + std::size_t(Less(h[c + 3], h[c + 2]));
      m = Less(h[b], h[a]) ? b : a;
    } else if (c < n) {
      m = c;
      for (std::size_t k = c + 1; k < n; ++k) m = Less(h[k], h[m]) ? k : m;
    } else {
      break;
    }
    h[i] = h[m];
    cells[h[i].node].pos = std::uint32_t(i);
    i = m;
  }
  SiftUp(i, last);
  return top;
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
         eg_.capacity() * sizeof(double) + heap_.capacity() * sizeof(HeapEntry) +
         (w_.capacity() + cand_.capacity() + add_.capacity()) * sizeof(double);
}

template <bool kEight, bool kCut, bool kEuclid>
Status FusedAStar::Run(const MapSet& maps, int start, int goal, double gamma,
                       const StopCheck& stop, std::uint64_t* expansions_out) {
  constexpr Connectivity kConn = kEight ? Connectivity::kEight : Connectivity::kFour;
  constexpr int kMoves = kEight ? 8 : 4;
  const int n = maps.size();
  const int rows = maps.rows(), cols = maps.cols();
  const std::uint64_t* mask = maps.blocked_mask().data();
  const std::uint64_t all = maps.all_mask();
  const int goal_r = goal / cols, goal_c = goal % cols;
  const std::uint32_t gen = generation_;
  CellState* cells = cells_.data();
  // h exactly as HeuristicDistance computes it, so f values match the other searches bit for bit.
  auto h_of = [&](int r, int c) -> double {
    const int dr = goal_r - r, dc = goal_c - c;
    if constexpr (kEuclid) return std::sqrt(double(dr) * dr + double(dc) * dc);
    return MoveDistance(dr, dc, kConn);
  };
  auto is_closed = [&](const CellState& c) { return c.reached == gen && c.pos == kClosed; };

  // D(p, r) of every replacement offset, for this move model.
  double rep_dist[8][5];
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < kReplacement[k].count; ++j)
      rep_dist[k][j] = MoveDistance(kReplacement[k].offset[j].dr, kReplacement[k].offset[j].dc,
                                    kConn);

  {
    CellState& s = cells[start];
    s.reached = gen;
    s.slot = NewSlot(n);
    s.parent = -1;
    std::fill_n(g_.begin() + std::size_t(s.slot) * n, n, 0.0);
    eg_[s.slot] = 0.0;
    const double h = h_of(start / cols, start % cols);
    Push({Key(h), Key(h), std::uint32_t(start)});
  }

  std::uint64_t expansions = 0;
  while (!heap_.empty()) {
    const int p = int(Pop().node);
    CellState& ps = cells[p];
    ps.pos = kClosed;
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
    const std::size_t p_slot = ps.slot;

    for (int k = 0; k < kMoves; ++k) {
      const Offset m = kNeighbourOffsets[k];
      const int nr = pr + m.dr, nc = pc + m.dc;
      if (nr < 0 || nc < 0 || nr >= rows || nc >= cols) continue;
      const int q = nr * cols + nc;
      if (is_closed(cells[q])) continue;
      const std::uint64_t mn = mask[q];
      const bool diagonal = kEight && k >= 4;
      std::uint64_t legal, corner = 0;
      if (!diagonal || kCut) {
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
            if (is_closed(cells[r])) continue;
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
      CellState& qs = cells[q];
      const bool reached = qs.reached == gen;
      if (reached && !(e < eg_[qs.slot] - kCostEpsilon)) continue;  // SPEC 3 replace rule
      if (!reached) {
        qs.reached = gen;
        qs.slot = NewSlot(n);  // may move g_; gp is not used below
      }
      std::copy_n(cand, n, g_.begin() + std::size_t(qs.slot) * n);
      eg_[qs.slot] = e;
      qs.parent = p;
      const double h = h_of(nr, nc);
      const HeapEntry entry{Key(e + h), Key(h), std::uint32_t(q)};
      if (reached) {
        SiftUp(qs.pos, entry);  // decrease-key: f only went down
      } else {
        Push(entry);
      }
    }
  }
  *expansions_out = expansions;
  return Status::NotFound("open list empty");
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
  for (int i = 0; i < n_hyp; ++i) w_[i] = maps.weight(i);
  std::uint64_t expansions = 0;
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  if (eight) {
    if (cut) {
      status = euclid ? Run<true, true, true>(maps, start, goal, gamma, stop, &expansions)
                      : Run<true, true, false>(maps, start, goal, gamma, stop, &expansions);
    } else {
      status = euclid ? Run<true, false, true>(maps, start, goal, gamma, stop, &expansions)
                      : Run<true, false, false>(maps, start, goal, gamma, stop, &expansions);
    }
  } else {  // no diagonals, so corner cutting does not matter
    status = euclid ? Run<false, false, true>(maps, start, goal, gamma, stop, &expansions)
                    : Run<false, false, false>(maps, start, goal, gamma, stop, &expansions);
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
