#pragma once
// A scripted expert for the Kitchen's seven sub-tasks (docs/design.md, Kitchen expert). It acts
// only through the environment's 9-d action, as a tele-operator would: each sub-task is a short
// script of gripper waypoints laid out from where the objects are now (so it works from the state
// the earlier sub-tasks left), followed by a moving set point at a chosen speed, turned into
// joint targets by KitchenArm. Variety as in human data: each episode draws its approach offsets,
// speeds, pauses and a small action noise from its own random stream.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "fist/common/rng.h"
#include "fist/tasks/kitchen/kitchen_arm.h"
#include "fist/tasks/kitchen/kitchen_subtasks.h"

namespace fist {

class Kitchen;

struct KitchenExpertOptions {
  double speed_low = 0.7, speed_high = 1.3;  // the episode's speed factor is drawn in this range
  double jitter = 0.012;                      // metres: approach waypoints are shifted by up to this
  double pause_probability = 0.08;            // chance of a pause after a waypoint
  int pause_max = 3;                          // steps
  double action_noise = 0.03;                 // N(0, sd^2) added to every action element
  int retries = 2;                            // a sub-task that did not complete is tried again (times)
};

struct KitchenWaypoint {
  GripperPose pose;
  double speed = 0.3;        // m/s of the set point (orientation turns at 8 rad per metre)
  double tolerance = 0.02;   // metres: reached when the end effector is this close
  int max_steps = 40;        // gives up on the waypoint after this many steps
  int pause = 0;             // steps to hold once reached
  // Part of the manipulation itself: also reached once the sub-task is complete with a margin
  // (distance below 0.6 of the completion radius), and then the rest of the manipulation is skipped.
  bool until_done = false;
  // If set, the waypoint's position is recomputed every step from the scene (e.g. a point pressed
  // into a swinging door's handle), so that the hand keeps contact however the door lags.
  std::function<std::array<double, 3>(const Kitchen&)> track;
};

class KitchenExpert {
 public:
  KitchenExpert(std::shared_ptr<const KitchenModel> model, KitchenExpertOptions options = {});

  // Starts an episode of `plan` (sub-tasks in order) from the environment's current state.
  void begin(const Kitchen& env, std::vector<KitchenSubtask> plan, uint64_t seed);
  // The next action (9) for the environment's current state.
  void act(const Kitchen& env, double* action);
  // True when every sub-task of the plan has been scripted through (done or given up).
  bool finished() const { return current_ >= plan_.size(); }
  // The sub-task being worked on (its index in the plan).
  size_t current() const { return current_; }

  // The arm posture the expert works in (its null-space target), reached joint by joint at the
  // start of an episode: every sub-task's waypoints are reachable from it.
  static const std::array<double, KitchenArm::kArmJoints>& working_posture();

  // The waypoints of a sub-task from the current state (exposed for tests and pictures).
  std::vector<KitchenWaypoint> script(const Kitchen& env, KitchenSubtask id);

 private:
  void start_subtask(const Kitchen& env);

  std::shared_ptr<const KitchenModel> model_;
  KitchenExpertOptions options_;
  KitchenArm arm_;
  Rng rng_;
  std::vector<KitchenSubtask> plan_;
  size_t current_ = 0;
  int attempts_ = 0;
  double speed_factor_ = 1.0;
  std::vector<KitchenWaypoint> waypoints_;
  size_t waypoint_ = 0;
  int steps_on_waypoint_ = 0, paused_ = 0;
  bool reached_ = false;
  bool reconfiguring_ = false;
  GripperPose set_point_;
  std::array<double, KitchenArm::kArmJoints> q_des_{};
};

}  // namespace fist
