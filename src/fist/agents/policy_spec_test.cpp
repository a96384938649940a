#include "fist/agents/policy_spec.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"

namespace fist {
namespace {

PolicySpec anywhere_spec() {
  PolicySpec s;
  s.skills = "runs/left/skills-1/model.pt";
  s.distance_model = "runs/left/distance-2/model.pt";
  s.lookup_dims = 0;
  s.sample_z = false;
  s.reselect_every = 2;
  s.horizon = 10;
  s.demos = "runs/left/demos.h5";
  s.first_demos = 3;
  PlanSpec p;
  p.data = "runs/left/data.h5";
  p.skills = "runs/left/skills-3/model.pt";
  p.dims = 2;
  p.nodes = 0;
  p.link_steps = 20;
  p.ahead = 1;
  p.near = 0.5;
  p.leave = 0.75;
  p.progress_lookup = false;
  s.plan = p;
  return s;
}

std::string error_of(const std::string& json) {
  try {
    policy_spec_from_json(json, "p.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// Every setting survives JSON and back, the plan's too.
TEST(PolicySpec, RoundTripsThroughJson) {
  const PolicySpec s = anywhere_spec();
  const std::string text = to_json(s);
  const PolicySpec back = policy_spec_from_json(text, "p.json");
  EXPECT_EQ(to_json(back), text);
  ASSERT_TRUE(back.plan);
  EXPECT_EQ(back.plan->skills, "runs/left/skills-3/model.pt");
  EXPECT_EQ(back.plan->link_steps, 20);
  EXPECT_FALSE(back.plan->progress_lookup);
  EXPECT_EQ(back.first_demos, 3);
  PolicySpec plain = s;
  plain.plan.reset();
  EXPECT_FALSE(policy_spec_from_json(to_json(plain), "p.json").plan);
}

// A missing key keeps its default: the smallest spec is a skill model with the Euclidean look-up.
TEST(PolicySpec, MissingKeysKeepTheirDefaults) {
  const PolicySpec s = policy_spec_from_json(R"({"skills": "m.pt", "lookup": "euclidean"})", "p.json");
  EXPECT_EQ(s.z_from, SkillSource::InverseLookahead);
  EXPECT_TRUE(s.sample_z);
  EXPECT_EQ(s.reselect_every, 1);
  EXPECT_EQ(s.horizon, 0);
  EXPECT_FALSE(s.plan);
  const PolicySpec p = policy_spec_from_json(R"({"skills": "m.pt", "lookup": "euclidean", "plan": {"data": "d.h5"}})",
                                             "p.json");
  ASSERT_TRUE(p.plan);
  EXPECT_EQ(p.plan->nodes, 50000);
  EXPECT_EQ(p.plan->link_steps, 3);
  EXPECT_DOUBLE_EQ(p.plan->ahead, 2.0);
}

// Bad input is named by file and key: unknown keys, wrong types, unknown names, contradictions.
TEST(PolicySpec, BadSpecsAreNamedByFileAndKey) {
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "sampel_z": true})")
                .find("p.json: unknown key 'sampel_z'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "cosine"})").find("p.json: key 'lookup' must be learned or euclidean, "
                                                                      "got 'cosine'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "reselect_every": "2"})")
                .find("p.json: key 'reselect_every' must be an integer"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt"})").find("p.json: key 'lookup' learned needs key 'distance_model'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "distance_model": "d.pt", "lookup_dims": 2})")
                .find("p.json: key 'lookup_dims' needs key 'lookup' euclidean"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"lookup": "euclidean"})").find("p.json: key 'skills' must name a skill model"), std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "plan": {"data": "d.h5", "link_step": 3}})")
                .find("p.json: unknown key 'plan.link_step'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "plan": {"data": "d.h5", "near": 2, "leave": 1}})")
                .find("p.json: key 'plan.leave' must be at least key 'plan.near'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "plan": {}})").find("p.json: key 'plan.data' must name"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"skills": "m.pt", "lookup": "euclidean", "z_from": "prior", "plan": {"data": "d.h5"}})")
                .find("p.json: key 'plan' needs key 'z_from' inverse"),
            std::string::npos);
  EXPECT_NE(error_of("{\"skills\": ").find("p.json: not JSON"), std::string::npos);
}

}  // namespace fist
