#include "fist/training/window_sampler.h"

#include <algorithm>
#include <numeric>

#include "fist/common/error.h"

namespace fist {
namespace {

void copy_rows(const Array2D& array, int64_t first_row, int64_t rows, float* out) {
  const double* in = array.row(first_row);
  const int64_t n = rows * array.cols;
  for (int64_t i = 0; i < n; ++i) out[i] = static_cast<float>(in[i]);
}

}  // namespace

const char* window_sampling_name(WindowSampling mode) {
  return mode == WindowSampling::UniformWindow ? "window" : "episode";
}

WindowSampling window_sampling_from_string(const std::string& name) {
  if (name == "window") return WindowSampling::UniformWindow;
  if (name == "episode") return WindowSampling::UniformEpisode;
  throw Error("window sampling '" + name + "' is not one of: window, episode");
}

WindowSampler::WindowSampler(const Dataset& data, const std::vector<Episode>& episodes, WindowSamplerOptions options)
    : data_(&data), options_(options) {
  if (options.horizon < 1) throw Error("window horizon must be >= 1, got " + std::to_string(options.horizon));
  if (data.actions.rows != data.observations.rows)
    throw Error("window sampler: dataset has " + std::to_string(data.observations.rows) + " observations but " +
                std::to_string(data.actions.rows) + " actions");
  cumulative_.push_back(0);
  for (const auto& e : episodes) {
    if (e.begin < 0 || e.end > data.size() || e.begin > e.end)
      throw Error("window sampler: episode [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
                  ") lies outside the " + std::to_string(data.size()) + " rows of the dataset");
    const int64_t windows = e.length() - options.horizon;  // starts begin..end-H-1
    if (windows < 1) continue;
    episodes_.push_back(e);
    cumulative_.push_back(cumulative_.back() + windows);
  }
  if (episodes_.empty())
    throw Error("window sampler: no episode has the " + std::to_string(options.horizon + 1) +
                " rows a window of horizon " + std::to_string(options.horizon) + " needs");
}

int64_t WindowSampler::window_start(int64_t index) const {
  if (index < 0 || index >= window_count())
    throw Error("window index " + std::to_string(index) + " outside [0, " + std::to_string(window_count()) + ")");
  const auto next = std::upper_bound(cumulative_.begin(), cumulative_.end(), index);
  const size_t e = static_cast<size_t>(next - cumulative_.begin()) - 1;
  return episodes_[e].begin + (index - cumulative_[e]);
}

int64_t WindowSampler::sample_start(Rng& rng) const {
  if (options_.mode == WindowSampling::UniformWindow)
    return window_start(static_cast<int64_t>(rng.below(static_cast<uint64_t>(window_count()))));
  const size_t e = static_cast<size_t>(rng.below(episodes_.size()));
  const int64_t windows = cumulative_[e + 1] - cumulative_[e];
  return episodes_[e].begin + static_cast<int64_t>(rng.below(static_cast<uint64_t>(windows)));
}

void WindowSampler::copy_window(int64_t start, float* states, float* actions) const {
  copy_rows(data_->observations, start, horizon() + 1, states);
  copy_rows(data_->actions, start, horizon(), actions);
}

void WindowSampler::sample_batch(Rng& rng, int64_t batch_size, float* states, float* actions,
                                 int64_t* starts) const {
  for (int64_t b = 0; b < batch_size; ++b) {
    const int64_t start = sample_start(rng);
    if (starts) starts[b] = start;
    copy_window(start, states + b * state_floats(), actions + b * action_floats());
  }
}

void WindowSampler::copy_windows(int64_t first, int64_t count, float* states, float* actions) const {
  if (first < 0 || count < 0 || first + count > window_count())
    throw Error("windows [" + std::to_string(first) + ", " + std::to_string(first + count) + ") outside [0, " +
                std::to_string(window_count()) + ")");
  for (int64_t i = 0; i < count; ++i)
    copy_window(window_start(first + i), states + i * state_floats(), actions + i * action_floats());
}

EpisodeSplit split_for_validation(const std::vector<Episode>& episodes, double fraction, uint64_t seed,
                                  int64_t piece_rows) {
  if (!(fraction >= 0.0 && fraction < 1.0))
    throw Error("validation fraction must lie in [0, 1), got " + std::to_string(fraction));
  if (piece_rows < 1) throw Error("validation piece_rows must be >= 1, got " + std::to_string(piece_rows));
  EpisodeSplit split;
  if (fraction == 0.0) {
    split.train = episodes;
    return split;
  }
  struct Piece {
    Episode rows;
    size_t origin;  // index of the episode it was cut from
    bool validation = false;
  };
  std::vector<Piece> pieces;
  int64_t total_rows = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    for (int64_t b = episodes[i].begin; b < episodes[i].end; b += piece_rows)
      pieces.push_back({{b, std::min(b + piece_rows, episodes[i].end)}, i});
    total_rows += episodes[i].length();
  }
  if (pieces.size() < 2)
    throw Error("cannot hold out a validation fraction: the data forms a single piece of " +
                std::to_string(total_rows) + " rows (lower piece_rows)");
  std::vector<size_t> order(pieces.size());
  std::iota(order.begin(), order.end(), size_t{0});
  Rng rng(seed);
  for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  const double target = fraction * static_cast<double>(total_rows);
  int64_t held_out = 0;
  // The last piece in shuffled order always stays in training, so training is never empty.
  for (size_t k = 0; k + 1 < order.size() && static_cast<double>(held_out) < target; ++k) {
    pieces[order[k]].validation = true;
    held_out += pieces[order[k]].rows.length();
  }
  for (size_t i = 0; i < pieces.size(); ++i) {
    auto& side = pieces[i].validation ? split.validation : split.train;
    const bool joins_previous = i > 0 && pieces[i - 1].origin == pieces[i].origin &&
                                pieces[i - 1].validation == pieces[i].validation;
    if (joins_previous)
      side.back().end = pieces[i].rows.end;
    else
      side.push_back(pieces[i].rows);
  }
  return split;
}

const char* positive_offset_name(PositiveOffset offset) {
  return offset == PositiveOffset::Horizon ? "horizon" : "uniform";
}

PositiveOffset positive_offset_from_string(const std::string& name) {
  if (name == "horizon") return PositiveOffset::Horizon;
  if (name == "uniform") return PositiveOffset::UniformUpToHorizon;
  throw Error("positive offset '" + name + "' is not one of: horizon, uniform");
}

DistancePairSampler::DistancePairSampler(const Dataset& data, const std::vector<Episode>& episodes,
                                         PairSamplerOptions options)
    : windows_(data, episodes, WindowSamplerOptions{options.horizon, options.mode}), offset_(options.offset) {}

void DistancePairSampler::sample_pairs(Rng& rng, int64_t count, float* anchors, float* positives,
                                       int64_t* anchor_rows, int64_t* positive_rows) const {
  const auto& observations = windows_.data().observations;
  const int64_t dim = observations.cols;
  const int64_t horizon = windows_.horizon();
  for (int64_t i = 0; i < count; ++i) {
    const int64_t anchor = windows_.sample_start(rng);
    const int64_t offset =
        offset_ == PositiveOffset::Horizon ? horizon : 1 + static_cast<int64_t>(rng.below(static_cast<uint64_t>(horizon)));
    copy_rows(observations, anchor, 1, anchors + i * dim);
    copy_rows(observations, anchor + offset, 1, positives + i * dim);
    if (anchor_rows) anchor_rows[i] = anchor;
    if (positive_rows) positive_rows[i] = anchor + offset;
  }
}

}  // namespace fist
