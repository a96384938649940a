#pragma once
// The results page of the PointMaze comparison, generated from the result.json files that
// `fist reproduce pointmaze` leaves in each region's directory: the tables of pointmaze_results_markdown,
// a check of the paper's claims against our numbers (where they disagree, the page says so), and
// one PNG bar chart of the normalised score (2000 - length) / 2000, as the paper's figure 4.
#include <string>
#include <vector>

#include "fist/experiments/pointmaze_reproduction.h"

namespace fist {

// Reads the result.json of each region that has one (left, right, bottom order) under
// <budget_dir>/<region>/ (pointmaze_results_dir for the fine-tuning mode `finetune`).
// Throws fist::Error naming the file when one is unreadable or lacks the per-method results.
// `regions` empty: every region; otherwise only those (each must have its file).
std::vector<PointMazeRegionResult> read_pointmaze_results(const std::string& budget_dir,
                                                          const std::vector<std::string>& regions = {},
                                                          const std::string& finetune = "all");

// The page's markdown; `png_name` is the picture's file name as the page links it.
std::string pointmaze_report_markdown(const std::vector<PointMazeRegionResult>& results, const PointMazeBudget& budget,
                                      const std::string& png_name);
// The bar chart: one group per region, one bar per method (mean across seeds, error bar the std),
// from the demos' starts or the random starts.
void render_pointmaze_report_png(const std::vector<PointMazeRegionResult>& results, bool demo_starts,
                                 const std::string& path);

}  // namespace fist
