// Correctness bar of algorithms.md §3: every query of every MovingAI .scen file in
// tests/data/movingai (six maps, ~17,600 queries) must come out at its optimal length within one
// unit of the last printed digit. Under RESCUEPLAN_SANITIZED=1 (the ASan/UBSan CI run, 5-10x
// slower) only every 10th query is checked, and the test log says so.
//
// One wrinkle, measured on the data: Berlin_1_256.map.scen prints 8 decimals but its generator
// used sqrt(2) = 1.414213562, so long paths are up to 6.6 units of the last digit below the true
// length (e.g. 116 + 167 sqrt(2) = 352.1736649..., printed 352.17366485 = 116 + 167 *
// 1.414213562 rounded). A length therefore matches when it is within one unit of the printed
// value computed either with sqrt(2) or with 1.414213562 from the path's own step counts; both
// readings need the right numbers of straight and diagonal steps, so neither hides a wrong path.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/movingai.h"

namespace rescueplan {
namespace {

bool Sanitized() {
  const char* v = std::getenv("RESCUEPLAN_SANITIZED");
  return v != nullptr && std::string(v) == "1";
}

class ScenTest : public testing::TestWithParam<const char*> {};

TEST_P(ScenTest, EveryQueryHasTheOptimalLength) {
  const std::string base = std::string(RESCUEPLAN_TEST_DATA) + "/movingai/" + GetParam();
  Result<Grid> grid = ReadMovingAiMap(base);
  ASSERT_TRUE(grid.ok()) << grid.status().ToString();
  auto queries = ReadMovingAiScen(base + ".scen");
  ASSERT_TRUE(queries.ok()) << queries.status().ToString();
  ASSERT_GT(queries->size(), 100u);

  const int stride = Sanitized() ? 10 : 1;
  if (stride > 1)
    std::cout << "[ sanitized ] RESCUEPLAN_SANITIZED=1: checking every " << stride << "th query of "
              << GetParam() << " only\n";
  SearchOptions options;  // octile moves, no corner cutting, octile heuristic: the files' rules
  AStar astar;
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t checked = 0;
  std::uint64_t expansions = 0;
  for (std::size_t k = 0; k < queries->size(); k += stride) {
    const ScenQuery& q = (*queries)[k];
    ASSERT_EQ(q.map_width, grid->cols()) << "query " << k;
    ASSERT_EQ(q.map_height, grid->rows()) << "query " << k;
    const int s = grid->Index(q.start), g = grid->Index(q.goal);
    auto r = astar.Search(*grid, s, g, options);
    ASSERT_TRUE(r.ok()) << "query " << k << ": " << r.status().ToString();
    ++checked;
    expansions += r->expansions;
    // Count the path's straight and diagonal steps, and check it is a legal path.
    ASSERT_TRUE(PathLegal(*grid, r->path, options)) << "query " << k;
    ASSERT_EQ(r->path.front(), s);
    ASSERT_EQ(r->path.back(), g);
    ASSERT_EQ(PathLengthCells(r->path, grid->cols()), r->length) << "query " << k;
    const ScenCheck c = CheckScenLength(q, r->path, grid->cols());
    ASSERT_NE(c.verdict, ScenVerdict::kMismatch)
        << GetParam() << " query " << k << " from (" << q.start.row << ", " << q.start.col
        << ") to (" << q.goal.row << ", " << q.goal.col << "): found " << r->length << " ("
        << c.straight << " straight, " << c.diagonal << " diagonal), file says " << q.optimal_text;
    const double exact = c.length;
    ASSERT_NEAR(r->length, exact, 1e-9);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[ scen      ] " << GetParam() << ": " << checked << " of " << queries->size()
            << " queries optimal, " << expansions << " expansions, " << seconds << " s\n";
  EXPECT_EQ(checked, (queries->size() + stride - 1) / stride);
}

INSTANTIATE_TEST_SUITE_P(MovingAi, ScenTest,
                         testing::Values("den312d.map", "arena2.map", "Berlin_1_256.map",
                                         "random512-10-0.map", "16room_000.map", "maze512-1-0.map"),
                         [](const testing::TestParamInfo<const char*>& param_info) {
                           std::string name = param_info.param;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
}  // namespace rescueplan
