#include "fist/tasks/kitchen/kitchen_subtasks.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "fist/common/test_support.h"
#include "fist/tasks/kitchen/kitchen_scorer.h"

namespace fist {
namespace {

using Qpos = std::array<double, kKitchenQposSize>;

// A qpos with `id` placed at its goal, shifted by `distance` spread evenly over its elements.
void place(Qpos& q, KitchenSubtask id, double distance = 0.0) {
  const auto& s = kitchen_subtask(id);
  for (int k = 0; k < s.count; ++k)
    q[static_cast<size_t>(s.first + k)] = s.goal[static_cast<size_t>(k)] + distance / std::sqrt(s.count);
}

// The scorer ignores the environment; a stub stands in for it.
class NoEnvironment final : public Environment {
 public:
  int observation_size() const override { return 60; }
  int action_size() const override { return 9; }
  int start_size() const override { return 59; }
  void action_range(double*, double*) const override {}
  double step_seconds() const override { return 0.08; }
  void reset_to(const double*) override {}
  void step(const double*) override {}
  void observation(double*) const override {}
  std::vector<double> state() const override { return {}; }
  void set_state(const std::vector<double>&) override {}
};

}  // namespace

TEST(KitchenSubtasks, EachCompletesWithinThePointThreeRadius) {
  for (const auto& s : kitchen_subtasks()) {
    Qpos q{};
    place(q, s.id, 0.0);
    EXPECT_TRUE(kitchen_subtask_complete(s.id, q.data())) << s.name;
    place(q, s.id, 0.29);
    EXPECT_NEAR(kitchen_subtask_distance(s.id, q.data()), 0.29, 1e-12) << s.name;
    EXPECT_TRUE(kitchen_subtask_complete(s.id, q.data())) << s.name;
    place(q, s.id, -0.31);
    EXPECT_FALSE(kitchen_subtask_complete(s.id, q.data())) << s.name;
    // Only its own elements count: moving every other element far away changes nothing.
    Qpos far;
    far.fill(100.0);
    place(far, s.id, 0.1);
    EXPECT_TRUE(kitchen_subtask_complete(s.id, far.data())) << s.name;
  }
  // The initial kitchen completes nothing.
  Qpos zero{};
  for (const auto& s : kitchen_subtasks()) EXPECT_FALSE(kitchen_subtask_complete(s.id, zero.data())) << s.name;
}

TEST(KitchenSubtasks, GoalBlockHoldsOnlyTheListedGoals) {
  const auto g = kitchen_goal_block(kitchen_default_goal());
  const Qpos expected = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -0.88, -0.01, 0, 0, 0, 0, -0.69, -0.05, 0, 0, 0,
                         -0.75, -0.23, 0.75, 1.62, 0.99, 0.0, 0.0, -0.06};
  EXPECT_EQ(g, expected);
  const auto h = kitchen_goal_block({KitchenSubtask::HingeCabinet});
  for (size_t i = 0; i < h.size(); ++i) EXPECT_EQ(h[i], i == 21 ? 1.45 : 0.0) << i;
}

TEST(KitchenSubtasks, NamesParse) {
  EXPECT_EQ(parse_kitchen_subtask("light switch"), KitchenSubtask::LightSwitch);
  EXPECT_EQ(parse_kitchen_subtask("bottom-burner"), KitchenSubtask::BottomBurner);
  EXPECT_EQ(parse_kitchen_subtask("hinge_cabinet"), KitchenSubtask::HingeCabinet);
  expect_error([] { parse_kitchen_subtask("oven"); }, {"oven", "microwave", "kettle"});
  expect_error([] { InOrderSubtasks({}); }, {"at least one"});
  expect_error([] { InOrderSubtasks({KitchenSubtask::Kettle, KitchenSubtask::Kettle}); }, {"kettle", "twice"});
}

TEST(KitchenReward, CountsInOrderAndDefersOneDoneEarly) {
  InOrderSubtasks r({KitchenSubtask::Microwave, KitchenSubtask::Kettle, KitchenSubtask::BottomBurner,
                     KitchenSubtask::LightSwitch});
  Qpos q{};
  EXPECT_EQ(r.update(q.data()), 0);
  // The light switch, last in the task, is done first: it does not count yet.
  place(q, KitchenSubtask::LightSwitch);
  EXPECT_EQ(r.update(q.data()), 0);
  place(q, KitchenSubtask::Microwave);
  EXPECT_EQ(r.update(q.data()), 1);
  // The bottom burner out of turn: still 1.
  place(q, KitchenSubtask::BottomBurner);
  EXPECT_EQ(r.update(q.data()), 1);
  // Undoing the microwave after it counted takes nothing back.
  q[22] = 0.0;
  EXPECT_EQ(r.update(q.data()), 1);
  // The kettle counts, and with it the burner and the switch, still complete from before.
  place(q, KitchenSubtask::Kettle);
  EXPECT_EQ(r.update(q.data()), 4);
  EXPECT_TRUE(r.done());
  r.reset();
  EXPECT_EQ(r.count(), 0);

  // A sub-task done early and undone before its turn never counts.
  InOrderSubtasks s({KitchenSubtask::Microwave, KitchenSubtask::SlideCabinet});
  Qpos p{};
  place(p, KitchenSubtask::SlideCabinet);
  EXPECT_EQ(s.update(p.data()), 0);
  p[19] = 0.0;
  place(p, KitchenSubtask::Microwave);
  EXPECT_EQ(s.update(p.data()), 1);
  EXPECT_FALSE(s.done());
}

TEST(KitchenReward, ScorerEndsTheEpisodeAtFourAndReportsTheCount) {
  const NoEnvironment env;
  KitchenScorer scorer({KitchenSubtask::Microwave, KitchenSubtask::Kettle, KitchenSubtask::SlideCabinet,
                        KitchenSubtask::HingeCabinet});
  std::array<double, 60> obs{};
  scorer.begin(env, obs.data());
  Qpos q{};
  place(q, KitchenSubtask::Microwave);
  place(q, KitchenSubtask::Kettle);
  std::copy(q.begin(), q.end(), obs.begin());
  EXPECT_FALSE(scorer.after_step(env, obs.data(), 1));
  double metric = -1;
  scorer.finish(1, kKitchenEpisodeSteps, &metric);
  EXPECT_EQ(metric, 2.0);
  place(q, KitchenSubtask::SlideCabinet);
  place(q, KitchenSubtask::HingeCabinet);
  std::copy(q.begin(), q.end(), obs.begin());
  EXPECT_TRUE(scorer.after_step(env, obs.data(), 2));
  scorer.finish(2, kKitchenEpisodeSteps, &metric);
  EXPECT_EQ(metric, 4.0);
  // A new episode starts from zero.
  scorer.begin(env, obs.data());
  scorer.finish(0, kKitchenEpisodeSteps, &metric);
  EXPECT_EQ(metric, 0.0);

  const auto m = kitchen_metrics();
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].name, "subtasks");
  EXPECT_DOUBLE_EQ(m[0].normalised(3.0), 0.75);
}

}  // namespace fist
