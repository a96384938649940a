#include "fist/envs/maze_layout.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "fist/common/error.h"
#include "fist/common/test_support.h"

namespace fist {

static std::string error_of(const std::string& text) {
  try {
    MazeLayout::parse(text, "test-maze");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MazeLayout, BuiltinLargeMatchesD4rl) {
  const auto m = MazeLayout::builtin("large");
  EXPECT_EQ(m.rows(), 9);
  EXPECT_EQ(m.cols(), 12);
  EXPECT_EQ(m.free_cells().size(), 46u);
  EXPECT_TRUE(m.is_free(7, 9));   // 'G'
  EXPECT_TRUE(m.is_wall(0, 0));
  EXPECT_TRUE(m.is_wall(-1, 3));  // outside counts as wall
  EXPECT_TRUE(m.is_free(1, 1));
  EXPECT_TRUE(m.is_wall(1, 5));
}

TEST(MazeLayout, EveryBuiltinParses) {
  // parse() refuses free cells that cannot reach each other, so every built-in is also connected.
  for (const auto& name : MazeLayout::builtin_names()) {
    const auto m = MazeLayout::builtin(name);
    EXPECT_GT(m.free_cells().size(), 0u) << name;
    EXPECT_EQ(MazeLayout::parse(m.to_string()).to_string(), m.to_string()) << name;
  }
  EXPECT_EQ(MazeLayout::builtin("umaze").rows(), 5);
  EXPECT_EQ(MazeLayout::builtin("medium").cols(), 8);
}

TEST(MazeLayout, BackslashAndNewlineFormsAgree) {
  const auto a = MazeLayout::parse("####\\#OG#\\####");
  const auto b = MazeLayout::parse("####\n#OG#\r\n####\n");
  EXPECT_EQ(a.to_string(), b.to_string());
  EXPECT_EQ(a.free_cells().size(), 2u);
}

TEST(MazeLayout, BlockedLayoutsBlockTheirRegionTarget) {
  const auto large = MazeLayout::builtin("large");
  for (const auto& name : maze_region_names()) {
    const auto& region = maze_region(name);
    const auto blocked = MazeLayout::builtin(region.blocked_layout);
    EXPECT_TRUE(large.is_free(region.target)) << name;
    EXPECT_TRUE(blocked.is_wall(region.target.row, region.target.col)) << name;
    // A blocked layout only removes cells: every free cell of it is free in LARGE.
    for (const auto& c : blocked.free_cells()) EXPECT_TRUE(large.is_free(c)) << name;
  }
  expect_error([] { maze_region("top"); }, {"unknown maze region 'top'", "left, right or bottom"});
}

TEST(MazeLayout, MalformedLayoutsNameThePosition) {
  EXPECT_NE(error_of("####\\#OX#\\####").find("row 1, column 2"), std::string::npos) << error_of("####\\#OX#\\####");
  EXPECT_NE(error_of("####\\#OX#\\####").find("'X'"), std::string::npos);
  EXPECT_NE(error_of("####\\#O#\\####").find("row 1 has 3 cells"), std::string::npos);
  EXPECT_NE(error_of("####\\OO##\\####").find("row 1, column 0"), std::string::npos);
  EXPECT_NE(error_of("####\\####").find("no free cell"), std::string::npos);
  EXPECT_NE(error_of("  \n ").find("empty"), std::string::npos);
  EXPECT_NE(error_of("####\\#OX#\\####").find("test-maze"), std::string::npos);
}

TEST(MazeLayout, DisconnectedFreeCellsAreRefused) {
  // Two rooms: row-major, the first free cell is (1, 1) and the first one it cannot reach is (1, 4).
  expect_error([] { MazeLayout::parse("######\\#OO#O#\\#O##O#\\######", "test-maze"); },
               {"test-maze", "row 1, column 1 and row 1, column 4", "cannot reach each other"});
  // Diagonal neighbours do not connect.
  expect_error([] { MazeLayout::parse("####\\#O##\\##O#\\####", "diagonal"); },
               {"diagonal", "row 1, column 1 and row 2, column 2", "cannot reach each other"});
}

TEST(MazeLayout, LoadsUserFilesAndRejectsUnknownNames) {
  const std::string path = test_path("my_maze.txt");
  {
    std::ofstream f(path);
    f << "#####\n#OOO#\n#O#O#\n#####\n";
  }
  const auto m = MazeLayout::resolve(path);
  EXPECT_EQ(m.rows(), 4);
  EXPECT_EQ(m.free_cells().size(), 5u);
  std::remove(path.c_str());
  try {
    MazeLayout::resolve("largest");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left-blocked"), std::string::npos);
  }
  expect_error([] { MazeLayout::resolve("/no/such/maze.txt"); }, {"cannot read", "'/no/such/maze.txt'"});
}

TEST(MazeLayout, CellOfRoundsLikeD4rl) {
  EXPECT_EQ(MazeLayout::cell_of(2.4, 3.6), (MazeCell{2, 4}));
  EXPECT_EQ(MazeLayout::cell_of(0.8, 1.2), (MazeCell{1, 1}));
}

}  // namespace fist
