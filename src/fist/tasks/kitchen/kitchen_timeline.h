#pragma once
// A per-sub-task timeline of Kitchen episodes, rendered with Cairo to PNG (the picture people
// want of kitchen data when no headless renderer is at hand): one row per episode, a grey bar for
// its length and, for each sub-task it completes, a coloured segment from where the previous one
// ended to where this one first counts as complete.
#include <string>
#include <vector>

#include "fist/tasks/kitchen/kitchen_data.h"

namespace fist {

struct KitchenTimelineOptions {
  std::string title;
  int max_episodes = 60;  // the first this many episodes are drawn
  int width = 1100;
};

// Throws fist::Error naming `path` when it cannot be written (written atomically).
void render_kitchen_timeline_png(const std::vector<KitchenEpisodeSummary>& episodes, const KitchenTimelineOptions& options,
                                 const std::string& path);

}  // namespace fist
