#include "rescueplan/core/map_set.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan {

namespace {

std::string Num(double v, int max_precision = 17) {
  // Shortest text that reads back as v, so a message shows the value the caller sent; a sum is
  // shown to 10 digits, where rounding noise would only distract.
  char buf[32];
  for (int precision = 6; precision <= max_precision; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::isnan(v) || std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string HypName(int i, const std::string& name) {
  return "hypothesis " + std::to_string(i) + " '" + name + "'";
}

// Create's checks of the sizes, resolution, origin and hypothesis count, in that order.
Status CheckGeometry(const MapSetInput& input) {
  if (input.rows < 1 || input.cols < 1) {
    return Status::InvalidArgument("rows and cols must be >= 1, got " + std::to_string(input.rows) +
                                   " x " + std::to_string(input.cols));
  }
  if (std::size_t(input.rows) > kMaxGridCells / std::size_t(input.cols)) {
    return Status::ResourceExhausted("grid of " + std::to_string(input.rows) + " x " +
                                     std::to_string(input.cols) + " cells exceeds the limit of " +
                                     std::to_string(kMaxGridCells) + " cells");
  }
  if (!std::isfinite(input.resolution) || !(input.resolution > 0)) {
    return Status::InvalidArgument("resolution must be finite and > 0, got " +
                                   Num(input.resolution));
  }
  if (!std::isfinite(input.origin_x)) {
    return Status::InvalidArgument("origin_x must be finite, got " + Num(input.origin_x));
  }
  if (!std::isfinite(input.origin_y)) {
    return Status::InvalidArgument("origin_y must be finite, got " + Num(input.origin_y));
  }
  if (input.hypotheses.empty()) {
    return Status::InvalidArgument("hypotheses: a map set needs at least one hypothesis, got 0");
  }
  if (input.hypotheses.size() > std::size_t(kMaxHypotheses)) {
    return Status::InvalidArgument("hypotheses: at most " + std::to_string(kMaxHypotheses) +
                                   " hypotheses are supported, got " +
                                   std::to_string(input.hypotheses.size()));
  }
  return Status::Ok();
}

// Create's per-hypothesis checks (grid size, weight) and the weight sum; names the unnamed
// hypotheses and, when normalising, divides the weights by their sum.
Status CheckHypotheses(MapSetInput* input) {
  const int n = int(input->hypotheses.size());
  // Default names first, so that every later message can name the hypothesis.
  for (int i = 0; i < n; ++i) {
    if (input->hypotheses[i].name.empty())
      input->hypotheses[i].name = "map" + std::to_string(i + 1);
  }
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const Hypothesis& h = input->hypotheses[i];
    if (h.grid.rows() != input->rows || h.grid.cols() != input->cols ||
        h.grid.size() != std::size_t(input->rows) * input->cols) {
      return Status::InvalidArgument(HypName(i, h.name) + " is " + std::to_string(h.grid.rows()) +
                                     " x " + std::to_string(h.grid.cols()) +
                                     " cells but the map set is " + std::to_string(input->rows) +
                                     " x " + std::to_string(input->cols));
    }
    if (!std::isfinite(h.weight) || !(h.weight > 0)) {
      return Status::InvalidArgument("weight of " + HypName(i, h.name) +
                                     " must be finite and > 0, got " + Num(h.weight));
    }
    sum += h.weight;
  }
  if (!std::isfinite(sum)) {
    return Status::InvalidArgument("weights: their sum is not finite");
  }
  if (input->normalise_weights) {
    for (Hypothesis& h : input->hypotheses) h.weight /= sum;
  } else if (std::fabs(sum - 1.0) > 1e-6) {
    return Status::InvalidArgument(
        "weights must sum to 1 within 1e-6 (or set normalise_weights), "
        "got a sum of " +
        Num(sum, 10));
  }
  return Status::Ok();
}

bool HasFixedLayer(const MapSetInput& input) {
  return input.fixed_layer.size() != 0 || input.fixed_layer.rows() != 0 ||
         input.fixed_layer.cols() != 0;
}

// Create's last check: the fixed layer is empty or rows x cols.
Status CheckFixedLayer(const MapSetInput& input) {
  if (HasFixedLayer(input) &&
      (input.fixed_layer.rows() != input.rows || input.fixed_layer.cols() != input.cols ||
       input.fixed_layer.size() != std::size_t(input.rows) * input.cols)) {
    return Status::InvalidArgument("fixed_layer is " + std::to_string(input.fixed_layer.rows()) +
                                   " x " + std::to_string(input.fixed_layer.cols()) +
                                   " cells but the map set is " + std::to_string(input.rows) +
                                   " x " + std::to_string(input.cols) +
                                   " (leave it empty for none)");
  }
  return Status::Ok();
}

// ORs `fixed_in` (when not null) into every hypothesis' grid, stores blocked as 1 and sets bit i
// of mask[k] where cell k is blocked in hypothesis i (mask starts at 0).
// Block by block of cells, every hypothesis in turn, so the block's mask words stay in L1;
// branch-free, so the compiler vectorises the inner loops (the mission loop rebuilds effective
// map sets of 16 x 1024 x 1024 cells when a hypothesis leaves them).
void BuildMask(std::vector<Hypothesis>& hypotheses, const std::uint8_t* fixed_in, std::size_t cells,
               std::uint64_t* mask) {
  const int n = int(hypotheses.size());
  constexpr std::size_t kBlock = 4096;
  for (std::size_t k0 = 0; k0 < cells; k0 += kBlock) {
    const std::size_t k1 = std::min(cells, k0 + kBlock);
    for (int i = 0; i < n; ++i) {
      std::uint8_t* g = hypotheses[i].grid.data().data();
      if (fixed_in != nullptr) {
        for (std::size_t k = k0; k < k1; ++k) g[k] = (g[k] | fixed_in[k]) != 0 ? 1 : 0;
      } else {
        for (std::size_t k = k0; k < k1; ++k) g[k] = g[k] != 0 ? 1 : 0;
      }
      for (std::size_t k = k0; k < k1; ++k) mask[k] |= std::uint64_t(g[k]) << i;
    }
  }
}

}  // namespace

Result<MapSet> MapSet::Create(MapSetInput input) {
  if (Status s = CheckGeometry(input); !s.ok()) return s;
  if (Status s = CheckHypotheses(&input); !s.ok()) return s;
  if (Status s = CheckFixedLayer(input); !s.ok()) return s;

  MapSet m;
  m.rows_ = input.rows;
  m.cols_ = input.cols;
  m.resolution_ = input.resolution;
  m.origin_x_ = input.origin_x;
  m.origin_y_ = input.origin_y;
  const int n = int(input.hypotheses.size());
  const std::size_t cells = std::size_t(input.rows) * input.cols;
  m.all_mask_ = n == 64 ? ~std::uint64_t(0) : ((std::uint64_t(1) << n) - 1);
  m.mask_.assign(cells, 0);
  const std::uint8_t* fixed_in = HasFixedLayer(input) ? input.fixed_layer.data().data() : nullptr;
  BuildMask(input.hypotheses, fixed_in, cells, m.mask_.data());
  m.fixed_ = Grid(input.rows, input.cols);
  m.any_blocked_ = Grid(input.rows, input.cols);
  std::uint8_t* fixed = m.fixed_.data().data();
  std::uint8_t* any = m.any_blocked_.data().data();
  for (std::size_t k = 0; k < cells; ++k) {
    fixed[k] = m.mask_[k] == m.all_mask_ ? 1 : 0;
    any[k] = m.mask_[k] != 0 ? 1 : 0;
  }
  m.hypotheses_ = std::move(input.hypotheses);
  return m;
}

std::size_t MapSet::MemoryBytes() const {
  std::size_t bytes = sizeof(MapSet);
  bytes += hypotheses_.capacity() * sizeof(Hypothesis);
  for (const Hypothesis& h : hypotheses_) {
    bytes += h.grid.data().capacity();
    if (h.name.capacity() > 15) bytes += h.name.capacity() + 1;  // beyond the inline buffer
  }
  bytes += fixed_.data().capacity() + any_blocked_.data().capacity();
  bytes += mask_.capacity() * sizeof(std::uint64_t);
  return bytes;
}

MapSetInput InputLike(const MapSet& maps) {
  MapSetInput in;
  CopyGeometry(maps, &in);
  in.normalise_weights = true;
  return in;
}

void MapSet::SetCell(int i, CellIndex index, bool blocked) {
  hypotheses_[i].grid.SetBlocked(index, blocked);
  const std::uint64_t bit = std::uint64_t(1) << i;
  mask_[index] = blocked ? (mask_[index] | bit) : (mask_[index] & ~bit);
  fixed_.SetBlocked(index, mask_[index] == all_mask_);
  any_blocked_.SetBlocked(index, mask_[index] != 0);
}

Status MapSet::SetWeights(const std::vector<double>& weights) {
  if (int(weights.size()) != size())
    return Status::InvalidArgument("SetWeights: " + std::to_string(weights.size()) +
                                   " weights for " + std::to_string(size()) + " hypotheses");
  double sum = 0;  // Summed and divided in Create's order, so the weights are bit for bit its.
  for (int i = 0; i < size(); ++i) {
    if (!std::isfinite(weights[i]) || !(weights[i] > 0))
      return Status::InvalidArgument("weight of " + HypName(i, hypotheses_[i].name) +
                                     " must be finite and > 0, got " + Num(weights[i]));
    sum += weights[i];
  }
  if (!std::isfinite(sum)) return Status::InvalidArgument("weights: their sum is not finite");
  for (int i = 0; i < size(); ++i) hypotheses_[i].weight = weights[i] / sum;
  return Status::Ok();
}

bool MapSet::CellAt(double x, double y, Cell* out) const {
  if (!std::isfinite(x) || !std::isfinite(y) || rows_ == 0) return false;
  const double fc = std::floor((x - origin_x_) / resolution_);
  const double fy = std::floor((y - origin_y_) / resolution_);  // cells up from the bottom row
  if (fc < 0 || fc >= cols_ || fy < 0 || fy >= rows_) return false;
  out->col = int(fc);
  out->row = rows_ - 1 - int(fy);
  return true;
}

void MapSet::CellCentre(Cell c, double* x, double* y) const {
  *x = origin_x_ + (c.col + 0.5) * resolution_;
  *y = origin_y_ + (rows_ - c.row - 0.5) * resolution_;
}

Status ValidateRequest(const MapSet& maps, Cell start, Cell goal, const SearchOptions& options,
                       const StopCheck& stop, std::vector<SearchResult>* optimal_paths) {
  if (maps.size() == 0) return Status::FailedPrecondition("the map set has no hypotheses");
  const std::string grid_size =
      std::to_string(maps.rows()) + " x " + std::to_string(maps.cols()) + " grid";
  const Grid& g0 = maps.grid(0);
  if (!g0.Inside(start))
    return Status::InvalidArgument("start " + FormatCell(start) + " is outside the " + grid_size);
  if (!g0.Inside(goal))
    return Status::InvalidArgument("goal " + FormatCell(goal) + " is outside the " + grid_size);
  if (start == goal)
    return Status::InvalidArgument("start and goal are the same cell " + FormatCell(start));
  const int s = g0.Index(start), t = g0.Index(goal);
  // The lowest-index hypothesis in which the cell is blocked is named (the mask gives it at once).
  auto first_blocked = [&](int index) {
    const std::uint64_t m = maps.blocked_mask()[index];
    return m == 0 ? -1 : __builtin_ctzll(m);
  };
  if (int i = first_blocked(s); i >= 0)
    return Status::FailedPrecondition("start " + FormatCell(start) + " is blocked in " +
                                      HypName(i, maps.hypothesis(i).name));
  if (int i = first_blocked(t); i >= 0)
    return Status::FailedPrecondition("goal " + FormatCell(goal) + " is blocked in " +
                                      HypName(i, maps.hypothesis(i).name));
  AStar astar;
  std::vector<SearchResult> found;
  found.reserve(maps.size());
  for (int i = 0; i < maps.size(); ++i) {
    Result<SearchResult> r = astar.Search(maps.grid(i), s, t, options, stop);
    if (r.ok()) {
      found.push_back(std::move(r.value()));
      continue;
    }
    if (r.status().code() == StatusCode::kNotFound)
      return Status::FailedPrecondition("goal " + FormatCell(goal) +
                                        " is not reachable from start " + FormatCell(start) +
                                        " in " + HypName(i, maps.hypothesis(i).name));
    return r.status();
  }
  if (optimal_paths != nullptr) *optimal_paths = std::move(found);
  return Status::Ok();
}

}  // namespace rescueplan
