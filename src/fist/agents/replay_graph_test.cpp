// The plan over the offline data: on a tiny data set of straight-line episodes, a start no demo
// passes gets a path along what the data shows to the demos, with the cost in skills it should have.
#include "fist/agents/replay_graph.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/common/test_support.h"

namespace fist {
namespace {

// Appends an episode of 2-D states moving from `from` to `to` in steps of 0.1.
void add_line(Dataset& d, std::array<double, 2> from, std::array<double, 2> to) {
  const int steps = static_cast<int>(std::lround(std::hypot(to[0] - from[0], to[1] - from[1]) / 0.1));
  for (int t = 0; t <= steps; ++t) {
    const double f = static_cast<double>(t) / steps;
    d.observations.values.push_back(from[0] + f * (to[0] - from[0]));
    d.observations.values.push_back(from[1] + f * (to[1] - from[1]));
    d.actions.values.insert(d.actions.values.end(), {0.0, 0.0});
    d.rewards.push_back(0);
    d.terminals.push_back(0);
    d.timeouts.push_back(t == steps ? 1 : 0);
  }
  d.observations.rows = d.actions.rows = static_cast<int64_t>(d.rewards.size());
}

Dataset empty_2d() {
  Dataset d;
  d.observations.cols = d.actions.cols = 2;
  return d;
}

// Data: out of a dead end at (0, 0) up to a junction (0, 10), from the junction right to (10, 10),
// and from the junction up a branch to (0, 20) that leads nowhere. The demo runs (5, 10) -> (10, 10).
struct Scene {
  Dataset data = empty_2d(), demos = empty_2d();
  Scene() {
    add_line(data, {0, 0}, {0, 10});
    add_line(data, {0, 10}, {10, 10});
    add_line(data, {0, 10}, {0, 20});
    add_line(demos, {5, 10}, {10, 10});
  }
  ReplayGraph graph(double target_skills = 1.0) const {
    ReplayGraphOptions o;
    o.calibration_pairs = 512;
    o.target_skills = target_skills;
    return ReplayGraph(data, split_episodes(data), demos, split_episodes(demos), LookupDistance::Euclidean,
                       DenseNetwork{}, o, 1);
  }
};

int64_t nearest(ReplayGraph& g, float x, float y) {
  const float s[2] = {x, y};
  int64_t node = -1;
  g.nearest(1, s, &node);
  return node;
}

}  // namespace

TEST(ReplayGraph, RadiiAreTheDatasStepScales) {
  const Scene scene;
  const ReplayGraph g = scene.graph();
  EXPECT_NEAR(g.link_radius_squared(), 0.09, 1e-4);  // 3 steps of 0.1
  EXPECT_NEAR(g.skill_radius_squared(), 1.0, 1e-4);  // H = 10 steps
  EXPECT_EQ(g.offline_nodes(), 11 + 11 + 11);         // every 10th state of three 101-state episodes
  EXPECT_EQ(g.size(), 33 + 51);                       // and every demo state
}

TEST(ReplayGraph, PlanFromADeadEndFollowsTheDataToTheDemos) {
  const Scene scene;
  ReplayGraph g = scene.graph();
  int64_t node = nearest(g, 0.f, 0.05f);
  ASSERT_TRUE(g.reaches_demos(node));
  // 10 skills to the junction, 5 along the data to the demo, 5 to the demo's end.
  EXPECT_NEAR(g.cost_to_goal(node), 20.0, 0.5);
  // Aiming at each target in turn: every step costs a skill less, never enters the branch, and
  // arrives where the demo begins (5 skills from its end).
  int hops = 0;
  while (g.cost_to_goal(node) > 5.5f && hops < 30) {
    const float* t = g.target(node);
    EXPECT_LE(t[1], 10.05f) << "entered the branch at hop " << hops;
    const int64_t next = nearest(g, t[0], t[1]);
    EXPECT_NEAR(g.cost_to_goal(next), g.cost_to_goal(node) - 1.f, 0.05f) << "hop " << hops;
    node = next;
    ++hops;
  }
  EXPECT_EQ(hops, 15);  // one skill (H = 10 steps of 0.1) per hop
  EXPECT_NEAR(g.state(node)[0], 5.f, 1e-4);
  EXPECT_NEAR(g.state(node)[1], 10.f, 1e-4);
}

TEST(ReplayGraph, TargetsLieTwoSkillsAheadWhereThePathRunsStraightAndOneBeforeACorner) {
  const Scene scene;
  ReplayGraph g = scene.graph(/*target_skills=*/2.0);
  // Half-way up the dead end the path runs straight on: the target is two skills (2.0) up.
  const float* straight = g.target(nearest(g, 0.f, 5.f));
  EXPECT_NEAR(straight[0], 0.f, 1e-4);
  EXPECT_NEAR(straight[1], 7.f, 1e-4);
  // A skill below the junction the path turns right: two skills along would be (1, 10), only
  // sqrt(2) skills away, so the target is the junction itself, one skill up.
  const float* corner = g.target(nearest(g, 0.f, 9.f));
  EXPECT_NEAR(corner[0], 0.f, 1e-4);
  EXPECT_NEAR(corner[1], 10.f, 1e-4);
}

TEST(ReplayGraph, ALedTargetLiesASkillFromTheAgentWithinTheLongestPath) {
  const Scene scene;
  ReplayGraph g = scene.graph();
  auto led = [&](float x, float y, float max_cost) {
    const float agent[2] = {x, y};
    std::array<float, 2> out{};
    g.lead_target(nearest(g, x, y), agent, 1.f, max_cost, out.data());
    return out;
  };
  // 0.4 skills past its nearest node (0, 5), whose own target (0, 6) is 0.6 skills away: the led
  // target is a whole skill ahead, between nodes.
  EXPECT_NEAR(g.target(nearest(g, 0.f, 5.4f))[1], 6.f, 1e-4);
  EXPECT_NEAR(led(0.f, 5.4f, 1.5f)[0], 0.f, 1e-4);
  EXPECT_NEAR(led(0.f, 5.4f, 1.5f)[1], 6.4f, 1e-3);
  // No further than the longest path allows: one skill of path from the node.
  EXPECT_NEAR(led(0.f, 5.4f, 1.f)[1], 6.f, 1e-3);
  // Before the corner the path turns right at (0, 10): a skill from the agent lies 0.8 along the
  // turn; 1.5 skills of path from the node (0, 9) keep it at 0.5.
  const auto round = led(0.f, 9.4f, 2.5f);
  EXPECT_NEAR(round[0], 0.8f, 1e-3);
  EXPECT_NEAR(round[1], 10.f, 1e-3);
  const auto near_bend = led(0.f, 9.4f, 1.5f);
  EXPECT_NEAR(near_bend[0], 0.5f, 1e-2);
  EXPECT_NEAR(near_bend[1], 10.f, 1e-3);
}

TEST(ReplayGraph, StatesTheDataOnlyLeavesAwayFromTheDemosHaveNoPlan) {
  const Scene scene;
  ReplayGraph g = scene.graph();
  EXPECT_FALSE(g.reaches_demos(nearest(g, 0.f, 20.f)));  // the branch's far end: no data leads back
  EXPECT_TRUE(g.reaches_demos(nearest(g, 0.f, 10.f)));   // the junction
}

TEST(ReplayGraph, BadSettingsAreNamed) {
  const Scene scene;
  ReplayGraphOptions o;
  o.horizon = 0;
  expect_error([&] {
    ReplayGraph(scene.data, split_episodes(scene.data), scene.demos, split_episodes(scene.demos),
                LookupDistance::Euclidean, DenseNetwork{}, o, 1);
  }, {"replay graph", "horizon"});
  o = ReplayGraphOptions{};
  o.straightness = 1.5;
  expect_error([&] {
    ReplayGraph(scene.data, split_episodes(scene.data), scene.demos, split_episodes(scene.demos),
                LookupDistance::Euclidean, DenseNetwork{}, o, 1);
  }, {"replay graph", "straightness", "1.5"});
  Dataset three = empty_2d();
  three.observations.cols = 3;
  expect_error([&] {
    ReplayGraph(scene.data, split_episodes(scene.data), three, {}, LookupDistance::Euclidean, DenseNetwork{},
                ReplayGraphOptions{}, 1);
  }, {"replay graph", "2-dimensional", "demos 3"});
}

}  // namespace fist

namespace fist {

// With euclidean_dims, the graph measures places only: episodes that pass the same (x, y) with
// another third coordinate (a body's pose) link up there, where over the whole state they do not.
TEST(ReplayGraph, EuclideanDimsPlanOverThePositionAlone) {
  auto line = [](Dataset& d, std::array<double, 2> from, std::array<double, 2> to, double pose) {
    Dataset flat = empty_2d();
    add_line(flat, from, to);
    for (int64_t t = 0; t < flat.observations.rows; ++t) {
      d.observations.values.insert(d.observations.values.end(),
                                   {flat.observations.at(t, 0), flat.observations.at(t, 1), pose});
      d.actions.values.insert(d.actions.values.end(), {0.0, 0.0});
      d.rewards.push_back(0);
      d.terminals.push_back(0);
      d.timeouts.push_back(flat.timeouts[static_cast<size_t>(t)]);
    }
    d.observations.rows = d.actions.rows = static_cast<int64_t>(d.rewards.size());
  };
  Dataset data, demos;
  data.observations.cols = demos.observations.cols = 3;
  data.actions.cols = demos.actions.cols = 2;
  line(data, {0, 0}, {0, 10}, 0.0);
  line(data, {0, 10}, {10, 10}, 3.0);
  line(demos, {5, 10}, {10, 10}, 6.0);
  auto plan_cost = [&](int64_t dims) {
    ReplayGraphOptions o;
    o.calibration_pairs = 512;
    o.euclidean_dims = dims;
    ReplayGraph g(data, split_episodes(data), demos, split_episodes(demos), LookupDistance::Euclidean, DenseNetwork{},
                  o, 1);
    const float s[3] = {0.f, 0.05f, 0.f};
    int64_t node = -1;
    g.nearest(1, s, &node);
    return g.reaches_demos(node) ? g.cost_to_goal(node) : -1.f;
  };
  EXPECT_LT(plan_cost(0), 0.f);  // the poses keep the episodes apart
  EXPECT_NEAR(plan_cost(2), 20.0, 0.5);
}

}  // namespace fist
