// Fuzz target: the MovingAI .scen reader (ParseMovingAiScen) and the length check the scen
// command runs on each query (CheckScenLength, LastDigitUnit). Every accepted query must lie
// inside its stated map size.
#include "fuzz_api.h"
#include "rescueplan/core/movingai.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescueplan;
  Result<std::vector<ScenQuery>> queries = ParseMovingAiScen(fuzz::AsString(data, size));
  if (!queries.ok()) {
    FUZZ_CHECK(!queries.status().message().empty());
    return 0;
  }
  for (const ScenQuery& q : *queries) {
    FUZZ_CHECK(q.map_width > 0 && q.map_height > 0);
    FUZZ_CHECK(q.start.row >= 0 && q.start.row < q.map_height);
    FUZZ_CHECK(q.start.col >= 0 && q.start.col < q.map_width);
    FUZZ_CHECK(q.goal.row >= 0 && q.goal.row < q.map_height);
    FUZZ_CHECK(q.goal.col >= 0 && q.goal.col < q.map_width);
    (void)LastDigitUnit(q.optimal_text);
    // A two-cell path from the start to a neighbour (or itself), indices on the stated width.
    const long start = long(q.start.row) * q.map_width + q.start.col;
    if (start > 0x7fffffffL) continue;
    Path path{int(start)};
    if (q.start.col + 1 < q.map_width) path.push_back(int(start) + 1);
    (void)CheckScenLength(q, path, q.map_width);
  }
  return 0;
}
