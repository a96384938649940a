#pragma once
// The generic method definitions the registry lists, a file per family under experiments/methods/.
#include <memory>
#include <string>

#include "fist/runtime/fist_policy.h"
#include "fist/experiments/method.h"

namespace fist {

Method fist_method();              // fist.cpp: the paper's FIST
Method fist_from_anywhere_method();  // fist.cpp: FIST plus a plan over the offline data to the demos
Method fist_euclidean_method();    // fist.cpp: Euclidean look-up
Method fist_mean_z_method();       // fist.cpp: the inverse model's mean z
// fist.cpp: the inverse model and the look-up on the leading `position_dims` coordinates (a maze's x,
// y); `relative`: the inverse model reads them as the target minus the state's own; `egocentric`
// (relative too): no network reads the state's own position
Method fist_position_targets_method(int64_t position_dims, bool relative = false, bool egocentric = false);
// fist.cpp: FIST from anywhere with the relative position-target skills, the plan over positions
Method fist_position_anywhere_method(int64_t position_dims, bool egocentric = false);
Method fist_no_finetune_method();  // fist.cpp: pretrained models only
Method fist_no_pretrain_method();  // fist.cpp: trained on the demos only
Method fist_reselect_method(int every);  // fist.cpp: z re-selected every k steps
Method fist_one_shot_method();     // fist.cpp: a single demo
Method spirl_method();             // spirl.cpp: SPiRL's prior p(z | s_t)
Method spirl_prior_finetune_method();  // spirl.cpp: only the prior fine-tuned
Method spirl_one_shot_method();    // spirl.cpp: SPiRL from a single demo
Method spirl_closest_method();     // spirl.cpp: p(z | nearest demo state)
Method spirl_h_steps_method();     // spirl.cpp: p(z | demo state H after it)
Method bc_method();                // bc.cpp: BC+FT
Method goal_bc_method();           // bc.cpp: Goal-BC with FIST's look-up

// fist.cpp: the first demo alone and the pretrained skills fine-tuned on it, a stage that FIST's
// and SPiRL's one-shot methods share.
struct OneDemoSkills {
  Dataset demo;
  std::string model_path;
};
OneDemoSkills finetune_skills_on_one_demo(MethodContext& c);

// A skill-space policy from a skill model.pt and (for the learned look-up) a distance model.pt,
// pooling `demos`.
std::unique_ptr<FistPolicy> make_skill_policy(const std::string& skills_path, const std::string& distance_path,
                                              const Dataset& demos, FistPolicyOptions options);

}  // namespace fist
