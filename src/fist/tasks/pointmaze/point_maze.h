#pragma once
// PointMaze (D4RL maze2d) on MuJoCo: a point mass with two slide joints pushed by two motors
// through a maze of wall boxes generated from a MazeLayout. Physics, coordinates, reset, clipping
// and the success test follow D4RL (docs/design.md, PointMaze), so D4RL maze2d datasets line up with it.
#include <array>
#include <memory>
#include <string>

#include "fist/common/rng.h"
#include "fist/envs/environment.h"
#include "fist/envs/offscreen_renderer.h"
#include "fist/envs/maze_layout.h"

struct mjModel_;
struct mjData_;

namespace fist {

// The compiled MuJoCo model of one layout; immutable, shared by every environment on it.
class PointMazeModel {
 public:
  explicit PointMazeModel(const MazeLayout& layout);
  ~PointMazeModel();
  PointMazeModel(const PointMazeModel&) = delete;
  PointMazeModel& operator=(const PointMazeModel&) = delete;

  const mjModel_* model() const { return model_; }
  const MazeLayout& layout() const { return layout_; }
  // The MJCF text the model was compiled from.
  static std::string mjcf(const MazeLayout& layout);

 private:
  MazeLayout layout_;
  mjModel_* model_ = nullptr;
};

class PointMaze final : public Environment {
 public:
  static constexpr double kSuccessRadius = 0.5;
  static constexpr double kMaxSpeed = 5.0;

  explicit PointMaze(const MazeLayout& layout);
  explicit PointMaze(std::shared_ptr<const PointMazeModel> model);
  ~PointMaze() override;
  PointMaze(const PointMaze&) = delete;
  PointMaze& operator=(const PointMaze&) = delete;

  int observation_size() const override { return 4; }
  int action_size() const override { return 2; }
  static constexpr double kActionLimit = 1.0;  // step() clips every action element to [-1, 1]
  void action_range(double* low, double* high) const override {
    for (int k = 0; k < action_size(); ++k) low[k] = -kActionLimit, high[k] = kActionLimit;
  }
  int start_size() const override { return 4; }
  // Start (x, y, vx, vy).
  void reset_to(const double* start) override { reset_to(start[0], start[1], start[2], start[3]); }
  void step(const double* action) override;
  void observation(double* out) const override;
  // Seeds this environment's random stream, then resets to a random start state (D4RL's reset).
  void reset(uint64_t seed);
  // Within kSuccessRadius of the target (D4RL's test).
  bool success() const;
  // State: qpos (2), qvel (2), and the solver's warm start (2), so a restored state steps
  // bit-exactly as the original would.
  std::vector<double> state() const override;
  void set_state(const std::vector<double>& state) override;
  bool render(int width, int height, uint8_t* rgb) override;
  double step_seconds() const override;

  // Resets to a uniformly drawn free cell (+ U(-0.1, 0.1) per axis, qvel ~ N(0, 0.1^2)),
  // continuing this environment's random stream.
  void reset();
  // Places the point at qpos (x, y) with velocity (vx, vy).
  void reset_to(double x, double y, double vx = 0.0, double vy = 0.0);
  void set_target(double x, double y) { target_ = {x, y}; }
  const std::array<double, 2>& target() const { return target_; }
  std::array<double, 2> position() const;
  std::array<double, 2> velocity() const;
  double distance_to_target() const;

  const MazeLayout& layout() const { return model_->layout(); }
  const std::shared_ptr<const PointMazeModel>& model() const { return model_; }
  Rng& rng() { return rng_; }

 private:
  std::shared_ptr<const PointMazeModel> model_;
  mjData_* data_ = nullptr;
  std::array<double, 2> target_{0.0, 0.0};
  Rng rng_;
  std::unique_ptr<OffscreenRenderer> renderer_;  // made at the first render()
};

}  // namespace fist
