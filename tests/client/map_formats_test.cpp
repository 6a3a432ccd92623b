// Map file readers: ROS map_server YAML + PGM (P5 and P2, negate, thresholds, modes) with the
// expected occupancy derived by hand from map_server's rule occ = (255 - colour) / 255, text rows,
// MovingAI through ReadMapFile, and broken files of each kind (clear error naming file and line).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <string>

#include "cli_runner.h"
#include "rescueplan/client/io/map_formats.h"

namespace rescueplan::client {
namespace {

using testing::TempDir;
using testing::WriteFile;

// Rows of '#'/'.' for comparisons.
std::string Rows(const Grid& g) { return g.ToText(); }

std::string P2(int w, int h, int maxval, const std::vector<int>& px) {
  std::string s = "P2\n# test image\n" + std::to_string(w) + " " + std::to_string(h) + "\n" +
                  std::to_string(maxval) + "\n";
  for (std::size_t i = 0; i < px.size(); ++i)
    s += std::to_string(px[i]) + (i % w == std::size_t(w - 1) ? "\n" : " ");
  return s;
}

std::string P5(int w, int h, const std::vector<int>& px) {
  std::string s = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  for (int v : px) s.push_back(char(v));
  return s;
}

class RosMapTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = TempDir(); }
  std::string Write(const std::string& name, const std::string& contents) {
    const std::string p = dir_ + "/" + name;
    WriteFile(p, contents);
    return p;
  }
  std::string Yaml(const std::string& image, const std::string& extra) {
    return "image: " + image + "\nresolution: 0.05\norigin: [-1.5, 2.0, 0.0]\n" + extra;
  }
  std::string dir_;
};

// Pixels, row 0 at the top: 0 black, 255 white, 128 mid gray, 200 light gray, 50 dark, 254.
// Default thresholds (occupied 0.65, free 0.196), negate 0: occ = (255 - v) / 255:
//   0 -> 1.000 occupied; 255 -> 0 free; 128 -> 0.498 unknown; 200 -> 0.216 unknown;
//   50 -> 0.804 occupied; 254 -> 0.0039 free.
const std::vector<int> kPixels = {0, 255, 128, 200, 50, 254};
const char* kTrinaryRows = "#.#\n##.\n";

TEST_F(RosMapTest, P2TrinaryDefaultThresholds) {
  Write("m.pgm", P2(3, 2, 255, kPixels));
  const std::string yaml = Write("m.yaml", Yaml("m.pgm", "negate: 0\nmode: trinary\n"));
  Result<RosMap> m = ReadRosMap(yaml);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), kTrinaryRows);
  EXPECT_DOUBLE_EQ(m->meta.resolution, 0.05);
  EXPECT_DOUBLE_EQ(m->meta.origin_x, -1.5);
  EXPECT_DOUBLE_EQ(m->meta.origin_y, 2.0);
  // The values map_server would publish.
  const std::vector<int> expected = {100, 0, -1, -1, 100, 0};
  for (std::size_t i = 0; i < kPixels.size(); ++i)
    EXPECT_EQ(RosOccupancyValue(kPixels[i], 255, m->meta), expected[i]) << "pixel " << i;
}

TEST_F(RosMapTest, P5GivesTheSameGridAsP2) {
  Write("m.pgm", P5(3, 2, kPixels));
  const std::string yaml = Write("m.yaml", Yaml("m.pgm", "negate: 0\n"));
  Result<RosMap> m = ReadRosMap(yaml);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), kTrinaryRows);
}

TEST_F(RosMapTest, ImageRowZeroIsTheTopRow) {
  // A single black pixel in the image's first row must land in grid row 0 (not flipped).
  Write("t.pgm", P2(2, 3, 255, {0, 255, 255, 255, 255, 255}));
  Result<RosMap> m = ReadRosMap(Write("t.yaml", Yaml("t.pgm", "")));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), "#.\n..\n..\n");
}

TEST_F(RosMapTest, NegateWithCustomThresholds) {
  // negate 1: colour = 255 - v, so occ = v / 255. occupied_thresh 0.65, free_thresh 0.25:
  //   0 -> 0 free; 255 -> 1 occupied; 128 -> 0.502 unknown; 200 -> 0.784 occupied;
  //   50 -> 0.196 free (< 0.25); 254 -> 0.996 occupied.
  Write("n.pgm", P2(3, 2, 255, kPixels));
  const std::string yaml =
      Write("n.yaml", Yaml("n.pgm", "negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.25\n"));
  Result<RosMap> m = ReadRosMap(yaml);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), ".##\n#.#\n");
}

TEST_F(RosMapTest, TightThresholdsMoveCellsBetweenClasses) {
  // occupied 0.9, free 0.1 (negate 0): 20 -> occ 0.922 occupied; 240 -> 0.059 free;
  // 128 -> 0.498 unknown; 25 -> 0.902 occupied; 235 -> 0.078 free; 229 -> 0.102 unknown.
  Write("t.pgm", P2(3, 2, 255, {20, 240, 128, 25, 235, 229}));
  RosMapMeta meta;
  const std::string yaml =
      Write("t.yaml", Yaml("t.pgm", "occupied_thresh: 0.9\nfree_thresh: 0.1\n"));
  Result<RosMap> m = ReadRosMap(yaml);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), "#.#\n#.#\n");
  EXPECT_EQ(RosOccupancyValue(20, 255, m->meta), 100);
  EXPECT_EQ(RosOccupancyValue(240, 255, m->meta), 0);
  EXPECT_EQ(RosOccupancyValue(229, 255, m->meta), -1);
}

TEST_F(RosMapTest, ScaleModeGradesBetweenThresholdsAndBlocksThem) {
  Write("s.pgm", P2(3, 2, 255, kPixels));
  Result<RosMap> m = ReadRosMap(Write("s.yaml", Yaml("s.pgm", "mode: scale\n")));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  // Same free/blocked split as trinary: only definitely free cells are free.
  EXPECT_EQ(Rows(m->grid), kTrinaryRows);
  // 128: occ 127/255 = 0.498, ratio (0.498 - 0.196) / (0.65 - 0.196) = 0.665 -> 1 + 98*0.665 = 66.
  EXPECT_EQ(RosOccupancyValue(128, 255, m->meta), 66);
  // 200: occ 0.2157, ratio 0.0434 -> 1 + 4 = 5.
  EXPECT_EQ(RosOccupancyValue(200, 255, m->meta), 5);
  EXPECT_EQ(RosOccupancyValue(0, 255, m->meta), 100);
  EXPECT_EQ(RosOccupancyValue(255, 255, m->meta), 0);
}

TEST_F(RosMapTest, RawModeUsesThePixelAsTheValue) {
  // raw: the value is the pixel itself; 0 free, 1..100 occupancy, above 100 (255) unknown.
  Write("r.pgm", P2(4, 1, 255, {0, 100, 255, 1}));
  Result<RosMap> m = ReadRosMap(Write("r.yaml", Yaml("r.pgm", "mode: raw\n")));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), ".###\n");
  EXPECT_EQ(RosOccupancyValue(0, 255, m->meta), 0);
  EXPECT_EQ(RosOccupancyValue(100, 255, m->meta), 100);
  EXPECT_EQ(RosOccupancyValue(255, 255, m->meta), -1);
}

TEST_F(RosMapTest, SixteenBitP5) {
  // maxval 65535: 2 bytes per sample, big-endian. 0 black (occupied), 65535 white (free).
  std::string img = "P5\n2 1\n65535\n";
  img += std::string("\x00\x00", 2);
  img += std::string("\xff\xff", 2);
  Write("w.pgm", img);
  Result<RosMap> m = ReadRosMap(Write("w.yaml", Yaml("w.pgm", "")));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(Rows(m->grid), "#.\n");
}

TEST_F(RosMapTest, BrokenImagesNameTheFile) {
  struct Case {
    std::string bytes;
    std::string expect;  // substring of the message
  };
  const std::vector<Case> cases = {
      {"P6\n3 2\n255\n", "expected magic P5 or P2"},
      {"P5\n3 2\n255\n\x01\x02", "truncated PGM"},
      {"P5\n3 2\n255\n" + std::string(9, '\x01'), "bytes after"},
      {"P2\n3 x\n255\n", ":2: bad PGM height 'x'"},
      {"P2\n3 2\n255\n1 2 3\n4 5\n", "truncated PGM: expected 6 pixel values, found 5"},
      {"P2\n3 2\n255\n1 2 3\n4 5 12x\n", ":5: bad PGM pixel value '12x'"},
      {"P2\n3 2\n255\n1 2 3\n4 5 300\n", ":5: bad PGM pixel value '300'"},
      {"P2\n3 2\n255\n1 2 3 4 5 6 7\n", "more than the 6 pixel values"},
      {"P2\n3", "missing height"},
      {"", "expected magic"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const std::string name = "b" + std::to_string(k) + ".pgm";
    Write(name, cases[k].bytes);
    Result<RosMap> m = ReadRosMap(Write("b" + std::to_string(k) + ".yaml", Yaml(name, "")));
    ASSERT_FALSE(m.ok()) << "case " << k;
    EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument) << "case " << k;
    EXPECT_NE(m.status().message().find(name), std::string::npos) << m.status().message();
    EXPECT_NE(m.status().message().find(cases[k].expect), std::string::npos)
        << "case " << k << ": " << m.status().message();
  }
}

// Peak resident memory of this process so far, in MiB.
long PeakRssMib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;  // Linux reports KiB.
}

// Found by fuzzing (tests/fuzz/corpus/ros_map/bad_pgm_big_header): a 30-byte PGM whose header
// announced 30000 x 30000 made the reader allocate (and zero) the 3.6 GB image before it noticed
// the missing pixel data. Now the size is checked against the bytes first.
TEST(PgmTest, AHeaderAloneDoesNotMakeAHugeImage) {
  const long before = PeakRssMib();
  const std::string cases[] = {"P5\n32768 32768\n255\n\x01\x02\x03\x04",
                               "P5\n32768 32768\n65535\n\x01\x02",
                               "P2\n32768 32768\n255\n1 2 3 4\n"};
  for (const std::string& bytes : cases) {
    Result<PgmImage> img = ParsePgm(bytes, "huge.pgm");
    ASSERT_FALSE(img.ok()) << bytes;
    EXPECT_EQ(img.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(img.status().message().find("huge.pgm:"), std::string::npos)
        << img.status().message();
    EXPECT_NE(img.status().message().find("truncated PGM: 32768 x 32768 image needs"),
              std::string::npos)
        << img.status().message();
  }
  // The old reader's peak grew by 4 GiB here; a few MiB of noise is all that is allowed.
  EXPECT_LT(PeakRssMib() - before, 256);
}

TEST_F(RosMapTest, BrokenYamlNamesTheLine) {
  Write("ok.pgm", P2(1, 1, 255, {255}));
  struct Case {
    std::string yaml;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"resolution: 0.05\norigin: [0, 0, 0]\n", "missing 'image'"},
      {"image: ok.pgm\norigin: [0, 0, 0]\n", "missing 'resolution'"},
      {"image: ok.pgm\nresolution: 0.05\n", "missing 'origin'"},
      {"image: ok.pgm\nresolution: abc\norigin: [0, 0, 0]\n", ":2: bad number for 'resolution'"},
      {"image: ok.pgm\nresolution: 0.05\norigin: [0, 0]\n", ":3: origin must have 3 numbers"},
      {"image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0.5]\n", ":3: origin yaw must be 0"},
      {"image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n", ":4: mode must be"},
      {"image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n",
       ":4: negate must be 0 or 1"},
      {"image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 1.5\n",
       ":4: free_thresh must be in [0, 1]"},
      {"image: ok.pgm\nresolution: -1\norigin: [0, 0, 0]\n", ":2: resolution must be > 0"},
      // Not YAML (a list item inside the mapping): yaml-cpp's error, with its line.
      {"image: ok.pgm\n- just text\n", ":2: not valid YAML"},
      {"image: missing.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "missing.pgm: cannot open"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const std::string path = Write("y" + std::to_string(k) + ".yaml", cases[k].yaml);
    Result<RosMap> m = ReadRosMap(path);
    ASSERT_FALSE(m.ok()) << "case " << k;
    EXPECT_NE(m.status().message().find("y" + std::to_string(k) + ".yaml"), std::string::npos)
        << m.status().message();
    EXPECT_NE(m.status().message().find(cases[k].expect), std::string::npos)
        << "case " << k << ": " << m.status().message();
  }
}

// The YAML is read as YAML (yaml-cpp, like map_server): these spellings of the same map must all
// give the same metadata and grid as the plain block style.
TEST_F(RosMapTest, FlowStyleQuotingAndCommentsReadAsRosDoes) {
  Write("q.pgm", P2(3, 2, 255, kPixels));
  const std::vector<std::string> spellings = {
      // Flow mapping on one line.
      "{image: q.pgm, resolution: 0.05, origin: [-1.5, 2.0, 0.0], negate: 0}\n",
      // Quoted scalars, single and double, and a quoted key.
      "image: 'q.pgm'\n\"resolution\": \"0.05\"\norigin: [\"-1.5\", '2.0', 0]\nmode: \"trinary\"\n",
      // Comments: whole lines, after values, and a '#' inside a quoted value is not one.
      "# a map\nimage: q.pgm  # the image\nresolution: 0.05 # m/px\n"
      "origin: [-1.5, 2.0, 0.0]  # lower-left\nlabel: \"room #3\"\n",
      // Block-style list for origin, a document marker and an unknown key.
      "---\nimage: q.pgm\nresolution: 0.05\norigin:\n  - -1.5\n  - 2.0\n  - 0.0\nextra: [1, 2]\n",
  };
  for (std::size_t k = 0; k < spellings.size(); ++k) {
    Result<RosMap> m = ReadRosMap(Write("q" + std::to_string(k) + ".yaml", spellings[k]));
    ASSERT_TRUE(m.ok()) << "spelling " << k << ": " << m.status().ToString();
    EXPECT_EQ(Rows(m->grid), kTrinaryRows) << "spelling " << k;
    EXPECT_DOUBLE_EQ(m->meta.resolution, 0.05) << "spelling " << k;
    EXPECT_DOUBLE_EQ(m->meta.origin_x, -1.5) << "spelling " << k;
    EXPECT_DOUBLE_EQ(m->meta.origin_y, 2.0) << "spelling " << k;
    EXPECT_EQ(m->meta.image, "q.pgm") << "spelling " << k;
  }
  // A hand parser splitting at the first '#' or ':' would get these wrong.
  Write("a#b.pgm", P2(3, 2, 255, kPixels));
  Result<RosMap> hashed =
      ReadRosMap(Write("h.yaml", "image: \"a#b.pgm\"\nresolution: 0.05\norigin: [0, 0, 0]\n"));
  ASSERT_TRUE(hashed.ok()) << hashed.status().ToString();
  EXPECT_EQ(hashed->meta.image, "a#b.pgm");
  // A quoted number is still a number (map_server reads it with yaml-cpp's conversion), but a
  // quoted word is not.
  Result<RosMap> word =
      ReadRosMap(Write("w2.yaml", "image: q.pgm\nresolution: 'fine'\norigin: [0, 0, 0]\n"));
  ASSERT_FALSE(word.ok());
  EXPECT_NE(word.status().message().find(":2: bad number for 'resolution'"), std::string::npos)
      << word.status().message();
  // Broken YAML syntax names the line.
  Result<RosMap> broken =
      ReadRosMap(Write("x.yaml", "image: q.pgm\nresolution: 0.05\norigin: [0, 0, 0\n"));
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("x.yaml:"), std::string::npos);
  EXPECT_NE(broken.status().message().find("not valid YAML"), std::string::npos)
      << broken.status().message();
}

TEST(TextRowsTest, ReadsRowsSkippingCommentsAndBlankLines) {
  Result<Grid> g = ParseTextRows("; a comment\n..#\n\n#..\r\n", "x.txt");
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_EQ(g->rows(), 2);
  EXPECT_EQ(g->cols(), 3);
  EXPECT_EQ(g->ToText(), "..#\n#..\n");
}

TEST(TextRowsTest, MovingAiCharactersAreAccepted) {
  Result<Grid> g = ParseTextRows("@.T\nGSW\n", "x.txt");
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->ToText(), "#.#\n..#\n");
}

TEST(TextRowsTest, ErrorsNameFileAndLine) {
  Result<Grid> ragged = ParseTextRows("...\n..\n", "r.txt");
  ASSERT_FALSE(ragged.ok());
  EXPECT_NE(ragged.status().message().find("r.txt:2: row 1 has 2 cells, row 0 has 3"),
            std::string::npos)
      << ragged.status().message();
  Result<Grid> bad = ParseTextRows("...\n.x.\n", "b.txt");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("b.txt:2: unknown character 'x' at column 1"),
            std::string::npos)
      << bad.status().message();
  Result<Grid> empty = ParseTextRows("\n; only a comment\n", "e.txt");
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("e.txt: no map rows"), std::string::npos);
}

TEST(MapFileTest, FormatIsInferredFromTheExtension) {
  EXPECT_EQ(*InferMapFormat("a/b.map"), MapFileFormat::kMovingAi);
  EXPECT_EQ(*InferMapFormat("b.YAML"), MapFileFormat::kRosYaml);
  EXPECT_EQ(*InferMapFormat("b.yml"), MapFileFormat::kRosYaml);
  EXPECT_EQ(*InferMapFormat("b.txt"), MapFileFormat::kTextRows);
  Result<MapFileFormat> bad = InferMapFormat("b.png");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("b.png"), std::string::npos);
}

TEST(MapFileTest, WritersRoundTripThroughTheReaders) {
  Result<Grid> g = Grid::FromText({"..#.", "#...", "...#"});
  ASSERT_TRUE(g.ok());
  const std::string dir = TempDir();
  ASSERT_TRUE(WriteTextRows(*g, dir + "/g.txt").ok());
  ASSERT_TRUE(WriteMovingAiMap(*g, dir + "/g.map").ok());
  Result<LoadedMap> t = ReadMapFile(dir + "/g.txt", MapFileFormat::kTextRows);
  Result<LoadedMap> m = ReadMapFile(dir + "/g.map", MapFileFormat::kMovingAi);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(t->grid.data(), g->data());
  EXPECT_EQ(m->grid.data(), g->data());
  EXPECT_EQ(FormatMovingAiMap(*g), "type octile\nheight 3\nwidth 4\nmap\n..@.\n@...\n...@\n");
}

TEST(MapFileTest, BrokenMovingAiMapsNameFileAndLine) {
  const std::string dir = TempDir();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "truncated"},  // a row missing
      {"type octile\nheight x\nwidth 2\nmap\n..\n", "height"},         // bad number
      {"type hex\nheight 1\nwidth 2\nmap\n..\n", "type"},              // bad header
      {"type octile\nheight 1\nwidth 2\nmap\n...\n", "row"},           // wrong row size
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const std::string path = dir + "/m" + std::to_string(k) + ".map";
    WriteFile(path, cases[k].first);
    Result<LoadedMap> m = ReadMapFile(path, MapFileFormat::kMovingAi);
    ASSERT_FALSE(m.ok()) << "case " << k;
    const std::string& msg = m.status().message();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    // The core reader gives a 1-based line ("path:N: ..." or "line N").
    EXPECT_TRUE(msg.find(path + ":") != std::string::npos || msg.find("line") != std::string::npos)
        << msg;
  }
  Result<LoadedMap> missing = ReadMapFile(dir + "/nope.map", MapFileFormat::kMovingAi);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("nope.map"), std::string::npos);
}

}  // namespace
}  // namespace rescueplan::client
