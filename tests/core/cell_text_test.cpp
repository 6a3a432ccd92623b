// The one cell formatter and the one table of text-row characters (core/cell_text.h), and that
// every reader's error for a bad character lists the characters it accepts.
#include <gtest/gtest.h>

#include <string>

#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/movingai.h"

namespace rescueplan {
namespace {

TEST(CellTextTest, FormatsRowThenColumnNamed) {
  EXPECT_EQ(FormatCell(0, 49), "(row 0, col 49)");
  EXPECT_EQ(FormatCell(Cell{44, 4}), "(row 44, col 4)");
  // Index 49 in a 10-column grid is row 4, col 9.
  EXPECT_EQ(FormatCellIndex(49, 10), "(row 4, col 9)");
  EXPECT_EQ(FormatCell(-1, 0), "(row -1, col 0)");
}

TEST(CellTextTest, OneTableForEveryReader) {
  for (char c : std::string(".GS")) {
    EXPECT_EQ(CellCharValue(c), 0) << c;
    EXPECT_EQ(CellCharValue(c, CellChars::kMovingAi), 0) << c;
  }
  for (char c : std::string("@OTW")) {
    EXPECT_EQ(CellCharValue(c), 1) << c;
    EXPECT_EQ(CellCharValue(c, CellChars::kMovingAi), 1) << c;
  }
  EXPECT_EQ(CellCharValue('#'), 1);
  EXPECT_EQ(CellCharValue('#', CellChars::kMovingAi), -1);  // Not a MovingAI character.
  for (char c : std::string("x g,0 \t")) EXPECT_EQ(CellCharValue(c), -1) << int(c);
}

// The message names every character the table accepts, derived from the table itself.
void ExpectNamesEveryAccepted(const std::string& message, CellChars set) {
  for (int c = 1; c < 128; ++c) {
    if (CellCharValue(char(c), set) < 0) continue;
    EXPECT_NE(message.find(std::string("'") + char(c) + "'"), std::string::npos)
        << "'" << char(c) << "' missing from: " << message;
  }
}

TEST(CellTextTest, BadCharacterErrorsNameEveryAcceptedCharacter) {
  Result<Grid> text = Grid::FromText({"..", ".x"});
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.status().message().find("'x'"), std::string::npos);
  ExpectNamesEveryAccepted(text.status().message(), CellChars::kText);

  Result<Grid> movingai = ParseMovingAiMap("type octile\nheight 1\nwidth 2\nmap\n.#\n");
  ASSERT_FALSE(movingai.ok());
  EXPECT_NE(movingai.status().message().find("'#'"), std::string::npos);
  ExpectNamesEveryAccepted(movingai.status().message(), CellChars::kMovingAi);
}

}  // namespace
}  // namespace rescueplan
