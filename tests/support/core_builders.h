// Builders of core values for GoogleTest tests: the value of a Result a test expects to hold one
// (a failed expectation names the status), and grids drawn as text rows ('.' free, '#' blocked).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan::testing {

// r's value; when r holds an error the test fails with it (and value() then aborts).
template <class T>
T Valid(Result<T> r) {
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return std::move(r).value();
}

inline Grid TextGrid(const std::vector<std::string>& rows) { return Valid(Grid::FromText(rows)); }

}  // namespace rescueplan::testing
