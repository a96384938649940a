#include "fist/tasks/kitchen/kitchen_data.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <unistd.h>

#include "fist/common/test_support.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/kitchen/kitchen.h"
#include "fist/tasks/kitchen/kitchen_dataset.h"
#include "fist/tasks/kitchen/kitchen_test_support.h"
#include "fist/tasks/kitchen/kitchen_render.h"
#include "fist/tasks/kitchen/kitchen_timeline.h"

namespace fist {
namespace {

namespace fs = std::filesystem;
using S = KitchenSubtask;

TEST(KitchenCombinations, AreTwentyFourDistinctFourSubtaskOrdersCoveringEverySubtaskAndThePapersTasks) {
  const auto& all = kitchen_combinations();
  ASSERT_EQ(all.size(), 24u);
  std::set<KitchenTask> distinct(all.begin(), all.end());
  EXPECT_EQ(distinct.size(), 24u);
  for (const auto& spec : kitchen_subtasks()) {
    const auto n = std::count_if(all.begin(), all.end(), [&](const KitchenTask& t) {
      return std::find(t.begin(), t.end(), spec.id) != t.end();
    });
    EXPECT_GE(n, 12) << spec.name;
  }
  for (const auto& t : all) {
    ASSERT_EQ(t.size(), 4u);
    EXPECT_EQ(std::set<S>(t.begin(), t.end()).size(), 4u) << kitchen_combination_name(t);
  }
  for (const auto& paper : kitchen_paper_tasks())
    EXPECT_TRUE(distinct.count(paper.order)) << paper.name;
}

// A tiny hand-made Kitchen dataset: one episode per entry, each row's qpos part at the reset with
// the listed sub-tasks' elements at their goals from row 2 on.
Dataset synthetic(const std::vector<std::pair<int, KitchenTask>>& episodes) {
  Dataset d;
  d.observations = Array2D(0, Kitchen::kObservationSize);
  d.actions = Array2D(0, Kitchen::kRobotDofs);
  d.infos["combination"] = Array2D(0, 1);
  for (const auto& [combination, done] : episodes) {
    for (int r = 0; r < 4; ++r) {
      std::vector<double> o(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end());
      o.resize(Kitchen::kObservationSize, 0.0);
      if (r >= 2)
        for (S s : done) {
          const auto& spec = kitchen_subtask(s);
          for (int k = 0; k < spec.count; ++k) o[static_cast<size_t>(spec.first + k)] = spec.goal[static_cast<size_t>(k)];
        }
      d.observations.values.insert(d.observations.values.end(), o.begin(), o.end());
      ++d.observations.rows;
      d.actions.values.resize(d.actions.values.size() + Kitchen::kRobotDofs, 0.0);
      ++d.actions.rows;
      d.infos["combination"].values.push_back(combination);
      ++d.infos["combination"].rows;
      d.rewards.push_back(0);
      d.terminals.push_back(r == 3);
      d.timeouts.push_back(0);
    }
  }
  return d;
}

TEST(KitchenData, FilterDropsEveryEpisodeWhoseCombinationHoldsTheExcludedSubtask) {
  const auto& all = kitchen_combinations();
  std::vector<std::pair<int, KitchenTask>> episodes;
  for (size_t c = 0; c < all.size(); ++c) episodes.push_back({static_cast<int>(c), {}});
  const Dataset data = synthetic(episodes);
  const Dataset kept = drop_kitchen_subtasks(data, {S::TopBurner}, "synthetic");
  const auto summaries = summarize_kitchen_episodes(kept, "kept");
  size_t expected = 0;
  for (const auto& t : all) expected += std::find(t.begin(), t.end(), S::TopBurner) == t.end() ? 1 : 0;
  EXPECT_EQ(summaries.size(), expected);
  for (const auto& s : summaries) {
    const auto& t = all[static_cast<size_t>(s.combination)];
    EXPECT_EQ(std::find(t.begin(), t.end(), S::TopBurner), t.end()) << kitchen_combination_name(t);
  }
}

TEST(KitchenData, FilterAlsoDropsAnEpisodeThatCompletesTheExcludedSubtaskByAccident) {
  // Combination 1 (microwave, bottom burner, light switch, slide cabinet) holds no kettle, but
  // the second episode moved the kettle to its goal on the way.
  const Dataset data = synthetic({{1, {S::Microwave}}, {1, {S::Microwave, S::Kettle}}});
  const auto kept = summarize_kitchen_episodes(drop_kitchen_subtasks(data, {S::Kettle}, "synthetic"), "kept");
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].completed, (KitchenTask{S::Microwave}));
}

TEST(KitchenData, WithoutCombinationTagsTheFilterGoesByTheSubtasksAnEpisodeCompletes) {
  Dataset data = synthetic({{-1, {S::Microwave, S::Kettle}}, {-1, {S::Microwave, S::TopBurner}}, {-1, {}}});
  data.infos.erase("combination");
  const Dataset kept = drop_kitchen_subtasks(data, {S::TopBurner}, "synthetic");
  const auto summaries = summarize_kitchen_episodes(kept, "kept");
  ASSERT_EQ(summaries.size(), 2u);
  EXPECT_EQ(summaries[0].completed, (KitchenTask{S::Microwave, S::Kettle}));
  EXPECT_TRUE(summaries[1].completed.empty());
}

TEST(KitchenData, SummaryListsSubtasksInTheOrderFirstCompleted) {
  const Dataset data = synthetic({{3, {S::SlideCabinet, S::Microwave}}});
  const auto s = summarize_kitchen_episodes(data, "synthetic");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].combination, 3);
  EXPECT_EQ(s[0].length, 4);
  // Both complete at row 2; ties are listed in D4RL's element order.
  EXPECT_EQ(s[0].completed, (KitchenTask{S::SlideCabinet, S::Microwave}));
  EXPECT_EQ(s[0].completed_at, (std::vector<int64_t>{2, 2}));
}

TEST(KitchenTimeline, DrawsOneRowPerEpisodeToAPng) {
  const Dataset data = synthetic({{0, {S::Microwave}}, {1, {S::Kettle, S::LightSwitch}}, {2, {}}});
  const auto summaries = summarize_kitchen_episodes(data, "synthetic");
  const fs::path png = fs::path(test_path("kitchen_timeline.png"));
  KitchenTimelineOptions o;
  o.title = "three episodes";
  render_kitchen_timeline_png(summaries, o, png.string());
  ASSERT_TRUE(fs::exists(png));
  // A PNG: its signature, then the IHDR chunk with the width and a height of one row per episode.
  std::ifstream in(png, std::ios::binary);
  unsigned char head[24];
  in.read(reinterpret_cast<char*>(head), sizeof head);
  EXPECT_EQ(head[1], 'P');
  EXPECT_EQ(head[2], 'N');
  const int width = head[16] << 24 | head[17] << 16 | head[18] << 8 | head[19];
  const int height = head[20] << 24 | head[21] << 16 | head[22] << 8 | head[23];
  EXPECT_EQ(width, o.width);
  EXPECT_EQ(height, 50 + 12 * 3 + 40 + 60);
  fs::remove(png);
  expect_error([&] { render_kitchen_timeline_png(summaries, o, "/proc/no/such/dir/t.png"); }, {"/proc/no/such/dir"});
}

TEST(KitchenRender, DrawsTheResetAndAnOpenedMicrowaveDifferently) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenFrame closed, opened;
  std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end(), closed.qpos.begin());
  opened = closed;
  opened.qpos[22] = -1.0;  // the microwave door
  const fs::path png = fs::path(test_path("kitchen_render.png"));
  KitchenRenderOptions o;
  o.width = 160;
  o.height = 120;
  render_kitchen_frames_png(model, {closed, opened}, o, png.string());
  cairo_surface_t* s = cairo_image_surface_create_from_png(png.string().c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(s), 320);
  const unsigned char* d = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  // The two frames differ (the door), and neither is one flat colour.
  int64_t differing = 0, distinct_left = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const uint32_t a = *reinterpret_cast<const uint32_t*>(d + y * stride + 4 * x);
      const uint32_t b = *reinterpret_cast<const uint32_t*>(d + y * stride + 4 * (x + 160));
      differing += a != b;
      distinct_left += a != *reinterpret_cast<const uint32_t*>(d);
    }
  cairo_surface_destroy(s);
  fs::remove(png);
  EXPECT_GT(differing, 100);
  EXPECT_GT(distinct_left, 5000);
}

TEST(KitchenData, WrongLayoutNamesTheFileAndTheKey) {
  Dataset d;
  d.observations = Array2D(3, 59);
  d.actions = Array2D(3, 9);
  expect_error([&] { check_kitchen_layout(d, "my_demos.h5"); }, {"my_demos.h5", "observations", "N x 60"});
  d.observations = Array2D(3, 60);
  d.actions = Array2D(3, 8);
  expect_error([&] { check_kitchen_layout(d, "my_demos.h5"); }, {"my_demos.h5", "actions", "N x 9"});
}

TEST(KitchenData, AnExpertEpisodeIsTaggedRewardedInOrderAndEndsInATerminal) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenEpisodeConfig config;
  config.model = model;
  const KitchenTask task = kitchen_combinations()[1];  // microwave, bottom burner, light switch, slide
  const Dataset d = generate_kitchen_episodes(task, 1, 4, config);
  d.validate("expert episode");
  ASSERT_GT(d.size(), 50);
  EXPECT_EQ(d.terminals.back(), 1);
  EXPECT_EQ(d.rewards.back(), 4.0);
  EXPECT_TRUE(std::is_sorted(d.rewards.begin(), d.rewards.end()));
  EXPECT_EQ(d.infos.at("combination").at(0, 0), 1.0);
  const auto s = summarize_kitchen_episodes(d, "expert episode");
  ASSERT_EQ(s.size(), 1u);
  ASSERT_GE(s[0].completed.size(), 4u);
  EXPECT_EQ(KitchenTask(s[0].completed.begin(), s[0].completed.begin() + 4), task);
  // The goal block is D4RL's default in every row.
  const auto goal = kitchen_goal_block(kitchen_default_goal());
  for (int k = 0; k < kKitchenQposSize; ++k) EXPECT_EQ(d.observations.at(d.size() - 1, 30 + k), goal[static_cast<size_t>(k)]);
}

// With start noise every episode's first state is the reset with only the 7 arm joints moved, each
// by at most the noise, differently per episode; without it, the reset itself.
TEST(KitchenData, StartNoiseMovesOnlyTheArmOfEachEpisodesFirstStateWithinTheNoise) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenEpisodeConfig config;
  config.model = model;
  config.max_steps = 2;  // the first states are what is checked
  const KitchenTask task = kitchen_paper_tasks()[0].order;
  const auto first_states = [&](const Dataset& d) {
    std::vector<std::vector<double>> out;
    const Array2D& qpos = d.infos.at("qpos");
    for (const Episode& e : split_episodes(d))
      out.emplace_back(qpos.row(e.begin), qpos.row(e.begin) + Kitchen::kQpos);
    return out;
  };
  // (The simulator's own coordinates: the arm's as at the reset; the kettle's quaternion as the
  // simulator keeps it.)
  const auto reset = first_states(generate_kitchen_episodes(task, 3, 5, config));
  ASSERT_EQ(reset.size(), 3u);
  for (const auto& q : reset) {
    EXPECT_EQ(q, reset.front());
    for (size_t j = 0; j < 9; ++j) EXPECT_EQ(q[j], Kitchen::kInitQpos[j]) << j;
  }

  config.start_noise = 0.2;
  const auto moved = first_states(generate_kitchen_episodes(task, 3, 5, config));
  ASSERT_EQ(moved.size(), 3u);
  for (const auto& q : moved) {
    double largest = 0;
    for (size_t j = 0; j < static_cast<size_t>(Kitchen::kQpos); ++j) {
      const double change = std::abs(q[j] - reset.front()[j]);
      if (j < 7) {
        EXPECT_LE(change, 0.2 + 1e-12) << "joint " << j;
        largest = std::max(largest, change);
      } else {
        EXPECT_EQ(change, 0.0) << "qpos " << j;
      }
    }
    EXPECT_GT(largest, 0.01);
  }
  EXPECT_NE(moved[0], moved[1]);
  EXPECT_EQ(first_states(generate_kitchen_episodes(task, 3, 5, config)), moved);

  config.start_noise = -0.1;
  expect_error([&] { generate_kitchen_episodes(task, 1, 5, config); }, {"start noise", ">= 0"});
}

TEST(KitchenDataset, AKilledRunKeepsItsShardsAndARerunMakesOnlyTheMissingOnes) {
  KITCHEN_MODEL_OR_SKIP(model);
  const fs::path dir = fs::path(test_path("kitchen_dataset"));
  fs::remove_all(dir);
  KitchenDatasetConfig c;
  c.episodes_per_combination = 1;
  c.demos = 1;
  c.workers = 2;
  c.episode.max_steps = 4;  // tiny episodes: this checks the files, not the expert
  c.episode.model = model;
  const auto first = generate_kitchen_dataset(dir.string(), c);
  EXPECT_EQ(first.shards_made, 24);
  const Dataset merged = read_d4rl((dir / "kitchen_data.h5").string());
  EXPECT_EQ(split_episodes(merged).size(), 24u);

  // As if killed after all but two shards: those two are made again, the rest kept, and the
  // merged file comes out the same.
  int removed = 0;
  for (const auto& e : fs::directory_iterator(dir / "shards"))
    if (e.path().extension() == ".h5" && removed < 2) {
      fs::remove(e.path());
      ++removed;
    }
  const auto second = generate_kitchen_dataset(dir.string(), c);
  EXPECT_EQ(second.shards_made, 2);
  EXPECT_EQ(second.shards_kept, 22);
  EXPECT_TRUE(read_d4rl((dir / "kitchen_data.h5").string()) == merged);
  for (int t = 1; t <= 4; ++t) {
    EXPECT_TRUE(fs::exists(dir / "pretrain" / ("task" + std::to_string(t) + ".h5")));
    EXPECT_TRUE(fs::exists(dir / "demos" / ("task" + std::to_string(t) + ".h5")));
  }

  // Other settings do not mix with these shards, the episodes' start noise among them.
  c.seed = 1;
  expect_error([&] { generate_kitchen_dataset(dir.string(), c); }, {(dir / "shards").string(), "other settings"});
  c.seed = 0;
  c.episode.start_noise = 0.1;
  expect_error([&] { generate_kitchen_dataset(dir.string(), c); }, {(dir / "shards").string(), "other settings"});
  fs::remove_all(dir);

  // With start noise the shards' episodes start away from the reset, the demos at it.
  c.combinations = 2;
  generate_kitchen_dataset(dir.string(), c);
  const Dataset data = read_d4rl((dir / "kitchen_data.h5").string());
  const Dataset demos = read_d4rl((dir / "demos" / "task1.h5").string());
  // (Observed joints carry noise of at most 0.01.)
  double data_change = 0, demo_change = 0;
  for (int j = 0; j < 7; ++j) {
    const double reset = Kitchen::kInitQpos[static_cast<size_t>(j)];
    data_change = std::max(data_change, std::abs(data.observations.at(0, j) - reset));
    demo_change = std::max(demo_change, std::abs(demos.observations.at(0, j) - reset));
  }
  EXPECT_GT(data_change, 0.02);
  EXPECT_LE(demo_change, 0.01 + 1e-9);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fist
