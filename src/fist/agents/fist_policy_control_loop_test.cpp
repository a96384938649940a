// Properties of FIST's control step that a robot's control loop relies on: it allocates nothing,
// and a skill is kept for exactly k steps before it is re-selected.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <functional>
#include <new>

#include "fist/agents/pooled_demos.h"
#include "fist/agents/export_networks.h"
#include "fist/runtime/fist_policy.h"
#include "fist/models/torch_setup.h"

// Counts operator new calls made on this thread while counting is on. Replacing the global
// operators is how a test sees allocations made deep inside std::vector and friends.
namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace

void* operator new(std::size_t n) {
  if (counting) ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (counting) ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace fist {
namespace {

FistNetworks networks(bool with_distance) {
  seed_torch(3);
  auto model = SkillModel(SkillModelConfig::maze(4, 2));
  model->eval();
  auto distance = DistanceModel(DistanceModelConfig::for_state_dim(4));
  return export_fist_networks(*model, with_distance ? distance.get() : nullptr);
}

Dataset line_demo() {
  Dataset d;
  d.observations = Array2D(20, 4);
  d.actions = Array2D(20, 2);
  d.rewards.assign(20, 0);
  d.terminals.assign(20, 0);
  d.timeouts.assign(20, 0);
  for (int t = 0; t < 20; ++t) d.observations.at(t, 0) = 0.5 * t;
  d.terminals[19] = 1;
  return d;
}

long allocations_during(const std::function<void()>& f) {
  allocations = 0;
  counting = true;
  f();
  counting = false;
  return allocations;
}

}  // namespace

TEST(FistControlStep, ActAllocatesNothing) {
  const Dataset demos = line_demo();
  for (const bool learned : {true, false}) {
    for (const bool half : {false, true}) {
      FistPolicyOptions o;
      o.distance = learned ? LookupDistance::Learned : LookupDistance::Euclidean;
      o.half_precision_weights = half;
      o.max_batch = 4;
      FistPolicy policy(networks(learned), pooled_demos(demos), o);
      for (int64_t b = 0; b < 4; ++b) policy.reset(b, 11 + b);
      double obs[16] = {1, 0.2, 0, 0, 3, 0.1, 0, 0, 5, 0, 0.3, 0, 7, -0.1, 0, 0.2};
      double act[8];
      policy.act_batch(4, obs, act);  // warm: the first step may touch lazily sized state
      const long during = allocations_during([&] {
        for (int t = 0; t < 50; ++t) {
          policy.act_batch(4, obs, act);
          policy.act(obs, act);
          obs[0] += 0.01;
        }
      });
      EXPECT_EQ(during, 0) << "learned " << learned << ", half " << half;
    }
  }
  // The counter itself works: a vector allocates.
  EXPECT_GT(allocations_during([] { std::vector<int> v(10); }), 0);
}

// With a fixed observation the action changes only when z does, so the steps where the action
// changes are the re-selections: after exactly k steps, and every step when k = 1.
TEST(FistControlStep, SkillIsReselectedEveryKSteps) {
  const Dataset demos = line_demo();
  for (const int k : {1, 3, 4}) {
    FistPolicyOptions o;
    o.distance = LookupDistance::Euclidean;
    o.reselect_every = k;
    FistPolicy policy(networks(false), pooled_demos(demos), o);
    policy.reset(5);
    const double obs[4] = {2.0, 0.1, 0.0, 0.0};
    std::vector<std::array<double, 2>> actions;
    for (int t = 0; t < 3 * k + 1; ++t) {
      double a[2];
      policy.act(obs, a);
      actions.push_back({a[0], a[1]});
    }
    for (int t = 1; t < static_cast<int>(actions.size()); ++t) {
      const bool reselected = t % k == 0;
      if (reselected)
        EXPECT_NE(actions[t], actions[t - 1]) << "k " << k << ", step " << t;
      else
        EXPECT_EQ(actions[t], actions[t - 1]) << "k " << k << ", step " << t;
    }
    // A reset starts a new skill at the next step.
    policy.reset(6);
    double a[2];
    policy.act(obs, a);
    EXPECT_NE((std::array<double, 2>{a[0], a[1]}), actions.back()) << "k " << k;
  }
}

}  // namespace fist
