#pragma once
// An offline dataset in D4RL's flat layout: N rows, row t holding the observation s_t, the action
// a_t taken in it, the reward, and whether the episode ends after this row (terminal: the task
// ended; timeout: the episode was cut). Values are held as double so that float32 and float64
// files both round-trip exactly; `precision` remembers how the file stores them.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fist {

enum class Precision { Float32, Float64 };
// "float32" or "float64"; anything else is an error naming the text.
Precision parse_precision(const std::string& text);

// A row-major 2-D array (rows x cols) of doubles; cols == 1 for per-row scalars.
struct Array2D {
  int64_t rows = 0;
  int64_t cols = 0;
  std::vector<double> values;

  Array2D() = default;
  Array2D(int64_t r, int64_t c) : rows(r), cols(c), values(static_cast<size_t>(r * c), 0.0) {}
  double* row(int64_t i) { return values.data() + i * cols; }
  const double* row(int64_t i) const { return values.data() + i * cols; }
  double& at(int64_t i, int64_t j) { return values[static_cast<size_t>(i * cols + j)]; }
  double at(int64_t i, int64_t j) const { return values[static_cast<size_t>(i * cols + j)]; }
  bool operator==(const Array2D& o) const { return rows == o.rows && cols == o.cols && values == o.values; }
};

// One source of observation columns: a key of a dictionary observation (Minari's "observation",
// "achieved_goal", nested ones as "desired_goal/kettle") and how many columns it fills.
struct ObservationPart {
  std::string key;
  int64_t columns = 0;
  bool operator==(const ObservationPart& o) const { return key == o.key && columns == o.columns; }
};

struct Dataset {
  Array2D observations;  // N x S
  Array2D actions;       // N x A
  std::vector<double> rewards;     // N
  std::vector<uint8_t> terminals;  // N, 0 or 1
  std::vector<uint8_t> timeouts;   // N, 0 or 1
  std::map<std::string, Array2D> infos;  // infos/<name>, N rows each (e.g. goal, qpos, qvel)
  Precision precision = Precision::Float32;

  // Minari extras (docs/data.md). Empty when the file does not hold them (D4RL files).
  // The keys a dictionary observation was flattened from, in column order (their widths add up to S).
  std::vector<ObservationPart> observation_keys;
  // The observation after each episode's last action, one row per episode as split_episodes(*this)
  // lists them: Minari stores it, and writing the Minari layout needs it.
  Array2D final_observations;
  // Minari's dataset_id, from metadata.json.
  std::string dataset_id;

  int64_t size() const { return observations.rows; }
  int64_t observation_dim() const { return observations.cols; }
  int64_t action_dim() const { return actions.cols; }

  // Reserves room for `rows` rows in every array (columns must already be set).
  void reserve(int64_t rows);
  // Throws fist::Error naming `source` and the key at fault when the arrays disagree in length,
  // flags are not 0/1, or a value is NaN/Inf.
  void validate(const std::string& source) const;
  // Compares the rows and precision; the Minari extras above are compared on their own.
  bool operator==(const Dataset& o) const;
};

// Appends one episode's final observation (observation_dim values), rounded to the dataset's
// precision as its rows are.
void add_final_observation(Dataset& data, const double* observation);

// Half-open row range [begin, end) of one episode.
struct Episode {
  int64_t begin = 0;
  int64_t end = 0;
  int64_t length() const { return end - begin; }
};

struct EpisodeSplitOptions {
  bool on_terminals = true;
  bool on_timeouts = true;
  // When > 0: also split where consecutive positions (the first `position_dims` observation
  // values) jump by more than this Euclidean distance. Published D4RL files have unreliable
  // episode flags (maze2d timeouts mark goal hits, antmaze teleports), so this is offered.
  double position_jump = 0.0;
  int position_dims = 2;
};

// Splits the rows into episodes; the last episode ends at N even without a flag.
std::vector<Episode> split_episodes(const Dataset& data, const EpisodeSplitOptions& options = {});

// Copies rows of the given episodes into a new dataset (infos included), marking each episode's
// last row as a timeout unless it already ends with a terminal.
Dataset select_episodes(const Dataset& data, const std::vector<Episode>& episodes);

// Rows of all datasets in order; they must agree in dimensions, infos and precision.
Dataset concatenate(const std::vector<Dataset>& parts);

}  // namespace fist
