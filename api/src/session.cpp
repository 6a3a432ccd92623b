// Cell counts of a committed map set (see session.h).
#include "rescueplan/api/session.h"

namespace rescueplan::api {

CellCounts CountCells(const MapSet& maps) {
  CellCounts out;
  for (std::size_t i = 0; i < maps.cells(); ++i) {
    if (maps.fixed().Blocked(int(i))) ++out.fixed_cells;
    else if (maps.IsRandomObstacle(int(i))) ++out.random_cells;
  }
  out.blocked_cells.reserve(std::size_t(maps.size()));
  for (int i = 0; i < maps.size(); ++i) {
    std::int64_t blocked = 0;
    for (std::uint8_t v : maps.hypothesis(i).grid.data()) blocked += v != 0;
    out.blocked_cells.push_back(blocked);
  }
  return out;
}

std::int64_t BeliefState::MemoryBytes() const {
  return std::int64_t(belief.overlay().size()) +
         std::int64_t(2 * sizeof(int)) * belief.prior().size();
}

}  // namespace rescueplan::api
