#include "fist/envs/maze_layout.h"

#include <cmath>
#include <cstdio>
#include <deque>
#include <map>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace {

const std::map<std::string, std::string>& builtin_layouts() {
  static const std::map<std::string, std::string> layouts = {
      {"large",
       "############\\#OOOO#OOOOO#\\#O##O#O#O#O#\\#OOOOOO#OOO#\\#O####O###O#\\"
       "#OO#O#OOOOO#\\##O#O#O#O###\\#OO#OOO#OGO#\\############"},
      {"left-blocked",
       "############\\#OOOO#O#####\\#O##O#O#####\\#OOOOOO#####\\#O####O#####\\"
       "#OO#O#OOO###\\##O#O#O#O###\\#OO#OOO#OGO#\\############"},
      {"right-blocked",
       "############\\#OOOO#OOOOO#\\#O##O#O#O#O#\\#OOOOOO#OOG#\\#O####O#####\\"
       "#OO#O#O#####\\##O#O#O#####\\#OO#OOO#####\\############"},
      {"bottom-blocked",
       "############\\#OOOO#OOOOO#\\#O##O#O#O#O#\\#OOOOOO#OOO#\\######O###O#\\"
       "####O#OOOOO#\\####O#O#O###\\####OOO#OGO#\\############"},
      {"medium", "########\\#OO##OO#\\#OO#OOO#\\##OOO###\\#OO#OOO#\\#O#OO#O#\\#OOO#OG#\\########"},
      {"umaze", "#####\\#GOO#\\###O#\\#OOO#\\#####"},
  };
  return layouts;
}

std::string position(int row, int col) {
  return "row " + std::to_string(row) + ", column " + std::to_string(col);
}

}  // namespace

MazeLayout MazeLayout::parse(const std::string& text, const std::string& source) {
  std::vector<std::string> lines;
  std::string line;
  auto flush = [&]() {
    // Trim surrounding spaces and carriage returns; blank lines separate nothing.
    const auto b = line.find_first_not_of(" \t\r");
    const auto e = line.find_last_not_of(" \t\r");
    if (b != std::string::npos) lines.push_back(line.substr(b, e - b + 1));
    line.clear();
  };
  for (char c : text) {
    if (c == '\\' || c == '\n')
      flush();
    else
      line += c;
  }
  flush();
  if (lines.empty()) throw Error(source + ": the maze layout is empty");

  MazeLayout m;
  m.name_ = source;
  m.rows_ = static_cast<int>(lines.size());
  m.cols_ = static_cast<int>(lines[0].size());
  for (int i = 0; i < m.rows_; ++i) {
    if (static_cast<int>(lines[i].size()) != m.cols_)
      throw Error(source + ": row " + std::to_string(i) + " has " + std::to_string(lines[i].size()) +
                  " cells but row 0 has " + std::to_string(m.cols_) + " (a layout must be rectangular)");
    for (int j = 0; j < m.cols_; ++j) {
      const char c = lines[i][j];
      if (c != '#' && c != 'O' && c != 'G')
        throw Error(source + ": " + position(i, j) + ": unexpected character '" + std::string(1, c) +
                    "' (expected '#' wall, 'O' free or 'G' goal)");
      const bool border = i == 0 || j == 0 || i == m.rows_ - 1 || j == m.cols_ - 1;
      if (border && c != '#')
        throw Error(source + ": " + position(i, j) + ": the outer border must be walls ('#'), found '" +
                    std::string(1, c) + "'");
      m.cells_.push_back(c);
      if (c != '#') m.free_cells_.push_back({i, j});
    }
  }
  if (m.free_cells_.empty()) throw Error(source + ": the maze layout has no free cell ('O' or 'G')");
  // Every free cell must reach every other: data and demos drive toward goals drawn among them.
  std::vector<char> seen(m.cells_.size(), 0);
  std::vector<MazeCell> queue = {m.free_cells_.front()};
  seen[static_cast<size_t>(m.free_cells_.front().row * m.cols_ + m.free_cells_.front().col)] = 1;
  for (size_t q = 0; q < queue.size(); ++q) {
    const MazeCell c = queue[q];
    const MazeCell next[4] = {{c.row + 1, c.col}, {c.row - 1, c.col}, {c.row, c.col + 1}, {c.row, c.col - 1}};
    for (const MazeCell& n : next) {
      const size_t k = static_cast<size_t>(n.row * m.cols_ + n.col);
      if (m.is_free(n) && !seen[k]) {
        seen[k] = 1;
        queue.push_back(n);
      }
    }
  }
  if (queue.size() != m.free_cells_.size())
    for (const MazeCell& c : m.free_cells_)
      if (!seen[static_cast<size_t>(c.row * m.cols_ + c.col)])
        throw Error(source + ": free cells " + position(m.free_cells_.front().row, m.free_cells_.front().col) +
                    " and " + position(c.row, c.col) + " cannot reach each other (every free cell must be connected)");
  return m;
}

MazeLayout MazeLayout::from_file(const std::string& path) { return parse(read_text_file(path), path); }

MazeLayout MazeLayout::builtin(const std::string& name) {
  const auto& layouts = builtin_layouts();
  const auto it = layouts.find(name);
  if (it == layouts.end()) {
    std::string known;
    for (const auto& n : builtin_names()) known += (known.empty() ? "" : ", ") + n;
    throw Error("unknown maze layout '" + name + "' (built in: " + known + "; or give a layout file path)");
  }
  return parse(it->second, name);
}

std::vector<std::string> MazeLayout::builtin_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : builtin_layouts()) names.push_back(name);
  return names;
}

MazeLayout MazeLayout::resolve(const std::string& name_or_path) {
  if (builtin_layouts().count(name_or_path)) return builtin(name_or_path);
  if (name_or_path.find('/') != std::string::npos || name_or_path.find('.') != std::string::npos)
    return from_file(name_or_path);
  return builtin(name_or_path);  // throws with the list of known names
}

bool MazeLayout::is_wall(int row, int col) const {
  if (row < 0 || col < 0 || row >= rows_ || col >= cols_) return true;
  return cells_[static_cast<size_t>(row * cols_ + col)] == '#';
}

std::vector<MazeCell> MazeLayout::wall_cells() const {
  std::vector<MazeCell> walls;
  for (int i = 0; i < rows_; ++i)
    for (int j = 0; j < cols_; ++j)
      if (is_wall(i, j)) walls.push_back({i, j});
  return walls;
}

MazeCell MazeLayout::cell_of(double x, double y) {
  return {static_cast<int>(std::nearbyint(x)), static_cast<int>(std::nearbyint(y))};
}

MazeCell MazeLayout::free_cell_of(double x, double y, const std::string& what) const {
  char point[96];
  std::snprintf(point, sizeof point, "(%g, %g)", x, y);
  // On the doubles first: rounding a NaN or a huge value to int is undefined.
  const double row = std::nearbyint(x), col = std::nearbyint(y);
  if (!(row >= 0 && col >= 0 && row < rows_ && col < cols_))
    throw UsageError(what + " " + point + " lies outside the maze '" + name_ + "' (rows 0.." +
                     std::to_string(rows_ - 1) + ", columns 0.." + std::to_string(cols_ - 1) + ")");
  const MazeCell c = cell_of(x, y);
  if (is_wall(c.row, c.col))
    throw UsageError(what + " " + point + " lies in a wall of the maze '" + name_ + "' (cell " +
                     std::to_string(c.row) + ", " + std::to_string(c.col) + ")");
  return c;
}

std::string MazeLayout::to_string() const {
  std::string s;
  for (int i = 0; i < rows_; ++i) {
    s.append(cells_.begin() + i * cols_, cells_.begin() + (i + 1) * cols_);
    s += '\n';
  }
  return s;
}

const MazeRegion& maze_region(const std::string& name) {
  static const std::vector<MazeRegion> regions = {
      {"left", "left-blocked", {3, 10}},
      {"right", "right-blocked", {7, 10}},
      {"bottom", "bottom-blocked", {7, 1}},
  };
  for (const auto& r : regions)
    if (r.name == name) return r;
  throw Error("unknown maze region '" + name + "' (expected left, right or bottom)");
}

std::vector<std::string> maze_region_names() { return {"left", "right", "bottom"}; }

namespace {
constexpr int kRouteMoves[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
}  // namespace

MazeRoutes::MazeRoutes(const MazeLayout& layout)
    : layout_(layout), cols_(layout.cols()), cells_(layout.rows() * layout.cols()) {
  distance_.assign(static_cast<size_t>(cells_) * cells_, -1);
  std::deque<MazeCell> queue;
  for (const auto& t : layout_.free_cells()) {
    int* dist = distance_.data() + static_cast<size_t>(index(t)) * cells_;
    dist[index(t)] = 0;
    queue.assign(1, t);
    while (!queue.empty()) {
      const MazeCell c = queue.front();
      queue.pop_front();
      for (const auto& m : kRouteMoves) {
        const MazeCell n{c.row + m[0], c.col + m[1]};
        if (layout_.is_free(n) && dist[index(n)] < 0) {
          dist[index(n)] = dist[index(c)] + 1;
          queue.push_back(n);
        }
      }
    }
  }
}

int MazeRoutes::distance(const MazeCell& from, const MazeCell& to) const {
  if (!layout_.is_free(from) || !layout_.is_free(to)) return -1;
  return distance_[static_cast<size_t>(index(to)) * cells_ + index(from)];
}

MazeCell MazeRoutes::next(const MazeCell& from, const MazeCell& to) const {
  const int left = distance(from, to);
  if (left <= 0) return from;
  for (const auto& m : kRouteMoves) {
    const MazeCell n{from.row + m[0], from.col + m[1]};
    if (layout_.is_free(n) && distance(n, to) == left - 1) return n;
  }
  return from;
}

std::vector<MazeTaskRegion> paper_maze_task_regions() {
  std::vector<MazeTaskRegion> regions;
  for (const auto& name : maze_region_names()) {
    const MazeRegion& r = maze_region(name);
    regions.push_back({r.name, MazeLayout::builtin(r.blocked_layout), r.target});
  }
  return regions;
}

void check_maze_task_regions(const std::string& task, const MazeLayout& maze, const std::vector<MazeTaskRegion>& regions) {
  if (regions.empty()) throw Error(task + ": no region");
  for (const auto& r : regions) {
    if (!maze.is_free(r.target))
      throw Error(task + ": region " + r.name + "'s target cell (" + std::to_string(r.target.row) + ", " +
                  std::to_string(r.target.col) + ") is not free in " + maze.name());
    if (r.data_layout.rows() != maze.rows() || r.data_layout.cols() != maze.cols())
      throw Error(task + ": region " + r.name + "'s data layout " + r.data_layout.name() + " is not the size of " +
                  maze.name());
  }
}

const MazeTaskRegion& find_maze_task_region(const std::string& task_name, const std::vector<MazeTaskRegion>& regions,
                                            const std::string& name) {
  std::string known;
  for (const auto& r : regions) {
    if (r.name == name) return r;
    known += (known.empty() ? "" : ", ") + r.name;
  }
  throw Error("unknown " + task_name + " region '" + name + "' (expected one of: " + known + ")");
}

}  // namespace fist
