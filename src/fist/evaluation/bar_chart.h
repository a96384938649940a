#pragma once
// A grouped bar chart with error bars, rendered with Cairo to PNG: the results page's picture
// (one group per task, one bar per method, as the paper's figure 4).
#include <string>
#include <vector>

namespace fist {

struct BarGroup {
  std::string label;
  std::vector<double> values;  // one per series; NaN leaves the slot empty
  std::vector<double> errors;  // half-heights of the error bars (same size as values, or empty)
};

struct BarChartOptions {
  std::string title;
  std::string y_label;
  std::vector<std::string> series;  // legend entries, in the order of each group's values
  double y_min = 0.0, y_max = 1.0;
  int width = 1100, height = 520;
};

// Throws fist::Error naming `path` when a group's sizes do not match the series or the file
// cannot be written (written atomically).
void render_bar_chart_png(const std::vector<BarGroup>& groups, const BarChartOptions& options, const std::string& path);

}  // namespace fist
