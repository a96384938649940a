#include "fist/tasks/kitchen/kitchen.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "fist/common/test_support.h"
#include "fist/tasks/kitchen/kitchen_test_support.h"

namespace fist {
namespace {

std::array<double, 60> observe(const Kitchen& env) {
  std::array<double, 60> o{};
  env.observation(o.data());
  return o;
}

}  // namespace

TEST(KitchenModel, LoadsWithTheExpectedSizesGainsAndLimits) {
  KITCHEN_MODEL_OR_SKIP(km);
  const mjModel* m = km->model();
  EXPECT_EQ(m->nq, 30);
  EXPECT_EQ(m->nv, 29);
  EXPECT_EQ(m->nu, 9);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
  const double kp[9] = {870, 870, 870, 870, 120, 120, 120, 500, 500};
  const double force[9] = {87, 87, 87, 87, 12, 12, 12, 70, 70};
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(m->actuator_gainprm[i * mjNGAIN], kp[i]) << i;
    EXPECT_EQ(m->actuator_biasprm[i * mjNBIAS + 1], -kp[i]) << i;
    EXPECT_TRUE(m->actuator_forcelimited[i]) << i;
    EXPECT_EQ(m->actuator_forcerange[2 * i], -force[i]) << i;
    EXPECT_EQ(m->actuator_forcerange[2 * i + 1], force[i]) << i;
  }
  // The config's target bounds, velocity limits and noise.
  const double low[9] = {-2.9, -1.8, -2.9, -3.1, -2.9, 0.0, -2.9, 0.0, 0.0};
  const double high[9] = {2.9, 1.8, 2.9, 0.0, 2.9, 3.8, 2.9, 0.04, 0.04};
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(km->position_low()[i], low[i]) << i;
    EXPECT_EQ(km->position_high()[i], high[i]) << i;
    EXPECT_EQ(km->velocity_low()[i], -10.0) << i;
    EXPECT_EQ(km->velocity_high()[i], 10.0) << i;
    EXPECT_EQ(km->noise_amplitude()[i], 0.1) << i;
  }
  for (const auto& s : kitchen_subtasks()) EXPECT_GE(km->handle_site(s.id), 0) << s.name;
}

TEST(KitchenModel, AWrongFolderFailsNamingTheFile) {
  expect_error([] { KitchenModel("/nonexistent/kitchen"); }, {"/nonexistent/kitchen", "franka_kitchen_jntpos_act_ab.xml"});
  try {
    KitchenModel("/nonexistent/kitchen");
  } catch (const Error& e) {  // a folder given is the caller's, not the environment variable's
    EXPECT_EQ(std::string(e.what()).find(KitchenModel::kFolderVariable), std::string::npos) << e.what();
  }
  {
    const char* before = std::getenv(KitchenModel::kFolderVariable);
    const std::string kept = before ? before : "";
    setenv(KitchenModel::kFolderVariable, "/nonexistent/from-the-variable", 1);
    expect_error([] { KitchenModel(""); }, {"/nonexistent/from-the-variable", "FIST_KITCHEN_MODEL_DIR"});
    if (before)
      setenv(KitchenModel::kFolderVariable, kept.c_str(), 1);
    else
      unsetenv(KitchenModel::kFolderVariable);
  }
  // A folder whose model does not parse: the file and MuJoCo's own message.
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(test_path("kitchen_broken"));
  fs::create_directories(dir / "adept_envs/franka/assets");
  std::ofstream(dir / KitchenModel::kModelFile) << "<mujoco><worldbody><body></mujoco>\n";
  expect_error([&] { KitchenModel(dir.string()); }, {"franka_config.xml"});
  fs::create_directories(dir / "adept_envs/franka/robot");
  std::ofstream(dir / KitchenModel::kConfigFile) << "<config name='Franka'></config>\n";
  expect_error([&] { KitchenModel(dir.string()); }, {"franka_config.xml", "qpos0"});
  {
    std::ofstream config(dir / KitchenModel::kConfigFile);
    config << "<config name='Franka'>\n";
    for (int i = 0; i < 30; ++i)
      config << "<qpos" << i << " name='q' pos_bound='-1 1' vel_bound='-10 10' pos_noise_amp='0.1'/>\n";
    config << "</config>\n";
  }
  expect_error([&] { KitchenModel(dir.string()); }, {"franka_kitchen_jntpos_act_ab.xml", "MuJoCo", "XML"});
  fs::remove_all(dir);
}

TEST(Kitchen, ResetPutsTheFixedInitialStateAtRest) {
  KITCHEN_MODEL_OR_SKIP(km);
  Kitchen env(km);
  const double a[9] = {1, -1, 1, -1, 1, -1, 1, 1, 1};
  for (int t = 0; t < 3; ++t) env.step(a);
  env.reset(3);
  const auto& init = Kitchen::kInitQpos;
  for (int i = 0; i < 26; ++i) EXPECT_EQ(env.qpos()[i], init[static_cast<size_t>(i)]) << i;
  // The kettle's quaternion in the initial qpos has norm 1.006; MuJoCo normalises it on the first
  // forward pass (as on D4RL's reset).
  const double norm = std::sqrt(init[26] * init[26] + init[27] * init[27] + init[28] * init[28] + init[29] * init[29]);
  for (int i = 26; i < 30; ++i) EXPECT_NEAR(env.qpos()[i], init[static_cast<size_t>(i)] / norm, 1e-12) << i;
  for (int i = 0; i < 29; ++i) EXPECT_EQ(env.qvel()[i], 0.0) << i;
  EXPECT_EQ(env.observation_size(), 60);
  EXPECT_EQ(env.action_size(), 9);
  EXPECT_EQ(env.start_size(), 59);
}

TEST(Kitchen, ActionMovesThePositionTargetFromTheObservedQpos) {
  KITCHEN_MODEL_OR_SKIP(km);
  Kitchen env(km);
  env.reset(11);
  auto obs = observe(env);
  const double a[9] = {0.5, -0.25, 1.0, -1.0, 0.1, 0.0, -0.7, 0.3, -0.2};
  env.step(a);
  for (int i = 0; i < 9; ++i) {
    const double expected = std::clamp(obs[static_cast<size_t>(i)] + 2.0 * a[i] * 0.08, km->position_low()[i],
                                       km->position_high()[i]);
    EXPECT_NEAR(env.position_target()[i], expected, 1e-12) << i;
  }
  // |a| beyond 1 acts as 1 (and NaN as 0).
  obs = observe(env);
  const double big[9] = {5, -5, 3, -3, 2, -2, 1.5, NAN, -9};
  env.step(big);
  const double unit[9] = {1, -1, 1, -1, 1, -1, 1, 0, -1};
  for (int i = 0; i < 9; ++i) {
    const double expected = std::clamp(obs[static_cast<size_t>(i)] + 2.0 * unit[i] * 0.08, km->position_low()[i],
                                       km->position_high()[i]);
    EXPECT_NEAR(env.position_target()[i], expected, 1e-12) << i;
  }
  // Near the bounds the target stops at them: j0 at 2.85 pushed up, j3 at -0.05 up, j5 at 0.05
  // down, the fingers at 0.035 opened.
  std::array<double, 59> start{};
  std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end(), start.begin());
  start[0] = 2.85;
  start[3] = -0.05;
  start[5] = 0.05;
  start[7] = 0.035;
  start[8] = 0.035;
  env.reset_to(start.data());
  const double push[9] = {1, 0, 0, 1, 0, -1, 0, 1, 1};
  env.step(push);
  EXPECT_EQ(env.position_target()[0], 2.9);
  EXPECT_EQ(env.position_target()[3], 0.0);
  EXPECT_EQ(env.position_target()[5], 0.0);
  EXPECT_EQ(env.position_target()[7], 0.04);
  EXPECT_EQ(env.position_target()[8], 0.04);
}

TEST(Kitchen, ObservationHoldsNoisyQposAndTheGoalBlock) {
  KITCHEN_MODEL_OR_SKIP(km);
  Kitchen a(km), b(km), c(km);
  a.reset(5);
  b.reset(5);
  c.reset(6);
  EXPECT_EQ(observe(a), observe(b));
  EXPECT_NE(observe(a), observe(c));
  const auto goal = kitchen_goal_block(kitchen_default_goal());
  const double act[9] = {0.2, -0.1, 0.3, 0.1, -0.2, 0.1, 0.0, -0.5, -0.5};
  double largest_robot = 0;
  for (int t = 0; t < 20; ++t) {
    const auto o = observe(a);
    EXPECT_EQ(o, observe(b));
    for (size_t i = 0; i < 30; ++i) {
      const double noise = std::abs(o[i] - a.qpos()[i]);
      EXPECT_LE(noise, 0.1 * km->noise_amplitude()[i] + 1e-12) << i;
      if (i < 9) largest_robot = std::max(largest_robot, noise);
      EXPECT_EQ(o[30 + i], goal[i]) << i;
    }
    a.step(act);
    b.step(act);
  }
  // The robot's noise is U(-0.01, 0.01): some of 180 draws come near the bound.
  EXPECT_GT(largest_robot, 0.008);
  // The goal block is a setting.
  a.set_goal({KitchenSubtask::TopBurner});
  const auto o = observe(a);
  for (size_t i = 0; i < 30; ++i) EXPECT_EQ(o[30 + i], i == 15 ? -0.92 : i == 16 ? -0.01 : 0.0) << i;
}

TEST(Kitchen, RestoredStateContinuesBitExactly) {
  KITCHEN_MODEL_OR_SKIP(km);
  Kitchen env(km);
  env.reset(8);
  Rng rng(2);
  std::vector<std::array<double, 9>> actions(30);
  for (auto& a : actions)
    for (double& x : a) x = rng.uniform(-1, 1);
  for (int t = 0; t < 10; ++t) env.step(actions[static_cast<size_t>(t)].data());
  const auto saved = env.state();
  EXPECT_EQ(saved.size(), env.state_size());
  std::vector<std::vector<double>> states;
  std::vector<std::array<double, 60>> observations;
  for (int t = 10; t < 30; ++t) {
    env.step(actions[static_cast<size_t>(t)].data());
    states.push_back(env.state());
    observations.push_back(observe(env));
  }
  // Restored into a fresh environment, after other work on it.
  Kitchen other(km);
  other.reset(99);
  other.step(actions[0].data());
  other.set_state(saved);
  EXPECT_EQ(other.state(), saved);
  for (int t = 10; t < 30; ++t) {
    other.step(actions[static_cast<size_t>(t)].data());
    ASSERT_EQ(other.state(), states[static_cast<size_t>(t - 10)]) << "step " << t;
    ASSERT_EQ(observe(other), observations[static_cast<size_t>(t - 10)]) << "step " << t;
  }
  expect_error([&] { other.set_state({1.0, 2.0}); }, {"Kitchen state", "got 2"});
}

TEST(Kitchen, HandleSitesSitAtTheObjects) {
  KITCHEN_MODEL_OR_SKIP(km);
  Kitchen env(km);
  env.reset(1);
  // The kettle's site moves with the kettle's free joint.
  const auto before = env.handle_position(KitchenSubtask::Kettle);
  auto s = env.state();
  s[23] += 0.1;  // kettle x
  env.set_state(s);
  const auto after = env.handle_position(KitchenSubtask::Kettle);
  EXPECT_NEAR(after[0] - before[0], 0.1, 1e-9);
  EXPECT_NEAR(after[1], before[1], 1e-9);
  // Every handle is within reach of the arm's base, above the floor.
  for (const auto& st : kitchen_subtasks()) {
    const auto p = env.handle_position(st.id);
    EXPECT_GT(p[2], 0.5) << st.name;
    EXPECT_LT(std::hypot(p[0], p[1]), 1.5) << st.name;
  }
}

}  // namespace fist
