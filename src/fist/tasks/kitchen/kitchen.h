#pragma once
// The Kitchen (D4RL's Franka kitchen) on MuJoCo: the 7-joint arm with two fingers as position
// servos, driven by velocity actions relative to the last observed joint positions, with the
// kitchen's burners, switch, cabinets, microwave and kettle. Model, reset, control, observation
// noise and goal block follow D4RL (docs/design.md, Kitchen (planned)).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fist/common/rng.h"
#include "fist/envs/environment.h"
#include "fist/envs/offscreen_renderer.h"
#include "fist/tasks/kitchen/kitchen_subtasks.h"

struct mjModel_;
struct mjData_;

namespace fist {

// The compiled kitchen of a model folder in D4RL's layout (D4RL's `d4rl/kitchen/`); immutable,
// shared by every environment on it, since it takes about a second to compile.
class KitchenModel {
 public:
  static constexpr const char* kModelFile = "adept_envs/franka/assets/franka_kitchen_jntpos_act_ab.xml";
  static constexpr const char* kConfigFile = "adept_envs/franka/robot/franka_config.xml";
  static constexpr const char* kFolderVariable = "FIST_KITCHEN_MODEL_DIR";
  static constexpr int kRobotDofs = 9;  // 7 arm joints, 2 fingers
  static constexpr int kQpos = 30, kQvel = 29;

  // Loads `folder`; empty: the folder FIST_KITCHEN_MODEL_DIR names. Throws fist::Error naming the
  // file that is missing or does not load (with MuJoCo's message), or what in it is not the kitchen.
  explicit KitchenModel(const std::string& folder = "");
  ~KitchenModel();
  KitchenModel(const KitchenModel&) = delete;
  KitchenModel& operator=(const KitchenModel&) = delete;
  // FIST_KITCHEN_MODEL_DIR, or fist::Error saying to set it.
  static std::string default_folder();

  const mjModel_* model() const { return model_; }
  const std::string& folder() const { return folder_; }

  // The robot's limits from the config: a position target is clipped to [position_low,
  // position_high], a velocity to [velocity_low, velocity_high] (per joint).
  const std::array<double, kRobotDofs>& position_low() const { return position_low_; }
  const std::array<double, kRobotDofs>& position_high() const { return position_high_; }
  const std::array<double, kRobotDofs>& velocity_low() const { return velocity_low_; }
  const std::array<double, kRobotDofs>& velocity_high() const { return velocity_high_; }
  // The config's position noise amplitude per qpos element (robot, then objects), before D4RL's 0.1.
  const std::array<double, kQpos>& noise_amplitude() const { return noise_amplitude_; }

  int handle_site(KitchenSubtask id) const { return handle_sites_[static_cast<size_t>(id)]; }
  int end_effector_site() const { return end_effector_site_; }

 private:
  std::string folder_;
  mjModel_* model_ = nullptr;
  std::array<double, kRobotDofs> position_low_{}, position_high_{}, velocity_low_{}, velocity_high_{};
  std::array<double, kQpos> noise_amplitude_{};
  std::array<int, 7> handle_sites_{};
  int end_effector_site_ = -1;
};

class Kitchen final : public Environment {
 public:
  static constexpr int kRobotDofs = KitchenModel::kRobotDofs;
  static constexpr int kQpos = KitchenModel::kQpos, kQvel = KitchenModel::kQvel;
  static constexpr int kObservationSize = 2 * kQpos;  // noisy qpos (30), goal block (30)
  static constexpr int kSubsteps = 40;                // mj_steps per control step (12.5 Hz)
  // The camera render() and the frame pictures (kitchen_render.h) look through: beside and above
  // the robot, at the stove, the cabinets and the microwave.
  static RenderCamera camera();
  static constexpr double kActionScale = 2.0;         // velocity = 2 a
  // Observed qpos = qpos + kNoiseRatio x the config's pos_noise_amp x U(-1, 1), element by element
  // as D4RL applies it: +-0.01 on the robot; on the objects +-5e-5 (knobs and burners 11-16),
  // +-0.01 (hinge doors, microwave, kettle quaternion w, x, y) and +-0.0005 elsewhere.
  static constexpr double kNoiseRatio = 0.1;
  // D4RL's fixed reset (9 robot, then 21 object coordinates), not the model's keyframe.
  static const std::array<double, kQpos> kInitQpos;

  // `goal`: the sub-tasks whose goals fill the observation's goal block.
  explicit Kitchen(std::shared_ptr<const KitchenModel> model,
                   std::vector<KitchenSubtask> goal = kitchen_default_goal());
  ~Kitchen() override;
  Kitchen(const Kitchen&) = delete;
  Kitchen& operator=(const Kitchen&) = delete;

  int observation_size() const override { return kObservationSize; }
  int action_size() const override { return kRobotDofs; }
  void action_range(double* low, double* high) const override {  // step() clips to [-1, 1]
    for (int k = 0; k < action_size(); ++k) low[k] = -1.0, high[k] = 1.0;
  }
  // A start is qpos (30) then qvel (29).
  int start_size() const override { return kQpos + kQvel; }
  // Seeds the observation noise stream (the next reset_to draws from it).
  void seed_episode(uint64_t seed) override { rng_.seed_with(seed); }
  // Puts qpos and qvel, zero solver warm start, and draws a noisy observation (continuing this
  // environment's random stream).
  void reset_to(const double* start) override;
  // Seeds the noise stream, then resets to kInitQpos at rest (D4RL's reset).
  void reset(uint64_t seed);
  // kInitQpos at rest, continuing the noise stream.
  void reset();
  // Velocity action: clip a to [-1, 1]; velocity 2a within the velocity limits; position target =
  // last observed robot qpos + velocity * (40 timesteps), within the position limits; 40 mj_steps;
  // then a new noisy observation. A non-finite element counts as 0. Never allocates.
  void step(const double* action) override;
  // The noisy qpos drawn when the current state was entered, then the goal block.
  void observation(double* out) const override;

  // qpos (30), qvel (29), act (na), ctrl (9), qacc_warmstart (29), observed qpos (30), then the
  // noise generator (10: four 64-bit words as 32-bit halves, has-spare flag, spare), so a restored
  // state steps and observes bit-exactly as the original would.
  std::vector<double> state() const override;
  void set_state(const std::vector<double>& state) override;
  bool render(int width, int height, uint8_t* rgb) override;
  double step_seconds() const override;
  size_t state_size() const;

  void set_goal(std::vector<KitchenSubtask> goal);
  const std::vector<KitchenSubtask>& goal() const { return goal_; }

  // The simulator's own (noise-free) coordinates.
  const double* qpos() const;
  const double* qvel() const;
  // The position target the last step sent to the servos (the servos' ctrlrange still applies).
  const double* position_target() const;
  // World positions of a site, of a sub-task's handle site, of the end effector (current state;
  // recomputes the kinematics in this environment's data, so not concurrently with a step).
  std::array<double, 3> site_position(int site) const;
  std::array<double, 3> handle_position(KitchenSubtask id) const { return site_position(model_->handle_site(id)); }
  std::array<double, 3> end_effector_position() const { return site_position(model_->end_effector_site()); }

  const std::shared_ptr<const KitchenModel>& model() const { return model_; }
  const mjData_* data() const { return data_; }
  Rng& rng() { return rng_; }

 private:
  void observe();

  std::shared_ptr<const KitchenModel> model_;
  mjData_* data_ = nullptr;
  std::vector<KitchenSubtask> goal_;
  std::array<double, kQpos> goal_block_{};
  std::array<double, kQpos> observed_{};  // the noisy qpos of the current state
  std::array<double, kQpos> noise_{};     // kNoiseRatio x the config's amplitudes
  Rng rng_;
  std::unique_ptr<OffscreenRenderer> renderer_;  // made at the first render()
};

// A start (qpos, then qvel) at D4RL's reset, at rest, with each of the arm's 7 joints moved by
// U(-noise, noise), drawn from `rng` joint by joint and clipped to the joint's position limits;
// the fingers and the objects stay as at the reset. Throws fist::Error unless noise >= 0.
std::vector<double> kitchen_perturbed_start(const KitchenModel& model, double noise, Rng& rng);
// D4RL's reset at rest in the same layout (the start kitchen_perturbed_start moves).
std::vector<double> kitchen_reset_start();

}  // namespace fist
