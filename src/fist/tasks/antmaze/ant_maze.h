#pragma once
// AntMaze (D4RL antmaze) on MuJoCo: D4RL's ant (the HIRO ant, not gym's) walking through a maze of
// wall boxes generated from a MazeLayout scaled by 4. Physics, coordinates, reset, observation and
// action scaling follow D4RL (docs/design.md, AntMaze), so antmaze datasets line up with it.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "fist/common/rng.h"
#include "fist/envs/environment.h"
#include "fist/envs/offscreen_renderer.h"
#include "fist/envs/maze_layout.h"

struct mjModel_;
struct mjData_;

namespace fist {

// Grid <-> world coordinates of the ant maze: cell (row i, column j) is centred at world
// (4 j - 4, 4 i - 4) (x runs along the columns; cell (1, 1) is the origin, where the ant starts).
struct AntMazeGrid {
  static constexpr double kScale = 4.0;
  static std::array<double, 2> centre(const MazeCell& c) {
    return {kScale * c.col - kScale, kScale * c.row - kScale};
  }
  // The cell a world position lies in (nearest centre).
  static MazeCell cell_of(double x, double y);
};

// The compiled MuJoCo model of one layout; immutable, shared by every environment on it.
class AntMazeModel {
 public:
  explicit AntMazeModel(const MazeLayout& layout);
  ~AntMazeModel();
  AntMazeModel(const AntMazeModel&) = delete;
  AntMazeModel& operator=(const AntMazeModel&) = delete;

  const mjModel_* model() const { return model_; }
  const MazeLayout& layout() const { return layout_; }
  // The MJCF text the model was compiled from.
  static std::string mjcf(const MazeLayout& layout);

 private:
  MazeLayout layout_;
  mjModel_* model_ = nullptr;
};

class AntMaze final : public Environment {
 public:
  static constexpr int kQpos = 15, kQvel = 14, kActions = 8;
  static constexpr double kSuccessRadius = 0.5;
  static constexpr double kActionScale = 30.0;  // actions in [-1, 1] -> motor torques in [-30, 30]
  static constexpr int kFrameSkip = 5;          // 5 physics steps of 0.02 s per step
  static constexpr double kStepSeconds = 0.1;
  // The torso's centre below this height (it stands at about 0.55-0.75) means the ant has fallen
  // over: on its back or side the torso sphere (radius 0.25) rests on the floor.
  static constexpr double kFallenHeight = 0.3;

  explicit AntMaze(const MazeLayout& layout);
  explicit AntMaze(std::shared_ptr<const AntMazeModel> model);
  ~AntMaze() override;
  AntMaze(const AntMaze&) = delete;
  AntMaze& operator=(const AntMaze&) = delete;

  int observation_size() const override { return kQpos + kQvel; }
  int action_size() const override { return kActions; }
  static constexpr double kActionLimit = 1.0;  // step() clips every action element to [-1, 1]
  void action_range(double* low, double* high) const override {
    for (int k = 0; k < action_size(); ++k) low[k] = -kActionLimit, high[k] = kActionLimit;
  }
  // A start is a full observation: qpos (15) then qvel (14).
  int start_size() const override { return kQpos + kQvel; }
  void reset_to(const double* start) override;
  // Clips the action to [-1, 1] (non-finite elements count as 0), scales it by 30 and runs 5
  // physics steps.
  void step(const double* action) override;
  using Environment::observation;
  // qpos (x, y, z, quaternion w x y z, hip_1, ankle_1, ..., hip_4, ankle_4), then qvel.
  void observation(double* out) const override;
  // qpos, qvel and the solver's warm start, so a restored state steps bit-exactly as the original.
  std::vector<double> state() const override;
  void set_state(const std::vector<double>& state) override;
  bool render(int width, int height, uint8_t* rgb) override;
  double step_seconds() const override;

  // D4RL's reset noise around the standing pose at (x, y): qpos0 + U(-0.1, 0.1) on every
  // coordinate (then x, y moved to the given point), qvel ~ N(0, 0.1^2).
  void reset_at(double x, double y, Rng& rng);
  // reset_at the origin (D4RL's evaluation start, cell (1, 1)).
  void reset(Rng& rng) { reset_at(0.0, 0.0, rng); }
  // reset_at a uniformly drawn free cell's centre + U(0, 1) per axis (D4RL's random start).
  void reset_in_random_cell(Rng& rng);

  std::array<double, 2> position() const;
  double torso_height() const;
  bool fallen() const { return torso_height() < kFallenHeight; }
  void set_target(double x, double y) { target_ = {x, y}; }
  const std::array<double, 2>& target() const { return target_; }
  double distance_to_target() const;
  bool success() const { return distance_to_target() <= kSuccessRadius; }

  const MazeLayout& layout() const { return model_->layout(); }
  const std::shared_ptr<const AntMazeModel>& model() const { return model_; }
  double time() const;

 private:
  std::shared_ptr<const AntMazeModel> model_;
  mjData_* data_ = nullptr;
  std::array<double, 2> target_{0.0, 0.0};
  std::unique_ptr<OffscreenRenderer> renderer_;  // made at the first render()
};

}  // namespace fist
