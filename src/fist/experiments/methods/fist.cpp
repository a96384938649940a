// FIST and its ablations (paper Table 4; section 4.3; appendix C).
#include "fist/agents/load_networks.h"
#include "fist/agents/pooled_demos.h"
#include "fist/experiments/methods/methods.h"
#include "fist/experiments/task.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist {

std::unique_ptr<FistPolicy> make_skill_policy(const std::string& skills_path, const std::string& distance_path,
                                              const Dataset& demos, FistPolicyOptions options) {
  return std::make_unique<FistPolicy>(load_fist_networks(skills_path, distance_path), pooled_demos(demos), options);
}

namespace {

// FIST's policy (the paper's settings, the task's re-selection) with these skills and distance.
PolicySpec fist_spec(const MethodContext& c, const std::string& skills, const std::string& distance) {
  PolicySpec s;
  s.skills = skills;
  s.distance_model = distance;
  s.reselect_every = c.task().skill_reselect_every();
  return s;
}

// The fine-tuned skills and distance with `adjust` applied to the paper's settings.
Method fist_variant(std::string name, MethodOrigin origin, std::string description,
                    std::function<void(PolicySpec&)> adjust) {
  PolicySpec probe;
  adjust(probe);
  std::vector<SharedStage> shared = {skill_pretraining_stage()};
  if (probe.lookup == LookupDistance::Learned) shared.push_back(distance_pretraining_stage());
  return {std::move(name), origin, std::move(description), [adjust](MethodContext& c, int64_t max_batch) {
            PolicySpec s = fist_spec(c, "", "");
            adjust(s);
            s.skills = c.finetuned_skills().model_path;
            if (s.lookup == LookupDistance::Learned) s.distance_model = c.finetuned_distance().model_path;
            return c.skill_policy(s, max_batch);
          },
          shared};
}

}  // namespace

Method fist_method() {
  return fist_variant("fist", MethodOrigin::Paper, "FIST: fine-tuned skills, learned distance look-up, z sampled every step",
                      [](PolicySpec&) {});
}

// FIST from anywhere (docs/design.md, FIST from anywhere): the pretrained skills everywhere, the
// fine-tuned distance's look-up taking the demo state within a skill closest to its demo's end,
// and a plan over the offline data where no demo state is within a skill. The plan's graph links
// nearby states by plain Euclidean distance: locally the state space measures reachability well
// (a link never crosses a wall), where the learned distance, trained for ranking over longer
// ranges, misjudged short hops.
Method fist_from_anywhere_method() {
  return {"fist-anywhere", MethodOrigin::BeyondThePaper,
          "FIST from anywhere (beyond the paper): the pretrained skills; near the demos FIST's look-up aiming along "
          "the demo closest to its end, elsewhere a plan over the offline data to them",
          [](MethodContext& c, int64_t max_batch) {
            // The pretrained skills, not the fine-tuned ones: on the paper budget's 10,000-step
            // skills, fine-tuning on the 10 demos left some seeds' skills stalling at corners the
            // pretrained ones pass (Right, seed 1: 0.71 success against 0.93). z sampled, as FIST's.
            PolicySpec s = fist_spec(c, c.pretrained_skills().model_path, c.finetuned_distance().model_path);
            // The plan's defaults: a Euclidean graph; near the demos where a demo state, under
            // FIST's learned distance, is within the median distance of data states one skill (H
            // steps) apart.
            s.plan = PlanSpec{};
            return c.skill_policy(s, max_batch);
          },
          {skill_pretraining_stage(), distance_pretraining_stage()}};
}

namespace {

struct PositionSkills {
  std::string pretrained, finetuned;  // model paths
};

// Skills whose inverse model reads only the target's position (`relative`: as the offset from the
// state's; `egocentric`: and no network reads the state's own position): pretrained and fine-tuned
// as FIST's, in stages of their own (the inverse model's input differs).
SkillTrainingConfig position_skill_config(const MethodContext& c, int64_t position_dims, bool relative, bool egocentric) {
  SkillTrainingConfig pre = c.skill_pretraining_config();
  pre.model.inverse_goal_dims = position_dims;
  pre.model.inverse_goal_relative = relative;
  if (egocentric) pre.model.hidden_state_dims = position_dims;
  return pre;
}

TrainingResult pretrain_position_skills(MethodContext& c, const SkillTrainingConfig& pre) {
  return c.stage("skill pretraining (position targets)", {"skills", to_json(pre), StageInput::Data},
                 [&](const std::string& dir) { return train_skills(c.data(), pre, dir); });
}

// The pretraining as a shared stage, named by the inverse model's input.
SharedStage position_skill_stage(int64_t position_dims, bool relative, bool egocentric) {
  return {"skill pretraining (position targets: " + std::to_string(position_dims) + " dims" +
              (relative ? ", relative" : "") + (egocentric ? ", egocentric" : "") + ")",
          [=](MethodContext& c) { pretrain_position_skills(c, position_skill_config(c, position_dims, relative, egocentric)); }};
}

PositionSkills train_position_skills(MethodContext& c, int64_t position_dims, bool relative, bool egocentric = false) {
  const SkillTrainingConfig pre = position_skill_config(c, position_dims, relative, egocentric);
  const TrainingResult p = pretrain_position_skills(c, pre);
  SkillTrainingConfig tune = c.skill_finetune_config();
  tune.model = pre.model;
  const TrainingResult t = c.stage(
      "skill fine-tuning (position targets)", {"skills_finetuned", to_json(tune), StageInput::Demos, p.model_path},
      [&](const std::string& dir) { return train_skills(c.demos(), tune, dir, p.model_path); });
  return {p.model_path, t.model_path};
}

PolicySpec position_lookup_spec(const MethodContext& c, const std::string& skills, int64_t position_dims) {
  PolicySpec s = fist_spec(c, skills, "");
  s.lookup = LookupDistance::Euclidean;
  s.lookup_dims = position_dims;
  return s;
}

}  // namespace

Method fist_position_targets_method(int64_t position_dims, bool relative, bool egocentric) {
  return {egocentric ? "fist-egocentric" : relative ? "fist-position-relative" : "fist-position", MethodOrigin::BeyondThePaper,
          "FIST with position targets (beyond the paper): the inverse model and the look-up read only the position "
          "(the first " + std::to_string(position_dims) + " coordinates) of the demo state H ahead" +
              (relative ? ", the inverse model as the offset from the current position" : "") +
              (egocentric ? ", and no network reads the state's own position" : ""),
          [position_dims, relative, egocentric](MethodContext& c, int64_t max_batch) {
            const PositionSkills skills = train_position_skills(c, position_dims, relative || egocentric, egocentric);
            return c.skill_policy(position_lookup_spec(c, skills.finetuned, position_dims), max_batch);
          },
          {position_skill_stage(position_dims, relative || egocentric, egocentric)}};
}

// FIST from anywhere over places: the relative position-target skills, the look-up and the plan
// both measured on the position alone, so a plan's next target is a place, which the skills can walk
// to whatever the body's pose (a whole data state's pose is not one this body reaches in H steps).
Method fist_position_anywhere_method(int64_t position_dims, bool egocentric) {
  return {egocentric ? "fist-egocentric-anywhere" : "fist-position-anywhere", MethodOrigin::BeyondThePaper,
          std::string("FIST from anywhere with position targets (beyond the paper): relative position-target skills") +
              (egocentric ? " that never read the state's own position" : "") +
              "; a plan over the offline data's positions to the demos wherever it reaches, FIST's position look-up "
              "elsewhere",
          [position_dims, egocentric](MethodContext& c, int64_t max_batch) {
            const PositionSkills skills = train_position_skills(c, position_dims, true, egocentric);
            PolicySpec s = position_lookup_spec(c, skills.finetuned, position_dims);
            PlanSpec plan;
            // The pretrained skills wherever the agent is away from the demos, which know the whole
            // offline data where the fine-tuned ones have narrowed to the demos. With the plan
            // everywhere (below), the fine-tuned ones act only on a demo state itself (a replay
            // start's first step).
            plan.skills = skills.pretrained;
            plan.dims = position_dims;
            // One skill ahead, never two: a body that cannot see the walls, aimed two skills along a
            // path that turns, cuts the corner and wedges against it (AntMaze Left, paper budget,
            // 3 seeds: 0.84 success from random starts against 0.72).
            plan.ahead = 1;
            // Linked within the distance of data states two skills apart, not three steps': a plan
            // over places alone stitches the data's paths wherever they pass that near (one skill:
            // 0.86 against 0.84 there). Two, and every data node, not 50,000: most of the data idles
            // at its goals, so half of it left few nodes on the walks past the wall corners, whose
            // neighbours' paths disagreed and held the ant there (Bottom, 50 random starts x 5 runs
            // on two start seeds other than the protocol's: 0.84 and 0.82 against 0.78 and 0.78).
            plan.link_steps = 2 * c.skill_pretraining_config().horizon;
            plan.nodes = 0;
            // The plan everywhere, near the demos too (the graph holds every demo state, so near
            // them it follows them): FIST's look-up within a skill of the demos, handing the ant to
            // the fine-tuned skills there, did worse (Left, paper budget, 3 seeds: 0.86 against
            // 0.89; within half a skill 0.88; within two skills 0.56 and 0.74 on two seeds).
            plan.near = 0;
            s.plan = plan;
            return c.skill_policy(s, max_batch);
          },
          {position_skill_stage(position_dims, true, egocentric)}};
}

Method fist_euclidean_method() {
  return fist_variant("fist-euclidean", MethodOrigin::Paper, "FIST with the Euclidean look-up instead of the learned distance",
                      [](PolicySpec& s) { s.lookup = LookupDistance::Euclidean; });
}

// The mean instead of a sample: a sampled z is a skill the inverse model thinks less likely. On
// one seed of Kitchen task 1 the mean scored 3.63 of 4 against 3.20 sampled (30 episodes); over
// the four tasks' 3 seeds the two were within the seeds' spread (README, Kitchen).
Method fist_mean_z_method() {
  return fist_variant("fist-mean-z", MethodOrigin::BeyondThePaper, "FIST with z the inverse model's mean instead of a sample (beyond the paper)",
                      [](PolicySpec& s) { s.sample_z = false; });
}

Method fist_reselect_method(int every) {
  return fist_variant("fist-reselect-" + std::to_string(every), MethodOrigin::Paper,
                      "FIST with z re-selected every " + std::to_string(every) + " steps",
                      [every](PolicySpec& s) { s.reselect_every = every; });
}

Method fist_no_finetune_method() {
  return {"fist-no-ft", MethodOrigin::Paper, "FIST-no-FT: the pretrained skills and distance, not fine-tuned on the demos",
          [](MethodContext& c, int64_t max_batch) {
            return c.skill_policy(fist_spec(c, c.pretrained_skills().model_path, c.pretrained_distance().model_path),
                                  max_batch);
          },
          {skill_pretraining_stage(), distance_pretraining_stage()}};
}

Method fist_no_pretrain_method() {
  return {"fist-no-pretrain", MethodOrigin::Paper, "FIST-no-pretrain: skills and distance trained on the demos alone",
          [](MethodContext& c, int64_t max_batch) {
            SkillTrainingConfig skills = c.skill_finetune_config();  // 50 epochs over the demos' windows
            // The task's own model (the Kitchen's E 128, 5 decoder blocks, beta 5e-4; AntMaze's Z 32,
            // beta 1e-3), as FIST's pretraining has it, without SPiRL's prior, which nothing here reads.
            skills.model = c.skill_pretraining_config().model;
            skills.model.with_state_prior = false;
            // From scratch at batch 128, RAdam's first steps (plain momentum steps before its variance
            // estimate is trusted) blew the inverse model's NLL up to NaN by step 5; Adam's normalised
            // steps train it (300 steps on the Left demos: inverse NLL 13.9 with Adam, 35.1 with RAdam).
            skills.optimizer = "adam";
            const TrainingResult s =
                c.stage("skills on the demos alone", {"skills_demos_only", to_json(skills), StageInput::Demos},
                        [&](const std::string& dir) { return train_skills(c.demos(), skills, dir); });
            DistanceTrainingConfig distance = c.distance_finetune_config();
            distance.demo_fraction = 0;
            const TrainingResult d =
                c.stage("distance on the demos alone", {"distance_demos_only", to_json(distance), StageInput::Demos},
                        [&](const std::string& dir) { return train_distance(c.demos(), nullptr, distance, dir); });
            return c.skill_policy(fist_spec(c, s.model_path, d.model_path), max_batch);
          }};
}

OneDemoSkills finetune_skills_on_one_demo(MethodContext& c) {
  const auto episodes = split_episodes(c.demos());
  OneDemoSkills out{select_episodes(c.demos(), {episodes.front()}), {}};
  SkillTrainingConfig tune = c.skill_finetune_config();
  // On one demo, RAdam's first steps (plain momentum steps before its variance estimate is
  // trusted) blew the inverse model's NLL up (paper budget, Left, seed 2: Inf at step 6);
  // Adam's normalised steps train it, as for FIST-no-pretrain.
  tune.optimizer = "adam";
  const std::string pre = c.pretrained_skills().model_path;
  out.model_path = c.stage("skill fine-tuning on one demo", {"skills_one_shot", to_json(tune), StageInput::FirstDemo, pre},
                           [&](const std::string& dir) { return train_skills(out.demo, tune, dir, pre); })
                       .model_path;
  return out;
}

Method fist_one_shot_method() {
  return {"fist-one-shot", MethodOrigin::Paper, "FIST from one demo: fine-tuned on and looking up only the first demo",
          [](MethodContext& c, int64_t max_batch) {
            const OneDemoSkills s = finetune_skills_on_one_demo(c);
            const DistanceTrainingConfig dtune = c.distance_finetune_config();
            const std::string dpre = c.pretrained_distance().model_path;
            const TrainingResult d = c.stage(
                "distance fine-tuning on one demo", {"distance_one_shot", to_json(dtune), StageInput::DataAndDemos, dpre},
                [&](const std::string& dir) { return train_distance(c.data(), &s.demo, dtune, dir, dpre); });
            PolicySpec spec = fist_spec(c, s.model_path, d.model_path);
            spec.first_demos = 1;  // s.demo
            return c.skill_policy(spec, max_batch);
          },
          {skill_pretraining_stage(), distance_pretraining_stage()}};
}

}  // namespace fist
