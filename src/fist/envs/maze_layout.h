#pragma once
// Maze layouts in D4RL's text form: rows separated by a backslash or a newline, '#' a wall, 'O' a
// free cell, 'G' the maze's goal cell (free). Shared by the maze tasks: in PointMaze row i is the x
// index and column j the y index (docs/design.md, PointMaze); AntMaze scales the grid by 4 with x
// along the columns (docs/design.md, AntMaze). Both line up with D4RL's datasets.
#include <string>
#include <vector>

namespace fist {

struct MazeCell {
  int row = 0;
  int col = 0;
  bool operator==(const MazeCell& o) const { return row == o.row && col == o.col; }
  bool operator!=(const MazeCell& o) const { return !(*this == o); }
};

class MazeLayout {
 public:
  // Parses a layout; `source` names it in errors, which give the row and column at fault.
  static MazeLayout parse(const std::string& text, const std::string& source = "<layout>");
  static MazeLayout from_file(const std::string& path);
  // Built-in layouts: large, left-blocked, right-blocked, bottom-blocked, medium, umaze.
  static MazeLayout builtin(const std::string& name);
  static std::vector<std::string> builtin_names();
  // A built-in name, or else a path to a layout text file.
  static MazeLayout resolve(const std::string& name_or_path);

  const std::string& name() const { return name_; }
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  // Cells outside the grid count as walls.
  bool is_wall(int row, int col) const;
  bool is_free(int row, int col) const { return !is_wall(row, col); }
  bool is_free(const MazeCell& c) const { return is_free(c.row, c.col); }
  const std::vector<MazeCell>& free_cells() const { return free_cells_; }
  std::vector<MazeCell> wall_cells() const;
  // The cell a PointMaze position (qpos) lies in, as D4RL's controller rounds it.
  static MazeCell cell_of(double x, double y);
  // The cell of point (x, y) when it is a free cell of this maze; else fist::UsageError naming
  // `what` (e.g. "--target"), the point and whether it lies outside the maze or in a wall.
  MazeCell free_cell_of(double x, double y, const std::string& what) const;
  // The text form, rows separated by newlines.
  std::string to_string() const;

 private:
  std::string name_;
  int rows_ = 0, cols_ = 0;
  std::vector<char> cells_;  // row-major, '#', 'O' or 'G'
  std::vector<MazeCell> free_cells_;
};

// Shortest routes over a layout's free cells (4-connected), all pairs, by one breadth-first search
// per target: mazes are small.
class MazeRoutes {
 public:
  explicit MazeRoutes(const MazeLayout& layout);
  // Grid moves on a shortest route between two cells (-1 if either is a wall or unreachable).
  int distance(const MazeCell& from, const MazeCell& to) const;
  // The first cell after `from` on a shortest route to `to` (ties broken in D4RL's move order:
  // column -1, column +1, row -1, row +1); `from` itself when it is `to` or `to` is unreachable.
  MazeCell next(const MazeCell& from, const MazeCell& to) const;

 private:
  int index(const MazeCell& c) const { return c.row * cols_ + c.col; }
  MazeLayout layout_;
  int cols_ = 0, cells_ = 0;
  std::vector<int> distance_;  // distance_[to * cells_ + from]
};

// A few-shot task of the paper: skill data is collected in `blocked_layout`; demonstrations go
// to `target` (a cell inside the blocked part) in the unblocked LARGE maze.
struct MazeRegion {
  std::string name;            // left, right, bottom
  std::string blocked_layout;  // built-in layout name
  MazeCell target;
};
const MazeRegion& maze_region(const std::string& name);
std::vector<std::string> maze_region_names();

// A region of a maze task (PointMaze, AntMaze): its offline data is collected in `data_layout` (the
// maze with the region walled off); its demos go to `target`, a cell inside the region, in the
// task's maze.
struct MazeTaskRegion {
  std::string name;
  MazeLayout data_layout;
  MazeCell target;
};
// The paper's three regions of LARGE (maze_region()), with their blocked layouts.
std::vector<MazeTaskRegion> paper_maze_task_regions();
// Throws fist::Error naming `task` ("PointMaze task 'pointmaze'") and the region when there is no
// region, a target is not free in `maze`, or a data layout is not the size of `maze`.
void check_maze_task_regions(const std::string& task, const MazeLayout& maze, const std::vector<MazeTaskRegion>& regions);
// The region named `name`; throws fist::Error naming `task_name`'s known ones.
const MazeTaskRegion& find_maze_task_region(const std::string& task_name, const std::vector<MazeTaskRegion>& regions,
                                            const std::string& name);

}  // namespace fist
