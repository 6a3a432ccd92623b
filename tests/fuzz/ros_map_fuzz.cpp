// Fuzz target: the ROS map_server reader (ParseRosYaml, ParsePgm, RosOccupancyValue and
// ReadRosMap end to end). The input is YAML, a NUL byte, then the PGM bytes (without a NUL both
// parsers see the whole input). Each part is parsed directly, then both are written to this
// process's own scratch folder as map.yaml + map.pgm and read back through ReadRosMap, as the
// client reads a ROS map named in a manifest.
#include <cmath>
#include <cstdlib>

#include "fuzz_api.h"

namespace {

const std::string& TempDir() {
  static const std::string dir = rescueplan::fuzz::MakeScratchDir("ros");
  return dir;
}

void CheckImage(const rescueplan::client::PgmImage& img) {
  FUZZ_CHECK(img.width > 0 && img.height > 0);
  FUZZ_CHECK(img.maxval > 0 && img.maxval <= 65535);
  FUZZ_CHECK(img.pixels.size() == std::size_t(img.width) * std::size_t(img.height));
  for (int p : img.pixels) FUZZ_CHECK(p >= 0 && p <= img.maxval);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescueplan;
  const auto [yaml, pgm] = fuzz::SplitAtNul(fuzz::AsString(data, size));
  Result<fuzz::io::RosMapMeta> meta = fuzz::io::ParseRosYaml(yaml, "map.yaml");
  if (meta.ok()) {
    FUZZ_CHECK(std::isfinite(meta->resolution) && meta->resolution > 0);
    FUZZ_CHECK(meta->free_thresh >= 0 && meta->occupied_thresh <= 1);
  }
  Result<fuzz::io::PgmImage> img = fuzz::io::ParsePgm(pgm, "map.pgm");
  if (img.ok()) {
    CheckImage(*img);
    if (meta.ok()) {
      for (int p : img->pixels) {
        const int v = fuzz::io::RosOccupancyValue(p, img->maxval, *meta);
        FUZZ_CHECK(v >= -1 && v <= 100);
      }
    }
  }
  rescueplan::fuzz::WriteFile(TempDir() + "/map.yaml", yaml);
  rescueplan::fuzz::WriteFile(TempDir() + "/map.pgm", pgm);
  Result<fuzz::io::RosMap> map = fuzz::io::ReadRosMap(TempDir() + "/map.yaml");
  if (map.ok()) {
    FUZZ_CHECK(map->grid.rows() > 0 && map->grid.cols() > 0);
    if (meta.ok() && img.ok() && meta->image == "map.pgm")
      FUZZ_CHECK(map->grid.rows() == img->height && map->grid.cols() == img->width);
  }
  return 0;
}
