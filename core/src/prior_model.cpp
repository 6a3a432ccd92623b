// PriorModel (prior_model.h): validation, the per-cell cover index, and the derived-model rule
// for sessions that only have hypotheses (algorithms.md §10.14).
#include "rescueplan/core/prior_model.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "prior_checks.h"

namespace rescueplan {
namespace {

Status Validate(const HypothesisPrior& prior) {
  if (Status s =
          ValidatePriorGrid(prior.rows, prior.cols, prior.fixed, std::int64_t(kMaxGridCells));
      !s.ok())
    return s;
  const std::int64_t cells = std::int64_t(prior.rows) * prior.cols;
  for (std::size_t j = 0; j < prior.obstacles.size(); ++j) {
    const UncertainObstacle& o = prior.obstacles[j];
    const std::string name = "prior.obstacles[" + std::to_string(j) + "]";
    if (!std::isfinite(o.probability) || o.probability < 0 || o.probability > 1)
      return Status::InvalidArgument(name + ".probability must be in [0, 1], got " +
                                     FullPrecision(o.probability));
    if (o.cells.empty()) return Status::InvalidArgument(name + ".cells is empty");
    for (std::size_t k = 0; k < o.cells.size(); ++k)
      if (o.cells[k] < 0 || o.cells[k] >= cells)
        return Status::InvalidArgument(name + ".cells[" + std::to_string(k) + "] = " +
                                       std::to_string(o.cells[k]) + " is outside the grid");
  }
  return Status::Ok();
}

std::string CellName(int cols, CellIndex c) {
  return "r" + std::to_string(c / cols) + "c" + std::to_string(c % cols);
}

// kConnectedSameMask: flood fill over 8-neighbours with the same blocking mask. Cells are
// visited in ascending index, so obstacles come out ordered by their lowest cell.
std::vector<UncertainObstacle> ConnectedObstacles(const MapSet& maps,
                                                  const std::vector<double>& p_of_cell) {
  const int rows = maps.rows(), cols = maps.cols();
  const std::vector<std::uint64_t>& mask = maps.blocked_mask();
  std::vector<std::uint8_t> seen(maps.cells(), 0);
  std::vector<UncertainObstacle> out;
  std::vector<CellIndex> stack;
  for (CellIndex c = 0; c < CellIndex(maps.cells()); ++c) {
    if (seen[c] || !maps.IsRandomObstacle(c)) continue;
    UncertainObstacle o;
    o.name = CellName(cols, c);
    o.probability = p_of_cell[c];
    seen[c] = 1;
    stack.assign(1, c);
    while (!stack.empty()) {
      const CellIndex x = stack.back();
      stack.pop_back();
      o.cells.push_back(x);
      const int r = x / cols, k = x % cols;
      for (const Offset& d : kNeighbourOffsets) {
        const int nr = r + d.dr, nc = k + d.dc;
        if (nr < 0 || nc < 0 || nr >= rows || nc >= cols) continue;
        const CellIndex y = nr * cols + nc;
        if (seen[y] || mask[y] != mask[c]) continue;
        seen[y] = 1;
        stack.push_back(y);
      }
    }
    std::sort(o.cells.begin(), o.cells.end());
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

Result<PriorModel> PriorModel::Create(HypothesisPrior prior) {
  if (Status s = Validate(prior); !s.ok()) return s;
  PriorModel m;
  m.has_fixed_ = prior.fixed.size() != 0;
  const int J = int(prior.obstacles.size());
  std::vector<std::pair<CellIndex, int>> pairs;
  m.obstacle_begin_.reserve(J + 1);
  for (int j = 0; j < J; ++j) {
    m.obstacle_begin_.push_back(m.obstacle_cells_.size());
    std::vector<CellIndex> cells = prior.obstacles[j].cells;
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    for (CellIndex c : cells) {
      m.obstacle_cells_.push_back(c);
      pairs.emplace_back(c, j);
    }
  }
  m.obstacle_begin_.push_back(m.obstacle_cells_.size());
  std::sort(pairs.begin(), pairs.end());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (k == 0 || pairs[k].first != pairs[k - 1].first) {
      m.covered_.push_back(pairs[k].first);
      m.cover_begin_.push_back(k);
    }
    m.cover_obstacle_.push_back(pairs[k].second);
  }
  m.cover_begin_.push_back(pairs.size());
  m.prior_ = std::move(prior);
  return m;
}

Result<PriorModel> PriorModel::FromHypotheses(const MapSet& maps, const DeriveOptions& options) {
  if (maps.size() < 1) return Status::InvalidArgument("the map set has no hypotheses");
  HypothesisPrior prior;
  CopyGeometry(maps, &prior);
  prior.fixed = maps.fixed();
  const std::vector<std::uint64_t>& mask = maps.blocked_mask();
  std::vector<double> p_of_cell(maps.cells(), 0.0);
  for (CellIndex c = 0; c < CellIndex(maps.cells()); ++c) {
    if (!maps.IsRandomObstacle(c)) continue;
    double p = 0;
    for (int i = 0; i < maps.size(); ++i)
      if ((mask[c] >> i) & 1) p += maps.weight(i);
    p_of_cell[c] = std::clamp(p, 0.0, 1.0);
  }
  if (options.rule == DeriveRule::kConnectedSameMask) {
    prior.obstacles = ConnectedObstacles(maps, p_of_cell);
  } else {
    for (CellIndex c = 0; c < CellIndex(maps.cells()); ++c) {
      if (!maps.IsRandomObstacle(c)) continue;
      UncertainObstacle o;
      o.name = CellName(maps.cols(), c);
      o.cells.push_back(c);
      o.probability = p_of_cell[c];
      prior.obstacles.push_back(std::move(o));
    }
  }
  return Create(std::move(prior));
}

std::span<const int> PriorModel::Covering(CellIndex c) const {
  const auto it = std::lower_bound(covered_.begin(), covered_.end(), c);
  if (it == covered_.end() || *it != c) return {};
  const std::size_t k = std::size_t(it - covered_.begin());
  return {cover_obstacle_.data() + cover_begin_[k], cover_obstacle_.data() + cover_begin_[k + 1]};
}

Grid PriorModel::WorldGrid(std::span<const std::uint8_t> present) const {
  Grid g = has_fixed_ ? prior_.fixed : Grid(prior_.rows, prior_.cols);
  const int J = std::min(obstacle_count(), int(present.size()));
  for (int j = 0; j < J; ++j)
    if (present[j] != 0)
      for (CellIndex c : obstacle_cells(j)) g.SetBlocked(c, true);
  return g;
}

std::size_t PriorModel::MemoryBytes() const {
  std::size_t bytes = sizeof(*this) + prior_.fixed.size();
  for (const UncertainObstacle& o : prior_.obstacles)
    bytes += sizeof(o) + o.name.capacity() + o.cells.capacity() * sizeof(CellIndex);
  bytes += obstacle_begin_.capacity() * sizeof(std::size_t);
  bytes += obstacle_cells_.capacity() * sizeof(CellIndex);
  bytes += covered_.capacity() * sizeof(CellIndex);
  bytes += cover_begin_.capacity() * sizeof(std::size_t);
  bytes += cover_obstacle_.capacity() * sizeof(int);
  return bytes;
}

}  // namespace rescueplan
