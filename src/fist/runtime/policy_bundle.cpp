#include "fist/runtime/policy_bundle.h"

#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/json_object_reader.h"
#include "fist/runtime/safetensors.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;

constexpr const char* kNetworkNames[] = {"decoder", "inverse", "state_prior", "distance_encoder"};

DenseNetwork* network_named(FistNetworks& n, const std::string& name) {
  if (name == "decoder") return &n.decoder;
  if (name == "inverse") return &n.inverse;
  if (name == "state_prior") return &n.state_prior;
  if (name == "distance_encoder") return &n.distance_encoder;
  return nullptr;
}
const DenseNetwork* network_named(const FistNetworks& n, const std::string& name) {
  return network_named(const_cast<FistNetworks&>(n), name);  // the same lookup, read-only
}

Activation activation_named(const std::string& name) {
  for (const auto a : {Activation::None, Activation::Relu, Activation::LeakyRelu})
    if (name == activation_name(a)) return a;
  throw Error("must be none, relu or leaky_relu, got '" + name + "'");
}

// The settings the header's "policy" key holds.
Json settings_json(const PolicyBundle& b) {
  const FistNetworks& n = b.networks;
  const FistPolicyOptions& o = b.options;
  Json j;
  j["state_dim"] = n.state_dim;
  j["action_dim"] = n.action_dim;
  j["latent_dim"] = n.latent_dim;
  j["goal_dim"] = n.goal_dim;
  j["goal_relative"] = n.goal_relative;
  j["hidden_state_dims"] = n.hidden_state_dims;
  j["horizon"] = o.horizon;
  j["log_sigma_min"] = n.log_sigma_min;
  j["log_sigma_max"] = n.log_sigma_max;
  j["lookup"] = lookup_distance_name(o.distance);
  j["lookup_dims"] = o.lookup_dims;
  j["z_from"] = skill_source_name(o.source);
  j["sample_z"] = o.sample_z;
  j["reselect_every"] = o.reselect_every;
  j["half_weights"] = o.half_precision_weights;
  Json nets = Json::object();
  for (const char* name : kNetworkNames) {
    const DenseNetwork& net = *network_named(n, name);
    if (net.empty()) continue;
    Json layers = Json::array();
    for (const DenseLayer& l : net.layers()) {
      Json layer = {{"activation", activation_name(l.activation)}};
      if (l.activation == Activation::LeakyRelu) layer["slope"] = l.leaky_slope;
      layers.push_back(layer);
    }
    nets[name] = layers;
  }
  j["networks"] = nets;
  return j;
}

void add_network(SafetensorsWriter& w, const std::string& name, const DenseNetwork& net) {
  if (net.half_precision_weights())
    throw Error("policy bundle: network '" + name + "' holds half-precision weights; bundles store float32 weights "
                "(half_weights converts them when the policy loads)");
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const DenseLayer& l = net.layers()[i];
    std::vector<float> weight(static_cast<size_t>(l.in * l.out));  // [out, in], as torch stores it
    for (int64_t o = 0; o < l.out; ++o)
      for (int64_t k = 0; k < l.in; ++k) weight[static_cast<size_t>(o * l.in + k)] = l.weight_t[static_cast<size_t>(k * l.out + o)];
    const std::string prefix = name + "." + std::to_string(i);
    w.add_f32(prefix + ".weight", {l.out, l.in}, weight);
    w.add_f32(prefix + ".bias", {l.out}, l.bias);
  }
}

// Reads one of the header's required keys with JsonObjectReader's checks.
class Settings {
 public:
  Settings(const Json& j, const std::string& source) : json_(j), source_(source), reader_(j, source, "policy.") {}
  template <typename T, typename Read>
  void need(const char* key, T& out, Read read) {
    if (!json_.contains(key)) throw Error(source_ + ": the header's policy settings have no '" + key + "'");
    read(reader_, key, out);
  }
  JsonObjectReader& reader() { return reader_; }

 private:
  const Json& json_;
  std::string source_;
  JsonObjectReader reader_;
};

}  // namespace

const char* activation_name(Activation activation) {
  switch (activation) {
    case Activation::None: return "none";
    case Activation::Relu: return "relu";
    case Activation::LeakyRelu: return "leaky_relu";
  }
  return "?";
}

void write_policy_bundle(const std::string& path, const PolicyBundle& bundle) {
  // Built once here, as a loader will build it: every check the policy makes, and the demos'
  // embeddings exactly as the loaded policy computes them.
  FistPolicyOptions options = bundle.options;
  options.max_batch = 1;
  FistPolicy policy(bundle.networks, bundle.demos, options);
  PolicyBundle b = bundle;
  b.options.horizon = policy.options().horizon;
  SafetensorsWriter w;
  for (const char* name : kNetworkNames) {
    const DenseNetwork* net = network_named(b.networks, name);
    if (!net->empty()) add_network(w, name, *net);
  }
  if (policy.lookup()) {
    const int64_t P = b.demos.size(), S = b.demos.state_dim;
    w.add_f32("demos.states", {P, S}, b.demos.states);
    w.add_i64("demos.lengths", {static_cast<int64_t>(b.demos.lengths.size())}, b.demos.lengths);
    if (b.options.distance == LookupDistance::Learned) {
      const NearestStates& pool = policy.lookup()->pool();
      const int64_t E = pool.embed_dim();
      std::vector<float> embeddings(static_cast<size_t>(P * E));
      for (int64_t i = 0; i < P; ++i) std::memcpy(embeddings.data() + i * E, pool.embedding(i), sizeof(float) * E);
      w.add_f32("demos.embeddings", {P, E}, embeddings);
    }
  }
  w.set_metadata("format", kPolicyBundleFormat);
  w.set_metadata("format_version", std::to_string(kPolicyBundleVersion));
  w.set_metadata("policy", settings_json(b).dump());
  for (const auto& [key, value] : b.provenance) {
    if (key == "format" || key == "format_version" || key == "policy")
      throw Error("policy bundle: provenance key '" + key + "' is the format's own");
    w.set_metadata(key, value);
  }
  w.write(path);
}

PolicyBundle read_policy_bundle(const std::string& path, std::map<std::string, std::string>* metadata) {
  const SafetensorsFile file = SafetensorsFile::read(path);
  const auto& meta = file.metadata();
  if (metadata) *metadata = meta;
  const auto format = meta.find("format");
  if (format == meta.end() || format->second != kPolicyBundleFormat)
    throw Error(path + ": not a fist policy bundle (expected __metadata__ format '" + kPolicyBundleFormat + "', got " +
                (format == meta.end() ? std::string("none") : "'" + format->second + "'") + ")");
  const std::string& version = file.metadata("format_version");
  if (version != std::to_string(kPolicyBundleVersion))
    throw Error(path + ": policy bundle format version " + version + "; this fist reads version " +
                std::to_string(kPolicyBundleVersion) + " (written by another fist release?)");
  Json j;
  try {
    j = Json::parse(file.metadata("policy"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": __metadata__ 'policy' is not valid JSON (" + e.what() + ")");
  }
  PolicyBundle b;
  FistNetworks& n = b.networks;
  FistPolicyOptions& o = b.options;
  const auto integer = [](JsonObjectReader& r, const char* key, auto& out) { r.integer(key, out); };
  const auto boolean = [](JsonObjectReader& r, const char* key, bool& out) { r.boolean(key, out); };
  const auto real = [](JsonObjectReader& r, const char* key, float& out) {
    double v = out;
    r.number(key, v);
    out = static_cast<float>(v);
  };
  Settings s(j, path);
  s.need("state_dim", n.state_dim, integer);
  s.need("action_dim", n.action_dim, integer);
  s.need("latent_dim", n.latent_dim, integer);
  s.need("goal_dim", n.goal_dim, integer);
  s.need("goal_relative", n.goal_relative, boolean);
  s.need("hidden_state_dims", n.hidden_state_dims, integer);
  s.need("horizon", o.horizon, integer);
  n.horizon = o.horizon;
  s.need("log_sigma_min", n.log_sigma_min, real);
  s.need("log_sigma_max", n.log_sigma_max, real);
  s.need("lookup", o.distance, [](JsonObjectReader& r, const char* key, LookupDistance& out) {
    r.choice(key, out, lookup_distance_named);
  });
  s.need("lookup_dims", o.lookup_dims, integer);
  s.need("z_from", o.source,
         [](JsonObjectReader& r, const char* key, SkillSource& out) { r.choice(key, out, skill_source_named); });
  s.need("sample_z", o.sample_z, boolean);
  s.need("reselect_every", o.reselect_every, integer);
  s.need("half_weights", o.half_precision_weights, boolean);
  if (n.state_dim < 1 || n.action_dim < 1 || n.latent_dim < 1 || n.horizon < 1)
    throw Error(path + ": the policy settings need positive state_dim, action_dim, latent_dim and horizon");
  if (n.goal_dim < 0 || n.goal_dim > n.state_dim || n.hidden_state_dims < 0 || n.hidden_state_dims > n.state_dim ||
      o.lookup_dims < 0 || o.lookup_dims > n.state_dim)
    throw Error(path + ": goal_dim, hidden_state_dims and lookup_dims must lie in 0.." + std::to_string(n.state_dim));
  const Json* nets = s.reader().object("networks");
  if (!nets || !nets->is_object()) throw Error(path + ": the header's policy settings have no 'networks' object");
  s.reader().finish();
  for (const auto& [name, layers] : nets->items()) {
    DenseNetwork* net = network_named(n, name);
    if (!net) throw Error(path + ": unknown network '" + name + "' (expected decoder, inverse, state_prior or distance_encoder)");
    if (!layers.is_array() || layers.empty()) throw Error(path + ": network '" + name + "' lists no layers");
    for (size_t i = 0; i < layers.size(); ++i) {
      const std::string prefix = name + "." + std::to_string(i);
      std::string activation = "none";
      double slope = 0.2;
      JsonObjectReader r(layers[i], path, "policy.networks." + prefix + ".");
      r.string("activation", activation);
      r.number("slope", slope);
      r.finish();
      Activation act;
      try {
        act = activation_named(activation);
      } catch (const Error& e) {
        throw Error(path + ": network layer " + prefix + " activation " + e.what());
      }
      const std::vector<float> weight = file.f32(prefix + ".weight", {-1, -1});
      const int64_t out = file.tensor(prefix + ".weight", "F32").shape[0], in = file.tensor(prefix + ".weight", "F32").shape[1];
      const std::vector<float> bias = file.f32(prefix + ".bias", {out});
      if (net->output_dim() != 0 && net->output_dim() != in)
        throw Error(path + ": tensor '" + prefix + ".weight' reads " + std::to_string(in) + " inputs, but the layer before it gives " +
                    std::to_string(net->output_dim()));
      net->add_layer(in, out, weight.data(), bias.data(), act, static_cast<float>(slope));
    }
    if (file.has(name + "." + std::to_string(layers.size()) + ".weight"))
      throw Error(path + ": tensor '" + name + "." + std::to_string(layers.size()) + ".weight' beyond the " +
                  std::to_string(layers.size()) + " layers the header lists");
  }
  if (!n.distance_encoder.empty() && n.distance_encoder.input_dim() != n.state_dim)
    throw Error(path + ": the distance encoder reads " + std::to_string(n.distance_encoder.input_dim()) + " inputs, the state has " +
                std::to_string(n.state_dim));
  if (o.distance == LookupDistance::Learned && o.source != SkillSource::StatePrior && n.distance_encoder.empty())
    throw Error(path + ": a learned look-up, but no distance_encoder network");
  if (o.source != SkillSource::StatePrior) {
    b.demos.state_dim = n.state_dim;
    b.demos.states = file.f32("demos.states", {-1, n.state_dim});
    b.demos.lengths = file.i64("demos.lengths", {-1});
    check_demo_states(b.demos, path.c_str());
    if (o.distance == LookupDistance::Learned)
      b.embeddings = file.f32("demos.embeddings", {b.demos.size(), n.distance_encoder.output_dim()});
  }
  for (const auto& [key, value] : meta)
    if (key != "format" && key != "format_version" && key != "policy") b.provenance[key] = value;
  return b;
}

std::unique_ptr<FistPolicy> load_bundle_policy(const std::string& path, int64_t max_batch,
                                               std::map<std::string, std::string>* metadata) {
  PolicyBundle b = read_policy_bundle(path, metadata);
  b.options.max_batch = max_batch;
  std::unique_ptr<FistPolicy> policy;
  try {
    policy = std::make_unique<FistPolicy>(std::move(b.networks), b.demos, b.options);
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  if (!b.embeddings.empty()) {
    // The stored embeddings are for readers without the networks; the loaded policy's own must
    // equal them, or the file was altered since it was written.
    const NearestStates& pool = policy->lookup()->pool();
    const int64_t E = pool.embed_dim();
    for (int64_t i = 0; i < pool.size(); ++i)
      if (std::memcmp(pool.embedding(i), b.embeddings.data() + i * E, sizeof(float) * E) != 0)
        throw Error(path + ": the stored embedding of demo state " + std::to_string(i) +
                    " differs from the distance encoder's (the file was altered after it was written?)");
  }
  return policy;
}

}  // namespace fist
