#pragma once
// Exports trained torch modules to the plain float networks the control loop runs (see
// dense_network.h): BatchNorm in inference mode is folded into the linear layer before it.
#include "fist/runtime/dense_network.h"
#include "fist/runtime/fist_policy.h"
#include "fist/models/action_policy.h"
#include "fist/models/block_mlp.h"
#include "fist/models/distance_model.h"
#include "fist/models/skill_model.h"

namespace fist {

DenseNetwork export_block_mlp(BlockMlpImpl& mlp);
DenseNetwork export_distance_encoder(DistanceModelImpl& distance);
// `distance` may be null: the policy can then only use the Euclidean look-up.
FistNetworks export_fist_networks(SkillModelImpl& model, DistanceModelImpl* distance);
// BC / Goal-BC: input s (or cat(s, goal)) -> (mu, log sigma) of the action.
DenseNetwork export_action_policy(ActionPolicyImpl& policy);

}  // namespace fist
