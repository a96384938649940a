#include "fist/agents/replay_graph.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "fist/common/error.h"
#include "fist/common/rng.h"

namespace fist {
namespace {

struct Edge {
  int64_t from;
  float cost;
};

// The median of `values` (which it reorders).
float median(std::vector<float>& values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace

float median_squared_distance(const Dataset& data, const std::vector<Episode>& episodes, LookupDistance distance,
                              const DenseNetwork& encoder, int64_t steps, int64_t pairs, uint64_t seed,
                              int64_t euclidean_dims) {
  const int64_t S = data.observation_dim();
  std::vector<const Episode*> usable;
  for (const auto& e : episodes)
    if (e.length() > steps) usable.push_back(&e);
  if (usable.empty() || steps < 1 || pairs < 1)
    throw Error("distance calibration: no episode longer than " + std::to_string(steps) + " steps");
  Rng rng(seed);
  std::vector<float> states(static_cast<size_t>(2 * pairs * S));
  for (int64_t i = 0; i < pairs; ++i) {
    const Episode& e = *usable[rng.below(usable.size())];
    const int64_t t = e.begin + static_cast<int64_t>(rng.below(static_cast<uint64_t>(e.length() - steps)));
    for (int64_t k = 0; k < S; ++k) {
      states[static_cast<size_t>(2 * i * S + k)] = static_cast<float>(data.observations.at(t, k));
      states[static_cast<size_t>((2 * i + 1) * S + k)] = static_cast<float>(data.observations.at(t + steps, k));
    }
  }
  NearestStates pool(std::move(states), S, distance, encoder, 1, "distance calibration", euclidean_dims);
  std::vector<float> d2(static_cast<size_t>(pairs));
  for (int64_t i = 0; i < pairs; ++i) d2[static_cast<size_t>(i)] = pool.squared_distance(2 * i, 2 * i + 1);
  return median(d2);
}

ReplayGraph::ReplayGraph(const Dataset& data, const std::vector<Episode>& data_episodes, const Dataset& demos,
                         const std::vector<Episode>& demo_episodes, LookupDistance distance, DenseNetwork encoder,
                         const ReplayGraphOptions& options, int64_t max_batch) {
  const int64_t S = data.observation_dim(), H = options.horizon;
  if (H < 1) throw Error("replay graph: horizon must be at least 1, got " + std::to_string(H));
  if (options.max_nodes < 1 || options.link_steps < 1 || options.max_links < 1 || options.calibration_pairs < 1)
    throw Error("replay graph: max_nodes, link_steps, max_links and calibration_pairs must be at least 1");
  if (!(options.target_skills >= 1) || !(options.straightness >= 0 && options.straightness <= 1))
    throw Error("replay graph: target_skills must be at least 1 (got " + std::to_string(options.target_skills) +
                ") and straightness within [0, 1] (got " + std::to_string(options.straightness) + ")");
  if (demos.observation_dim() != S)
    throw Error("replay graph: the offline data has " + std::to_string(S) + "-dimensional observations, the demos " +
                std::to_string(demos.observation_dim()));
  std::vector<const Episode*> usable;
  for (const auto& e : data_episodes)
    if (e.length() > std::max(H, options.link_steps)) usable.push_back(&e);
  if (usable.empty())
    throw Error("replay graph: no offline-data episode is longer than " + std::to_string(std::max(H, options.link_steps)) +
                " steps");

  // 1. Nodes: chains of offline states H apart (whole episodes, in an order drawn from the seed),
  //    then every demo state, chained to the state H later in its demo.
  Rng rng(options.seed);
  std::vector<size_t> order(usable.size());
  std::iota(order.begin(), order.end(), size_t{0});
  for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng.below(k)]);
  std::vector<float> states;
  std::vector<int64_t> chain_next;  // the node H steps later, -1 at a chain's end
  std::vector<float> source;        // skills from a demo node to its demo's end; kUnreached elsewhere
  auto push = [&](const Dataset& d, int64_t row, int64_t next, float cost) {
    for (int64_t k = 0; k < S; ++k) states.push_back(static_cast<float>(d.observations.at(row, k)));
    chain_next.push_back(next);
    source.push_back(cost);
  };
  for (size_t i : order) {
    if (static_cast<int64_t>(chain_next.size()) >= options.max_nodes) break;
    const Episode& e = *usable[i];
    for (int64_t t = e.begin; t < e.end; t += H) {
      const int64_t node = static_cast<int64_t>(chain_next.size());
      push(data, t, t + H < e.end ? node + 1 : -1, kUnreached);
    }
  }
  offline_nodes_ = static_cast<int64_t>(chain_next.size());
  for (const auto& e : demo_episodes) {
    const int64_t first = static_cast<int64_t>(chain_next.size());
    for (int64_t t = e.begin; t < e.end; ++t) {
      const int64_t next = t + 1 < e.end ? first + std::min(t + H, e.end - 1) - e.begin : -1;
      push(demos, t, next, static_cast<float>(e.end - 1 - t) / static_cast<float>(H));
    }
  }
  if (static_cast<int64_t>(chain_next.size()) == offline_nodes_) throw Error("replay graph: the demonstrations hold no state");
  // 2. The radii, from pairs of data states `link_steps` and H apart in one episode.
  link_r2_ = median_squared_distance(data, data_episodes, distance, encoder, options.link_steps,
                                     options.calibration_pairs, derive_seed(options.seed, 1), options.euclidean_dims);
  skill_r2_ = std::max(median_squared_distance(data, data_episodes, distance, encoder, H, options.calibration_pairs,
                                               derive_seed(options.seed, 2), options.euclidean_dims),
                       1e-12f);

  nodes_ = std::make_unique<NearestStates>(std::move(states), S, distance, std::move(encoder),
                                           max_batch, "replay graph", options.euclidean_dims);
  const int64_t N = nodes_->size();

  // 3. Edges, reversed for the search from the demos; links cost their distance in skills.
  std::vector<std::vector<Edge>> into(static_cast<size_t>(N));
  // A chain edge costs the distance it covers in skills, at most one: where the data idles (a
  // controller holding still at its goal) its edges cost next to nothing, so a path, and the
  // target one skill along it, passes through the wait instead of aiming at where the agent is.
  for (int64_t u = 0; u < N; ++u) {
    const int64_t v = chain_next[static_cast<size_t>(u)];
    if (v >= 0) into[static_cast<size_t>(v)].push_back({u, std::min(1.f, std::sqrt(nodes_->squared_distance(u, v) / skill_r2_))});
  }
  std::vector<std::pair<float, int64_t>> near;
  for (int64_t u = 0; u < N; ++u) {
    near.clear();
    nodes_->within_embedded(nodes_->embedding(u), link_r2_, static_cast<size_t>(options.max_links + 1), near);
    for (const auto& [d2, v] : near) {
      if (v == u) continue;
      into[static_cast<size_t>(v)].push_back({u, std::sqrt(d2 / skill_r2_)});
      ++links_;
    }
  }

  // 4. Shortest paths to a demo's end (Dijkstra from every demo node at its remaining cost).
  cost_ = source;
  std::vector<int64_t> next(static_cast<size_t>(N), -1);
  std::vector<float> next_cost(static_cast<size_t>(N), 0.f);
  using Item = std::pair<float, int64_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int64_t v = offline_nodes_; v < N; ++v) queue.push({cost_[static_cast<size_t>(v)], v});
  while (!queue.empty()) {
    const auto [c, v] = queue.top();
    queue.pop();
    if (c > cost_[static_cast<size_t>(v)]) continue;
    for (const Edge& e : into[static_cast<size_t>(v)]) {
      const float through = c + e.cost;
      if (through < cost_[static_cast<size_t>(e.from)]) {
        cost_[static_cast<size_t>(e.from)] = through;
        next[static_cast<size_t>(e.from)] = v;
        next_cost[static_cast<size_t>(e.from)] = e.cost;
        queue.push({through, e.from});
      }
    }
  }
  // Demo nodes left as sources keep their own demo's look-ahead as the next node.
  for (int64_t v = offline_nodes_; v < N; ++v)
    if (next[static_cast<size_t>(v)] < 0 && chain_next[static_cast<size_t>(v)] >= 0) {
      next[static_cast<size_t>(v)] = chain_next[static_cast<size_t>(v)];
      next_cost[static_cast<size_t>(v)] = 1.f;
    }

  // 5. Each node's target: the node `target_skills` further along its path (costs summed over
  //    chain edges and links) where the path runs straight to it, else the node one skill along,
  //    or the path's end.
  const auto ahead = static_cast<float>(options.target_skills);
  const auto straightness = static_cast<float>(options.straightness);
  target_.resize(static_cast<size_t>(N));
  for (int64_t u = 0; u < N; ++u) {
    int64_t n = u, one_skill = -1;
    float travelled = 0.f;
    for (int hops = 0; next[static_cast<size_t>(n)] >= 0 && travelled < ahead && hops < 256; ++hops) {
      travelled += next_cost[static_cast<size_t>(n)];
      n = next[static_cast<size_t>(n)];
      if (one_skill < 0 && travelled >= 1.f) one_skill = n;
    }
    if (one_skill >= 0 && n != one_skill && std::sqrt(nodes_->squared_distance(u, n) / skill_r2_) < straightness * travelled)
      n = one_skill;
    target_[static_cast<size_t>(u)] = n;
  }
  next_ = std::move(next);
  next_cost_ = std::move(next_cost);
}

void ReplayGraph::lead_target(int64_t node, const float* state, float lead, float max_cost, float* out) const {
  if (distance() != LookupDistance::Euclidean)
    throw Error("replay graph: a target led from the agent's own state needs the Euclidean distance");
  if (node < 0 || node >= size()) throw Error("replay graph: node " + std::to_string(node) + " out of range");
  // Euclidean look-up vectors are the states' leading coordinates, embed_dim() of them.
  const int64_t S = nodes_->state_dim(), dims = nodes_->embed_dim();
  auto squared_from_state = [&](const float* s) {
    float d2 = 0.f;
    for (int64_t k = 0; k < dims; ++k) d2 += (s[k] - state[k]) * (s[k] - state[k]);
    return d2;
  };
  // A skill here is the step from the node to its own target: the data's pace at this place (the
  // median over all data, skill_radius_squared(), counts a controller idling at its goal).
  const float lead_squared = lead * lead * nodes_->squared_distance(node, target_node(node));
  int64_t n = node;
  float travelled = 0.f;
  for (int hops = 0; hops < 256; ++hops) {
    const float* a = nodes_->state(n);
    if (squared_from_state(a) >= lead_squared) break;  // only the nearest node itself: aim at it
    const int64_t v = next_[static_cast<size_t>(n)];
    if (v < 0) break;
    const float* b = nodes_->state(v);
    const float cost = next_cost_[static_cast<size_t>(n)];
    float f = 1.f;  // how far along the edge a -> b the target lies
    if (squared_from_state(b) >= lead_squared) {
      // The point a + f (b - a) at the lead's distance: |a - x + f (b - a)|^2 = L^2, the larger root
      // (a is nearer than L and b not, so one root lies in [0, 1]).
      float ab = 0.f, ax_ab = 0.f, ax = 0.f;
      for (int64_t k = 0; k < dims; ++k) {
        const float d = b[k] - a[k], e = a[k] - state[k];
        ab += d * d, ax_ab += e * d, ax += e * e;
      }
      if (ab > 0.f) f = std::clamp((-ax_ab + std::sqrt(std::max(0.f, ax_ab * ax_ab - ab * (ax - lead_squared)))) / ab, 0.f, 1.f);
    }
    const bool capped = cost > 0.f && travelled + f * cost > max_cost;
    if (capped) f = std::max(0.f, (max_cost - travelled) / cost);
    if (f < 1.f || capped) {
      for (int64_t k = 0; k < S; ++k) out[k] = a[k] + f * (b[k] - a[k]);
      return;
    }
    travelled += cost;
    n = v;
  }
  const float* s = nodes_->state(n);
  std::copy(s, s + S, out);
}

}  // namespace fist
