// FIST from anywhere's choice of target: near the demos, the demo state within a skill that is
// closest to its demo's end (two demos passing one place in opposite directions must not pull the
// agent back); away from them, the plan's next state.
#include "fist/agents/pooled_demos.h"
#include "fist/agents/from_anywhere_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "fist/agents/export_networks.h"
#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/models/torch_setup.h"

namespace fist {
namespace {

// Appends 4-d states (x, y, 0, 0) from (x0, y0) to (x1, y1) in steps of 0.1; `last` ends the episode there.
void add_line(Dataset& d, double x0, double y0, double x1, double y1, bool last = true) {
  const int steps = static_cast<int>(std::lround(std::hypot(x1 - x0, y1 - y0) / 0.1));
  for (int t = 0; t <= steps; ++t) {
    const double f = static_cast<double>(t) / steps;
    d.observations.values.insert(d.observations.values.end(), {x0 + f * (x1 - x0), y0 + f * (y1 - y0), 0.0, 0.0});
    d.actions.values.insert(d.actions.values.end(), {0.0, 0.0});
    d.rewards.push_back(0);
    d.terminals.push_back(0);
    d.timeouts.push_back(last && t == steps ? 1 : 0);
  }
  d.observations.rows = d.actions.rows = static_cast<int64_t>(d.rewards.size());
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

Dataset empty_4d() {
  Dataset d;
  d.observations.cols = 4;
  d.actions.cols = 2;
  return d;
}

// Demo A runs right along y = 0 from x = 0 to its end at x = 10. Demo B passes the same stretch
// leftwards just above it (y = 0.05), from x = 10 to x = 0, then climbs to y = 10: at x = 5 it has
// 150 steps left where A has 50. The data joins (0, -10) to (0, 0), where the demos begin and end.
struct Scene {
  Dataset data = empty_4d(), demos = empty_4d();
  Scene() {
    add_line(demos, 0, 0, 10, 0);
    add_line(demos, 10, 0.05, 0, 0.05, /*last=*/false);
    add_line(demos, 0, 0.15, 0, 10);
    add_line(data, 0, -10, 0, 0);
  }
  FromAnywherePolicy policy(bool progress_lookup = true) const {
    seed_torch(3);
    auto model = SkillModel(SkillModelConfig::maze(4, 2));
    model->eval();
    FistPolicyOptions o;
    o.distance = LookupDistance::Euclidean;
    auto fist = std::make_unique<FistPolicy>(export_fist_networks(*model, nullptr), pooled_demos(demos), o);
    ReplayGraphOptions g;
    g.calibration_pairs = 256;
    auto graph = std::make_unique<ReplayGraph>(data, split_episodes(data), demos, split_episodes(demos),
                                               LookupDistance::Euclidean, DenseNetwork{}, g, o.max_batch);
    return FromAnywherePolicy(std::move(fist), nullptr, std::move(graph), /*near_demo_squared=*/1.f, progress_lookup);
  }
};

}  // namespace

TEST(FromAnywherePolicy, NearTheDemosAimsAlongTheDemoClosestToItsEnd) {
  const Scene scene;
  // Demo B's state (5, 0.05) is the nearest. Within a skill (distance 1), A's state at x = 5.9 has
  // the fewest steps left (41; B's states there have over 140).
  auto policy = scene.policy();
  const double obs[4] = {5.0, 0.06, 0.0, 0.0};
  policy.select_targets(1, obs);
  EXPECT_FALSE(policy.follows_plan(0));
  EXPECT_NEAR(policy.target(0)[0], 6.9, 1e-5);  // 10 steps on along A, not B's look-ahead at x = 4
  EXPECT_NEAR(policy.target(0)[1], 0.0, 1e-5);
  // FIST's own look-up takes the nearest state's look-ahead: B's, pointing back.
  auto nearest = scene.policy(/*progress_lookup=*/false);
  nearest.select_targets(1, obs);
  EXPECT_NEAR(nearest.target(0)[0], 4.0, 1e-5);
  EXPECT_NEAR(nearest.target(0)[1], 0.05, 1e-5);
}

TEST(FromAnywherePolicy, AwayFromTheDemosFollowsThePlan) {
  const Scene scene;
  auto policy = scene.policy();
  const double obs[4] = {0.0, -8.0, 0.0, 0.0};  // 8 skills down the data's corridor
  policy.select_targets(1, obs);
  EXPECT_TRUE(policy.follows_plan(0));
  EXPECT_NEAR(policy.target(0)[0], 0.0, 1e-5);
  EXPECT_NEAR(policy.target(0)[1], -6.0, 0.05);  // two skills up the straight corridor toward the demos
  EXPECT_EQ(policy.planned_steps(), 1);
}

// With a leaving distance beyond the joining one, a slot that came near the demos keeps their
// target until it is farther than the leaving distance, then follows the plan until it comes near
// again; a new episode starts away from them.
TEST(FromAnywherePolicy, StaysWithTheDemosUntilFartherThanTheLeavingDistance) {
  const Scene scene;
  auto policy = scene.policy();
  policy.set_leave_demo_squared(4.f);  // joins within 1 of a demo state, leaves beyond 2
  auto follows_plan_at = [&](double y) {
    const double obs[4] = {0.0, y, 0.0, 0.0};  // on the data's corridor, below the demos' start at (0, 0)
    policy.select_targets(1, obs);
    return policy.follows_plan(0);
  };
  EXPECT_TRUE(follows_plan_at(-1.5));   // never near yet
  EXPECT_FALSE(follows_plan_at(-0.5));  // joins
  EXPECT_FALSE(follows_plan_at(-1.5));  // stays: within 2
  EXPECT_TRUE(follows_plan_at(-2.5));   // leaves
  EXPECT_TRUE(follows_plan_at(-1.5));   // must come within 1 to join again
  EXPECT_FALSE(follows_plan_at(-0.5));
  policy.reset(0, 1);
  EXPECT_TRUE(follows_plan_at(-1.5));  // a new episode
  EXPECT_THROW(policy.set_leave_demo_squared(0.5f), Error);  // closer than the joining distance
}

// Where no node of the plan lies within two skills (a pocket the data never entered), the plan's
// nearest node may be beyond a wall: the target is FIST's own, the look-ahead of the nearest demo state.
TEST(FromAnywherePolicy, FarFromEveryNodeAimsAtTheDemosInsteadOfThePlan) {
  const Scene scene;
  auto policy = scene.policy();
  const double obs[4] = {5.0, -8.0, 0.0, 0.0};  // 5 skills from the data's corridor, 8 from the demos
  policy.select_targets(1, obs);
  EXPECT_FALSE(policy.follows_plan(0));
  EXPECT_NEAR(policy.target(0)[0], 6.0, 1e-5);  // 10 steps on from demo A's (5, 0)
  EXPECT_NEAR(policy.target(0)[1], 0.0, 1e-5);
  EXPECT_EQ(policy.planned_steps(), 0);
}

// The trace has a header and one line per slot and step, the step counted from the episode's start.
TEST(FromAnywherePolicy, TraceWritesALinePerStepWithTheChoice) {
  const Scene scene;
  auto policy = scene.policy();
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  policy.trace_to(file);
  const double on_data[4] = {0.0, -8.0, 0.0, 0.0}, near_demos[4] = {5.0, 0.06, 0.0, 0.0};
  policy.select_targets(1, on_data);
  policy.select_targets(1, near_demos);
  policy.reset(0, 1);
  policy.select_targets(1, on_data);
  std::rewind(file);
  std::string text;
  for (int c; (c = std::fgetc(file)) != EOF;) text.push_back(static_cast<char>(c));
  std::fclose(file);
  const std::vector<std::string> lines = split_lines(text);
  ASSERT_EQ(lines.size(), 4u) << text;
  EXPECT_EQ(lines[0], "slot,step,x,y,plan,demo_d2,target_x,target_y,plan_cost");
  EXPECT_EQ(lines[1].rfind("0,0,0,-8,1,", 0), 0u) << lines[1];  // follows the plan, with its cost
  EXPECT_NE(lines[1].back(), ',') << lines[1];
  EXPECT_EQ(lines[2].rfind("0,1,5,0.06,0,", 0), 0u) << lines[2];  // near the demos: no plan cost
  EXPECT_EQ(lines[2].back(), ',') << lines[2];
  EXPECT_EQ(lines[3].rfind("0,0,0,-8,1,", 0), 0u) << lines[3];  // a new episode counts from 0
}

}  // namespace fist
