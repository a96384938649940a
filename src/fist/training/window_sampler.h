#pragma once
// Sampling of training windows from an offline dataset (docs/design.md, Skill model and losses): a window starting at row t holds
// the H+1 states s_t..s_t+H and the H actions a_t..a_t+H-1, all inside one episode, so an episode
// of L rows offers the starts 0..L-H-1. Batches are written into caller-provided float32 buffers
// (row-major [B, H+1, S] and [B, H, A]) so that this header stays free of torch; see
// fist/training/batches.h for the tensor conveniences.
#include <cstdint>
#include <string>
#include <vector>

#include "fist/common/rng.h"
#include "fist/data/dataset.h"

namespace fist {

enum class WindowSampling {
  UniformWindow,   // every valid start equally likely (the authors' maze setting)
  UniformEpisode,  // a uniform episode (among those long enough), then a uniform start in it (kitchen)
};
const char* window_sampling_name(WindowSampling mode);
WindowSampling window_sampling_from_string(const std::string& name);  // "window" | "episode"

struct WindowSamplerOptions {
  int64_t horizon = 10;  // H: actions per window
  WindowSampling mode = WindowSampling::UniformWindow;
};

class WindowSampler {
 public:
  // `data` must outlive the sampler. Episodes shorter than H+1 rows are skipped; throws fist::Error
  // when no episode is long enough or an episode lies outside the data.
  WindowSampler(const Dataset& data, const std::vector<Episode>& episodes, WindowSamplerOptions options = {});

  int64_t horizon() const { return options_.horizon; }
  WindowSampling mode() const { return options_.mode; }
  int64_t state_dim() const { return data_->observation_dim(); }
  int64_t action_dim() const { return data_->action_dim(); }
  int64_t state_floats() const { return (horizon() + 1) * state_dim(); }  // per window
  int64_t action_floats() const { return horizon() * action_dim(); }      // per window
  const Dataset& data() const { return *data_; }

  // The episodes that offer at least one window, in the order given.
  const std::vector<Episode>& episodes() const { return episodes_; }
  // Number of valid starts over all episodes.
  int64_t window_count() const { return cumulative_.back(); }
  // The dataset row of valid start `index` in [0, window_count()); ascending within each episode.
  int64_t window_start(int64_t index) const;

  // One start row drawn according to the mode.
  int64_t sample_start(Rng& rng) const;
  // Copies the window beginning at dataset row `start` (which must be a valid start).
  void copy_window(int64_t start, float* states, float* actions) const;
  // Draws `batch_size` starts and copies their windows back to back; `starts`, when given, receives
  // the start rows.
  void sample_batch(Rng& rng, int64_t batch_size, float* states, float* actions, int64_t* starts = nullptr) const;
  // Copies windows with indices first..first+count-1 in order (deterministic passes, e.g. validation).
  void copy_windows(int64_t first, int64_t count, float* states, float* actions) const;

 private:
  const Dataset* data_;
  WindowSamplerOptions options_;
  std::vector<Episode> episodes_;
  std::vector<int64_t> cumulative_;  // cumulative_[e] = windows in episodes before e; size episodes+1
};

// A deterministic train/validation split that never lets a window straddle the two: episodes
// longer than `piece_rows` are cut into consecutive pieces of `piece_rows` rows (so that a dataset
// recorded as one long rollout can still be split), the pieces are shuffled with `seed`, and pieces
// go to validation until they hold at least `fraction` of all rows. Neighbouring pieces of one
// episode that end up on the same side are joined again, so the only windows lost are those that
// would cross a train/validation cut. Both lists come back in row order.
struct EpisodeSplit {
  std::vector<Episode> train;
  std::vector<Episode> validation;
};
EpisodeSplit split_for_validation(const std::vector<Episode>& episodes, double fraction, uint64_t seed,
                                  int64_t piece_rows = 2000);

// Pairs for the contrastive distance (docs/design.md, Contrastive distance): an anchor s_t and a positive s_t+k from the same
// episode, k = H or uniform in 1..H ("reachable"). Anchors are the window starts of horizon H, so
// s_t+H always exists; the sampling mode is the window sampler's.
enum class PositiveOffset { Horizon, UniformUpToHorizon };
const char* positive_offset_name(PositiveOffset offset);
PositiveOffset positive_offset_from_string(const std::string& name);  // "horizon" | "uniform"

struct PairSamplerOptions {
  int64_t horizon = 10;
  WindowSampling mode = WindowSampling::UniformWindow;
  PositiveOffset offset = PositiveOffset::Horizon;
};

class DistancePairSampler {
 public:
  DistancePairSampler(const Dataset& data, const std::vector<Episode>& episodes, PairSamplerOptions options = {});
  int64_t state_dim() const { return windows_.state_dim(); }
  const WindowSampler& windows() const { return windows_; }
  // Writes `count` anchors and positives ([count, S] each); the rows, when asked for, too.
  void sample_pairs(Rng& rng, int64_t count, float* anchors, float* positives, int64_t* anchor_rows = nullptr,
                    int64_t* positive_rows = nullptr) const;

 private:
  WindowSampler windows_;
  PositiveOffset offset_;
};

}  // namespace fist
