#pragma once
// The semi-parametric FIST policy (paper Algorithm 1; docs/design.md, FIST policy). Every step: find the demo state
// nearest to the current state (learned distance ||h(s) - h(s')||^2, or Euclidean), look H steps
// ahead in that demo (clamped to its last state), draw a skill z ~ q_psi(z | s_t, target) (or take
// its mean), and decode the action pi_theta(a | s_t, z). z is re-selected every k steps.
//
// The same skill executor also runs the SPiRL baseline and its look-up ablations (paper Table 6):
// z ~ p(z | s_t), p(z | nearest demo state) or p(z | the state H after it), with SPiRL's prior.
//
// Plain arrays in and out, and all memory is allocated at construction: act() allocates nothing,
// so it can sit inside a robot's control loop. Up to `max_batch` environments are served at once
// (one slot each), with the networks batched across them.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/runtime/demo_lookup.h"
#include "fist/runtime/dense_network.h"
#include "fist/common/rng.h"
#include "fist/runtime/demo_states.h"

namespace fist {

// The trained networks of a skill agent, exported for inference.
struct FistNetworks {
  DenseNetwork decoder;           // cat(s, z) -> a
  DenseNetwork inverse;           // cat(s_t, s_t+H) -> (mu, log sigma) of z; empty when not trained
  DenseNetwork state_prior;       // s -> (mu, log sigma) of z (SPiRL); empty when not trained
  DenseNetwork distance_encoder;  // s -> h(s); empty: Euclidean look-up only
  int64_t state_dim = 0, action_dim = 0, latent_dim = 0;
  int64_t goal_dim = 0;  // leading coordinates of the target the inverse model reads (0: all)
  bool goal_relative = false;  // the inverse model reads them minus the state's own
  int64_t hidden_state_dims = 0;  // leading state coordinates the networks read as 0
  int64_t horizon = 0;  // H of the windows the skills were trained on (0: not known)
  float log_sigma_min = -10.f, log_sigma_max = 2.f;
};

// Where z comes from.
enum class SkillSource {
  InverseLookahead,     // FIST: q_psi(z | s_t, demo state H after the nearest)
  StatePrior,           // SPiRL: p(z | s_t)
  StatePriorClosest,    // SPiRL (closest): p(z | nearest demo state)
  StatePriorLookahead,  // SPiRL (H-steps): p(z | demo state H after the nearest)
};

struct FistPolicyOptions {
  // H: look-ahead along the demo. 0: the networks' own (FistNetworks::horizon); another value
  // than theirs is refused, since the inverse model maps a state and the one H later to a skill.
  int64_t horizon = 10;
  LookupDistance distance = LookupDistance::Learned;
  int64_t lookup_dims = 0;                // Euclidean look-up over the first k coordinates (0: all)
  SkillSource source = SkillSource::InverseLookahead;
  bool sample_z = true;                   // sample z (the authors' code) or take the mean
  int reselect_every = 1;                 // k: env steps between skill re-selections
  int64_t max_batch = 1;                  // environments served at once
  bool half_precision_weights = false;    // store the networks' weights as IEEE halves (dense_network.h)
};

// "learned" / "euclidean"; "inverse" / "prior" / "prior-closest" / "prior-h-ahead".
const char* lookup_distance_name(LookupDistance distance);
LookupDistance lookup_distance_named(const std::string& name);  // throws fist::Error
const char* skill_source_name(SkillSource source);
SkillSource skill_source_named(const std::string& name);  // throws fist::Error

class FistPolicy final : public BatchPolicy {
 public:
  // `demos`: every demo state pooled (agents/pooled_demos.h makes them from a dataset); not needed,
  // and may be empty, for SkillSource::StatePrior.
  FistPolicy(FistNetworks networks, const DemoStates& demos, const FistPolicyOptions& options);

  // Starts a new episode in `slot`: re-selects z at the next step, reseeds z sampling.
  void reset(int64_t slot, uint64_t seed) override;
  int64_t max_batch() const override { return options_.max_batch; }
  int64_t observation_size() const override { return state_dim_; }
  int64_t action_size() const override { return action_dim_; }
  void reset(uint64_t seed) { reset(0, seed); }
  // One control step for slot 0: observation [S] -> action [A].
  void act(const double* observation, double* action) { act_batch(1, observation, action); }
  // One control step for slots 0..n-1: observations [n, S] -> actions [n, A].
  void act_batch(int64_t n, const double* observations, double* actions) override;
  // Like act_batch, but conditions the inverse model on caller-given targets [n, S] instead of the
  // demo look-ahead (the paper's FIST-oracle ablation; tests).
  void act_batch_with_targets(int64_t n, const double* observations, const double* targets, double* actions);

  // The demo look-up (null for SkillSource::StatePrior).
  DemoLookup* lookup() { return lookup_.get(); }
  // The pooled demo state nearest to `observation` under the policy's distance.
  int64_t nearest_demo_state(const double* observation) { return lookup_->nearest(observation); }
  int64_t lookahead_index(int64_t index) const { return lookup_->lookahead_index(index); }
  const float* demo_state(int64_t index) const { return lookup_->state(index); }
  int64_t demo_state_count() const { return lookup_->size(); }
  const FistPolicyOptions& options() const { return options_; }
  int64_t state_dim() const { return state_dim_; }
  int64_t action_dim() const { return action_dim_; }

 private:
  // Marks the slots among 0..n-1 whose skill is due for re-selection; returns how many.
  int64_t due_slots(int64_t n);
  // Runs the skill network on the rows gathered in skill_in_ and draws z for the due slots.
  void sample_skills(const DenseNetwork& network);
  void decode(int64_t n, const double* observations, double* actions);

  FistNetworks nets_;
  FistPolicyOptions options_;
  int64_t state_dim_, action_dim_, latent_dim_, goal_dim_;
  std::unique_ptr<DemoLookup> lookup_;
  // Per slot.
  std::vector<Rng> rngs_;
  std::vector<int> steps_since_select_;
  std::vector<float> z_;  // [B, Z]
  // Scratch, sized for max_batch.
  std::vector<float> obs_f_, skill_in_, skill_out_, decoder_in_, decoder_out_, scratch_;
  std::vector<int64_t> selecting_, nearest_;  // slots that re-select z this step; their look-ups
};

}  // namespace fist
