#include "fist/evaluation/bar_chart.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "fist/common/error.h"
#include "fist/evaluation/png_file.h"

namespace fist {
namespace {

// A qualitative palette that stays distinguishable for many series.
const double kPalette[][3] = {{0.20, 0.45, 0.75}, {0.85, 0.37, 0.20}, {0.30, 0.65, 0.35}, {0.60, 0.40, 0.75},
                              {0.90, 0.65, 0.15}, {0.45, 0.75, 0.85}, {0.75, 0.30, 0.50}, {0.55, 0.55, 0.55},
                              {0.65, 0.55, 0.30}, {0.15, 0.60, 0.60}, {0.90, 0.50, 0.60}, {0.35, 0.35, 0.60},
                              {0.70, 0.80, 0.35}, {0.45, 0.25, 0.20}, {0.10, 0.25, 0.40}, {0.95, 0.80, 0.45},
                              {0.50, 0.15, 0.35}, {0.60, 0.75, 0.60}};

}  // namespace

void render_bar_chart_png(const std::vector<BarGroup>& groups, const BarChartOptions& o, const std::string& path) {
  const size_t n = o.series.size();
  if (n == 0 || groups.empty()) throw Error(path + ": a bar chart needs at least one series and one group");
  for (const auto& g : groups)
    if (g.values.size() != n || (!g.errors.empty() && g.errors.size() != n))
      throw Error(path + ": group '" + g.label + "' has " + std::to_string(g.values.size()) + " values for " +
                  std::to_string(n) + " series");
  if (!(o.y_max > o.y_min)) throw Error(path + ": y_max must exceed y_min");

  const int legend_rows = static_cast<int>((n + 3) / 4);
  const double left = 70, right = 20, top = 50, bottom = 40 + 20.0 * legend_rows + 20;
  const double plot_w = o.width - left - right, plot_h = o.height - top - bottom;
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, o.width, o.height), cairo_surface_destroy);
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> owned(cairo_create(surface.get()), cairo_destroy);
  cairo_t* cr = owned.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  auto y_of = [&](double v) {
    const double t = (std::clamp(v, o.y_min, o.y_max) - o.y_min) / (o.y_max - o.y_min);
    return top + plot_h * (1.0 - t);
  };

  // Title, axis, grid with labels.
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_font_size(cr, 16);
  cairo_move_to(cr, left, 28);
  cairo_show_text(cr, o.title.c_str());
  cairo_set_font_size(cr, 11);
  for (int k = 0; k <= 5; ++k) {
    const double v = o.y_min + (o.y_max - o.y_min) * k / 5.0;
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, left, y_of(v));
    cairo_line_to(cr, left + plot_w, y_of(v));
    cairo_stroke(cr);
    char label[32];
    std::snprintf(label, sizeof label, "%.2f", v);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, left - 38, y_of(v) + 4);
    cairo_show_text(cr, label);
  }
  cairo_save(cr);
  cairo_move_to(cr, 18, top + plot_h / 2 + 60);
  cairo_rotate(cr, -M_PI / 2);
  cairo_show_text(cr, o.y_label.c_str());
  cairo_restore(cr);

  // Bars.
  const double group_w = plot_w / static_cast<double>(groups.size());
  const double bar_w = group_w * 0.8 / static_cast<double>(n);
  for (size_t g = 0; g < groups.size(); ++g) {
    const double x0 = left + g * group_w + group_w * 0.1;
    for (size_t s = 0; s < n; ++s) {
      const double v = groups[g].values[s];
      if (std::isnan(v)) continue;
      const auto& c = kPalette[s % (sizeof kPalette / sizeof kPalette[0])];
      const double x = x0 + s * bar_w;
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      cairo_rectangle(cr, x + 1, y_of(v), bar_w - 2, y_of(o.y_min) - y_of(v));
      cairo_fill(cr);
      if (!groups[g].errors.empty() && groups[g].errors[s] > 0) {
        const double e = groups[g].errors[s], xc = x + bar_w / 2;
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_set_line_width(cr, 1.2);
        cairo_move_to(cr, xc, y_of(v - e));
        cairo_line_to(cr, xc, y_of(v + e));
        cairo_move_to(cr, xc - bar_w / 4, y_of(v + e));
        cairo_line_to(cr, xc + bar_w / 4, y_of(v + e));
        cairo_move_to(cr, xc - bar_w / 4, y_of(v - e));
        cairo_line_to(cr, xc + bar_w / 4, y_of(v - e));
        cairo_stroke(cr);
      }
    }
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_font_size(cr, 13);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, groups[g].label.c_str(), &ext);
    cairo_move_to(cr, left + g * group_w + group_w / 2 - ext.width / 2, top + plot_h + 20);
    cairo_show_text(cr, groups[g].label.c_str());
  }

  // Legend, four entries a row.
  cairo_set_font_size(cr, 12);
  for (size_t s = 0; s < n; ++s) {
    const double x = left + (s % 4) * (plot_w / 4), y = top + plot_h + 45 + 20.0 * static_cast<double>(s / 4);
    const auto& c = kPalette[s % (sizeof kPalette / sizeof kPalette[0])];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_rectangle(cr, x, y - 10, 14, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, x + 20, y);
    cairo_show_text(cr, o.series[s].c_str());
  }

  write_png_atomically(surface.get(), path);
}

}  // namespace fist
