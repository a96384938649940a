#pragma once
// A skill policy as a value: which skills and distance, how the look-up reads the demos, where z
// comes from, and FIST from anywhere's plan over the offline data. JSON in and out, checked on read
// with errors naming the file and the key. `fist reproduce` records the spec each seed's policy was
// built from (<method>/seed<k>/policy.json, model and data files by path), and
// `fist evaluate <task> --policy policy.json` rebuilds that policy (agents/build_policy.h).
#include <cstdint>
#include <optional>
#include <functional>
#include <string>

#include "fist/runtime/fist_policy.h"

namespace fist {

// FIST from anywhere's plan (docs/design.md, FIST from anywhere): a graph over the offline data
// toward the demos, followed where no demo state is near.
struct PlanSpec {
  std::string data;    // the offline data (HDF5) the graph is built over
  std::string skills;  // a skill model acting away from the demos ("": the policy's own)
  LookupDistance distance = LookupDistance::Euclidean;  // the graph's
  int64_t dims = 0;              // Euclidean over the first `dims` coordinates (2: a maze's x, y); 0: all
  int64_t nodes = 50000;         // data states kept; 0: every data state H apart, and each episode's last
  int64_t link_steps = 3;        // nodes closer than the median distance of data states this many steps apart link
  double ahead = 2.0;            // skills along the path its target lies where the path runs straight
  double straightness = 0.8;     // ... which it does where the target is this fraction of the path's length away
  double lead = 0, lead_max = 1.5;  // aim `lead` skills from the agent itself, within `lead_max` (0: the node's target)
  // Near the demos (FIST's look-up acts, not the plan): the nearest demo state within `near`
  // skills (of the median distance of data states H apart, under the look-up's distance); once
  // near, until farther than `leave` (negative: `near`). 0: the plan everywhere it reaches.
  double near = 1.0, leave = -1.0;
  bool progress_lookup = true;   // near the demos: the demo state within a skill closest to its end, or the nearest
};

struct PolicySpec {
  std::string skills;          // the skill model (model.pt)
  std::string distance_model;  // the distance model ("": none; needed for a learned look-up or plan)
  LookupDistance lookup = LookupDistance::Learned;
  int64_t lookup_dims = 0;     // a Euclidean look-up over the first k coordinates (0: all)
  SkillSource z_from = SkillSource::InverseLookahead;
  bool sample_z = true;        // sample z, or take the mean
  int reselect_every = 1;      // env steps between skill re-selections
  int64_t horizon = 0;         // the look-ahead H; 0: the skill model's
  bool half_weights = false;   // the networks' weights in half precision
  std::string demos;           // the demos the look-up pools ("": given where the policy is built)
  int64_t first_demos = 0;     // pool only the first this many demos (0: all)
  std::optional<PlanSpec> plan;  // FIST from anywhere
};

// The spec as JSON, every key written.
std::string to_json(const PolicySpec& spec);
// A spec from JSON; a missing key keeps its default. Throws fist::Error naming `source` and the key
// on an unknown key, a value of the wrong type or a setting that contradicts another.
PolicySpec policy_spec_from_json(const std::string& text, const std::string& source);
PolicySpec read_policy_spec(const std::string& path);
// Throws fist::Error naming `source` and the key when settings contradict each other (a learned
// look-up without a distance model, look-up dims with the learned distance, ...). `name_of` says
// what a key is called in the message (default "key 'lookup_dims'"; the command line's flags for a
// policy given by them); an empty `source` is left out.
void check_policy_spec(const PolicySpec& spec, const std::string& source,
                       const std::function<std::string(const std::string& key)>& name_of = {});

}  // namespace fist
