// MovingAI readers: good files (LF and CRLF, every map character), each malformed case with the
// 1-based line number in the message, file errors prefixed with the path, and LastDigitUnit.
#include "rescueplan/core/movingai.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace rescueplan {
namespace {

const char kGoodMap[] =
    "type octile\n"
    "height 3\n"
    "width 4\n"
    "map\n"
    ".G@S\n"
    "OTW.\n"
    "....\n";

std::string Crlf(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

// `parsed`, what a reader made of `text`, is kInvalidArgument with a message that starts with
// "<line>:" and names `words`.
template <class T>
void ExpectLineError(const Result<T>& parsed, const std::string& text, const std::string& line,
                     const std::string& words) {
  ASSERT_FALSE(parsed.ok()) << text;
  EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(parsed.status().message().rfind(line + ":", 0), 0u) << parsed.status().message();
  if (!words.empty()) {
    EXPECT_NE(parsed.status().message().find(words), std::string::npos)
        << parsed.status().message();
  }
}

void ExpectMapError(const std::string& text, const std::string& line,
                    const std::string& words = "") {
  ExpectLineError(ParseMovingAiMap(text), text, line, words);
}

TEST(MovingAiMapTest, ParsesGoodMap) {
  for (const std::string& text : {std::string(kGoodMap), Crlf(kGoodMap)}) {
    Result<Grid> g = ParseMovingAiMap(text);
    ASSERT_TRUE(g.ok()) << g.status().ToString();
    EXPECT_EQ(g->rows(), 3);
    EXPECT_EQ(g->cols(), 4);
    EXPECT_EQ(g->ToText(), "..#.\n###.\n....\n");
  }
  // No final newline, trailing blank lines, width before height.
  EXPECT_TRUE(ParseMovingAiMap("type octile\nheight 1\nwidth 2\nmap\n..").ok());
  EXPECT_TRUE(ParseMovingAiMap("type octile\nheight 1\nwidth 2\nmap\n..\n\n\n").ok());
  EXPECT_TRUE(ParseMovingAiMap("type octile\nwidth 2\nheight 1\nmap\n.@\n").ok());
}

TEST(MovingAiMapTest, MalformedMapsNameTheLine) {
  ExpectMapError("", "line 1", "empty");
  ExpectMapError("type tile\nheight 1\nwidth 1\nmap\n.\n", "line 1", "type octile");
  ExpectMapError("type octile\nheight x\nwidth 1\nmap\n.\n", "line 2", "height");
  ExpectMapError("type octile\nheight 1\nwidth -3\nmap\n.\n", "line 3", "width");
  ExpectMapError("type octile\nheight 1\nwidth 2x\nmap\n..\n", "line 3", "width");
  ExpectMapError("type octile\nheight 1\nheight 1\nwidth 1\nmap\n.\n", "line 3", "twice");
  ExpectMapError("type octile\nheight 1\nwidth 1\nmapp\n.\n", "line 4", "map");
  ExpectMapError("type octile\nheight 1\nwidth 1\n", "line 4", "'map'");
  ExpectMapError("type octile\nwidth 1\nmap\n.\n", "line 3", "height");
  // Short and long rows, unknown characters.
  ExpectMapError("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "line 6", "2 characters");
  ExpectMapError("type octile\nheight 2\nwidth 3\nmap\n....\n...\n", "line 5", "4 characters");
  ExpectMapError("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", "line 6", "column 2");
  ExpectMapError(Crlf("type octile\nheight 2\nwidth 3\nmap\n...\n.#.\n"), "line 6", "'#'");
  // Too few and too many rows.
  ExpectMapError("type octile\nheight 3\nwidth 1\nmap\n.\n.\n", "line 7", "2 of 3");
  ExpectMapError("type octile\nheight 1\nwidth 1\nmap\n.\n.\n", "line 6", "more than 1");
  // Absurd sizes are refused before allocating.
  ExpectMapError("type octile\nheight 100000\nwidth 100000\nmap\n", "line 4", "limit");
}

const char kGoodScen[] =
    "version 1\n"
    "0\tmaps/dao/arena2.map\t281\t209\t100\t41\t98\t44\t3.82843\n"
    "\n"
    "7\tarena2.map\t281\t209\t0\t208\t280\t0\t370.125\n";

void ExpectScenError(const std::string& text, const std::string& line,
                     const std::string& words = "") {
  ExpectLineError(ParseMovingAiScen(text), text, line, words);
}

TEST(MovingAiScenTest, ParsesGoodScen) {
  for (const std::string& text : {std::string(kGoodScen), Crlf(kGoodScen)}) {
    auto q = ParseMovingAiScen(text);
    ASSERT_TRUE(q.ok()) << q.status().ToString();
    ASSERT_EQ(q->size(), 2u);
    const ScenQuery& a = (*q)[0];
    EXPECT_EQ(a.bucket, 0);
    EXPECT_EQ(a.map, "maps/dao/arena2.map");
    EXPECT_EQ(a.map_width, 281);
    EXPECT_EQ(a.map_height, 209);
    EXPECT_EQ(a.start, (Cell{41, 100}));  // y is the row, x the column
    EXPECT_EQ(a.goal, (Cell{44, 98}));
    EXPECT_DOUBLE_EQ(a.optimal_length, 3.82843);
    EXPECT_EQ(a.optimal_text, "3.82843");
    EXPECT_EQ((*q)[1].bucket, 7);
    EXPECT_EQ((*q)[1].start, (Cell{208, 0}));
    EXPECT_EQ((*q)[1].goal, (Cell{0, 280}));
    EXPECT_EQ((*q)[1].optimal_text, "370.125");
  }
  EXPECT_TRUE(ParseMovingAiScen("version 1.0\n").ok());
  // Space-separated copies are read too.
  auto spaced = ParseMovingAiScen("version 1\n0 a.map 4 4 0 0 3 3 4.24264\n");
  ASSERT_TRUE(spaced.ok()) << spaced.status().ToString();
  EXPECT_EQ((*spaced)[0].goal, (Cell{3, 3}));
}

TEST(MovingAiScenTest, MalformedScensNameTheLine) {
  ExpectScenError("", "line 1", "empty");
  ExpectScenError("version 2\n", "line 1", "version 1");
  ExpectScenError("0\ta.map\t4\t4\t0\t0\t3\t3\t4.2\n", "line 1", "version 1");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t3\t3\n", "line 2", "9");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t3\t3\t4.2\t9\n", "line 2", "got 10");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t3\t3\t4.2\nx\ta.map\t4\t4\t0\t0\t3\t3\t1\n",
                  "line 3", "bucket");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0.5\t0\t3\t3\t4.2\n", "line 2", "start x");
  ExpectScenError("version 1\n0\ta.map\t4\t0\t0\t0\t3\t3\t4.2\n", "line 2", "map height");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t-1\t3\t3\t4.2\n", "line 2", "start y");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t4\t3\t4.2\n", "line 2", "goal x 4");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t3\t3\tabc\n", "line 2", "length");
  ExpectScenError("version 1\n0\ta.map\t4\t4\t0\t0\t3\t3\tinf\n", "line 2", "length");
  ExpectScenError(Crlf("version 1\n\n0\ta.map\t4\t4\t0\t0\t3\t3\t-1\n"), "line 3", "length");
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(MovingAiFileTest, ReadersPrefixThePath) {
  const std::string map = WriteTemp("corebase_good.map", kGoodMap);
  Result<Grid> g = ReadMovingAiMap(map);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_EQ(g->rows(), 3);
  const std::string bad = WriteTemp("corebase_bad.map", "type octile\nheight 1\nwidth 1\nmap\nx\n");
  Result<Grid> b = ReadMovingAiMap(bad);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().message().rfind(bad + ": line 5:", 0), 0u) << b.status().message();

  const std::string scen = WriteTemp("corebase_good.scen", kGoodScen);
  auto q = ReadMovingAiScen(scen);
  ASSERT_TRUE(q.ok()) << q.status().ToString();
  EXPECT_EQ(q->size(), 2u);
  const std::string bad_scen = WriteTemp("corebase_bad.scen", "version 9\n");
  auto bq = ReadMovingAiScen(bad_scen);
  ASSERT_FALSE(bq.ok());
  EXPECT_EQ(bq.status().message().rfind(bad_scen + ": line 1:", 0), 0u);

  const std::string missing = ::testing::TempDir() + "/corebase_no_such_file.map";
  Result<Grid> m = ReadMovingAiMap(missing);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(m.status().message().rfind(missing + ":", 0), 0u) << m.status().message();
  EXPECT_EQ(ReadMovingAiScen(missing).status().message().rfind(missing + ":", 0), 0u);
}

TEST(LastDigitUnitTest, ByHand) {
  EXPECT_DOUBLE_EQ(LastDigitUnit("3.82843"), 1e-5);
  EXPECT_DOUBLE_EQ(LastDigitUnit("370.125"), 1e-3);
  EXPECT_DOUBLE_EQ(LastDigitUnit("361.20815277"), 1e-8);
  EXPECT_DOUBLE_EQ(LastDigitUnit("4786"), 1.0);
  EXPECT_DOUBLE_EQ(LastDigitUnit("1.00000000"), 1e-8);
  EXPECT_DOUBLE_EQ(LastDigitUnit("12."), 1.0);
  EXPECT_DOUBLE_EQ(LastDigitUnit("1.5e2"), 10.0);
}

}  // namespace
}  // namespace rescueplan
