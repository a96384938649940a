#pragma once
// A plan over the offline data to the demonstrations, for starts no demo passes (FIST from
// anywhere, beyond the paper; docs/design.md, FIST from anywhere). Nodes are offline-data states
// H steps apart along their episodes (each such pair is one skill the data shows) and every demo
// state; nodes closer than the distance of states a few steps apart are linked, so episodes
// stitch together where they cross. A shortest-path search from the demos backwards gives every
// node its cost to the goal (skills, the rest of a demo included) and the next node to aim at.
#include <cstdint>
#include <memory>
#include <vector>

#include "fist/runtime/demo_lookup.h"
#include "fist/runtime/nearest_states.h"
#include "fist/data/dataset.h"

namespace fist {

struct ReplayGraphOptions {
  int64_t horizon = 10;        // H: a chain edge joins states H steps apart (one skill)
  int64_t max_nodes = 50000;   // offline-data nodes kept: whole episodes' chains, drawn from the seed
  int64_t link_steps = 3;      // linked: closer than the median distance of states this many steps apart
  int64_t max_links = 16;      // the nearest links kept per node
  int64_t calibration_pairs = 4096;  // data pairs the radii are measured on
  // A node's target lies this many skills along its path where the path runs straight (the
  // target's distance from the node at least `straightness` times the path's cost to it, in
  // skills), else one skill along: a target further ahead moves the agent on faster, but around a
  // corner the skill aims across it into the wall.
  double target_skills = 2.0;
  double straightness = 0.8;
  uint64_t seed = 0;
  // With the Euclidean distance, measure it over the states' first this many coordinates only (a
  // maze's x, y: a plan over places, whatever the body's pose); 0: all of them.
  int64_t euclidean_dims = 0;
};

// The median squared distance (learned or Euclidean) between data states `steps` apart in one
// episode, over `pairs` pairs drawn from `seed`: the scale of "that many steps" in the distance.
// `euclidean_dims` as NearestStates'.
float median_squared_distance(const Dataset& data, const std::vector<Episode>& episodes, LookupDistance distance,
                              const DenseNetwork& encoder, int64_t steps, int64_t pairs, uint64_t seed,
                              int64_t euclidean_dims = 0);

class ReplayGraph {
 public:
  // `data` is the offline data, `demos` with `demo_episodes` the demonstrations; the distance is
  // the look-up's (learned with `encoder`, or Euclidean). Up to `max_batch` queries at once.
  ReplayGraph(const Dataset& data, const std::vector<Episode>& data_episodes, const Dataset& demos,
              const std::vector<Episode>& demo_episodes, LookupDistance distance, DenseNetwork encoder,
              const ReplayGraphOptions& options, int64_t max_batch);

  int64_t size() const { return nodes_->size(); }
  LookupDistance distance() const { return nodes_->distance(); }
  int64_t offline_nodes() const { return offline_nodes_; }
  // Squared distances: the median between data states `link_steps` apart (nodes closer are
  // linked) and H apart (one skill).
  float link_radius_squared() const { return link_r2_; }
  float skill_radius_squared() const { return skill_r2_; }

  // Nodes nearest to `n` states [n, S]; with `squared`, their squared distances too.
  void nearest(int64_t n, const float* states, int64_t* nodes, float* squared = nullptr) {
    nodes_->nearest(n, states, nodes, squared);
  }
  // Whether a path from `node` reaches a demo, its cost in skills to a demo's end, and the state
  // to aim at next: the node `target_skills` further along the path where it runs straight, else
  // one skill along (an edge costs the distance it covers over the median distance of data states
  // H apart, a chain edge at most one), or the path's end.
  bool reaches_demos(int64_t node) const { return cost_[static_cast<size_t>(node)] < kUnreached; }
  float cost_to_goal(int64_t node) const { return cost_[static_cast<size_t>(node)]; }
  const float* target(int64_t node) const { return nodes_->state(target_[static_cast<size_t>(node)]); }
  // The target for an agent at `state` whose nearest node is `node` (Euclidean graphs only): the
  // point of the path `lead` skills from the state itself (a skill: the distance from the node to
  // its own target), so that an agent ahead of its nearest
  // node still aims a whole skill on (nodes lie about a skill apart along a path, so a node's own
  // target is anywhere from none to one skill ahead of the agent). The point lies between two
  // nodes, every coordinate interpolated linearly (for skills whose inverse model reads the
  // target's position alone), and no further than `max_cost` skills of path from the node, so a
  // bend keeps it near; the last node within that reach if none is `lead` away. Writes [S] to `out`.
  void lead_target(int64_t node, const float* state, float lead, float max_cost, float* out) const;
  int64_t target_node(int64_t node) const { return target_[static_cast<size_t>(node)]; }
  bool is_demo_node(int64_t node) const { return node >= offline_nodes_; }
  const float* state(int64_t node) const { return nodes_->state(node); }
  int64_t link_count() const { return links_; }

  static constexpr float kUnreached = 1e30f;

 private:
  int64_t offline_nodes_ = 0, links_ = 0;
  float link_r2_ = 0, skill_r2_ = 0;
  std::unique_ptr<NearestStates> nodes_;
  std::vector<float> cost_;
  std::vector<int64_t> target_;
  std::vector<int64_t> next_;      // the next node along the path (-1 at its end or where none is known)
  std::vector<float> next_cost_;   // that edge's cost in skills
};

}  // namespace fist
