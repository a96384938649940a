#pragma once
// FIST from anywhere (beyond the paper; docs/design.md, FIST from anywhere): FIST where a demo
// state lies within one skill of the current state (closer under the look-up's distance than the
// median distance of data states H apart), and elsewhere the replay graph's plan over the offline
// data toward the demos, its next target fed to the same inverse skill model q(z | s_t, target).
// A start where no demo passes (a dead end the demos never enter) then still reaches the goal.
// Near the demos, the look-up takes the demo state within a skill that is closest to its demo's
// end, not the nearest one, so demos that cross or pass in opposite directions do not stall it.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <utility>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/runtime/fist_policy.h"
#include "fist/agents/replay_graph.h"

namespace fist {

class FromAnywherePolicy final : public BatchPolicy {
 public:
  // `fist` must use the inverse skill model and a demo look-up. A state is near the demos when its
  // nearest demo state under the look-up's distance is within `near_demo_squared` (the median
  // squared distance of data states H apart, median_squared_distance()).
  // `off_demo` (may be null: `fist` serves both) acts away from the demos: the pretrained skills,
  // which know the whole offline data where the fine-tuned ones have narrowed to the demos.
  // With `progress_lookup` false, the nearest demo state's look-ahead is the target near the
  // demos, as FIST's.
  FromAnywherePolicy(std::unique_ptr<FistPolicy> fist, std::unique_ptr<FistPolicy> off_demo,
                     std::unique_ptr<ReplayGraph> graph, float near_demo_squared, bool progress_lookup = true);
  // Hysteresis: a slot that is near the demos stays with them until its nearest demo state is
  // farther than `leave_demo_squared` (at least near_demo_squared), so that at the edge of the
  // demos' reach it does not flip between the plan's target and the demo's at every step.
  void set_leave_demo_squared(float leave_demo_squared);
  // Aim a planned slot at the point of its path `lead` skills from the agent itself, within
  // `max_cost` skills of path from its nearest node (ReplayGraph::lead_target; Euclidean graphs);
  // 0 (the default): the node's own target.
  void set_plan_lead(float lead, float max_cost);
  int64_t max_batch() const override { return fist_->max_batch(); }
  int64_t observation_size() const override { return fist_->observation_size(); }
  int64_t action_size() const override { return fist_->action_size(); }
  void reset(int64_t slot, uint64_t seed) override {
    fist_->reset(slot, seed);
    if (off_demo_) off_demo_->reset(slot, seed);
    on_demos_.at(static_cast<size_t>(slot)) = 0;
    episode_steps_.at(static_cast<size_t>(slot)) = 0;
  }
  void act_batch(int64_t n, const double* observations, double* actions) override;

  // Chooses every slot's target for the observations [n, S] (act_batch() does this first): the
  // look-ahead of a demo state near it, or the plan's next state.
  void select_targets(int64_t n, const double* observations);
  const double* target(int64_t slot) const { return targets_.data() + slot * state_dim_; }
  bool follows_plan(int64_t slot) const { return planned_[static_cast<size_t>(slot)] != 0; }

  const ReplayGraph& graph() const { return *graph_; }
  // Writes a CSV line per slot and step to `trace` (null: none): the slot, its step in the episode,
  // the state's first two coordinates, whether it follows the plan, the squared distance to the
  // nearest demo state, the target's first two coordinates and the plan's cost to the goal (skills;
  // empty near the demos). For seeing where and why an agent stalls; the caller owns the file.
  void trace_to(std::FILE* trace);
  // Control steps so far that followed the plan, and all control steps (per slot summed).
  int64_t planned_steps() const { return planned_steps_; }
  int64_t steps() const { return steps_; }

 private:
  std::unique_ptr<FistPolicy> fist_, off_demo_;
  std::unique_ptr<ReplayGraph> graph_;
  int64_t state_dim_;
  float near_demo_squared_, leave_demo_squared_;
  bool progress_lookup_;
  float plan_lead_ = 0, plan_lead_max_cost_ = 0;
  std::vector<float> lead_target_;  // one slot's led target
  int64_t planned_steps_ = 0, steps_ = 0;
  std::vector<float> obs_f_, off_states_, demo_d2_, node_d2_, graph_cost_, embedded_;
  std::vector<std::pair<float, int64_t>> within_;
  std::vector<int64_t> demo_index_, off_slots_, node_, episode_steps_;
  std::FILE* trace_ = nullptr;
  std::vector<double> targets_, off_actions_;
  std::vector<char> planned_, on_demos_;
};

}  // namespace fist
