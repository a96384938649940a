#include "fist/agents/policy_spec.h"

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/json_object_reader.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;

}  // namespace

std::string to_json(const PolicySpec& s) {
  Json j;
  j["skills"] = s.skills;
  j["distance_model"] = s.distance_model;
  j["lookup"] = lookup_distance_name(s.lookup);
  j["lookup_dims"] = s.lookup_dims;
  j["z_from"] = skill_source_name(s.z_from);
  j["sample_z"] = s.sample_z;
  j["reselect_every"] = s.reselect_every;
  j["horizon"] = s.horizon;
  j["half_weights"] = s.half_weights;
  j["demos"] = s.demos;
  j["first_demos"] = s.first_demos;
  if (s.plan) {
    const PlanSpec& p = *s.plan;
    Json plan;
    plan["data"] = p.data;
    plan["skills"] = p.skills;
    plan["distance"] = lookup_distance_name(p.distance);
    plan["dims"] = p.dims;
    plan["nodes"] = p.nodes;
    plan["link_steps"] = p.link_steps;
    plan["ahead"] = p.ahead;
    plan["straightness"] = p.straightness;
    plan["lead"] = p.lead;
    plan["lead_max"] = p.lead_max;
    plan["near"] = p.near;
    plan["leave"] = p.leave;
    plan["lookup"] = p.progress_lookup ? "progress" : "nearest";
    j["plan"] = plan;
  } else {
    j["plan"] = nullptr;
  }
  return j.dump(2) + "\n";
}

void check_policy_spec(const PolicySpec& s, const std::string& source,
                       const std::function<std::string(const std::string& key)>& name_of) {
  const auto fail = [&](const std::string& message) { throw Error(source.empty() ? message : source + ": " + message); };
  const auto k = [&](const std::string& key) { return name_of ? name_of(key) : "key '" + key + "'"; };
  if (s.skills.empty()) fail(k("skills") + " must name a skill model");
  if (s.lookup == LookupDistance::Learned && s.distance_model.empty() && s.z_from != SkillSource::StatePrior)
    fail(k("lookup") + " learned needs " + k("distance_model") + " (a model from fist train distance)");
  if (s.lookup_dims < 0) fail(k("lookup_dims") + " must be at least 0, got " + std::to_string(s.lookup_dims));
  if (s.lookup_dims != 0 && s.lookup != LookupDistance::Euclidean)
    fail(k("lookup_dims") + " needs " + k("lookup") + " euclidean");
  if (s.reselect_every < 1) fail(k("reselect_every") + " must be at least 1, got " + std::to_string(s.reselect_every));
  if (s.horizon < 0) fail(k("horizon") + " must be at least 0 (0: the skill model's), got " + std::to_string(s.horizon));
  if (s.first_demos < 0) fail(k("first_demos") + " must be at least 0 (0: all), got " + std::to_string(s.first_demos));
  if (!s.plan) return;
  const PlanSpec& p = *s.plan;
  if (s.z_from != SkillSource::InverseLookahead) fail(k("plan") + " needs " + k("z_from") + " inverse (the plan feeds targets)");
  if (p.data.empty()) fail(k("plan.data") + " must name the offline data the plan is built over");
  if (p.distance == LookupDistance::Learned && s.distance_model.empty())
    fail(k("plan.distance") + " learned needs " + k("distance_model"));
  if (p.dims < 0) fail(k("plan.dims") + " must be at least 0, got " + std::to_string(p.dims));
  if (p.dims != 0 && p.distance != LookupDistance::Euclidean) fail(k("plan.dims") + " needs " + k("plan.distance") + " euclidean");
  if (p.nodes < 0) fail(k("plan.nodes") + " must be at least 0 (0: every data state H apart), got " + std::to_string(p.nodes));
  if (p.link_steps < 1) fail(k("plan.link_steps") + " must be at least 1, got " + std::to_string(p.link_steps));
  if (!(p.ahead > 0)) fail(k("plan.ahead") + " must be above 0");
  if (!(p.near >= 0)) fail(k("plan.near") + " must be at least 0");
  if (p.leave >= 0 && !(p.leave >= p.near))
    fail(k("plan.leave") + " must be at least " + k("plan.near") + " (or negative: the same)");
  if (p.lead < 0 || (p.lead > 0 && p.distance != LookupDistance::Euclidean))
    fail(k("plan.lead") + " must be 0, or above 0 with " + k("plan.distance") + " euclidean");
}

PolicySpec policy_spec_from_json(const std::string& text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    throw Error(source + ": not JSON (" + e.what() + ")");
  }
  PolicySpec s;
  JsonObjectReader r(j, source, "");
  r.string("skills", s.skills);
  r.string("distance_model", s.distance_model);
  r.choice("lookup", s.lookup, lookup_distance_named);
  r.integer("lookup_dims", s.lookup_dims);
  r.choice("z_from", s.z_from, skill_source_named);
  r.boolean("sample_z", s.sample_z);
  r.integer("reselect_every", s.reselect_every);
  r.integer("horizon", s.horizon);
  r.boolean("half_weights", s.half_weights);
  r.string("demos", s.demos);
  r.integer("first_demos", s.first_demos);
  if (const Json* plan = r.object("plan"); plan && !plan->is_null()) {
    PlanSpec p;
    JsonObjectReader pr(*plan, source, "plan.");
    pr.string("data", p.data);
    pr.string("skills", p.skills);
    pr.choice("distance", p.distance, lookup_distance_named);
    pr.integer("dims", p.dims);
    pr.integer("nodes", p.nodes);
    pr.integer("link_steps", p.link_steps);
    pr.number("ahead", p.ahead);
    pr.number("straightness", p.straightness);
    pr.number("lead", p.lead);
    pr.number("lead_max", p.lead_max);
    pr.number("near", p.near);
    pr.number("leave", p.leave);
    std::string lookup = "progress";
    pr.string("lookup", lookup);
    if (lookup != "progress" && lookup != "nearest")
      pr.fail(pr.quoted("lookup"), "must be progress or nearest, got '" + lookup + "'");
    p.progress_lookup = lookup == "progress";
    pr.finish();
    s.plan = p;
  }
  r.finish();
  check_policy_spec(s, source);
  return s;
}

PolicySpec read_policy_spec(const std::string& path) { return policy_spec_from_json(read_text_file(path), path); }

}  // namespace fist
