// The manifest: protobuf JSON parsing, every map format behind it, the geometry rules, errors
// naming the file and line, and the writer round trip.
#include <gtest/gtest.h>

#include <cmath>

#include "cli_fixture.h"
#include "cli_runner.h"
#include "rescueplan/client/io/manifest.h"
#include "rescueplan/client/io/map_formats.h"

namespace rescueplan::client {
namespace {

using testing::kSmall;
using testing::TempDir;
using testing::WriteFile;

TEST(ManifestTest, LoadsTheSmallExample) {
  Result<LoadedManifest> m = LoadManifest(kSmall + "/manifest.json");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->input.rows, 5);
  EXPECT_EQ(m->input.cols, 7);
  EXPECT_DOUBLE_EQ(m->input.resolution, 1.0);
  ASSERT_EQ(m->input.hypotheses.size(), 3u);
  EXPECT_EQ(m->input.hypotheses[1].name, "wall_top");
  EXPECT_DOUBLE_EQ(m->input.hypotheses[1].weight, 0.25);
  // wall_top.txt blocks column 3 in rows 0..3.
  for (int r = 0; r < 5; ++r) EXPECT_EQ(m->input.hypotheses[1].grid.Blocked(r, 3), r <= 3) << r;
  ASSERT_EQ(m->queries.size(), 1u);
  EXPECT_EQ(m->queries[0].name, "across");
  EXPECT_EQ(m->queries[0].start, (Cell{2, 0}));
  EXPECT_EQ(m->queries[0].goal, (Cell{2, 6}));
  EXPECT_FALSE(m->queries[0].gamma.has_value());
  // The result is a valid map set.
  EXPECT_TRUE(MapSet::Create(m->input).ok());
}

class ManifestFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir();
    WriteFile(dir_ + "/a.txt", "...\n.#.\n");
    WriteFile(dir_ + "/b.map", "type octile\nheight 2\nwidth 3\nmap\n@..\n...\n");
    // ROS: 3 x 2 image, black (0) at the top-right pixel.
    WriteFile(dir_ + "/c.pgm", "P2\n3 2\n255\n255 255 0\n255 255 255\n");
    WriteFile(dir_ + "/c.yaml",
              "image: c.pgm\nresolution: 0.5\norigin: [10.0, -4.0, 0.0]\n"
              "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  }
  std::string Manifest(const std::string& json) {
    const std::string p = dir_ + "/manifest.json";
    WriteFile(p, json);
    return p;
  }
  std::string dir_;
};

TEST_F(ManifestFiles, MixedFormatsTakeGeometryFromTheRosMap) {
  Result<LoadedManifest> m = LoadManifest(Manifest(R"({
  "hypotheses": [
    {"name": "a", "weight": 0.5, "file": "a.txt"},
    {"name": "b", "weight": 0.3, "file": "b.map", "format": "MAP_FORMAT_MOVINGAI"},
    {"name": "c", "weight": 0.2, "file": "c.yaml"}
  ],
  "queries": [{"name": "q", "start": {"row": 1, "col": 0}, "goal": {"row": 0, "col": 1}, "gamma": 1.2}]
})"));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->input.rows, 2);
  EXPECT_EQ(m->input.cols, 3);
  EXPECT_DOUBLE_EQ(m->input.resolution, 0.5);
  EXPECT_DOUBLE_EQ(m->input.origin_x, 10.0);
  EXPECT_DOUBLE_EQ(m->input.origin_y, -4.0);
  EXPECT_EQ(m->input.hypotheses[0].grid.ToText(), "...\n.#.\n");
  EXPECT_EQ(m->input.hypotheses[1].grid.ToText(), "#..\n...\n");
  EXPECT_EQ(m->input.hypotheses[2].grid.ToText(), "..#\n...\n");
  ASSERT_EQ(m->queries.size(), 1u);
  EXPECT_DOUBLE_EQ(*m->queries[0].gamma, 1.2);
}

TEST_F(ManifestFiles, FixedLayerAndNormaliseAreCarried) {
  WriteFile(dir_ + "/fixed.txt", "#..\n...\n");
  Result<LoadedManifest> m = LoadManifest(Manifest(R"({"rows": 2, "cols": 3,
    "fixed_layer_file": "fixed.txt", "normalise_weights": true,
    "hypotheses": [{"weight": 2, "file": "a.txt"}, {"weight": 6, "file": "a.txt"}]})"));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m->input.normalise_weights);
  EXPECT_EQ(m->input.fixed_layer.ToText(), "#..\n...\n");
  Result<MapSet> set = MapSet::Create(m->input);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  EXPECT_DOUBLE_EQ(set->weight(0), 0.25);
  EXPECT_TRUE(set->fixed().Blocked(0, 0));
}

TEST_F(ManifestFiles, ErrorsNameFileAndLine) {
  struct Case {
    std::string json;
    std::string expect;
  };
  const std::vector<Case> cases = {
      // Syntax error on line 3.
      {"{\n  \"rows\": 2,\n  \"cols\": ,\n}\n", "manifest.json:3: invalid manifest JSON"},
      // Unknown field (a typo must not silently drop a weight).
      {"{\"hypotheses\": [{\"wieght\": 1, \"file\": \"a.txt\"}]}", "invalid manifest JSON"},
      // An empty key inside a hypothesis (protobuf's parser would file it as an unknown field;
      // found by the manifest fuzzer).
      {"{\"hypotheses\": [{\"weight\": 1, \"file\": \"a.txt\", \"\": {}}]}",
       "hypotheses[0]: a key names no field"},
      {"{\"rows\": 2}", "lists no hypotheses"},
      // A missing map file: the reader names it.
      {"{\n\"hypotheses\": [\n{\"weight\": 1, \"file\": \"nope.txt\"}]}", "nope.txt: cannot open"},
      // A map of the wrong size: manifest line 4 names hypothesis 1.
      {"{\"rows\": 2, \"cols\": 3,\n\"hypotheses\": [\n{\"weight\": 0.5, \"file\": \"a.txt\"},\n"
       "{\"name\": \"big\", \"weight\": 0.5, \"file\": \"big.txt\"}]}",
       "manifest.json:4: hypothesis 1 (\"big\"): map "},
      // ROS resolution disagrees with the manifest's.
      {"{\"resolution\": 1.0,\n\"hypotheses\": [{\"weight\": 1, \"file\": \"c.yaml\"}]}",
       "has resolution 0.500000"},
      {"{\"hypotheses\": [{\"weight\": 1, \"file\": \"a.png\"}]}", "cannot tell the map format"},
      {"{\"hypotheses\": [{\"weight\": 1, \"file\": \"a.txt\"}],\n\"queries\": [{\"start\": "
       "{\"row\": 5, \"col\": 0}, \"goal\": {\"row\": 0, \"col\": 0}}]}",
       "query 0: start (row 5, col 0) is outside the 2 x 3 grid"},
      {"{\"hypotheses\": [{\"weight\": 1, \"file\": \"a.txt\"}],\n\"queries\": [{\"start\": "
       "{\"row\": 1, \"col\": 0}, \"goal\": {\"row\": 0, \"col\": 0}, \"gamma\": 0.5}]}",
       "gamma must be finite and >= 1"},
      {"{\"hypotheses\": [{\"weight\": 1, \"file\": \"a.txt\"}],\n\"queries\": [{\"start\": "
       "{\"row\": 1, \"col\": 0}}]}",
       "needs both start and goal"},
  };
  WriteFile(dir_ + "/big.txt", "....\n....\n");
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Result<LoadedManifest> m = LoadManifest(Manifest(cases[k].json));
    ASSERT_FALSE(m.ok()) << "case " << k;
    const std::string& msg = m.status().message();
    EXPECT_NE(msg.find(cases[k].expect), std::string::npos) << "case " << k << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

TEST_F(ManifestFiles, WriterRoundTrips) {
  rescueplan::v1::Manifest m;
  m.set_label("round trip");
  m.set_rows(2);
  m.set_cols(3);
  m.set_resolution(0.25);
  m.set_origin_x(1.5);
  auto* h = m.add_hypotheses();
  h->set_name("a");
  h->set_weight(1.0);
  h->set_file("a.txt");
  h->set_format(rescueplan::v1::MAP_FORMAT_TEXT_ROWS);
  auto* q = m.add_queries();
  q->set_name("q");
  q->mutable_start()->set_row(1);
  q->mutable_goal()->set_col(2);
  q->set_gamma(1.4);
  const std::string path = dir_ + "/written.json";
  ASSERT_TRUE(WriteManifest(m, path).ok());
  const std::string text = testing::Slurp(path);
  // Proto field names, pretty printed.
  EXPECT_NE(text.find("\"origin_x\": 1.5"), std::string::npos) << text;
  EXPECT_NE(text.find("\n"), std::string::npos);
  Result<LoadedManifest> back = LoadManifest(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->manifest.SerializeAsString(), m.SerializeAsString());
  EXPECT_DOUBLE_EQ(back->input.resolution, 0.25);
  EXPECT_DOUBLE_EQ(back->input.origin_x, 1.5);
  EXPECT_DOUBLE_EQ(back->input.origin_y, 0.0);
  EXPECT_DOUBLE_EQ(*back->queries[0].gamma, 1.4);
}

// Found by the manifest fuzzer: protobuf prints -0.0 as "-0" and reads that back as +0.0, so the
// reader canonicalises negative zeros and what the writer prints reads back as the same message.
TEST(ManifestTest, NegativeZerosReadBackUnchanged) {
  const std::string json =
      R"({"originX": -0.0, "originY": -0.0, "hypotheses": [{"weight": -0.0, "file": "a.txt"}],)"
      R"( "queries": [{"start": {}, "goal": {"row": 1}, "gamma": -0.0}]})";
  Result<rescueplan::v1::Manifest> m = ParseManifestJson(json, "m.json");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_FALSE(std::signbit(m->origin_x()));
  EXPECT_FALSE(std::signbit(m->origin_y()));
  EXPECT_FALSE(std::signbit(m->hypotheses(0).weight()));
  EXPECT_FALSE(std::signbit(m->queries(0).gamma()));
  EXPECT_TRUE(m->has_origin_y());  // Set to zero, not cleared.
  Result<rescueplan::v1::Manifest> again = ParseManifestJson(FormatManifestJson(*m), "again.json");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->SerializeAsString(), m->SerializeAsString());
}

}  // namespace
}  // namespace rescueplan::client
