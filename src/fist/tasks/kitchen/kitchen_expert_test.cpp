#include "fist/tasks/kitchen/kitchen_expert.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>

#include "fist/tasks/kitchen/kitchen.h"
#include "fist/tasks/kitchen/kitchen_arm.h"
#include "fist/tasks/kitchen/kitchen_test_support.h"

namespace fist {
namespace {

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

TEST(KitchenArm, SolvesAPoseFiveCentimetresAwayToAMillimetre) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenArm arm(model);
  const double* q0 = KitchenExpert::working_posture().data();
  arm.set_posture(q0);
  GripperPose target = arm.forward(q0);
  target.position[1] += 0.05;
  target.position[2] -= 0.02;
  double q[KitchenArm::kArmJoints];
  const double error = arm.solve(q0, target, q, 50);
  const GripperPose reached = arm.forward(q);
  EXPECT_LT(error, 1e-3);
  EXPECT_LT(distance(reached.position, target.position), 1e-3);
  EXPECT_LT(orientation_distance(reached.orientation, target.orientation), 0.01);
}

TEST(KitchenArm, GravityFeedForwardHoldsTheArmWhereAZeroActionLetsItSag) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenArm arm(model);
  Kitchen held(model), sagging(model);
  held.reset(3);
  sagging.reset(3);
  const auto start = held.end_effector_position();
  double q0[KitchenArm::kArmJoints];
  std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.begin() + KitchenArm::kArmJoints, q0);
  double action[Kitchen::kRobotDofs], zero[Kitchen::kRobotDofs] = {};
  for (int t = 0; t < 25; ++t) {
    arm.action(held, q0, Kitchen::kInitQpos[7], action);
    held.step(action);
    sagging.step(zero);
  }
  EXPECT_LT(distance(held.end_effector_position(), start), 0.01);
  EXPECT_GT(distance(sagging.end_effector_position(), start), 0.05);
}

// One episode of `task` from D4RL's reset; returns the steps until every sub-task was done in
// order (-1 if not within `limit`).
int steps_to_do(const std::shared_ptr<const KitchenModel>& model, const std::vector<KitchenSubtask>& task,
                uint64_t seed, int limit) {
  Kitchen env(model);
  env.reset(seed);
  KitchenExpert expert(model);
  expert.begin(env, task, seed + 100);
  InOrderSubtasks reward(task);
  double action[Kitchen::kRobotDofs], observation[Kitchen::kObservationSize];
  for (int t = 1; t <= limit; ++t) {
    expert.act(env, action);
    env.step(action);
    env.observation(observation);
    reward.update(observation);
    if (reward.done()) return t;
  }
  return -1;
}

TEST(KitchenExpert, DoesEverySubtaskFromTheReset) {
  KITCHEN_MODEL_OR_SKIP(model);
  for (const auto& spec : kitchen_subtasks()) {
    const int steps = steps_to_do(model, {spec.id}, 7, 250);
    EXPECT_GT(steps, 0) << spec.name << " was not done within 250 steps";
  }
}

TEST(KitchenExpert, DoesThePapersFirstTaskInOrderWithin280Steps) {
  KITCHEN_MODEL_OR_SKIP(model);
  const std::vector<KitchenSubtask> task = {KitchenSubtask::Microwave, KitchenSubtask::Kettle,
                                            KitchenSubtask::TopBurner, KitchenSubtask::LightSwitch};
  const int steps = steps_to_do(model, task, 11, 280);
  EXPECT_GT(steps, 0) << "microwave, kettle, top burner, light switch not done in order within 280 steps";
}

std::vector<double> actions_of(const std::shared_ptr<const KitchenModel>& model, uint64_t seed, int steps) {
  Kitchen env(model);
  env.reset(1);
  KitchenExpert expert(model);
  expert.begin(env, {KitchenSubtask::Microwave}, seed);
  std::vector<double> out;
  double action[Kitchen::kRobotDofs];
  for (int t = 0; t < steps; ++t) {
    expert.act(env, action);
    env.step(action);
    out.insert(out.end(), action, action + Kitchen::kRobotDofs);
  }
  return out;
}

TEST(KitchenExpert, ASeedGivesTheSameEpisodeAndAnotherSeedAnother) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto a = actions_of(model, 5, 30), b = actions_of(model, 5, 30), c = actions_of(model, 6, 30);
  EXPECT_EQ(a, b);
  double difference = 0.0;
  for (size_t i = 0; i < a.size(); ++i) difference = std::max(difference, std::abs(a[i] - c[i]));
  EXPECT_GT(difference, 0.1);
}

TEST(KitchenExpert, ActsOnlyInsideTheActionRange) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto a = actions_of(model, 9, 60);
  for (double x : a) {
    EXPECT_GE(x, -1.0);
    EXPECT_LE(x, 1.0);
  }
}

}  // namespace
}  // namespace fist
