#include "fist/training/window_sampler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "fist/common/error.h"
#include "fist/common/test_support.h"

namespace fist {
namespace {

// Rows carry their own identity: observation (row, episode, 0.25 * row), action (row + 0.5, -row),
// so a copied window shows exactly which rows it came from.
Dataset dataset_with_episodes(const std::vector<int64_t>& lengths) {
  int64_t rows = 0;
  for (auto l : lengths) rows += l;
  Dataset data;
  data.observations = Array2D(rows, 3);
  data.actions = Array2D(rows, 2);
  data.rewards.assign(static_cast<size_t>(rows), 0.0);
  data.terminals.assign(static_cast<size_t>(rows), 0);
  data.timeouts.assign(static_cast<size_t>(rows), 0);
  int64_t t = 0;
  for (size_t e = 0; e < lengths.size(); ++e) {
    for (int64_t k = 0; k < lengths[e]; ++k, ++t) {
      data.observations.at(t, 0) = static_cast<double>(t);
      data.observations.at(t, 1) = static_cast<double>(e);
      data.observations.at(t, 2) = 0.25 * static_cast<double>(t);
      data.actions.at(t, 0) = static_cast<double>(t) + 0.5;
      data.actions.at(t, 1) = -static_cast<double>(t);
    }
    data.terminals[static_cast<size_t>(t - 1)] = 1;
  }
  return data;
}

std::vector<int64_t> expected_starts(const std::vector<Episode>& episodes, int64_t horizon) {
  std::vector<int64_t> starts;
  for (const auto& e : episodes)
    for (int64_t t = e.begin; t + horizon < e.end; ++t) starts.push_back(t);
  return starts;
}

TEST(WindowSampler, EnumeratesExactlyTheStartsInsideEpisodes) {
  // Lengths 5 (too short for H=10), 11 (one start), 12 (two), 30 (twenty).
  const Dataset data = dataset_with_episodes({5, 11, 12, 30});
  const auto episodes = split_episodes(data);
  ASSERT_EQ(episodes.size(), 4u);
  const WindowSampler sampler(data, episodes, {10, WindowSampling::UniformWindow});
  EXPECT_EQ(sampler.episodes().size(), 3u);  // the 5-row episode is skipped
  ASSERT_EQ(sampler.window_count(), 1 + 2 + 20);
  const auto expected = expected_starts(episodes, 10);
  for (int64_t i = 0; i < sampler.window_count(); ++i) EXPECT_EQ(sampler.window_start(i), expected[i]) << i;
  EXPECT_EQ(expected.front(), 5);         // first row of the 11-row episode
  EXPECT_EQ(expected.back(), 5 + 11 + 12 + 19);  // L - H - 1 inside the last episode
  expect_error([&] { sampler.window_start(23); }, {"window index 23", "outside [0, 23)"});
}

TEST(WindowSampler, CopiedWindowHoldsHPlusOneStatesAndHActions) {
  const Dataset data = dataset_with_episodes({40});
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow});
  std::vector<float> states(static_cast<size_t>(sampler.state_floats())),
      actions(static_cast<size_t>(sampler.action_floats()));
  ASSERT_EQ(states.size(), 11u * 3u);
  ASSERT_EQ(actions.size(), 10u * 2u);
  sampler.copy_window(7, states.data(), actions.data());
  for (int k = 0; k <= 10; ++k) {
    EXPECT_EQ(states[k * 3 + 0], 7.0f + k);
    EXPECT_EQ(states[k * 3 + 2], 0.25f * (7 + k));
  }
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(actions[k * 2 + 0], 7.5f + k);
    EXPECT_EQ(actions[k * 2 + 1], -(7.0f + k));
  }
}

void expect_batches_stay_inside_episodes(WindowSampling mode) {
  const Dataset data = dataset_with_episodes({13, 11, 3, 25, 10, 40});
  const WindowSampler sampler(data, split_episodes(data), {10, mode});
  Rng rng(5);
  const int64_t batch = 512;
  std::vector<float> states(static_cast<size_t>(batch * sampler.state_floats())),
      actions(static_cast<size_t>(batch * sampler.action_floats()));
  std::vector<int64_t> starts(static_cast<size_t>(batch));
  for (int round = 0; round < 4; ++round) {
    sampler.sample_batch(rng, batch, states.data(), actions.data(), starts.data());
    for (int64_t b = 0; b < batch; ++b) {
      const float* s = states.data() + b * sampler.state_floats();
      const float* a = actions.data() + b * sampler.action_floats();
      EXPECT_EQ(s[0], static_cast<float>(starts[b]));
      for (int k = 0; k <= 10; ++k) {
        EXPECT_EQ(s[k * 3 + 0], s[0] + k) << "rows must be consecutive";
        EXPECT_EQ(s[k * 3 + 1], s[1]) << "window crosses an episode boundary at start " << starts[b];
      }
      for (int k = 0; k < 10; ++k) EXPECT_EQ(a[k * 2 + 0], s[0] + k + 0.5f);
    }
  }
}

TEST(WindowSampler, UniformWindowBatchesNeverCrossEpisodes) {
  expect_batches_stay_inside_episodes(WindowSampling::UniformWindow);
}

TEST(WindowSampler, UniformEpisodeBatchesNeverCrossEpisodes) {
  expect_batches_stay_inside_episodes(WindowSampling::UniformEpisode);
}

TEST(WindowSampler, UniformWindowCoversEveryStartEvenly) {
  const Dataset data = dataset_with_episodes({14, 11, 30});
  const auto episodes = split_episodes(data);
  const WindowSampler sampler(data, episodes, {10, WindowSampling::UniformWindow});
  const auto expected = expected_starts(episodes, 10);
  const std::set<int64_t> valid(expected.begin(), expected.end());
  std::map<int64_t, int> hits;
  Rng rng(11);
  const int draws = 25 * 2000;
  for (int i = 0; i < draws; ++i) {
    const int64_t start = sampler.sample_start(rng);
    ASSERT_TRUE(valid.count(start)) << "invalid start " << start;
    ++hits[start];
  }
  ASSERT_EQ(hits.size(), valid.size());  // every valid start drawn
  const double mean = static_cast<double>(draws) / static_cast<double>(valid.size());  // 2000
  for (const auto& [start, count] : hits) EXPECT_NEAR(count, mean, 0.15 * mean) << start;  // ~7 sigma
}

TEST(WindowSampler, UniformEpisodeWeighsEpisodesEqually) {
  // Window counts 1, 5 and 30: uniform over windows would pick the last episode 30/36 of the time.
  const Dataset data = dataset_with_episodes({11, 15, 40});
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformEpisode});
  std::map<double, int> per_episode;
  std::set<int64_t> seen;
  Rng rng(3);
  const int draws = 30000;
  std::vector<float> s(static_cast<size_t>(sampler.state_floats())), a(static_cast<size_t>(sampler.action_floats()));
  for (int i = 0; i < draws; ++i) {
    const int64_t start = sampler.sample_start(rng);
    sampler.copy_window(start, s.data(), a.data());
    ++per_episode[s[1]];
    seen.insert(start);
  }
  ASSERT_EQ(per_episode.size(), 3u);
  for (const auto& [episode, count] : per_episode) EXPECT_NEAR(count, draws / 3.0, 0.05 * draws) << episode;
  EXPECT_EQ(static_cast<int64_t>(seen.size()), sampler.window_count());
}

TEST(WindowSampler, SameSeedSameBatchesOtherSeedOthers) {
  const Dataset data = dataset_with_episodes({50, 60, 70});
  for (auto mode : {WindowSampling::UniformWindow, WindowSampling::UniformEpisode}) {
    const WindowSampler sampler(data, split_episodes(data), {10, mode});
    auto draw = [&](uint64_t seed) {
      Rng rng(seed);
      std::vector<float> s(static_cast<size_t>(64 * sampler.state_floats())),
          a(static_cast<size_t>(64 * sampler.action_floats()));
      sampler.sample_batch(rng, 64, s.data(), a.data());
      return s;
    };
    EXPECT_EQ(draw(42), draw(42));
    EXPECT_NE(draw(42), draw(43));
  }
}

TEST(WindowSampler, RejectsDataWithoutAnyWindow) {
  const Dataset data = dataset_with_episodes({4, 10, 7});  // H=10 needs 11 rows
  expect_error([&] { WindowSampler(data, split_episodes(data), {10, WindowSampling::UniformWindow}); },
               {"no episode has the 11 rows", "horizon 10"});
  EXPECT_NO_THROW(WindowSampler(data, split_episodes(data), {9, WindowSampling::UniformWindow}));
  expect_error([&] { WindowSampler(data, {{0, 100}}, {2, WindowSampling::UniformWindow}); },
               {"episode [0, 100)", "outside the 21 rows"});
}

TEST(WindowSampler, SequentialCopyMatchesIndexOrder) {
  const Dataset data = dataset_with_episodes({12, 20});
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow});
  const int64_t n = sampler.window_count();
  std::vector<float> s(static_cast<size_t>(n * sampler.state_floats())), a(static_cast<size_t>(n * sampler.action_floats()));
  sampler.copy_windows(0, n, s.data(), a.data());
  for (int64_t i = 0; i < n; ++i) EXPECT_EQ(s[i * sampler.state_floats()], static_cast<float>(sampler.window_start(i)));
  expect_error([&] { sampler.copy_windows(1, n, s.data(), a.data()); },
               {"windows [1, " + std::to_string(n + 1) + ")", "outside [0, " + std::to_string(n) + ")"});
}

int64_t rows_in(const std::vector<Episode>& episodes) {
  int64_t n = 0;
  for (const auto& e : episodes) n += e.length();
  return n;
}

TEST(ValidationSplit, PartitionsRowsDeterministically) {
  const std::vector<Episode> episodes = {{0, 500}, {500, 5300}, {5300, 5400}, {5400, 9000}, {9000, 20000}};
  const auto split = split_for_validation(episodes, 0.1, 7, 1000);
  // Every row lands on exactly one side.
  std::vector<int> owner(20000, 0);
  for (const auto& e : split.train)
    for (int64_t t = e.begin; t < e.end; ++t) owner[static_cast<size_t>(t)] += 1;
  for (const auto& e : split.validation)
    for (int64_t t = e.begin; t < e.end; ++t) owner[static_cast<size_t>(t)] += 2;
  for (int64_t t = 0; t < 20000; ++t) ASSERT_TRUE(owner[static_cast<size_t>(t)] == 1 || owner[static_cast<size_t>(t)] == 2) << t;
  // About the asked fraction: at least it, at most one piece (1000 rows) more.
  const int64_t held = rows_in(split.validation);
  EXPECT_GE(held, 2000);
  EXPECT_LT(held, 3000);
  // Pieces never span two source episodes, and same-side neighbours are merged.
  for (const auto* side : {&split.train, &split.validation}) {
    for (size_t i = 0; i < side->size(); ++i) {
      const auto& e = (*side)[i];
      const auto source = std::find_if(episodes.begin(), episodes.end(),
                                       [&](const Episode& s) { return s.begin <= e.begin && e.end <= s.end; });
      EXPECT_NE(source, episodes.end()) << "[" << e.begin << ", " << e.end << ") spans episodes";
      if (i > 0) EXPECT_LE((*side)[i - 1].end, e.begin);
    }
  }
  for (size_t i = 1; i < split.train.size(); ++i)
    if (split.train[i - 1].end == split.train[i].begin)
      EXPECT_TRUE(std::any_of(episodes.begin(), episodes.end(), [&](const Episode& s) { return s.begin == split.train[i].begin; }))
          << "neighbouring training pieces of one episode were left unmerged";
  // Deterministic for a seed, different for another.
  const auto again = split_for_validation(episodes, 0.1, 7, 1000);
  ASSERT_EQ(again.validation.size(), split.validation.size());
  for (size_t i = 0; i < again.validation.size(); ++i) {
    EXPECT_EQ(again.validation[i].begin, split.validation[i].begin);
    EXPECT_EQ(again.validation[i].end, split.validation[i].end);
  }
  const auto other = split_for_validation(episodes, 0.1, 8, 1000);
  bool differs = other.validation.size() != split.validation.size();
  for (size_t i = 0; !differs && i < other.validation.size(); ++i) differs = other.validation[i].begin != split.validation[i].begin;
  EXPECT_TRUE(differs);
}

TEST(ValidationSplit, SplitsOneLongRolloutAndKeepsWholeDataWithoutFraction) {
  const std::vector<Episode> one = {{0, 100000}};
  const auto split = split_for_validation(one, 0.05, 1, 2000);
  EXPECT_FALSE(split.train.empty());
  EXPECT_FALSE(split.validation.empty());
  EXPECT_EQ(rows_in(split.train) + rows_in(split.validation), 100000);
  EXPECT_GE(rows_in(split.validation), 5000);
  EXPECT_LE(rows_in(split.validation), 7000);
  const auto none = split_for_validation(one, 0.0, 1);
  ASSERT_EQ(none.train.size(), 1u);
  EXPECT_TRUE(none.validation.empty());
  expect_error([&] { split_for_validation(one, 1.0, 1); }, {"validation fraction", "[0, 1)", "got 1.0"});
  expect_error([] { split_for_validation({{0, 500}}, 0.1, 1, 1000); },  // a single piece cannot be split
               {"single piece of 500 rows", "piece_rows"});
}

TEST(DistancePairSampler, PositiveIsHStepsLaterInTheSameEpisode) {
  const Dataset data = dataset_with_episodes({12, 30, 9, 50});
  const DistancePairSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow, PositiveOffset::Horizon});
  Rng rng(2);
  const int64_t n = 2000;
  std::vector<float> anchors(static_cast<size_t>(n * 3)), positives(static_cast<size_t>(n * 3));
  std::vector<int64_t> anchor_rows(static_cast<size_t>(n)), positive_rows(static_cast<size_t>(n));
  sampler.sample_pairs(rng, n, anchors.data(), positives.data(), anchor_rows.data(), positive_rows.data());
  for (int64_t i = 0; i < n; ++i) {
    EXPECT_EQ(positive_rows[i], anchor_rows[i] + 10);
    EXPECT_EQ(anchors[i * 3], static_cast<float>(anchor_rows[i]));
    EXPECT_EQ(positives[i * 3], static_cast<float>(positive_rows[i]));
    EXPECT_EQ(anchors[i * 3 + 1], positives[i * 3 + 1]) << "pair crosses an episode boundary";
  }
}

TEST(DistancePairSampler, UniformOffsetsSpanOneToH) {
  const Dataset data = dataset_with_episodes({15, 40});
  const DistancePairSampler sampler(data, split_episodes(data),
                                    {10, WindowSampling::UniformEpisode, PositiveOffset::UniformUpToHorizon});
  Rng rng(9);
  const int64_t n = 5000;
  std::vector<float> anchors(static_cast<size_t>(n * 3)), positives(static_cast<size_t>(n * 3));
  std::vector<int64_t> anchor_rows(static_cast<size_t>(n)), positive_rows(static_cast<size_t>(n));
  sampler.sample_pairs(rng, n, anchors.data(), positives.data(), anchor_rows.data(), positive_rows.data());
  std::map<int64_t, int> offsets;
  for (int64_t i = 0; i < n; ++i) {
    ++offsets[positive_rows[i] - anchor_rows[i]];
    EXPECT_EQ(anchors[i * 3 + 1], positives[i * 3 + 1]);
  }
  ASSERT_EQ(offsets.size(), 10u);
  EXPECT_EQ(offsets.begin()->first, 1);
  EXPECT_EQ(offsets.rbegin()->first, 10);
  for (const auto& [k, count] : offsets) EXPECT_NEAR(count, n / 10.0, 0.25 * n / 10.0) << k;
}

TEST(WindowSampling, NamesRoundTrip) {
  for (auto m : {WindowSampling::UniformWindow, WindowSampling::UniformEpisode})
    EXPECT_EQ(window_sampling_from_string(window_sampling_name(m)), m);
  for (auto o : {PositiveOffset::Horizon, PositiveOffset::UniformUpToHorizon})
    EXPECT_EQ(positive_offset_from_string(positive_offset_name(o)), o);
  expect_error([] { window_sampling_from_string("uniform"); }, {"window sampling 'uniform'", "window, episode"});
}

}  // namespace
}  // namespace fist
