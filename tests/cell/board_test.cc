#include "pickplace/cell/board.h"

#include <gtest/gtest.h>

#include "pickplace/core/error.h"

namespace pickplace::cell {
namespace {

TEST(BoardTest, ParsesCommandLineForm) {
  const Board b = Board::Parse("7x10@25mm");
  EXPECT_EQ(b.squares_rows, 7);
  EXPECT_EQ(b.squares_cols, 10);
  EXPECT_DOUBLE_EQ(b.square_mm, 25.0);
  EXPECT_EQ(b.NumInnerCorners(), 54);
  const Board m = Board::Parse(" 5 x 8 @ 30.5 + 12mm");
  EXPECT_DOUBLE_EQ(m.square_mm, 30.5);
  EXPECT_DOUBLE_EQ(m.margin_mm, 12.0);
  EXPECT_EQ(Board::Parse(m.ToString()).ToString(), m.ToString());
}

TEST(BoardTest, RejectsMalformedText) {
  for (const char* text : {"", "7x10", "7*10@25", "2x10@25mm", "7x10@0mm", "axb@1mm"}) {
    EXPECT_THROW(Board::Parse(text), Error) << text;
  }
}

TEST(BoardTest, CornerIndexingAndColours) {
  const Board b;
  EXPECT_EQ(b.CornerIndex(3, 2), 2 * 9 + 3);
  EXPECT_EQ(b.CornerCol(b.CornerIndex(3, 2)), 3);
  EXPECT_EQ(b.CornerRow(b.CornerIndex(3, 2)), 2);
  EXPECT_EQ(b.CornerPoint(3, 2), Eigen::Vector3d(75, 50, 0));
  // Square (0, 0) spans x, y in [-25, 0] and is black; its neighbours are white.
  EXPECT_TRUE(b.IsBlackAt(-12.5, -12.5));
  EXPECT_FALSE(b.IsBlackAt(12.5, -12.5));
  EXPECT_FALSE(b.IsBlackAt(-12.5, 12.5));
  EXPECT_TRUE(b.IsBlackAt(12.5, 12.5));
  // Margin and outside are white.
  EXPECT_FALSE(b.IsBlackAt(-30, -30));
  EXPECT_FALSE(b.IsBlackAt(1000, 0));
}

}  // namespace
}  // namespace pickplace::cell
