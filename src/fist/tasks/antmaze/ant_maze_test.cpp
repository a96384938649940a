#include "fist/tasks/antmaze/ant_maze.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

#include "fist/common/test_support.h"

namespace fist {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

std::string joint_name(const mjModel* m, int joint) { return mj_id2name(m, mjOBJ_JOINT, joint); }

}  // namespace

TEST(AntMazeModel, PhysicsMatchesD4RLsAnt) {
  const AntMazeModel model(MazeLayout::builtin("large"));
  const mjModel* m = model.model();
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.02);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->nq, 15);
  EXPECT_EQ(m->nv, 14);
  double mass = 0;
  for (int b = 0; b < m->nbody; ++b) mass += m->body_mass[b];
  EXPECT_NEAR(mass, 0.91, 0.02);  // density 5 over the torso sphere and the leg capsules
  const int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  EXPECT_DOUBLE_EQ(m->body_pos[3 * torso + 2], 0.75);
}

TEST(AntMazeModel, JointRangesMatchD4RLsAnt) {
  const AntMazeModel model(MazeLayout::builtin("large"));
  const mjModel* m = model.model();
  for (int n = 1; n <= 4; ++n) {
    const int hip = mj_name2id(m, mjOBJ_JOINT, ("hip_" + std::to_string(n)).c_str());
    const int ankle = mj_name2id(m, mjOBJ_JOINT, ("ankle_" + std::to_string(n)).c_str());
    ASSERT_GE(hip, 0);
    ASSERT_GE(ankle, 0);
    EXPECT_NEAR(m->jnt_range[2 * hip], -30 * kDegree, 1e-12);
    EXPECT_NEAR(m->jnt_range[2 * hip + 1], 30 * kDegree, 1e-12);
    const double sign = (n == 1 || n == 4) ? 1.0 : -1.0;
    EXPECT_NEAR(std::min(m->jnt_range[2 * ankle], m->jnt_range[2 * ankle + 1]), sign > 0 ? 30 * kDegree : -70 * kDegree, 1e-12);
    EXPECT_NEAR(std::max(m->jnt_range[2 * ankle], m->jnt_range[2 * ankle + 1]), sign > 0 ? 70 * kDegree : -30 * kDegree, 1e-12);
    EXPECT_DOUBLE_EQ(m->dof_damping[m->jnt_dofadr[hip]], 1.0);
    EXPECT_DOUBLE_EQ(m->dof_armature[m->jnt_dofadr[ankle]], 1.0);
    // qpos: the free joint's 7 values, then hip_1, ankle_1, ..., hip_4, ankle_4.
    EXPECT_EQ(m->jnt_qposadr[hip], 7 + 2 * (n - 1));
    EXPECT_EQ(m->jnt_qposadr[ankle], 8 + 2 * (n - 1));
  }
}

TEST(AntMazeModel, ActuatorsAreInD4RLsOrder) {
  const AntMazeModel model(MazeLayout::builtin("large"));
  const mjModel* m = model.model();
  ASSERT_EQ(m->nu, 8);
  const char* order[8] = {"hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3"};
  for (int u = 0; u < 8; ++u) {
    EXPECT_EQ(joint_name(m, m->actuator_trnid[2 * u]), order[u]);
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * u], 1.0);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * u], -30.0);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * u + 1], 30.0);
  }
}

TEST(AntMazeModel, WallsAreTheLayoutScaledByFour) {
  const MazeLayout layout = MazeLayout::builtin("large");
  const AntMazeModel model(layout);
  const mjModel* m = model.model();
  const auto walls = layout.wall_cells();
  int boxes = 0;
  for (int g = 0; g < m->ngeom; ++g) boxes += m->geom_type[g] == mjGEOM_BOX;
  EXPECT_EQ(boxes, static_cast<int>(walls.size()));
  // Cell (row 0, column 5) is a wall: its box is centred at x = 4 * 5 - 4, y = 4 * 0 - 4.
  const int g = mj_name2id(m, mjOBJ_GEOM, "block_0_5");
  ASSERT_GE(g, 0);
  EXPECT_DOUBLE_EQ(m->geom_pos[3 * g], 16.0);
  EXPECT_DOUBLE_EQ(m->geom_pos[3 * g + 1], -4.0);
  EXPECT_DOUBLE_EQ(m->geom_pos[3 * g + 2], 1.0);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(m->geom_size[3 * g + k], k < 2 ? 2.0 : 1.0);
}

TEST(AntMazeGrid, CellCentresAndLookupAgree) {
  EXPECT_EQ(AntMazeGrid::centre({1, 1})[0], 0.0);
  EXPECT_EQ(AntMazeGrid::centre({1, 1})[1], 0.0);
  EXPECT_EQ(AntMazeGrid::centre({7, 10})[0], 36.0);
  EXPECT_EQ(AntMazeGrid::centre({7, 10})[1], 24.0);
  // The layout outlives the loop: a range-for over a temporary's member reads freed memory.
  const MazeLayout large = MazeLayout::builtin("large");
  for (const auto& c : large.free_cells()) {
    const auto p = AntMazeGrid::centre(c);
    EXPECT_EQ(AntMazeGrid::cell_of(p[0] + 1.9, p[1] - 1.9), c);
  }
}

TEST(AntMaze, ObservationIsQposThenQvelAfterD4RLsResetNoise) {
  AntMaze env(MazeLayout::builtin("large"));
  EXPECT_EQ(env.observation_size(), 29);
  EXPECT_EQ(env.action_size(), 8);
  Rng rng(3);
  env.reset_at(8.0, 0.0, rng);
  const auto obs = env.observation();
  EXPECT_DOUBLE_EQ(obs[0], 8.0);
  EXPECT_DOUBLE_EQ(obs[1], 0.0);
  EXPECT_NEAR(obs[2], 0.75, 0.1);
  EXPECT_NEAR(obs[3], 1.0, 0.1);
  for (int k = 4; k < 15; ++k) EXPECT_LE(std::abs(obs[k]), 0.1) << "qpos " << k;
  const auto state = env.state();
  for (int k = 0; k < 29; ++k) EXPECT_EQ(obs[k], state[k]);
  double velocity_norm = 0;
  for (int k = 15; k < 29; ++k) velocity_norm += obs[k] * obs[k];
  EXPECT_GT(velocity_norm, 0.0);
  EXPECT_LT(std::sqrt(velocity_norm), 1.0);
}

TEST(AntMaze, RandomCellResetsLandInFreeCells) {
  AntMaze env(MazeLayout::builtin("large"));
  Rng rng(5);
  for (int k = 0; k < 100; ++k) {
    env.reset_in_random_cell(rng);
    const auto p = env.position();
    const MazeCell c = AntMazeGrid::cell_of(p[0], p[1]);
    EXPECT_TRUE(env.layout().is_free(c));
    const auto centre = AntMazeGrid::centre(c);
    EXPECT_GE(p[0] - centre[0], 0.0);
    EXPECT_LE(p[0] - centre[0], 1.0);
  }
}

TEST(AntMaze, ActionsAreClippedToTheUnitBox) {
  AntMaze a(MazeLayout::builtin("large")), b(MazeLayout::builtin("large"));
  Rng ra(1), rb(1);
  a.reset(ra);
  b.reset(rb);
  const double big[8] = {3, -2, 1, -1, 5, 0.5, NAN, -9};
  const double unit[8] = {1, -1, 1, -1, 1, 0.5, 0, -1};
  for (int t = 0; t < 20; ++t) {
    a.step(big);
    b.step(unit);
  }
  EXPECT_EQ(a.state(), b.state());
}

TEST(AntMaze, RestoredStateStepsBitExactly) {
  AntMaze env(MazeLayout::builtin("large"));
  Rng rng(2);
  env.reset(rng);
  double action[8];
  for (int t = 0; t < 30; ++t) {
    for (double& x : action) x = rng.uniform(-1, 1);
    env.step(action);
  }
  const auto saved = env.state();
  std::vector<std::vector<double>> first;
  Rng actions(9);
  for (int t = 0; t < 30; ++t) {
    for (double& x : action) x = actions.uniform(-1, 1);
    env.step(action);
    first.push_back(env.observation());
  }
  env.set_state(saved);
  Rng again(9);
  for (int t = 0; t < 30; ++t) {
    for (double& x : action) x = again.uniform(-1, 1);
    env.step(action);
    EXPECT_EQ(env.observation(), first[static_cast<size_t>(t)]) << "step " << t;
  }
  expect_error([&] { env.set_state({1.0, 2.0}); }, {"AntMaze state", "29", "43", "got 2"});
}

TEST(AntMaze, AnAntOnItsBackHasFallen) {
  AntMaze env(MazeLayout::builtin("large"));
  Rng rng(4);
  env.reset(rng);
  const double zero[8] = {};
  for (int t = 0; t < 20; ++t) env.step(zero);
  EXPECT_FALSE(env.fallen()) << "height " << env.torso_height();
  // Upside down (rotated half a turn about x), dropped from just above the floor.
  std::vector<double> state(29, 0.0);
  state[0] = 8.0;
  state[2] = 0.5;
  state[4] = 1.0;  // quaternion (0, 1, 0, 0)
  env.set_state(state);
  for (int t = 0; t < 20; ++t) env.step(zero);
  EXPECT_TRUE(env.fallen()) << "height " << env.torso_height();
}

}  // namespace fist
