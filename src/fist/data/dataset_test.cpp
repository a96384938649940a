#include "fist/data/dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/data/dataset_summary.h"

namespace fist {
namespace {

// A dataset whose observations are (x, y) positions, with one action column equal to the row index.
Dataset positions_dataset(const std::vector<std::pair<double, double>>& xy, std::vector<uint8_t> terminals = {},
                          std::vector<uint8_t> timeouts = {}) {
  const auto n = static_cast<int64_t>(xy.size());
  Dataset d;
  d.observations = Array2D(n, 2);
  d.actions = Array2D(n, 1);
  for (int64_t i = 0; i < n; ++i) {
    d.observations.at(i, 0) = xy[static_cast<size_t>(i)].first;
    d.observations.at(i, 1) = xy[static_cast<size_t>(i)].second;
    d.actions.at(i, 0) = static_cast<double>(i);
  }
  d.rewards.assign(static_cast<size_t>(n), 0.0);
  d.terminals = terminals.empty() ? std::vector<uint8_t>(static_cast<size_t>(n), 0) : std::move(terminals);
  d.timeouts = timeouts.empty() ? std::vector<uint8_t>(static_cast<size_t>(n), 0) : std::move(timeouts);
  return d;
}

// A straight walk of `n` rows in steps of 0.1 along x.
std::vector<std::pair<double, double>> walk(int n) {
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < n; ++i) xy.emplace_back(0.1 * i, 0.0);
  return xy;
}

std::vector<std::pair<int64_t, int64_t>> ranges(const std::vector<Episode>& episodes) {
  std::vector<std::pair<int64_t, int64_t>> out;
  for (const auto& e : episodes) out.emplace_back(e.begin, e.end);
  return out;
}

using Ranges = std::vector<std::pair<int64_t, int64_t>>;

TEST(DatasetSplit, EndsEpisodesOnTerminalsAndTimeouts) {
  const Dataset d = positions_dataset(walk(8), {0, 0, 1, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0});
  EXPECT_EQ(ranges(split_episodes(d)), (Ranges{{0, 3}, {3, 6}, {6, 8}}));  // last one ends at N unflagged
}

TEST(DatasetSplit, FlagsCanBeIgnored) {
  const Dataset d = positions_dataset(walk(8), {0, 0, 1, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0});
  EpisodeSplitOptions only_terminals;
  only_terminals.on_timeouts = false;
  EXPECT_EQ(ranges(split_episodes(d, only_terminals)), (Ranges{{0, 3}, {3, 8}}));
  EpisodeSplitOptions only_timeouts;
  only_timeouts.on_terminals = false;
  EXPECT_EQ(ranges(split_episodes(d, only_timeouts)), (Ranges{{0, 6}, {6, 8}}));
  EpisodeSplitOptions neither;
  neither.on_terminals = neither.on_timeouts = false;
  EXPECT_EQ(ranges(split_episodes(d, neither)), (Ranges{{0, 8}}));
}

TEST(DatasetSplit, FlagOnLastRowGivesNoEmptyEpisode) {
  const Dataset d = positions_dataset(walk(3), {0, 0, 1});
  EXPECT_EQ(ranges(split_episodes(d)), (Ranges{{0, 3}}));
  EXPECT_TRUE(split_episodes(positions_dataset({})).empty());
}

TEST(DatasetSplit, OnPositionJumps) {
  // A teleport between rows 3 and 4 (as in antmaze), nothing flagged.
  auto xy = walk(8);
  for (int i = 4; i < 8; ++i) xy[static_cast<size_t>(i)] = {5.0 + 0.1 * i, 3.0};
  const Dataset d = positions_dataset(xy);
  EXPECT_EQ(ranges(split_episodes(d)), (Ranges{{0, 8}}));  // off by default
  EpisodeSplitOptions jumps;
  jumps.position_jump = 1.0;
  EXPECT_EQ(ranges(split_episodes(d, jumps)), (Ranges{{0, 4}, {4, 8}}));
  jumps.position_jump = 100.0;
  EXPECT_EQ(ranges(split_episodes(d, jumps)), (Ranges{{0, 8}}));
}

TEST(DatasetSplit, JumpsUseEuclideanDistanceOverPositionDimsOnly) {
  // Steps of (0.3, 0.4): length 0.5 in (x, y).
  std::vector<std::pair<double, double>> xy = {{0, 0}, {0.3, 0.4}, {0.6, 0.8}};
  Dataset d = positions_dataset(xy);
  EpisodeSplitOptions jumps;
  jumps.position_jump = 0.49;
  EXPECT_EQ(split_episodes(d, jumps).size(), 3u);
  jumps.position_jump = 0.51;
  EXPECT_EQ(split_episodes(d, jumps).size(), 1u);
  // Only the first coordinate counted: steps of 0.3.
  jumps.position_dims = 1;
  jumps.position_jump = 0.31;
  EXPECT_EQ(split_episodes(d, jumps).size(), 1u);
  jumps.position_jump = 0.29;
  EXPECT_EQ(split_episodes(d, jumps).size(), 3u);
}

TEST(DatasetSplit, JumpsAndFlagsCombine) {
  auto xy = walk(6);
  xy[4] = {9, 9};
  xy[5] = {9.1, 9};
  const Dataset d = positions_dataset(xy, {0, 1, 0, 0, 0, 0});
  EpisodeSplitOptions jumps;
  jumps.position_jump = 1.0;
  EXPECT_EQ(ranges(split_episodes(d, jumps)), (Ranges{{0, 2}, {2, 4}, {4, 6}}));
}

TEST(DatasetSelect, CopiesRowsAndInfosAndMarksEpisodeEnds) {
  Dataset d = positions_dataset(walk(9), {0, 0, 1, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0, 0});
  d.precision = Precision::Float64;
  d.infos["goal"] = Array2D(9, 2);
  for (int64_t i = 0; i < 9; ++i) d.infos["goal"].at(i, 1) = 100.0 + i;
  for (int64_t i = 0; i < 9; ++i) d.rewards[static_cast<size_t>(i)] = 0.5 * i;

  // Episodes [0,3) (terminal), [6,9) (unflagged end), and a cut [3,5) of the middle one.
  const Dataset s = select_episodes(d, {{0, 3}, {6, 9}, {3, 5}});
  ASSERT_EQ(s.size(), 8);
  s.validate("selected");
  EXPECT_EQ(s.precision, Precision::Float64);
  EXPECT_EQ(s.observation_dim(), 2);
  const std::vector<double> source_rows = {0, 1, 2, 6, 7, 8, 3, 4};
  for (int64_t i = 0; i < 8; ++i) {
    EXPECT_EQ(s.actions.at(i, 0), source_rows[static_cast<size_t>(i)]);
    EXPECT_EQ(s.infos.at("goal").at(i, 1), 100.0 + source_rows[static_cast<size_t>(i)]);
    EXPECT_EQ(s.rewards[static_cast<size_t>(i)], 0.5 * source_rows[static_cast<size_t>(i)]);
  }
  EXPECT_EQ(s.terminals, (std::vector<uint8_t>{0, 0, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(s.timeouts, (std::vector<uint8_t>{0, 0, 0, 0, 0, 1, 0, 1}));  // terminal ends keep timeout 0
  EXPECT_EQ(ranges(split_episodes(s)), (Ranges{{0, 3}, {3, 6}, {6, 8}}));
}

TEST(DatasetSelect, NoEpisodesGivesAnEmptyDatasetOfTheSameWidths) {
  Dataset d = positions_dataset(walk(4));
  d.infos["qpos"] = Array2D(4, 3);
  const Dataset s = select_episodes(d, {});
  EXPECT_EQ(s.size(), 0);
  EXPECT_EQ(s.observation_dim(), 2);
  EXPECT_EQ(s.action_dim(), 1);
  EXPECT_EQ(s.infos.at("qpos").cols, 3);
}

TEST(DatasetValidate, NamesTheKeyAtFault) {
  Dataset d = positions_dataset(walk(4));
  EXPECT_NO_THROW(d.validate("src"));
  Dataset ragged = d;
  ragged.timeouts.pop_back();
  try {
    ragged.validate("src.hdf5");
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("src.hdf5: key 'timeouts' has 3 rows"), std::string::npos) << e.what();
  }
  Dataset bad_flag = d;
  bad_flag.terminals[1] = 2;
  expect_error([&] { bad_flag.validate("src"); }, {"src: key 'terminals'", "must be 0 or 1", "row 1"});
  Dataset nan = d;
  nan.actions.at(2, 0) = std::numeric_limits<double>::quiet_NaN();
  expect_error([&] { nan.validate("src"); }, {"src: key 'actions'", "non-finite", "row 2, column 0"});
}

TEST(DatasetSummary, ReportsSizesEpisodesAndStatistics) {
  // x = 0, 0.1, ..., 0.5; y = 0; actions = row index 0..5; two episodes of 3.
  Dataset d = positions_dataset(walk(6), {0, 0, 1, 0, 0, 0});
  d.rewards = {0, 0, 1, 0, 0, 2};
  d.infos["goal"] = Array2D(6, 2);
  const std::vector<Episode> episodes = split_episodes(d);

  const nlohmann::json j = dataset_summary_json("data.hdf5", d, episodes);
  EXPECT_EQ(j["path"], "data.hdf5");
  EXPECT_EQ(j["rows"], 6);
  EXPECT_EQ(j["observation_dim"], 2);
  EXPECT_EQ(j["action_dim"], 1);
  EXPECT_EQ(j["precision"], "float32");
  EXPECT_EQ(j["terminals"], 1);
  EXPECT_EQ(j["timeouts"], 0);
  EXPECT_EQ(j["episodes"]["count"], 2);
  EXPECT_EQ(j["episodes"]["length"]["min"], 3.0);
  EXPECT_EQ(j["episodes"]["length"]["max"], 3.0);
  EXPECT_DOUBLE_EQ(j["rewards"]["sum"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j["rewards"]["mean"].get<double>(), 0.5);
  ASSERT_EQ(j["observations"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["observations"][0]["max"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["observations"][0]["mean"].get<double>(), 0.25);
  EXPECT_EQ(j["observations"][1]["min"], 0.0);
  EXPECT_DOUBLE_EQ(j["actions"][0]["mean"].get<double>(), 2.5);
  EXPECT_EQ(j["infos"]["goal"], 2);

  const std::string text = describe_dataset("data.hdf5", d, episodes);
  for (const char* part : {"data.hdf5", "rows:         6 (stored as float32)", "2 dimensions", "1 dimensions",
                           "episodes:     2, length min 3 / mean 3.0 / max 3", "1 terminals, 0 timeouts",
                           "goal (2)", "observations (per dimension)", "actions (per dimension)"})
    EXPECT_NE(text.find(part), std::string::npos) << "lacks: " << part << "\n" << text;
}

TEST(DatasetSummary, EmptyDatasetHasNullStatistics) {
  const Dataset d = positions_dataset({});
  const nlohmann::json j = dataset_summary_json("empty.hdf5", d, {});
  EXPECT_EQ(j["rows"], 0);
  EXPECT_TRUE(j["episodes"]["length"]["min"].is_null());
  EXPECT_TRUE(j["rewards"]["mean"].is_null());
  EXPECT_NE(describe_dataset("empty.hdf5", d, {}).find("episodes:     0"), std::string::npos);
}

}  // namespace
}  // namespace fist
