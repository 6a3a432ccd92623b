// The exact strategy (algorithms.md §7.1): A* over (cell, alive set) states whose cost is the
// expected driven length under repair = replan.
//
// Why (cell, alive set) is a proper search state although the driven length `len` is not in it.
// Take a path prefix ending at cell c with alive set A, driven length len, and dead fixed costs
// F = sum over dead i of w_i (len_i + d_i(s_i)). Its cost so far is g = F + W_A len, where W_A is
// the total weight of A. Continue it by any suffix. A hypothesis i of A either dies later, at a
// cell s after driving x more, and contributes w_i (len + x + d_i(s)), or reaches the goal alive
// after driving x and contributes w_i (len + x). Either way its contribution is w_i len plus a
// term that depends only on (c, A, suffix): which steps are allowed and who dies where depends on
// A and the cells, never on len. So the total is g + sum_{i in A} w_i future_i(suffix), with the
// second term independent of the prefix: of two prefixes reaching the same (c, A), the one with
// the smaller g is never worse, and the ordinary A* argument applies to the state (c, A) with
// cost g. The increment of one move c -> n of length d is then
//     W_{A'} d + sum_{i in A \ A'} w_i d_i(c),
// A' the hypotheses in which the move is legal: a dying hypothesis' w_i len is already in g.
//
// The heuristic h(n, A) = sum_{i in A} w_i d_i(n) is admissible (every future_i >= d_i(c): a
// suffix legal in i up to s is no shorter than i's distance from c to s, and the triangle
// inequality gives x + d_i(s) >= d_i(c)) and consistent (d_i(c) <= d + d_i(n) for an alive i,
// and a dying i contributes w_i d_i(c) both to the step cost and to h(c, A)), so a closed state
// is final and the first goal state popped is optimal.
//
// Ties (algorithms.md §3, 7.1): f, then smaller h, then lower cell index, then lower alive mask.
// The open list (the core's SearchHeap, with lazy deletion) orders by (f, h, key) with a 64-bit
// key; when the cell index and the N-bit mask fit in 64 bits together the key is (cell << N) |
// mask, which is exactly that order. Otherwise (many hypotheses on a large grid) the key holds the
// cell and the mask's high bits, and entries whose (f, h, key) are equal are resolved by the full
// mask here, at pop time.
#include "rescueplan/core/exact.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"
#include "search_heap.h"

namespace rescueplan {
namespace {

constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();

// One (cell, alive set) state. 24 bytes; the closed flags live in their own array.
struct State {
  std::uint64_t mask;    // Alive hypotheses.
  double g;              // Cost so far: dead fixed costs + len * alive weight.
  CellIndex cell;        // Row-major cell index.
  std::uint32_t parent;  // Slot of the predecessor state, kNoSlot for the start.
};

// Open-addressing hash from (cell, mask) to state slot, linear probing, load <= 1/2.
class StateIndex {
 public:
  // Empties the index, starting small: most searches create a few thousand states, and clearing
  // a table sized for the largest search so far would cost more than those searches.
  void Reset() { table_.assign(kInitialCapacity, kNoSlot); }
  std::size_t CapacityBytes() const { return table_.capacity() * sizeof(std::uint32_t); }
  void Release() { std::vector<std::uint32_t>().swap(table_); }

  // Slot of (cell, mask), or kNoSlot; `*pos` receives the table position to insert at.
  std::uint32_t Find(const std::vector<State>& states, CellIndex cell, std::uint64_t mask,
                     std::size_t* pos) const {
    const std::size_t m = table_.size() - 1;
    std::size_t p = Hash(cell, mask) & m;
    for (;;) {
      const std::uint32_t s = table_[p];
      if (s == kNoSlot) {
        *pos = p;
        return kNoSlot;
      }
      if (states[s].cell == cell && states[s].mask == mask) return s;
      p = (p + 1) & m;
    }
  }

  // Records `slot` at `pos` (from Find). Rehashes when the load passes 1/2, which invalidates
  // earlier positions but not slots.
  void Insert(const std::vector<State>& states, std::size_t pos, std::uint32_t slot) {
    table_[pos] = slot;
    if (2 * (states.size()) > table_.size()) Grow(states);
  }

 private:
  static std::size_t Hash(CellIndex cell, std::uint64_t mask) {
    std::uint64_t x =
        mask * 0x9E3779B97F4A7C15ull ^ (std::uint64_t(std::uint32_t(cell)) + 0x632BE59BD9B4E019ull);
    x ^= x >> 31;
    x *= 0xBF58476D1CE4E5B9ull;
    x ^= x >> 29;
    return std::size_t(x);
  }

  void Grow(const std::vector<State>& states) {
    table_.assign(table_.size() * 2, kNoSlot);
    const std::size_t m = table_.size() - 1;
    for (std::uint32_t s = 0; s < states.size(); ++s) {
      std::size_t p = Hash(states[s].cell, states[s].mask) & m;
      while (table_[p] != kNoSlot) p = (p + 1) & m;
      table_[p] = s;
    }
  }

  static constexpr std::size_t kInitialCapacity = 2048;
  std::vector<std::uint32_t> table_;
};

using detail::CostKey;
using detail::KeyedEntry;

// Per-thread workspace, reused across plans so a small search allocates nothing once warm
// (allocating and zeroing fresh arrays cost more than a whole 100 x 100 search). After a large
// search the memory above kRetainBytes is given back, so a server thread does not keep the peak
// of its largest plan.
struct Workspace {
  std::vector<State> states;
  std::vector<std::uint8_t> closed;
  StateIndex index;
  detail::SearchHeap<KeyedEntry> open;  // lazy deletion: stale entries are skipped when popped
  std::vector<KeyedEntry> ties;         // fallback tie resolution only
  std::vector<const double*> dist;
  std::vector<double> weight;

  static constexpr std::size_t kRetainBytes = std::size_t(32) << 20;

  void Reset() {
    states.clear();
    closed.clear();
    index.Reset();
    open.Clear();
    ties.clear();
  }
  void Trim() {
    const std::size_t bytes = states.capacity() * sizeof(State) + closed.capacity() +
                              index.CapacityBytes() + open.CapacityBytes();
    if (bytes <= kRetainBytes) return;
    std::vector<State>().swap(states);
    std::vector<std::uint8_t>().swap(closed);
    index.Release();
    open.Release();
  }
};

// The distance fields as the search reads them: one pointer per hypothesis, none null.
using FieldPointers = std::vector<const std::vector<double>*>;

std::string HypothesisLabel(const MapSet& maps, int i) {
  return "hypothesis " + std::to_string(i) + " (" + maps.hypothesis(i).name + ")";
}

std::string CellLabel(const MapSet& maps, CellIndex index) {
  return FormatCellIndex(index, maps.cols());
}

int BitWidth(std::uint64_t v) { return v == 0 ? 0 : 64 - std::countl_zero(v); }

// Phase 1: every input check, so nothing is computed for a bad request.
Status ValidateInput(const MapSet& maps, CellIndex start, CellIndex goal,
                     std::uint64_t state_budget, const FieldPointers* distance_fields) {
  const int n_hyp = maps.size();
  if (n_hyp < 1) return Status::FailedPrecondition("exact search: the map set has no hypotheses");
  if (n_hyp > kMaxHypotheses)
    return Status::InvalidArgument("exact search: at most " + std::to_string(kMaxHypotheses) +
                                   " hypotheses, got " + std::to_string(n_hyp));
  const std::int64_t cells = std::int64_t(maps.cells());
  if (start < 0 || start >= cells)
    return Status::InvalidArgument("exact search: start index " + std::to_string(start) +
                                   " is outside the " + std::to_string(maps.rows()) + " x " +
                                   std::to_string(maps.cols()) + " grid");
  if (goal < 0 || goal >= cells)
    return Status::InvalidArgument("exact search: goal index " + std::to_string(goal) +
                                   " is outside the " + std::to_string(maps.rows()) + " x " +
                                   std::to_string(maps.cols()) + " grid");
  if (start == goal)
    return Status::InvalidArgument("exact search: start equals goal at cell " +
                                   CellLabel(maps, start));
  if (state_budget < 1)
    return Status::InvalidArgument("exact search: state_budget must be >= 1, got 0");
  if (distance_fields != nullptr) {
    if (int(distance_fields->size()) != n_hyp)
      return Status::InvalidArgument("exact search: distance_fields holds " +
                                     std::to_string(distance_fields->size()) + " fields for " +
                                     std::to_string(n_hyp) + " hypotheses");
    for (int i = 0; i < n_hyp; ++i) {
      if ((*distance_fields)[i] == nullptr)
        return Status::InvalidArgument("exact search: distance field of " +
                                       HypothesisLabel(maps, i) + " is null");
      const std::vector<double>& field = *(*distance_fields)[i];
      if (std::int64_t(field.size()) != cells)
        return Status::InvalidArgument(
            "exact search: distance field of " + HypothesisLabel(maps, i) + " has " +
            std::to_string(field.size()) + " cells, the grid " + std::to_string(cells));
      // A field to another goal would make the heuristic wrong and the answer silently not
      // optimal; d_i(goal) = 0 catches the likely mistake cheaply.
      if (field[goal] != 0.0)
        return Status::InvalidArgument(
            "exact search: distance field of " + HypothesisLabel(maps, i) + " is not to the goal " +
            CellLabel(maps, goal) + " (its value there is " + std::to_string(field[goal]) + ")");
    }
  }
  for (int i = 0; i < n_hyp; ++i) {
    if (maps.grid(i).Blocked(start))
      return Status::FailedPrecondition("exact search: start " + CellLabel(maps, start) +
                                        " is blocked in " + HypothesisLabel(maps, i));
    if (maps.grid(i).Blocked(goal))
      return Status::FailedPrecondition("exact search: goal " + CellLabel(maps, goal) +
                                        " is blocked in " + HypothesisLabel(maps, i));
  }
  return Status::Ok();
}

// Phase 2: d_i, one Dijkstra from the goal per hypothesis (moves are symmetric).
Status ComputeDistanceFields(const MapSet& maps, CellIndex goal, const SearchOptions& options,
                             const StopCheck& stop, std::vector<std::vector<double>>* fields) {
  std::vector<const Grid*> grids;
  for (int i = 0; i < maps.size(); ++i) grids.push_back(&maps.grid(i));
  Result<std::vector<std::vector<double>>> d = DistanceFields(grids, goal, options, stop);
  if (!d.ok()) return d.status();
  *fields = std::move(d).value();
  return Status::Ok();
}

// Phase 3: the A* over (cell, alive set) states, on the workspace's arrays (ws.dist and
// ws.weight filled for this plan).
class StateSearch {
 public:
  StateSearch(const MapSet& maps, const SearchOptions& options, std::uint64_t state_budget,
              const StopCheck& stop, Workspace& ws)
      : maps_(maps),
        stop_(stop),
        ws_(ws),
        weight_(ws.weight.data()),
        dist_(ws.dist.data()),
        cols_(maps.cols()),
        rows_(maps.rows()),
        blocked_(maps.blocked_mask().data()),
        n_moves_(NeighbourCount(options.connectivity)),
        cut_(options.allow_corner_cutting),
        state_budget_(state_budget),
        // Slots are 32-bit; no machine holds 2^32 states, but the budget must not promise them.
        budget_(std::min<std::uint64_t>(state_budget, kNoSlot - 1)) {
    // Tie key: (cell << N) | mask when it fits, else the cell and the mask's high bits.
    const int n_hyp = maps.size();
    const int cell_bits = BitWidth(std::uint64_t(maps.cells() - 1));
    composite_ = cell_bits + n_hyp <= 64;
    mask_shift_ = composite_ ? 0 : n_hyp - (64 - cell_bits);  // mask bits dropped
    cell_shift_ = composite_ ? n_hyp : 64 - cell_bits;
  }

  // Runs from `start` with every hypothesis alive until the goal state is popped; its slot.
  Result<std::uint32_t> Run(CellIndex start, CellIndex goal) {
    const std::uint64_t all = maps_.all_mask();
    std::size_t pos = 0;
    ws_.index.Find(ws_.states, start, all, &pos);
    ws_.states.push_back({all, 0.0, start, kNoSlot});
    ws_.closed.push_back(0);
    ws_.index.Insert(ws_.states, pos, 0);
    const double h = Heuristic(start, all);
    ws_.open.Push({CostKey(h), CostKey(h), TieKey(start, all), 0});

    while (!ws_.open.Empty()) {
      const std::uint32_t slot = PopBest();
      if (slot == kNoSlot) continue;  // stale entry (lazy deletion)
      ws_.closed[slot] = 1;
      ++expansions_;
      if (expansions_ % kStopPollInterval == 0) {
        if (Status s = stop_(); !s.ok()) return s;
      }
      const State cur = ws_.states[slot];
      if (cur.cell == goal) return slot;
      if (Status s = Expand(slot, cur); !s.ok()) return s;
    }
    // Unreachable after the input checks: the start state's hypotheses all reach the goal, and
    // one of them stays alive along its own optimal path.
    return Status::Internal("exact search: open list emptied before reaching the goal " +
                            CellLabel(maps_, goal));
  }

  std::uint64_t expansions() const { return expansions_; }

 private:
  std::uint64_t TieKey(CellIndex cell, std::uint64_t mask) const {
    const std::uint64_t hi = cell_shift_ >= 64 ? 0 : std::uint64_t(cell) << cell_shift_;
    return hi | (mask_shift_ >= 64 ? 0 : mask >> mask_shift_);
  }
  double Heuristic(CellIndex cell, std::uint64_t mask) const {
    double h = 0;
    for (std::uint64_t m = mask; m != 0; m &= m - 1) {
      const int i = std::countr_zero(m);
      h += weight_[i] * dist_[i][cell];
    }
    return h;
  }

  // The slot of the next state to expand, or kNoSlot for a stale entry.
  std::uint32_t PopBest() {
    KeyedEntry e = ws_.open.Pop();
    if (ws_.closed[e.node]) return kNoSlot;
    if (!composite_) {
      // Entries equal in (f, h, key) differ only in mask bits the key dropped: take the lowest
      // full mask among them and put the rest back.
      ws_.ties.clear();
      while (!ws_.open.Empty()) {
        KeyedEntry next = ws_.open.Pop();
        if (next.f != e.f || next.h != e.h || next.key != e.key) {
          ws_.open.Push(next);
          break;
        }
        if (ws_.closed[next.node] || next.node == e.node) continue;
        if (ws_.states[next.node].mask < ws_.states[e.node].mask) std::swap(next, e);
        ws_.ties.push_back(next);
      }
      for (const KeyedEntry& t : ws_.ties) ws_.open.Push(t);
    }
    return e.node;
  }

  // Generates the successors of state `slot` (= cur) in kNeighbourOffsets order. Forced inline
  // into Run (one call per expansion otherwise, and the members reloaded at every call).
  __attribute__((always_inline)) Status Expand(std::uint32_t slot, const State& cur) {
    const int r = cur.cell / cols_, c = cur.cell % cols_;
    for (int k = 0; k < n_moves_; ++k) {
      const int dr = kNeighbourOffsets[k].dr, dc = kNeighbourOffsets[k].dc;
      const int nr = r + dr, nc = c + dc;
      if (nr < 0 || nc < 0 || nr >= rows_ || nc >= cols_) continue;
      const CellIndex nb = nr * cols_ + nc;
      const bool diagonal = dr != 0 && dc != 0;
      // Hypotheses in which the move is illegal (Grid::MoveLegal, all hypotheses at once).
      std::uint64_t illegal = blocked_[nb];
      if (diagonal)
        illegal |= ~CornerRulePasses(~std::uint64_t(0), ~blocked_[nr * cols_ + c],
                                     ~blocked_[r * cols_ + nc], cut_);
      const std::uint64_t alive = cur.mask & ~illegal;
      if (alive == 0) continue;  // no still-alive hypothesis allows this step
      const double step = diagonal ? kSqrt2 : 1.0;
      double alive_weight = 0;
      for (std::uint64_t m = alive; m != 0; m &= m - 1)
        alive_weight += weight_[std::countr_zero(m)];
      double dead_cost = 0;
      for (std::uint64_t m = cur.mask & illegal; m != 0; m &= m - 1) {
        const int i = std::countr_zero(m);
        dead_cost += weight_[i] * dist_[i][cur.cell];
      }
      const double ng = cur.g + alive_weight * step + dead_cost;

      std::size_t pos = 0;
      std::uint32_t ns = ws_.index.Find(ws_.states, nb, alive, &pos);
      if (ns == kNoSlot) {
        if (ws_.states.size() >= budget_)
          return Status::ResourceExhausted(
              "exact search exceeded its state budget of " + std::to_string(state_budget_) +
              " states (" + std::to_string(expansions_) + " expanded, " +
              std::to_string(maps_.size()) +
              " hypotheses); raise exact_state_budget, merge hypotheses or use another strategy");
        ns = std::uint32_t(ws_.states.size());
        ws_.states.push_back({alive, ng, nb, slot});
        ws_.closed.push_back(0);
        ws_.index.Insert(ws_.states, pos, ns);
      } else {
        if (ws_.closed[ns] || !(ng < ws_.states[ns].g - kCostEpsilon)) continue;
        ws_.states[ns].g = ng;
        ws_.states[ns].parent = slot;
      }
      const double h = Heuristic(nb, alive);
      ws_.open.Push({CostKey(ng + h), CostKey(h), TieKey(nb, alive), ns});
    }
    return Status::Ok();
  }

  const MapSet& maps_;
  const StopCheck& stop_;
  Workspace& ws_;
  const double* const weight_;       // ws.weight, fixed for the search
  const double* const* const dist_;  // ws.dist, fixed for the search
  const int cols_, rows_;
  const std::uint64_t* blocked_;
  const int n_moves_;
  const bool cut_;
  const std::uint64_t state_budget_, budget_;
  bool composite_ = true;
  int mask_shift_ = 0, cell_shift_ = 0;
  std::uint64_t expansions_ = 0;
};

// Phase 4: the result, with the path read back along the parent slots.
ExactResult RebuildPath(const Workspace& ws, std::uint32_t goal_slot, std::uint64_t expansions) {
  ExactResult result;
  result.weighted_length = ws.states[goal_slot].g;
  result.states = ws.states.size();
  result.expansions = expansions;
  for (std::uint32_t s = goal_slot; s != kNoSlot; s = ws.states[s].parent)
    result.planning_path.push_back(ws.states[s].cell);
  std::reverse(result.planning_path.begin(), result.planning_path.end());
  return result;
}

// ExactPlan with the fields by pointer (null: compute them here).
Result<ExactResult> ExactPlanImpl(const MapSet& maps, CellIndex start, CellIndex goal,
                                  const SearchOptions& options, std::uint64_t state_budget,
                                  const FieldPointers* distance_fields, const StopCheck& stop) {
  if (Status s = ValidateInput(maps, start, goal, state_budget, distance_fields); !s.ok()) return s;
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = check(); !s.ok()) return s;

  std::vector<std::vector<double>> own_fields;
  FieldPointers own_pointers;
  if (distance_fields == nullptr) {
    if (Status s = ComputeDistanceFields(maps, goal, options, check, &own_fields); !s.ok())
      return s;
    for (const std::vector<double>& f : own_fields) own_pointers.push_back(&f);
    distance_fields = &own_pointers;
  }
  thread_local Workspace ws;
  // Trimmed on every exit, so an early return after a large search gives its memory back too.
  struct TrimOnExit {
    Workspace& w;
    ~TrimOnExit() { w.Trim(); }
  } trim_on_exit{ws};
  ws.Reset();
  const int n_hyp = maps.size();
  ws.dist.assign(n_hyp, nullptr);
  ws.weight.assign(n_hyp, 0.0);
  for (int i = 0; i < n_hyp; ++i) {
    ws.dist[i] = (*distance_fields)[i]->data();
    ws.weight[i] = maps.weight(i);
    if (!std::isfinite(ws.dist[i][start]))
      return Status::FailedPrecondition("exact search: goal " + CellLabel(maps, goal) +
                                        " is not reachable from start " + CellLabel(maps, start) +
                                        " in " + HypothesisLabel(maps, i));
  }

  StateSearch search(maps, options, state_budget, check, ws);
  Result<std::uint32_t> goal_slot = search.Run(start, goal);
  if (!goal_slot.ok()) return goal_slot.status();
  return RebuildPath(ws, *goal_slot, search.expansions());
}

}  // namespace

Result<ExactResult> ExactPlan(const MapSet& maps, CellIndex start, CellIndex goal,
                              const SearchOptions& options, std::uint64_t state_budget,
                              const std::vector<std::vector<double>>* distance_fields,
                              const StopCheck& stop) {
  if (distance_fields == nullptr)
    return ExactPlanImpl(maps, start, goal, options, state_budget, nullptr, stop);
  FieldPointers pointers;
  pointers.reserve(distance_fields->size());
  for (const std::vector<double>& f : *distance_fields) pointers.push_back(&f);
  return ExactPlanImpl(maps, start, goal, options, state_budget, &pointers, stop);
}

Result<ExactResult> ExactPlanWithFields(const MapSet& maps, CellIndex start, CellIndex goal,
                                        const SearchOptions& options, std::uint64_t state_budget,
                                        const FieldPointers& distance_fields,
                                        const StopCheck& stop) {
  return ExactPlanImpl(maps, start, goal, options, state_budget, &distance_fields, stop);
}

}  // namespace rescueplan
