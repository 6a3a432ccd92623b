// What the readers of a HypothesisPrior (the generator, PriorModel) share, private to core/src:
// the grid checks they make first, on its rows, cols and fixed layer (a size of at least 1 x 1
// and at most `max_cells` cells, a fixed layer that is empty or of that size; the messages name
// the prior's fields), and how their messages print a probability.
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan {

// `v` with all 17 significant digits, as the prior checks print a probability.
inline std::string FullPrecision(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

inline Status ValidatePriorGrid(int rows, int cols, const Grid& fixed, std::int64_t max_cells) {
  if (rows < 1 || cols < 1)
    return Status::InvalidArgument("prior.rows and prior.cols must be >= 1, got " +
                                   std::to_string(rows) + " x " + std::to_string(cols));
  if (std::int64_t(rows) * cols > max_cells)
    return Status::InvalidArgument("prior grid of " + std::to_string(rows) + " x " +
                                   std::to_string(cols) + " cells is too large");
  const bool no_fixed = fixed.rows() == 0 && fixed.cols() == 0;
  if (!no_fixed && (fixed.rows() != rows || fixed.cols() != cols))
    return Status::InvalidArgument("prior.fixed is " + std::to_string(fixed.rows()) + " x " +
                                   std::to_string(fixed.cols()) + ", expected " +
                                   std::to_string(rows) + " x " + std::to_string(cols) +
                                   " (or 0 x 0 for none)");
  return Status::Ok();
}

}  // namespace rescueplan
