// Fuzz target: the manifest reader (ParseManifestJson, then LoadManifest end to end: map files,
// ManifestQueries, and MapSet::Create on what it returns, as upload and --local do). The input is
// the manifest JSON. It is written into this process's temporary folder next to a few small map
// files (one per format); LoadManifest runs only when every file the manifest names is one of
// those, so a fuzzed path never reads the rest of the machine (or /dev/zero).
#include <cstdlib>
#include <set>

#include "fuzz_api.h"

namespace {

// The folder with the fixture maps (4 rows x 5 cols each), made once.
const std::string& TempDir() {
  static const std::string dir = [] {
    const std::string d = rescueplan::fuzz::MakeScratchDir("manifest");
    rescueplan::fuzz::WriteFile(
        d + "/a.map", "type octile\nheight 4\nwidth 5\nmap\n.....\n..@..\n..@..\n.....\n");
    rescueplan::fuzz::WriteFile(d + "/b.txt", ".....\n.....\n..#..\n.....\n");
    rescueplan::fuzz::WriteFile(d + "/c.yaml",
                                "image: c.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\n");
    rescueplan::fuzz::WriteFile(d + "/c.pgm",
                                "P2\n5 4\n255\n254 254 254 254 254\n254 0 254 254 254\n"
                                "254 254 254 254 254\n254 254 254 254 254\n");
    rescueplan::fuzz::WriteFile(d + "/fixed.txt", "#....\n.....\n.....\n.....\n");
    return d;
  }();
  return dir;
}

bool OnlyFixtureFiles(const rescueplan::v1::Manifest& m) {
  static const std::set<std::string> kFiles = {"a.map", "b.txt", "c.yaml", "fixed.txt"};
  for (const auto& h : m.hypotheses())
    if (!kFiles.count(h.file())) return false;
  return m.fixed_layer_file().empty() || kFiles.count(m.fixed_layer_file()) > 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescueplan;
  using namespace rescueplan::fuzz;
  const std::string json = fuzz::AsString(data, size);
  Result<pb::Manifest> manifest = fuzz::io::ParseManifestJson(json, "manifest.json");
  if (!manifest.ok()) {
    FUZZ_CHECK(!manifest.status().message().empty());
    return 0;
  }
  // What the client writes, it reads back as the same message.
  Result<pb::Manifest> again =
      fuzz::io::ParseManifestJson(fuzz::io::FormatManifestJson(*manifest), "again.json");
  FUZZ_CHECK(again.ok());
  FUZZ_CHECK(again->SerializeAsString() == manifest->SerializeAsString());
  (void)fuzz::io::ManifestQueries(*manifest, 4, 5, "manifest.json");
  if (!OnlyFixtureFiles(*manifest)) return 0;
  const std::string path = TempDir() + "/manifest.json";
  rescueplan::fuzz::WriteFile(path, json);
  Result<fuzz::io::LoadedManifest> loaded = fuzz::io::LoadManifest(path);
  if (!loaded.ok()) return 0;
  FUZZ_CHECK(loaded->input.rows == 4 && loaded->input.cols == 5);
  for (const auto& q : loaded->queries) {
    FUZZ_CHECK(q.start.row >= 0 && q.start.row < 4 && q.start.col >= 0 && q.start.col < 5);
    FUZZ_CHECK(q.goal.row >= 0 && q.goal.row < 4 && q.goal.col >= 0 && q.goal.col < 5);
  }
  (void)MapSet::Create(std::move(loaded->input));
  return 0;
}
