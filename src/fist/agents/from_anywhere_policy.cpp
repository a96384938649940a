#include "fist/agents/from_anywhere_policy.h"

#include <algorithm>

#include "fist/common/error.h"

namespace fist {

FromAnywherePolicy::FromAnywherePolicy(std::unique_ptr<FistPolicy> fist, std::unique_ptr<FistPolicy> off_demo,
                                       std::unique_ptr<ReplayGraph> graph, float near_demo_squared,
                                       bool progress_lookup)
    : fist_(std::move(fist)), off_demo_(std::move(off_demo)), graph_(std::move(graph)),
      near_demo_squared_(near_demo_squared), leave_demo_squared_(near_demo_squared), progress_lookup_(progress_lookup) {
  if (!fist_ || !graph_) throw Error("FIST from anywhere: needs a FIST policy and a replay graph");
  if (fist_->options().source != SkillSource::InverseLookahead || !fist_->lookup())
    throw Error("FIST from anywhere: the FIST policy must draw z from the inverse skill model with a demo look-up");
  state_dim_ = fist_->lookup()->state_dim();
  const auto B = static_cast<size_t>(fist_->max_batch());
  obs_f_.resize(B * static_cast<size_t>(state_dim_));
  off_states_.resize(B * static_cast<size_t>(state_dim_));
  demo_d2_.resize(B);
  node_d2_.resize(B);
  graph_cost_.resize(B);
  embedded_.resize(B * static_cast<size_t>(fist_->lookup()->pool().embed_dim()));
  within_.reserve(static_cast<size_t>(fist_->lookup()->size()));  // every demo state: no allocation per step
  demo_index_.resize(B);
  node_.resize(B);
  off_slots_.reserve(B);
  targets_.resize(B * static_cast<size_t>(state_dim_));
  planned_.resize(B);
  on_demos_.assign(B, 0);
  episode_steps_.assign(B, 0);
  if (off_demo_ && (off_demo_->max_batch() != fist_->max_batch() || off_demo_->options().source != SkillSource::InverseLookahead))
    throw Error("FIST from anywhere: the off-demo skills must use the inverse model and serve the same batch");
  if (off_demo_) off_actions_.resize(B * static_cast<size_t>(off_demo_->action_dim()));
}

void FromAnywherePolicy::set_leave_demo_squared(float leave_demo_squared) {
  if (!(leave_demo_squared >= near_demo_squared_))
    throw Error("FIST from anywhere: the distance at which a slot leaves the demos (" +
                std::to_string(leave_demo_squared) + ", squared) must be at least the one at which it joins them (" +
                std::to_string(near_demo_squared_) + ")");
  leave_demo_squared_ = leave_demo_squared;
}

void FromAnywherePolicy::set_plan_lead(float lead, float max_cost) {
  if (!(lead >= 0) || !(max_cost >= 0))
    throw Error("FIST from anywhere: the plan's lead and its longest path must be at least 0 skills, got " +
                std::to_string(lead) + " and " + std::to_string(max_cost));
  if (lead > 0 && graph_->distance() != LookupDistance::Euclidean)
    throw Error("FIST from anywhere: a plan target led from the agent needs a graph over the Euclidean distance");
  lead_target_.resize(static_cast<size_t>(state_dim_));
  plan_lead_ = lead;
  plan_lead_max_cost_ = max_cost;
}

void FromAnywherePolicy::trace_to(std::FILE* trace) {
  trace_ = trace;
  if (trace_) std::fprintf(trace_, "slot,step,x,y,plan,demo_d2,target_x,target_y,plan_cost\n");
}

void FromAnywherePolicy::select_targets(int64_t n, const double* observations) {
  if (n < 1 || n > max_batch())
    throw Error("FIST from anywhere: batch of " + std::to_string(n) + " outside 1.." + std::to_string(max_batch()));
  DemoLookup& demos = *fist_->lookup();
  const int64_t S = state_dim_;
  for (int64_t i = 0; i < n * S; ++i) obs_f_[static_cast<size_t>(i)] = static_cast<float>(observations[i]);
  // The states embedded once, for the nearest demo state and the progress look-up both.
  demos.embed(n, obs_f_.data(), embedded_.data());
  const int64_t E = demos.pool().embed_dim();
  for (int64_t b = 0; b < n; ++b) {
    const auto i = static_cast<size_t>(b);
    demo_index_[i] = demos.pool().nearest_embedded(embedded_.data() + b * E, &demo_d2_[i]);
    on_demos_[i] = demo_d2_[i] <= near_demo_squared_ || (on_demos_[i] && demo_d2_[i] <= leave_demo_squared_);
  }
  // Near the demos, the demo state within a skill with the fewest steps left to its demo's end
  // (the nearest one on ties): where demos pass one place in opposite directions, the nearest
  // state alone flips between them and stalls the agent.
  for (int64_t b = 0; b < n && progress_lookup_; ++b) {
    if (!on_demos_[static_cast<size_t>(b)]) continue;
    within_.clear();
    demos.pool().within_embedded(embedded_.data() + b * E, near_demo_squared_, within_.capacity(), within_);
    int64_t best = demo_index_[static_cast<size_t>(b)];
    for (const auto& [d2, index] : within_)
      if (demos.steps_to_end(index) < demos.steps_to_end(best)) best = index;
    demo_index_[static_cast<size_t>(b)] = best;
  }
  // FIST's own target where a demo is within a skill; the others ask the graph.
  off_slots_.clear();
  std::fill(planned_.begin(), planned_.begin() + n, 0);
  for (int64_t b = 0; b < n; ++b) {
    const float* target = demos.state(demos.lookahead_index(demo_index_[static_cast<size_t>(b)]));
    std::copy(target, target + S, targets_.begin() + b * S);
    if (!on_demos_[static_cast<size_t>(b)]) {
      std::copy(obs_f_.begin() + b * S, obs_f_.begin() + (b + 1) * S,
                off_states_.begin() + static_cast<std::ptrdiff_t>(off_slots_.size()) * S);
      off_slots_.push_back(b);
    }
  }
  const int64_t m = static_cast<int64_t>(off_slots_.size());
  if (m > 0) {
    graph_->nearest(m, off_states_.data(), node_.data(), node_d2_.data());
    // A node farther than two skills is no plan from here: in a pocket the data never entered, the
    // nearest node may lie beyond a wall, and aiming at its path drives the agent into the wall.
    const float far_squared = 4.f * graph_->skill_radius_squared();
    for (int64_t i = 0; i < m; ++i) {
      const int64_t node = node_[static_cast<size_t>(i)];
      graph_cost_[static_cast<size_t>(off_slots_[static_cast<size_t>(i)])] = graph_->cost_to_goal(node);
      // No path known, or no node near: FIST's own target.
      if (!graph_->reaches_demos(node) || node_d2_[static_cast<size_t>(i)] > far_squared) continue;
      const float* target = graph_->target(node);
      if (plan_lead_ > 0) {
        graph_->lead_target(node, off_states_.data() + i * S, plan_lead_, plan_lead_max_cost_, lead_target_.data());
        target = lead_target_.data();
      }
      std::copy(target, target + S, targets_.begin() + off_slots_[static_cast<size_t>(i)] * S);
      planned_[static_cast<size_t>(off_slots_[static_cast<size_t>(i)])] = 1;
      ++planned_steps_;
    }
  }
  steps_ += n;
  for (int64_t b = 0; b < n; ++b) {
    const auto i = static_cast<size_t>(b);
    if (trace_) {
      const double* o = observations + b * S;
      const double* t = targets_.data() + b * S;
      std::fprintf(trace_, "%lld,%lld,%.9g,%.9g,%d,%.6g,%.6g,%.6g,", static_cast<long long>(b),
                   static_cast<long long>(episode_steps_[i]), o[0], S > 1 ? o[1] : 0.0, planned_[i] ? 1 : 0,
                   demo_d2_[i], t[0], S > 1 ? t[1] : 0.0);
      if (!on_demos_[i]) std::fprintf(trace_, "%.6g", graph_cost_[i]);
      std::fputc('\n', trace_);
    }
    ++episode_steps_[i];
  }
}

void FromAnywherePolicy::act_batch(int64_t n, const double* observations, double* actions) {
  select_targets(n, observations);
  fist_->act_batch_with_targets(n, observations, targets_.data(), actions);
  if (off_demo_) {
    // Both keep every slot's skill current (each re-selects on its own schedule); a slot takes the
    // off-demo action while it is away from the demos, whether its target is the plan's or not.
    const int64_t A = off_demo_->action_dim();
    off_demo_->act_batch_with_targets(n, observations, targets_.data(), off_actions_.data());
    for (int64_t b = 0; b < n; ++b)
      if (!on_demos_[static_cast<size_t>(b)])
        for (int64_t k = 0; k < A; ++k) actions[b * A + k] = off_actions_[static_cast<size_t>(b * A + k)];
  }
}

}  // namespace fist
