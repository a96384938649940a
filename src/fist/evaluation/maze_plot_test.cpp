#include "fist/evaluation/maze_plot.h"
#include "fist/common/test_support.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <cstdio>

namespace fist {

// Reads back the pixel at qpos (x, y) of a picture drawn with `cell` pixels per cell and no title.
static uint32_t pixel_at(cairo_surface_t* s, double x, double y, int cell) {
  const int px = static_cast<int>((y + 0.7) * cell), py = static_cast<int>((x + 0.7) * cell);
  const unsigned char* data = cairo_image_surface_get_data(s);
  return *reinterpret_cast<const uint32_t*>(data + py * cairo_image_surface_get_stride(s) + px * 4) & 0xFFFFFF;
}

TEST(MazePlot, DrawsWallsFloorAndTrajectories) {
  const auto layout = MazeLayout::builtin("umaze");
  TrajectoryLayer layer{"path", {{{1, 1}, {1, 2}, {1, 3}}}, {1.0, 0.0, 0.0, 1.0}, 6.0, false};
  MazePlotOptions o;
  o.cell_pixels = 40;
  const std::string path = test_path("plot_test.png");
  render_maze_png(layout, {layer}, o, path);
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(s), 5 * 40);
  EXPECT_EQ(pixel_at(s, 1.0, 2.0, 40), 0xFF0000u);        // on the red path
  EXPECT_EQ(pixel_at(s, 0.0 - 0.2, 0.0 - 0.2, 40), 0x383D47u);  // wall cell (0, 0) centre
  EXPECT_NE(pixel_at(s, 3.0 - 0.2, 1.0 - 0.2, 40), 0xFF0000u);  // free floor away from the path
  cairo_surface_destroy(s);
  std::remove(path.c_str());
}

TEST(MazePlot, EpisodePathsSampleEpisodesEvenly) {
  Dataset d;
  d.observations = Array2D(10, 4);
  d.actions = Array2D(10, 2);
  for (int t = 0; t < 10; ++t) d.observations.at(t, 0) = t;
  const std::vector<Episode> episodes = {{0, 5}, {5, 10}};
  const auto paths = episode_paths(d, episodes, 1, 2);
  ASSERT_EQ(paths.size(), 1u);
  // Points 0, 2, 4 of the first episode (its last row, 4, is always included).
  ASSERT_EQ(paths[0].size(), 3u);
  EXPECT_EQ(paths[0].back()[0], 4.0);
  EXPECT_EQ(episode_paths(d, episodes, 5, 1).size(), 2u);
}

}  // namespace fist
