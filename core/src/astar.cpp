#include "rescueplan/core/astar.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "rescueplan/core/cell_text.h"
#include "search_heap.h"
#include "step_cost.h"

namespace rescueplan {

namespace {

using detail::CellEntry;
using detail::CostKey;
using detail::kDiagonalKey;
using detail::kStraightKey;

// Open-list keys (algorithms.md §3; docs/decisions.md, "Single-map search"). With the move-model
// heuristic f and h are exact step keys (g is a sum of step keys, h the key of the octile or
// Manhattan distance), so every tie is a real tie and the tie rule decides it. The Euclidean
// heuristic is irrational, so there f and h are doubles compared by bit pattern: h =
// sqrt(dr^2 + dc^2) and f = g / kStraightKey + h, both functions of the exact step counts, so
// equal costs still give equal keys; g itself is compared exactly in both cases.
struct Keys {
  std::uint64_t f, h;
};
template <bool kEight, bool kEuclid>
inline Keys OpenKeys(const detail::StepScale& sc, std::uint64_t g, int dr, int dc) {
  if constexpr (kEuclid) {
    const double h = std::sqrt(double(dr) * dr + double(dc) * dc);
    return {CostKey(double(g) * (1.0 / double(kStraightKey)) + h), CostKey(h)};
  } else {
    const std::uint64_t h = detail::MoveDistanceKey<kEight>(dr, dc, sc);
    return {g + h, h};
  }
}

// The open list's entry type and how keys go into it. Packed: f, h and the cell in one 128-bit
// integer (f from bit f_shift >= 64, h from bit 32, the cell below); chosen by PackedLayout when
// the keys of the grid fit.
template <bool kPacked>
struct OpenEntry {
  using Type = CellEntry;
  static CellEntry Make(const Keys& k, std::uint32_t cell, int /*f_shift*/) {
    return CellEntry{k.f, k.h, cell};
  }
};
template <>
struct OpenEntry<true> {
  using Type = detail::PackedCellEntry;
  // f_shift >= 64, so the two 64-bit halves take one 64-bit shift each (a variable 128-bit
  // shift costs several instructions): high = f << (f_shift - 64) | h >> 32, low = h << 32 | cell.
  static Type Make(const Keys& k, std::uint32_t cell, int f_shift) {
    const std::uint64_t high = (k.f << (f_shift - 64)) | (k.h >> 32);
    const std::uint64_t low = (k.h << 32) | cell;
    return Type{(detail::HeapU128(high) << 64) | low};
  }
};

int BitWidth(std::uint64_t x) { return int(std::bit_width(x)); }

// The step scale of a move-model search on `grid`, and the f shift of the packed layout (0 when
// the keys do not fit 128 bits, as on grids much above 4096 x 4096). Bounds: a tentative g has
// fewer than cells steps, h at most rows + cols, so every count and count difference of an f is
// below cells + rows + cols, h's below rows + cols, and keys are below (their step count) * T.
struct Layout {
  detail::StepScale scale;
  int f_shift = 0;
};
Layout PackedLayout(const Grid& grid) {
  const std::uint64_t rc = std::uint64_t(grid.rows()) + std::uint64_t(grid.cols());
  const std::uint64_t steps = std::uint64_t(grid.size()) + rc;
  Layout l;
  // Far beyond the packable sizes: keep the default pair (and the products below small).
  if (steps > (std::uint64_t(1) << 28)) return l;
  l.scale = detail::ScaleFor(steps);
  const int h_bits = std::max(32, BitWidth(rc * l.scale.diagonal));
  const int f_bits = BitWidth(steps * l.scale.diagonal);
  if (32 + h_bits + f_bits <= 128) l.f_shift = 32 + h_bits;
  return l;
}

}  // namespace

// Per-cell state in one 16-byte record, so a relaxation touches one cache line. `g` is the exact
// cost as a step key in the search's scale (step_cost.h). `tag` holds a generation stamp (<< 3)
// and the direction (0..7, kNeighbourOffsets) of the move from the
// parent, so no parent index is stored. The record is valid only when the stamp is
// generation (open) or generation + 1 (closed); every search advances generation by 2, so
// nothing is cleared between searches. `pos` is the cell's slot in the heap while it is open:
// an improved cell is moved up in place (decrease-key) rather than pushed again.
struct AStar::Workspace {
  struct Node {
    std::uint64_t g;
    std::uint32_t tag;
    std::uint32_t pos;
  };
  std::vector<Node> nodes;
  std::vector<std::uint8_t> path_dirs;  // scratch of the path reconstruction
  std::uint32_t generation = 0;
  detail::SearchHeap<CellEntry> heap;
  detail::SearchHeap<detail::PackedCellEntry> packed_heap;

  void Prepare(std::size_t cells);
  template <bool kEight, bool kCut, bool kEuclid, bool kPacked>
  Status Run(const Grid& grid, CellIndex start, CellIndex goal, const Layout& layout,
             const StopCheck& stop, std::uint64_t* expansions);
  template <bool kEight, bool kCut>
  Status RunWith(const Grid& grid, CellIndex start, CellIndex goal, bool euclid,
                 const StopCheck& stop, std::uint64_t* expansions);
};

AStar::AStar() : ws_(std::make_unique<Workspace>()) {}
AStar::~AStar() = default;
AStar::AStar(AStar&&) noexcept = default;
AStar& AStar::operator=(AStar&&) noexcept = default;

void AStar::Workspace::Prepare(std::size_t cells) {
  if (nodes.size() != cells) {
    nodes.assign(cells, Node{0, 0, 0});
    generation = 0;
  }
  // Stamps 0 and 1 are never "current", so fresh records read as unreached. The stamp has 29
  // bits; before it would wrap, the records are cleared once instead of ever being misread.
  if (generation >= (1u << 29) - 3) {
    for (Node& n : nodes) n.tag = 0;
    generation = 0;
  }
  generation += 2;
  heap.Clear();
  packed_heap.Clear();
}

// The search proper, specialised on the move model so that the neighbour loop is fully unrolled
// and carries no run-time option tests. Neighbours are visited in kNeighbourOffsets order
// (N, W, E, S, NW, NE, SW, SE). Bounds are tested from the expanded cell's row and column once per
// expansion, not once per neighbour.
template <bool kEight, bool kCut, bool kEuclid, bool kPacked>
Status AStar::Workspace::Run(const Grid& grid, CellIndex start, CellIndex goal,
                             const Layout& layout, const StopCheck& stop,
                             std::uint64_t* expansions) {
  using Entry = OpenEntry<kPacked>;
  auto& open_list = [this]() -> auto& {
    if constexpr (kPacked) return packed_heap;
    else return this->heap;
  }
  ();
  const detail::StepScale sc = layout.scale;
  const int f_shift = layout.f_shift;
  const std::uint64_t straight = sc.straight, diagonal = sc.diagonal;
  const int rows = grid.rows(), cols = grid.cols();
  const std::uint8_t* blocked = grid.data().data();
  Node* node_at = this->nodes.data();
  auto track = [node_at](std::uint32_t node, std::uint32_t slot) { node_at[node].pos = slot; };
  const std::uint32_t open_stamp = generation << 3, closed_stamp = (generation + 1) << 3;
  const int goal_r = goal / cols, goal_c = goal % cols;
  const int start_r = start / cols, start_c = start % cols;

  {
    Node& s = node_at[start];
    s.g = 0;
    s.tag = open_stamp;
    const Keys k = OpenKeys<kEight, kEuclid>(sc, 0, start_r - goal_r, start_c - goal_c);
    open_list.Push(Entry::Make(k, std::uint32_t(start), f_shift), track);
  }

  std::uint64_t expanded = 0;
  while (!open_list.Empty()) {
    const CellIndex u = CellIndex(detail::NodeOf(open_list.Pop(track)));
    Node& nu = node_at[u];
    nu.tag = closed_stamp | (nu.tag & 7u);  // keep the parent direction
    ++expanded;
    if (u == goal) {
      *expansions = expanded;
      return Status::Ok();
    }
    if (expanded % kStopPollInterval == 0) {
      if (Status s = stop(); !s.ok()) {
        *expansions = expanded;
        return s;
      }
    }
    const std::uint64_t gu = nu.g;
    const int r = u / cols, c = u - (u / cols) * cols;

    // Relax v, reached from u by a step whose key is `step`; (vr, vc) is v's cell. The cost is
    // replaced only when strictly smaller (exact keys: algorithms.md §3's rule without an epsilon).
    // Forced inline: it is called up to 8 times per expansion, and GCC 12 otherwise outlines it
    // (measured: 45 % of the time was the call and its captured-state loads).
    auto relax = [&](CellIndex v, std::uint64_t step, int vr, int vc, std::uint32_t dir)
        __attribute__((always_inline)) {
      Node& nv = node_at[v];
      const std::uint64_t ng = gu + step;
      const std::uint32_t st = nv.tag & ~7u;
      if (st == open_stamp) {
        if (ng < nv.g) {
          nv.g = ng;
          nv.tag = open_stamp | dir;
          const Keys k = OpenKeys<kEight, kEuclid>(sc, ng, vr - goal_r, vc - goal_c);
          open_list.DecreaseKey(nv.pos, Entry::Make(k, std::uint32_t(v), f_shift), track);
        }
      } else if (st != closed_stamp) {
        nv.g = ng;
        nv.tag = open_stamp | dir;
        const Keys k = OpenKeys<kEight, kEuclid>(sc, ng, vr - goal_r, vc - goal_c);
        open_list.Push(Entry::Make(k, std::uint32_t(v), f_shift), track);
      }
    };

    const bool has_n = r > 0, has_s = r<rows - 1, has_w = c> 0, has_e = c < cols - 1;
    const bool free_n = has_n && !blocked[u - cols];
    const bool free_w = has_w && !blocked[u - 1];
    const bool free_e = has_e && !blocked[u + 1];
    const bool free_s = has_s && !blocked[u + cols];
    if (free_n) relax(u - cols, straight, r - 1, c, 0);
    if (free_w) relax(u - 1, straight, r, c - 1, 1);
    if (free_e) relax(u + 1, straight, r, c + 1, 2);
    if (free_s) relax(u + cols, straight, r + 1, c, 3);
    if constexpr (kEight) {
      // The diagonal's side cells (and target) are inside when both its straight directions
      // are; free_x says the side cell x is inside and free.
      if (CornerRulePasses(has_n && has_w, free_n, free_w, kCut) && !blocked[u - cols - 1])
        relax(u - cols - 1, diagonal, r - 1, c - 1, 4);
      if (CornerRulePasses(has_n && has_e, free_n, free_e, kCut) && !blocked[u - cols + 1])
        relax(u - cols + 1, diagonal, r - 1, c + 1, 5);
      if (CornerRulePasses(has_s && has_w, free_s, free_w, kCut) && !blocked[u + cols - 1])
        relax(u + cols - 1, diagonal, r + 1, c - 1, 6);
      if (CornerRulePasses(has_s && has_e, free_s, free_e, kCut) && !blocked[u + cols + 1])
        relax(u + cols + 1, diagonal, r + 1, c + 1, 7);
    }
  }
  *expansions = expanded;
  return Status::NotFound("no path from " + FormatCellIndex(start, grid.cols()) + " to " +
                          FormatCellIndex(goal, grid.cols()));
}

// The packed open list where the grid's keys fit it; the Euclidean heuristic's double keys do
// not, and use the default step scale (its f divides by kStraightKey).
template <bool kEight, bool kCut>
Status AStar::Workspace::RunWith(const Grid& grid, CellIndex start, CellIndex goal, bool euclid,
                                 const StopCheck& stop, std::uint64_t* expansions) {
  if (euclid) return Run<kEight, kCut, true, false>(grid, start, goal, Layout(), stop, expansions);
  const Layout layout = PackedLayout(grid);
  if (layout.f_shift > 0)
    return Run<kEight, kCut, false, true>(grid, start, goal, layout, stop, expansions);
  return Run<kEight, kCut, false, false>(grid, start, goal, layout, stop, expansions);
}

Result<SearchResult> AStar::Search(const Grid& grid, CellIndex start, CellIndex goal,
                                   const SearchOptions& options, const StopCheck& stop) {
  const int n = int(grid.size());
  if (start < 0 || start >= n)
    return Status::InvalidArgument("A* start index " + std::to_string(start) + " is outside the " +
                                   std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  if (goal < 0 || goal >= n)
    return Status::InvalidArgument("A* goal index " + std::to_string(goal) + " is outside the " +
                                   std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  if (stop) {
    if (Status s = stop(); !s.ok()) return s;
  }
  SearchResult result;
  if (start == goal) {
    // Nothing to search: the robot is already there (even on a blocked cell: no move is made).
    result.path = {start};
    return result;
  }
  if (grid.Blocked(goal))
    return Status::NotFound("no path from " + FormatCellIndex(start, grid.cols()) + " to " +
                            FormatCellIndex(goal, grid.cols()) + ": the goal is blocked");

  Workspace& ws = *ws_;
  ws.Prepare(grid.size());
  const StopCheck& check = OrNeverStop(stop);
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  std::uint64_t expansions = 0;
  if (eight) {
    status = cut ? ws.RunWith<true, true>(grid, start, goal, euclid, check, &expansions)
                 : ws.RunWith<true, false>(grid, start, goal, euclid, check, &expansions);
  } else {
    status = ws.RunWith<false, false>(grid, start, goal, euclid, check, &expansions);
  }
  if (!status.ok()) return status;

  result.expansions = expansions;
  // Walk the parent directions back from the goal, then sum the steps from the start in path
  // order exactly as PathLengthCells does, so the two agree to the last bit.
  const int cols = grid.cols();
  ws.path_dirs.clear();
  for (CellIndex v = goal;;) {
    result.path.push_back(v);
    if (v == start) break;
    const std::uint32_t dir = ws.nodes[v].tag & 7u;
    ws.path_dirs.push_back(std::uint8_t(dir));
    v -= kNeighbourOffsets[dir].dr * cols + kNeighbourOffsets[dir].dc;
  }
  std::reverse(result.path.begin(), result.path.end());
  result.length = 0;
  for (auto it = ws.path_dirs.rbegin(); it != ws.path_dirs.rend(); ++it)
    result.length += *it >= 4 ? kSqrt2 : 1.0;
  return result;
}

}  // namespace rescueplan
