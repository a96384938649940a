// SPiRL adapted to imitation (paper section 4.1) and the look-up ablations of Table 6: the same
// pretrained and fine-tuned skill model, with z from SPiRL's state prior p(z | s).
#include "fist/experiments/methods/methods.h"
#include "fist/training/skill_trainer.h"

namespace fist {
namespace {

// SPiRL's policy: z from its prior p(z | s) given the state itself (no look-up) or a demo state
// (the learned look-up, with `distance`), re-selected every step.
PolicySpec spirl_spec(SkillSource source, const std::string& skills, const std::string& distance = "") {
  PolicySpec s;
  s.skills = skills;
  s.z_from = source;
  if (source == SkillSource::StatePrior) s.lookup = LookupDistance::Euclidean;  // no look-up at all
  s.distance_model = distance;
  return s;
}

Method spirl_variant(std::string name, std::string description, SkillSource source) {
  std::vector<SharedStage> shared = {skill_pretraining_stage()};
  if (source != SkillSource::StatePrior) shared.push_back(distance_pretraining_stage());
  return {std::move(name), MethodOrigin::Paper, std::move(description), [source](MethodContext& c, int64_t max_batch) {
            const std::string distance = source == SkillSource::StatePrior ? "" : c.finetuned_distance().model_path;
            return c.skill_policy(spirl_spec(source, c.finetuned_skills().model_path, distance), max_batch);
          },
          shared};
}

}  // namespace

Method spirl_method() {
  return spirl_variant("spirl", "SPiRL: fine-tuned skills, z ~ p(z | s_t) from the state prior", SkillSource::StatePrior);
}
Method spirl_prior_finetune_method() {
  // The released maze configurations fine-tune only the prior (docs/design.md).
  return {"spirl-prior-ft", MethodOrigin::Authors,
          "SPiRL with only its prior p(z | s) fine-tuned on the demos (encoder and decoder as pretrained), as the "
          "authors' maze configurations",
          [](MethodContext& c, int64_t max_batch) {
            SkillTrainingConfig tune = c.skill_finetune_config();
            tune.finetune = "inverse";  // the priors only; the same stage as --finetune inverse
            const std::string pre = c.pretrained_skills().model_path;
            const TrainingResult f =
                c.stage("skill fine-tuning (priors only)", {"skills_finetuned", to_json(tune), StageInput::Demos, pre},
                        [&](const std::string& dir) { return train_skills(c.demos(), tune, dir, pre); });
            return c.skill_policy(spirl_spec(SkillSource::StatePrior, f.model_path), max_batch);
          },
          {skill_pretraining_stage()}};
}

// The paper explains FIST's lead over SPiRL by the state prior's many modes, which need more demos
// to narrow to the task's order than FIST's future-conditioned prior: from one demo, the same
// fine-tuned skills as FIST's one-shot run test that.
Method spirl_one_shot_method() {
  return {"spirl-one-shot", MethodOrigin::Paper, "SPiRL from one demo: the skills fine-tuned on the first demo alone (as fist-one-shot's)",
          [](MethodContext& c, int64_t max_batch) {
            const OneDemoSkills s = finetune_skills_on_one_demo(c);
            PolicySpec spec = spirl_spec(SkillSource::StatePrior, s.model_path);
            spec.first_demos = 1;  // s.demo
            return c.skill_policy(spec, max_batch);
          },
          {skill_pretraining_stage()}};
}

Method spirl_closest_method() {
  return spirl_variant("spirl-closest", "SPiRL (closest): z ~ p(z | the nearest demo state)",
                       SkillSource::StatePriorClosest);
}
Method spirl_h_steps_method() {
  return spirl_variant("spirl-h-steps", "SPiRL (H-steps): z ~ p(z | the demo state H after the nearest)",
                       SkillSource::StatePriorLookahead);
}

}  // namespace fist
