// Fuzz target: the MovingAI .map reader (ParseMovingAiMap). A grid it accepts must be as large as
// its header says and survive a write + read round trip unchanged.
#include "fuzz_api.h"
#include "rescueplan/core/movingai.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescueplan;
  const std::string text = fuzz::AsString(data, size);
  Result<Grid> grid = ParseMovingAiMap(text);
  if (!grid.ok()) {
    FUZZ_CHECK(!grid.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(grid->rows() > 0 && grid->cols() > 0);
  FUZZ_CHECK(grid->size() == std::size_t(grid->rows()) * std::size_t(grid->cols()));
  Result<Grid> again = ParseMovingAiMap(fuzz::io::FormatMovingAiMap(*grid));
  FUZZ_CHECK(again.ok());
  FUZZ_CHECK(again->rows() == grid->rows() && again->cols() == grid->cols());
  FUZZ_CHECK(again->data() == grid->data());
  return 0;
}
