// The registry of the methods every task has: one line per method (see experiments/method.h).
#include "fist/experiments/methods/methods.h"

#include "fist/common/error.h"

namespace fist {

const char* origin_name(MethodOrigin origin) {
  switch (origin) {
    case MethodOrigin::Paper: return "paper";
    case MethodOrigin::Authors: return "authors";
    case MethodOrigin::BeyondThePaper: return "beyond-the-paper";
  }
  return "?";
}

const char* origin_label(MethodOrigin origin) {
  switch (origin) {
    case MethodOrigin::Paper: return "the paper's";
    case MethodOrigin::Authors: return "the authors' code";
    case MethodOrigin::BeyondThePaper: return "beyond the paper";
  }
  return "?";
}

MethodOrigin origin_named(const std::string& name, const std::string& where) {
  for (const auto o : {MethodOrigin::Paper, MethodOrigin::Authors, MethodOrigin::BeyondThePaper})
    if (name == origin_name(o)) return o;
  throw Error(where + ": origin '" + name + "' is none of paper, authors, beyond-the-paper");
}

SharedStage skill_pretraining_stage() {
  return {"skill pretraining", [](MethodContext& c) { c.pretrained_skills(); }};
}
SharedStage distance_pretraining_stage() {
  return {"distance pretraining", [](MethodContext& c) { c.pretrained_distance(); }};
}

const std::vector<Method>& generic_methods() {
  static const std::vector<Method> methods = {
      fist_method(),
      fist_from_anywhere_method(),
      spirl_method(),
      spirl_prior_finetune_method(),
      bc_method(),
      goal_bc_method(),
      fist_euclidean_method(),
      fist_mean_z_method(),
      spirl_closest_method(),
      spirl_h_steps_method(),
      fist_no_finetune_method(),
      fist_no_pretrain_method(),
      fist_reselect_method(5),
      fist_reselect_method(10),
      fist_one_shot_method(),
      spirl_one_shot_method(),
  };
  return methods;
}

}  // namespace fist
