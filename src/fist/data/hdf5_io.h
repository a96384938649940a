#pragma once
// Reading and writing offline datasets stored as HDF5, in the two layouts users bring:
//
//  * D4RL (flat): observations (N x S), actions (N x A), rewards, terminals, timeouts (N or N x 1)
//    and optional infos/<name> datasets (N rows, 1-D or 2-D).
//  * Minari (per episode): groups episode_<id>, each with observations (T+1 rows), actions (T),
//    rewards, terminations, truncations (T) and an optional infos group.
//
// Both load into fist::Dataset's flat layout. Every failure throws fist::Error naming the file and
// the key at fault; HDF5's own error printing is silenced while these functions run.
#include <string>

#include "fist/data/dataset.h"

namespace fist {

struct ReadOptions {
  // infos can be large (qpos, qvel, goals) and are not needed for training; skip them when false.
  bool load_infos = true;
};

struct WriteOptions {
  bool gzip = false;   // chunked + shuffle + deflate; readable by any HDF5 / h5py
  int gzip_level = 4;  // 0..9
};

// Loads a D4RL-layout file. Values may be stored as float32/float64, integers or bools; flags
// (terminals, timeouts) count any nonzero value as 1. A missing `timeouts` key reads as all zeros
// (some published files lack it). `precision` is taken from how `observations` is stored.
Dataset read_d4rl(const std::string& path, const ReadOptions& options = {});

// Writes a D4RL-layout file atomically (temporary file, then rename). Observations and actions
// are stored with `data.precision` (float32 rounds each value to float). Rewards and infos use it
// too, except that under float32 an array holding a value float32 cannot represent exactly is
// stored as float64: published D4RL files pair float32 observations with float64 infos, and a
// rewrite must not lose them. Terminals and timeouts are stored as h5py's bool type (an int8 enum
// FALSE=0/TRUE=1), shape (N); rewards (N); infos (N, C). With gzip, arrays are chunked.
// Reading the file back gives a Dataset equal to `data` (bit-exact) whenever its observations and
// actions are representable in `data.precision` (always, for data read from a file).
void write_d4rl(const std::string& path, const Dataset& data, const WriteOptions& options = {});

// Loads a Minari-layout file and flattens it. Episodes are taken in numeric id order. Each episode
// contributes rows 0..T-1: its final observation is dropped, because a flat row pairs a state with
// the action taken in it and no action follows the final state. terminals = terminations,
// timeouts = truncations, and the last row of each episode is forced to end it (timeouts = 1
// unless it is terminal) so that episodes stay apart after flattening. Infos with T+1 rows are cut
// to T the same way; nested info groups become names like "a/b". Dict or tuple observation and
// action spaces (stored as groups) are rejected.
Dataset read_minari(const std::string& path, const ReadOptions& options = {});

enum class DatasetLayout { D4RL, Minari };

// Detects the layout: a top-level `observations` dataset means D4RL, `episode_*` groups mean
// Minari, and top-level actions/rewards/terminals without observations still mean D4RL (so that
// reading reports the missing key); anything else is an error listing the top-level keys found.
DatasetLayout detect_layout(const std::string& path);

// Loads either layout (see detect_layout). A Minari dataset directory (holding
// data/main_data.hdf5) is accepted in place of the file.
Dataset read_dataset(const std::string& path, const ReadOptions& options = {});

}  // namespace fist
