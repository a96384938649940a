#include "fist/cli/policy_flags.h"

#include <functional>

#include "fist/common/error.h"

namespace fist::cli {

void add_policy_options(Args& args) {
  args.option("skills", "", "fine-tuned skill model (model.pt from fist train skills / fist finetune)")
      .option("distance-model", "", "distance model (model.pt from fist train distance); needed for --lookup learned")
      .option("lookup", "learned", "learned (||h(s) - h(s')||^2) or euclidean")
      .option("lookup-dims", "0", "with --lookup euclidean: over the first K coordinates only (e.g. 2: a maze's x, y); 0: all")
      .option("z-from", "inverse", "where z comes from: inverse (FIST: q(z | s, the demo state H ahead)), prior "
              "(SPiRL: p(z | s)), prior-closest (p(z | the nearest demo state)) or prior-h-ahead (p(z | the one H "
              "after it))")
      .option("horizon", "", "look-ahead H along the demo (default: the H the skill model was trained on)", "N")
      .option("reselect", "1", "env steps between skill re-selections (k)")
      .flag("mean-z", "use the inverse model's mean instead of sampling z")
      .flag("half-weights", "store the networks' weights in half precision: half the bytes a step reads (faster on AVX2 "
            "CPUs; on AVX-512 ones float32's wider kernel is faster)");
}

void add_plan_options(Args& args) {
  args.option("plan-data", "",
              "offline data (HDF5): FIST from anywhere, planning over it toward the demos where no demo state is "
              "within a skill (beyond the paper)")
      .option("plan-distance", "euclidean", "the plan graph's distance: euclidean or learned (with --plan-data)")
      .option("plan-skills", "", "skill model that acts away from the demos (default: --skills; the "
              "pretrained one knows all the data)")
      .option("plan-nodes", "50000", "offline-data states the plan's graph keeps (with --plan-data)")
      .option("plan-link-steps", "3", "with --plan-data: nodes closer than the median distance of data states this many "
              "steps apart are linked")
      .option("plan-dims", "0", "with --plan-distance euclidean: measure the plan graph's distance over the first K "
              "coordinates only (2: a maze's x, y, a plan over places); 0: all")
      .option("plan-ahead", "2", "skills along the plan its target lies where the path runs straight (with --plan-data)")
      .option("plan-straightness", "0.8", "a path runs straight where its target is at least this fraction of the "
              "path's length away; else the target is one skill along (with --plan-data)")
      .option("plan-lead", "0", "with --plan-data and --plan-distance euclidean: aim at the point of the path this many "
              "skills from the agent itself, a skill being the step from its nearest node to that node's target (0: the "
              "node's own target, --plan-ahead)")
      .option("plan-lead-max", "1.5", "with --plan-lead: look no further than this many skills of path (as the graph "
              "costs them) from the nearest node")
      .option("plan-near", "1", "with --plan-data: FIST's own look-up acts where the nearest demo state is within this many "
              "skills (the median distance of data states H apart); 0 follows the plan everywhere it reaches")
      .option("plan-leave", "", "with --plan-data: once near the demos, keep their target until the nearest demo state is "
              "farther than this many skills (at least --plan-near; default: --plan-near)")
      .option("plan-lookup", "progress", "with --plan-data, near the demos: progress (the demo state within a skill "
              "closest to its demo's end) or nearest (FIST's own look-up)");
}

std::string flag_of(const std::string& key) {
  // The flags whose names are not the key's spelled with dashes.
  if (key == "reselect_every") return "--reselect";
  if (key == "sample_z") return "--mean-z";
  if (key == "plan.progress_lookup") return "--plan-lookup";
  if (key == "plan") return "--plan-data";
  if (key == "first_demos") return "key 'first_demos'";  // a spec key without a flag
  std::string flag = "--" + key;
  for (char& c : flag)
    if (c == '_' || c == '.') c = '-';
  return flag;
}

namespace {
// FIST from anywhere's --plan-* flags, each applied where `use` says.
void with_plan_flags(PolicySpec& spec, const Args& args, const std::function<bool(const char*)>& use);
}  // namespace

PolicySpec with_policy_flags(PolicySpec spec, const Args& args, bool only_given, bool plan_flags) {
  const auto use = [&](const char* flag) { return !only_given || args.given(flag); };
  if (use("skills")) spec.skills = args.str("skills");
  if (use("distance-model")) spec.distance_model = args.str("distance-model");
  if (use("lookup")) {
    const std::string lookup = args.str("lookup");
    if (lookup != "learned" && lookup != "euclidean")
      throw UsageError("--lookup must be learned or euclidean, got '" + lookup + "'");
    spec.lookup = lookup_distance_named(lookup);
  }
  if (use("lookup-dims")) spec.lookup_dims = args.integer("lookup-dims");
  if (use("z-from")) {
    try {
      spec.z_from = skill_source_named(args.str("z-from"));
    } catch (const Error& e) {
      throw UsageError(std::string("--z-from ") + e.what());
    }
  }
  if (use("horizon")) {
    spec.horizon = args.str("horizon").empty() ? 0 : args.integer("horizon");
    if (args.given("horizon") && spec.horizon < 1)
      throw UsageError("--horizon must be at least 1, got " + args.str("horizon"));
  }
  if (use("reselect")) spec.reselect_every = static_cast<int>(args.integer("reselect"));
  if (args.is_set("mean-z")) spec.sample_z = false;
  if (args.is_set("half-weights")) spec.half_weights = true;
  if (plan_flags) with_plan_flags(spec, args, use);
  // A policy given by flags alone is checked as a spec is, its errors naming the flags.
  if (!only_given) {
    try {
      check_policy_spec(spec, "", flag_of);
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  }
  return spec;
}

namespace {
void with_plan_flags(PolicySpec& spec, const Args& args, const std::function<bool(const char*)>& use) {
  // FIST from anywhere: a plan over --plan-data.
  if (use("plan-data") && !args.str("plan-data").empty()) {
    if (!spec.plan) spec.plan = PlanSpec{};
    spec.plan->data = args.str("plan-data");
  }
  if (!spec.plan) return;
  PlanSpec& p = *spec.plan;
  if (use("plan-distance")) {
    if (args.str("plan-distance") != "euclidean" && args.str("plan-distance") != "learned")
      throw UsageError("--plan-distance must be learned or euclidean, got '" + args.str("plan-distance") + "'");
    p.distance = lookup_distance_named(args.str("plan-distance"));
  }
  if (use("plan-near")) {
    p.near = args.number("plan-near");
    if (!(p.near >= 0)) throw UsageError("--plan-near must be at least 0, got '" + args.str("plan-near") + "'");
  }
  if (use("plan-lookup")) {
    const std::string plan_lookup = args.str("plan-lookup");
    if (plan_lookup != "progress" && plan_lookup != "nearest")
      throw UsageError("--plan-lookup must be progress or nearest, got '" + plan_lookup + "'");
    p.progress_lookup = plan_lookup == "progress";
  }
  if (use("plan-nodes")) p.nodes = args.integer("plan-nodes");
  if (use("plan-ahead")) p.ahead = args.number("plan-ahead");
  if (use("plan-straightness")) p.straightness = args.number("plan-straightness");
  if (use("plan-dims")) p.dims = args.integer("plan-dims");
  if (use("plan-link-steps")) {
    p.link_steps = args.integer("plan-link-steps");
    if (p.link_steps < 1) throw UsageError("--plan-link-steps must be at least 1, got '" + args.str("plan-link-steps") + "'");
  }
  if (use("plan-skills")) p.skills = args.str("plan-skills");
  if (use("plan-leave")) {
    p.leave = args.str("plan-leave").empty() ? -1.0 : args.number("plan-leave");
    if (p.leave >= 0 && !(p.leave >= p.near))
      throw UsageError("--plan-leave must be at least --plan-near (" + args.str("plan-near") + "), got '" +
                       args.str("plan-leave") + "'");
  }
  if (use("plan-lead")) p.lead = args.number("plan-lead");
  if (use("plan-lead-max")) p.lead_max = args.number("plan-lead-max");
}

}  // namespace

}  // namespace fist::cli
