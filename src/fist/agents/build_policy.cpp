#include "fist/agents/build_policy.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/agents/load_networks.h"
#include "fist/agents/pooled_demos.h"
#include "fist/common/build_info.h"
#include "fist/common/error.h"
#include "fist/common/fingerprint.h"
#include "fist/data/hdf5_io.h"

namespace fist {
namespace {

FistPolicyOptions policy_options(const PolicySpec& s, int64_t max_batch) {
  FistPolicyOptions o;
  o.horizon = s.horizon;
  o.distance = s.lookup;
  o.lookup_dims = s.lookup_dims;
  o.source = s.z_from;
  o.sample_z = s.sample_z;
  o.reselect_every = s.reselect_every;
  o.max_batch = max_batch;
  o.half_precision_weights = s.half_weights;
  return o;
}

// The demos the look-up pools: all, or the first few (a one-shot policy's) copied into `first`.
const Dataset* pooled_demos_of(const PolicySpec& spec, const PolicyInputs& in, Dataset& first) {
  if (!in.demos) throw Error("build_policy: no demos given");
  if (spec.first_demos <= 0) return in.demos;
  auto episodes = split_episodes(*in.demos);
  if (static_cast<int64_t>(episodes.size()) < spec.first_demos)
    throw Error(in.name_of("first_demos") + ": " + std::to_string(spec.first_demos) + " demos asked for, the demos hold " +
                std::to_string(episodes.size()));
  episodes.resize(static_cast<size_t>(spec.first_demos));
  first = select_episodes(*in.demos, episodes);
  return &first;
}

// The distance model a spec reads: for a learned look-up or plan, else none.
std::string distance_model_of(const PolicySpec& spec) {
  const bool learned = spec.lookup == LookupDistance::Learned && spec.z_from != SkillSource::StatePrior;
  const bool plan_learned = spec.plan && spec.plan->distance == LookupDistance::Learned;
  return learned || plan_learned ? spec.distance_model : std::string();
}

nlohmann::ordered_json source_file(const std::string& path) {
  return {{"path", std::filesystem::absolute(path).lexically_normal().string()}, {"fnv1a", file_fingerprint(path)}};
}

}  // namespace

PolicyBundle policy_bundle(const PolicySpec& spec, const PolicyInputs& in) {
  if (spec.plan)
    throw Error(in.name_of("plan.data") + ": a policy bundle holds FIST's and SPiRL's policies (and their look-up "
                "ablations); FIST from anywhere's plan is not exported yet");
  Dataset first;
  const Dataset* demos = pooled_demos_of(spec, in, first);
  const std::string distance_path = distance_model_of(spec);
  PolicyBundle b;
  b.networks = load_fist_networks(spec.skills, distance_path);
  if (in.check_sizes) in.check_sizes(in.name_of("skills") + " " + spec.skills, b.networks.state_dim, b.networks.action_dim);
  // Only the networks the policy runs: the inverse model or the prior, the encoder for a learned look-up.
  if (spec.z_from == SkillSource::InverseLookahead) b.networks.state_prior = DenseNetwork{};
  else b.networks.inverse = DenseNetwork{};
  if (spec.z_from != SkillSource::StatePrior) b.demos = pooled_demos(*demos);
  b.options = policy_options(spec, 1);
  b.provenance["spec"] = to_json(spec);
  b.provenance["code_version"] = build_info().version;
  nlohmann::ordered_json sources = {{"skills", source_file(spec.skills)}};
  if (!distance_path.empty()) sources["distance_model"] = source_file(distance_path);
  if (!spec.demos.empty()) sources["demos"] = source_file(spec.demos);
  b.provenance["sources"] = sources.dump();
  // The order a dictionary observation is flattened in, which a caller must feed it in.
  if (!demos->observation_keys.empty()) {
    nlohmann::ordered_json keys = nlohmann::ordered_json::array();
    for (const auto& part : demos->observation_keys) keys.push_back({part.key, part.columns});
    b.provenance["observation_keys"] = keys.dump();
  }
  return b;
}

BuiltPolicy build_policy(const PolicySpec& spec, const PolicyInputs& in) {
  if (!in.demos) throw Error("build_policy: no demos given");
  const auto name = [&](const std::string& key) { return in.name_of(key); };
  BuiltPolicy built;
  built.spec = spec;
  const std::string distance_path = distance_model_of(spec);
  Dataset first;
  const Dataset* demos = pooled_demos_of(spec, in, first);
  FistNetworks networks = load_fist_networks(spec.skills, distance_path);
  if (in.check_sizes) in.check_sizes(name("skills") + " " + spec.skills, networks.state_dim, networks.action_dim);
  const DenseNetwork distance_encoder = networks.distance_encoder;  // empty without a distance model
  FistPolicyOptions o = policy_options(spec, in.max_batch);
  std::unique_ptr<FistPolicy> fist;
  try {
    fist = std::make_unique<FistPolicy>(std::move(networks), pooled_demos(*demos), o);
  } catch (const Error& e) {
    throw Error(name("skills") + " " + spec.skills + ": " + e.what());
  }
  o.horizon = fist->options().horizon;
  built.spec.horizon = o.horizon;
  if (!spec.plan) {
    built.policy = std::move(fist);
    return built;
  }

  const PlanSpec& p = *spec.plan;
  Dataset read_data;
  const Dataset* data = in.plan_data;
  if (!data) {
    read_data = read_dataset(p.data);
    data = &read_data;
  }
  if (in.check_sizes) in.check_sizes(name("plan.data") + " " + p.data, data->observation_dim(), data->action_dim());
  const std::vector<Episode> episodes = split_episodes(*data);
  ReplayGraphOptions g;
  g.horizon = o.horizon;
  g.seed = in.seed;
  g.euclidean_dims = p.dims;
  g.link_steps = p.link_steps;
  g.target_skills = p.ahead;
  g.straightness = p.straightness;
  // 0: every data state H apart along its episode, and each episode's last.
  g.max_nodes = p.nodes > 0 ? p.nodes : data->size() / o.horizon + static_cast<int64_t>(episodes.size());
  const DenseNetwork graph_encoder = p.distance == LookupDistance::Learned ? distance_encoder : DenseNetwork{};
  auto graph = std::make_unique<ReplayGraph>(*data, episodes, *demos, split_episodes(*demos), p.distance, graph_encoder,
                                             g, in.max_batch);
  std::unique_ptr<FistPolicy> off_demo;
  if (!p.skills.empty()) {
    FistNetworks plan_networks = load_fist_networks(p.skills, distance_path);
    if (in.check_sizes)
      in.check_sizes(name("plan.skills") + " " + p.skills, plan_networks.state_dim, plan_networks.action_dim);
    try {
      off_demo = std::make_unique<FistPolicy>(std::move(plan_networks), pooled_demos(*demos), o);
    } catch (const Error& e) {
      throw Error(name("plan.skills") + " " + p.skills + ": " + e.what());
    }
  }
  // Near the demos: within `near` skills, a skill being the median distance (under the look-up's
  // distance) of data states H apart; measured only where it matters.
  float skill = 0;
  if (p.near > 0 || p.leave > 0)
    skill = median_squared_distance(*data, episodes, o.distance, distance_encoder, o.horizon, g.calibration_pairs,
                                    g.seed, o.lookup_dims);
  const float near_squared = static_cast<float>(p.near * p.near) * skill;
  auto anywhere = std::make_unique<FromAnywherePolicy>(std::move(fist), std::move(off_demo), std::move(graph),
                                                       near_squared, p.progress_lookup);
  const double leave = p.leave >= 0 ? p.leave : p.near;
  anywhere->set_leave_demo_squared(static_cast<float>(leave * leave) * skill);
  anywhere->set_plan_lead(static_cast<float>(p.lead), static_cast<float>(p.lead_max));
  built.anywhere = anywhere.get();
  built.policy = std::move(anywhere);
  return built;
}

}  // namespace fist
