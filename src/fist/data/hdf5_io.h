#pragma once
// Reading and writing offline datasets stored as HDF5, in the two layouts users bring:
//
//  * D4RL (flat): observations (N x S), actions (N x A), rewards, terminals, timeouts (N or N x 1)
//    and optional infos/<name> datasets (N rows, 1-D or 2-D).
//  * Minari (per episode): groups episode_<id>, each with observations (T+1 rows; a group of
//    datasets for a dictionary observation), actions (T), rewards, terminations, truncations (T)
//    and an optional infos group; metadata.json beside the file (docs/data.md).
//
// Both load into fist::Dataset's flat layout. Every failure throws fist::Error naming the file and
// the key at fault; HDF5's own error printing is silenced while these functions run.
#include <string>
#include <vector>

#include "fist/data/dataset.h"

namespace fist {

struct ReadOptions {
  // infos can be large (qpos, qvel, goals) and are not needed for training; skip them when false.
  bool load_infos = true;
  // Minari dictionary observations: the keys to flatten, in column order ("observation",
  // "achieved_goal"; a nested key as "desired_goal/kettle"; a key naming a group takes every
  // dataset under it in name order). Empty: default_observation_keys. An error for a file whose
  // observations are one array.
  std::vector<std::string> observation_keys;
};

enum class DatasetLayout { D4RL, Minari };

struct WriteOptions {
  bool gzip = false;   // chunked + shuffle + deflate; readable by any HDF5 / h5py
  int gzip_level = 4;  // 0..9
  DatasetLayout layout = DatasetLayout::D4RL;  // write_dataset's choice
  // ---- the Minari layout (write_minari) ----
  // metadata.json's dataset_id; empty: the folder's name, with "-v0" added unless it ends in -v<N>.
  std::string dataset_id;
  // action_space's bounds, one value per action column; empty: unbounded.
  std::vector<double> action_low, action_high;
  // Data without final observations (D4RL files) can still be written: each episode's last
  // row becomes its final observation and its last action is dropped (one-row episodes go).
  bool drop_last_step = false;
};

// The keys a dictionary observation is flattened from when none are chosen, given the names at
// the top of an episode's observations group and metadata.json's dataset_id. Chosen so that
// D4RL's datasets in Minari give D4RL's flat observation where one exists:
//  * D4RL/antmaze/*: achieved_goal, observation (the ant's qpos then qvel, D4RL's 29 values);
//  * D4RL/pointmaze/*: observation (position and velocity, D4RL's 4 values);
//  * D4RL/kitchen/*: observation (Minari's 59 values: the robot's and the objects' qpos and qvel;
//    D4RL's 60, qpos and a goal block, have no Minari counterpart);
//  * otherwise a goal-conditioned observation: observation, then desired_goal when present;
//  * otherwise every top-level key in name order (Gymnasium's order for flattening a Dict space).
std::vector<std::string> default_observation_keys(const std::vector<std::string>& top_level_keys,
                                                  const std::string& dataset_id);

// Loads a D4RL-layout file. Values may be stored as float32/float64, integers or bools; flags
// (terminals, timeouts) count any nonzero value as 1. A missing `timeouts` key reads as all zeros
// (some published files lack it). `precision` is taken from how `observations` is stored. A
// `final_observations` key (episodes x S; fist's generators write it) gives final_observations.
Dataset read_d4rl(const std::string& path, const ReadOptions& options = {});

// Writes a D4RL-layout file atomically (temporary file, then rename). Observations and actions
// are stored with `data.precision` (float32 rounds each value to float). Rewards and infos use it
// too, except that under float32 an array holding a value float32 cannot represent exactly is
// stored as float64: published D4RL files pair float32 observations with float64 infos, and a
// rewrite must not lose them. Terminals and timeouts are stored as h5py's bool type (an int8 enum
// FALSE=0/TRUE=1), shape (N); rewards (N); infos (N, C); final_observations (E, S) when the data
// hold them (D4RL's readers pass unknown keys through). With gzip, arrays are chunked.
// Reading the file back gives a Dataset equal to `data` (bit-exact) whenever its observations and
// actions are representable in `data.precision` (always, for data read from a file).
void write_d4rl(const std::string& path, const Dataset& data, const WriteOptions& options = {});

// Loads a Minari-layout file and flattens it. Episodes are taken in numeric id order. Each episode
// contributes rows 0..T-1 and its final observation goes to `final_observations`, because a flat
// row pairs a state with the action taken in it and no action follows the final state.
// terminals = terminations, timeouts = truncations, and the last row of each episode is forced to
// end it (timeouts = 1 unless it is terminal) so that episodes stay apart after flattening. Infos
// with T+1 rows are cut to T the same way; nested info groups become names like "a/b". A
// dictionary observation is flattened from ReadOptions::observation_keys (recorded in
// `observation_keys`); dict or tuple action spaces are rejected. metadata.json, beside the file or
// one folder up, is read when present: total_episodes, total_steps and the spaces' widths must
// agree with the file, and its dataset_id is kept.
Dataset read_minari(const std::string& path, const ReadOptions& options = {});

// Detects the layout: a top-level `observations` dataset means D4RL, `episode_*` groups mean
// Minari, and top-level actions/rewards/terminals without observations still mean D4RL (so that
// reading reports the missing key); anything else is an error listing the top-level keys found.
DatasetLayout detect_layout(const std::string& path);

// Loads either layout (see detect_layout). A Minari dataset directory (holding
// data/main_data.hdf5) is accepted in place of the file.
Dataset read_dataset(const std::string& path, const ReadOptions& options = {});

// Writes Minari's layout into folder `dir`: dir/data/main_data.hdf5 (one episode_<i> group per
// episode, ids from 0, attributes id and total_steps; observations with the final one, T+1 rows,
// as a group of datasets when `data.observation_keys` says where the columns came from; actions;
// rewards as float64; terminations and truncations as bool; infos with T rows) and
// dir/data/metadata.json (total_episodes, total_steps, data_format, the spaces as Minari
// serialises them, dataset_id, minari_version, and fist_observation_keys, the column order).
// Needs `final_observations` unless `drop_last_step`. Each file is written atomically; reading the
// folder back gives `data` bit-exact, extras included, when
// each episode's last row has its terminal or timeout set (reading sets it).
void write_minari(const std::string& dir, const Dataset& data, const WriteOptions& options = {});

// write_d4rl or write_minari, as options.layout says.
void write_dataset(const std::string& path, const Dataset& data, const WriteOptions& options = {});

// Where a generator writes the dataset it calls `name` inside `dir`: dir/name.h5 in D4RL's layout,
// the folder dir/name in Minari's.
std::string dataset_path(const std::string& dir, const std::string& name, DatasetLayout layout);

}  // namespace fist
