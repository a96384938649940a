#include "fist/evaluation/maze_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "fist/evaluation/png_file.h"

namespace fist {
namespace {

// Pixel position of world (x, y): rows run down the picture and columns to the right, as the
// layout reads in text.
struct Frame {
  double scale, top;
  MazeGridFrame grid;
  double px(double x, double y) const { return (grid.col_x * x + grid.col_y * y + grid.col0 + 0.5) * scale; }
  double py(double x, double y) const { return top + (grid.row_x * x + grid.row_y * y + grid.row0 + 0.5) * scale; }
};

void star(cairo_t* cr, double cx, double cy, double r) {
  for (int k = 0; k < 10; ++k) {
    const double a = -M_PI / 2 + k * M_PI / 5;
    const double rr = (k % 2 == 0) ? r : r * 0.45;
    if (k == 0)
      cairo_move_to(cr, cx + rr * std::cos(a), cy + rr * std::sin(a));
    else
      cairo_line_to(cr, cx + rr * std::cos(a), cy + rr * std::sin(a));
  }
  cairo_close_path(cr);
}

}  // namespace

void render_maze_png(const MazeLayout& layout, const std::vector<TrajectoryLayer>& layers,
                     const MazePlotOptions& options, const std::string& path) {
  const int s = std::max(8, options.cell_pixels);
  const int title_h = options.title.empty() ? 0 : 28;
  const int legend_rows = static_cast<int>(layers.size() + options.markers.size()) + (options.shaded_cells.empty() ? 0 : 1);
  const int legend_h = legend_rows == 0 ? 0 : 22 * legend_rows + 8;
  const int width = layout.cols() * s, height = title_h + layout.rows() * s + legend_h;
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> owned(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height), cairo_surface_destroy);
  cairo_surface_t* surface = owned.get();
  cairo_t* cr = cairo_create(surface);
  const Frame f{static_cast<double>(s), static_cast<double>(title_h), options.frame};

  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // Free floor and walls.
  for (int i = 0; i < layout.rows(); ++i)
    for (int j = 0; j < layout.cols(); ++j) {
      if (layout.is_wall(i, j))
        cairo_set_source_rgb(cr, 0.22, 0.24, 0.28);
      else
        cairo_set_source_rgb(cr, 0.96, 0.95, 0.91);
      cairo_rectangle(cr, j * s, title_h + i * s, s, s);
      cairo_fill(cr);
    }
  auto hatch = [&](double x0, double y0, double w, double h) {
    cairo_save(cr);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_set_source_rgb(cr, 0.93, 0.80, 0.78);
    cairo_fill_preserve(cr);
    cairo_clip(cr);
    cairo_set_source_rgba(cr, 0.75, 0.35, 0.3, 0.5);
    cairo_set_line_width(cr, 1.0);
    for (double d = -h; d < w; d += 8) {
      cairo_move_to(cr, x0 + d, y0 + h);
      cairo_line_to(cr, x0 + d + h, y0);
    }
    cairo_stroke(cr);
    cairo_restore(cr);
  };
  for (const auto& c : options.shaded_cells) hatch(c.col * s, title_h + c.row * s, s, s);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const auto& layer : layers) {
    cairo_set_source_rgba(cr, layer.rgba[0], layer.rgba[1], layer.rgba[2], layer.rgba[3]);
    cairo_set_line_width(cr, layer.line_width);
    for (const auto& p : layer.paths) {
      if (p.empty()) continue;
      cairo_move_to(cr, f.px(p[0][0], p[0][1]), f.py(p[0][0], p[0][1]));
      for (size_t k = 1; k < p.size(); ++k) cairo_line_to(cr, f.px(p[k][0], p[k][1]), f.py(p[k][0], p[k][1]));
      cairo_stroke(cr);
    }
    if (layer.mark_ends)
      for (const auto& p : layer.paths) {
        if (p.empty()) continue;
        cairo_arc(cr, f.px(p.front()[0], p.front()[1]), f.py(p.front()[0], p.front()[1]), layer.line_width * 2.2, 0, 2 * M_PI);
        cairo_fill(cr);
        cairo_arc(cr, f.px(p.back()[0], p.back()[1]), f.py(p.back()[0], p.back()[1]), layer.line_width * 2.5, 0, 2 * M_PI);
        cairo_stroke(cr);
      }
  }
  auto marker = [&](const PointMarkers& m, double cx, double cy) {
    const double r = s * 0.16;
    cairo_set_source_rgba(cr, m.rgba[0], m.rgba[1], m.rgba[2], m.rgba[3]);
    if (m.cross) {
      cairo_set_line_width(cr, 3.0);
      cairo_move_to(cr, cx - r, cy - r);
      cairo_line_to(cr, cx + r, cy + r);
      cairo_move_to(cr, cx - r, cy + r);
      cairo_line_to(cr, cx + r, cy - r);
      cairo_stroke(cr);
    } else {
      cairo_arc(cr, cx, cy, r * 0.8, 0, 2 * M_PI);
      cairo_fill(cr);
    }
  };
  for (const auto& m : options.markers)
    for (const auto& p : m.points) marker(m, f.px(p[0], p[1]), f.py(p[0], p[1]));
  for (const auto& t : options.targets) {
    star(cr, f.px(t[0], t[1]), f.py(t[0], t[1]), s * 0.3);
    cairo_set_source_rgb(cr, 0.95, 0.75, 0.1);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.3, 0.2, 0.0);
    cairo_set_line_width(cr, 1.5);
    cairo_stroke(cr);
  }
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  if (!options.title.empty()) {
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    // A title wider than a small maze's picture is set smaller rather than cut off.
    cairo_set_font_size(cr, 15);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, options.title.c_str(), &extents);
    if (extents.x_advance > width - 16)
      cairo_set_font_size(cr, std::max(7.0, 15.0 * (width - 16) / extents.x_advance));
    cairo_move_to(cr, 8, 19);
    cairo_show_text(cr, options.title.c_str());
  }
  double y = title_h + layout.rows() * s + 18;
  cairo_set_font_size(cr, 13);
  for (const auto& layer : layers) {
    cairo_set_source_rgba(cr, layer.rgba[0], layer.rgba[1], layer.rgba[2], 1.0);
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, 10, y - 4);
    cairo_line_to(cr, 40, y - 4);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, 48, y);
    const std::string text = layer.label + " (" + std::to_string(layer.paths.size()) + ")";
    cairo_show_text(cr, text.c_str());
    y += 22;
  }
  for (const auto& m : options.markers) {
    marker(m, 25, y - 4);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, 48, y);
    const std::string text = m.label + " (" + std::to_string(m.points.size()) + ")";
    cairo_show_text(cr, text.c_str());
    y += 22;
  }
  if (!options.shaded_cells.empty()) {
    hatch(10, y - 12, 30, 14);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, 48, y);
    cairo_show_text(cr, options.shaded_label.c_str());
  }
  cairo_destroy(cr);
  write_png_atomically(surface, path);
}

std::vector<Path2D> episode_paths(const Dataset& data, const std::vector<Episode>& episodes, size_t max_paths,
                                  int stride) {
  std::vector<Path2D> paths;
  if (episodes.empty() || max_paths == 0 || data.observation_dim() < 2) return paths;
  const size_t count = std::min(max_paths, episodes.size());
  stride = std::max(1, stride);
  for (size_t k = 0; k < count; ++k) {
    const Episode& e = episodes[k * episodes.size() / count];
    Path2D p;
    for (int64_t t = e.begin; t < e.end; t += stride) p.push_back({data.observations.at(t, 0), data.observations.at(t, 1)});
    if ((e.length() - 1) % stride != 0) p.push_back({data.observations.at(e.end - 1, 0), data.observations.at(e.end - 1, 1)});
    paths.push_back(std::move(p));
  }
  return paths;
}

void render_maze_rollouts_png(const MazeLayout& maze, const MazeLayout& data_layout, const std::array<double, 2>& target,
                              const Dataset& demos, const Rollouts& rollouts, size_t success_metric,
                              MazePlotOptions plot, const std::string& path) {
  const size_t S = static_cast<size_t>(rollouts.observation_size);
  std::vector<Path2D> paths;
  for (const auto& e : rollouts.episodes) {
    if (e.run != 0) continue;
    Path2D p;
    for (size_t k = 0; k + S <= e.observations.size(); k += S) p.push_back({e.observations[k], e.observations[k + 1]});
    paths.push_back(p);
  }
  plot.targets.push_back(target);
  for (const auto& c : maze.free_cells())
    if (data_layout.is_wall(c.row, c.col)) plot.shaded_cells.push_back(c);
  plot.shaded_label = "walled off in the offline data (" + data_layout.name() + ")";
  PointMarkers solved{"starts solved in every run", {}, {0.1, 0.45, 0.85, 1.0}, false};
  PointMarkers failed{"starts failed in some run", {}, {0.85, 0.1, 0.1, 1.0}, true};
  const auto means = per_start_means(rollouts, rollouts.summary.metrics.size());
  for (size_t k = 0; k < rollouts.starts.size(); ++k)
    (means[k].at(success_metric) >= 1.0 ? solved : failed).points.push_back({rollouts.starts[k][0], rollouts.starts[k][1]});
  plot.markers.insert(plot.markers.begin(), {solved, failed});
  render_maze_png(maze,
                  {{"demonstrations", episode_paths(demos, split_episodes(demos), 100), {0.85, 0.2, 0.15, 0.9}, 2.4, true},
                   {"rollouts (run 0)", paths, {0.1, 0.55, 0.3, 0.85}, 1.8, true}},
                  plot, path);
}

}  // namespace fist
