#include "fist/tasks/kitchen/kitchen_timeline.h"

#include <cairo.h>

#include <algorithm>
#include <memory>

#include "fist/evaluation/png_file.h"

namespace fist {

namespace {

// One colour per sub-task, in D4RL's element order.
constexpr double kColours[7][3] = {{0.84, 0.15, 0.16}, {0.58, 0.40, 0.74}, {0.89, 0.47, 0.76}, {0.17, 0.63, 0.17},
                                   {0.55, 0.34, 0.29}, {0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}};

}  // namespace

void render_kitchen_timeline_png(const std::vector<KitchenEpisodeSummary>& episodes, const KitchenTimelineOptions& o,
                                 const std::string& path) {
  const size_t n = std::min<size_t>(episodes.size(), static_cast<size_t>(std::max(o.max_episodes, 1)));
  int64_t longest = 1;
  for (size_t i = 0; i < n; ++i) longest = std::max(longest, episodes[i].length);
  const double left = 70, right = 30, top = 50, row = 12, legend = 60;
  const int height = static_cast<int>(top + row * static_cast<double>(n) + 40 + legend);
  const double plot_w = o.width - left - right;
  const auto x_of = [&](double step) { return left + plot_w * step / static_cast<double>(longest); };

  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, o.width, height), cairo_surface_destroy);
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> owned(cairo_create(surface.get()), cairo_destroy);
  cairo_t* cr = owned.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_font_size(cr, 15);
  cairo_move_to(cr, left, 28);
  cairo_show_text(cr, o.title.c_str());

  // Step grid every 50 steps.
  cairo_set_font_size(cr, 10);
  const double bottom = top + row * static_cast<double>(n);
  for (int64_t s = 0; s <= longest; s += 50) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, x_of(static_cast<double>(s)), top - 4);
    cairo_line_to(cr, x_of(static_cast<double>(s)), bottom + 4);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, x_of(static_cast<double>(s)) - 8, bottom + 16);
    cairo_show_text(cr, std::to_string(s).c_str());
  }
  cairo_move_to(cr, left + plot_w / 2 - 40, bottom + 30);
  cairo_show_text(cr, "control step (12.5 Hz)");

  for (size_t i = 0; i < n; ++i) {
    const auto& e = episodes[i];
    const double y = top + row * static_cast<double>(i);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_rectangle(cr, x_of(0), y + 2, x_of(static_cast<double>(e.length)) - x_of(0), row - 4);
    cairo_fill(cr);
    double from = 0;
    for (size_t k = 0; k < e.completed.size(); ++k) {
      const auto& c = kColours[static_cast<size_t>(e.completed[k]) % 7];
      const double to = static_cast<double>(e.completed_at[k]);
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      cairo_rectangle(cr, x_of(from), y + 1, std::max(2.0, x_of(to) - x_of(from)), row - 2);
      cairo_fill(cr);
      from = to;
    }
    if (i % 5 == 0) {
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
      cairo_move_to(cr, 12, y + row - 2);
      cairo_show_text(cr, ("ep " + std::to_string(i)).c_str());
    }
  }

  cairo_set_font_size(cr, 12);
  const auto& specs = kitchen_subtasks();
  for (size_t s = 0; s < specs.size(); ++s) {
    const double x = left + static_cast<double>(s % 4) * (plot_w / 4), y = bottom + 52 + 18.0 * static_cast<double>(s / 4);
    const auto& c = kColours[s];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_rectangle(cr, x, y - 10, 14, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, x + 20, y);
    cairo_show_text(cr, specs[s].name);
  }

  write_png_atomically(surface.get(), path);
}

}  // namespace fist
