#pragma once
// The method definitions the registry lists, a file per family under experiments/methods/.
#include <memory>
#include <string>

#include "fist/agents/fist_policy.h"
#include "fist/experiments/pointmaze_method.h"

namespace fist {

PointMazeMethod fist_method();              // fist.cpp: the paper's FIST
PointMazeMethod fist_euclidean_method();    // fist.cpp: Euclidean look-up
PointMazeMethod fist_no_finetune_method();  // fist.cpp: pretrained models only
PointMazeMethod fist_no_pretrain_method();  // fist.cpp: trained on the demos only
PointMazeMethod fist_oracle_method();       // fist.cpp: waypoint-controller look-ahead
PointMazeMethod fist_reselect_method(int every);  // fist.cpp: z re-selected every k steps
PointMazeMethod fist_one_shot_method();     // fist.cpp: a single demo
PointMazeMethod spirl_method();             // spirl.cpp: SPiRL's prior p(z | s_t)
PointMazeMethod spirl_prior_finetune_method();  // spirl.cpp: only the prior fine-tuned
PointMazeMethod spirl_closest_method();     // spirl.cpp: p(z | nearest demo state)
PointMazeMethod spirl_h_steps_method();     // spirl.cpp: p(z | demo state H after it)
PointMazeMethod fist_noisy_data_method();   // noisy_data.cpp: skills from far noisier data
PointMazeMethod bc_method();                // bc.cpp: BC+FT
PointMazeMethod goal_bc_method();           // bc.cpp: Goal-BC with FIST's look-up

// A skill-space policy from a skill model.pt and (for the learned look-up) a distance model.pt,
// pooling `demos`.
std::unique_ptr<FistPolicy> make_skill_policy(const std::string& skills_path, const std::string& distance_path,
                                              const Dataset& demos, FistPolicyOptions options);

}  // namespace fist
