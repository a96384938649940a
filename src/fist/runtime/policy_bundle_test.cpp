#include "fist/runtime/policy_bundle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/rng.h"
#include "fist/common/test_support.h"
#include "fist/runtime/safetensors_test_support.h"
#include "fist/runtime.h"
#include "fist/runtime/safetensors.h"

namespace fist {
namespace {

constexpr int64_t S = 4, A = 2, Z = 3;

DenseNetwork random_network(Rng& rng, std::vector<int64_t> widths, Activation hidden) {
  DenseNetwork net;
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    const int64_t in = widths[i], out = widths[i + 1];
    std::vector<float> w(static_cast<size_t>(in * out)), b(static_cast<size_t>(out));
    for (auto& v : w) v = static_cast<float>(rng.normal(0, 1.0 / std::sqrt(static_cast<double>(in))));
    for (auto& v : b) v = static_cast<float>(rng.normal(0, 0.1));
    net.add_layer(in, out, w.data(), b.data(), i + 2 < widths.size() ? hidden : Activation::None, 0.2f);
  }
  return net;
}

FistNetworks random_networks() {
  Rng rng(11);
  FistNetworks n;
  n.state_dim = S;
  n.action_dim = A;
  n.latent_dim = Z;
  n.horizon = 3;
  n.decoder = random_network(rng, {S + Z, 16, 16, A}, Activation::LeakyRelu);
  n.inverse = random_network(rng, {2 * S, 16, 2 * Z}, Activation::LeakyRelu);
  n.state_prior = random_network(rng, {S, 16, 2 * Z}, Activation::Relu);
  n.distance_encoder = random_network(rng, {S, 8, 5}, Activation::Relu);
  return n;
}

DemoStates random_demos() {
  Rng rng(12);
  DemoStates d;
  d.state_dim = S;
  d.lengths = {10, 5};
  for (int i = 0; i < 15 * S; ++i) d.states.push_back(static_cast<float>(rng.uniform(-3, 3)));
  return d;
}

PolicyBundle bundle_with(const FistPolicyOptions& o) {
  PolicyBundle b;
  b.networks = random_networks();
  b.demos = random_demos();
  b.options = o;
  b.provenance["code_version"] = "test";
  return b;
}

// `steps` actions of the loaded bundle and of the policy it was made from, episode seeds 7 and 8.
void expect_same_actions(const FistPolicyOptions& o, int steps = 25) {
  const std::string path = test_path("same_actions.safetensors");
  write_policy_bundle(path, bundle_with(o));
  Policy loaded = load_policy(path);
  FistPolicy source(random_networks(), random_demos(), o);
  Rng rng(3);
  for (const uint64_t seed : {7u, 8u}) {
    loaded.reset(seed);
    source.reset(seed);
    for (int t = 0; t < steps; ++t) {
      double obs[S], a[A], b[A];
      for (double& v : obs) v = rng.uniform(-3, 3);
      loaded.act(obs, S, a, A);
      source.act(obs, b);
      ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "step " << t << ": " << a[0] << " vs " << b[0];
    }
  }
}


}  // namespace

TEST(PolicyBundle, ActsBitForBitAsThePolicyItWasMadeFrom) {
  FistPolicyOptions o;
  o.horizon = 0;  // the networks' own
  expect_same_actions(o);  // learned look-up, sampled z
  o.sample_z = false;
  expect_same_actions(o);
  o.sample_z = true;
  o.reselect_every = 3;
  o.distance = LookupDistance::Euclidean;
  o.lookup_dims = 2;
  expect_same_actions(o);
  o.half_precision_weights = true;
  expect_same_actions(o);
  for (const auto source : {SkillSource::StatePrior, SkillSource::StatePriorClosest, SkillSource::StatePriorLookahead}) {
    FistPolicyOptions p;
    p.horizon = 0;
    p.source = source;
    expect_same_actions(p);
  }
}

TEST(PolicyBundle, ReadsBackEveryWeightAndSettingAndWritesTheSameBytes) {
  FistPolicyOptions o;
  o.horizon = 0;
  o.reselect_every = 2;
  const std::string path = test_path("round_trip.safetensors");
  write_policy_bundle(path, bundle_with(o));
  const PolicyBundle b = read_policy_bundle(path);
  const FistNetworks n = random_networks();
  const auto same = [](const DenseNetwork& x, const DenseNetwork& y) {
    ASSERT_EQ(x.layers().size(), y.layers().size());
    for (size_t i = 0; i < x.layers().size(); ++i) {
      EXPECT_EQ(x.layers()[i].weight_t, y.layers()[i].weight_t);
      EXPECT_EQ(x.layers()[i].bias, y.layers()[i].bias);
      EXPECT_EQ(x.layers()[i].activation, y.layers()[i].activation);
      EXPECT_EQ(x.layers()[i].leaky_slope, y.layers()[i].leaky_slope);
    }
  };
  same(b.networks.decoder, n.decoder);
  same(b.networks.inverse, n.inverse);
  same(b.networks.distance_encoder, n.distance_encoder);
  EXPECT_EQ(b.demos.states, random_demos().states);
  EXPECT_EQ(b.demos.lengths, random_demos().lengths);
  EXPECT_EQ(b.options.horizon, 3);  // resolved to the networks'
  EXPECT_EQ(b.options.reselect_every, 2);
  EXPECT_EQ(b.embeddings.size(), static_cast<size_t>(15 * 5));
  EXPECT_EQ(b.provenance.at("code_version"), "test");
  PolicyBundle again = b;
  const std::string path2 = test_path("round_trip2.safetensors");
  write_policy_bundle(path2, again);
  EXPECT_EQ(read_text_file(path2), read_text_file(path));
  Policy p = load_policy(path);
  EXPECT_EQ(p.observation_size(), S);
  EXPECT_EQ(p.action_size(), A);
  EXPECT_EQ(p.demo_states(), 15);
  EXPECT_EQ(p.horizon(), 3);
  EXPECT_EQ(p.metadata("code_version"), "test");
  EXPECT_EQ(nlohmann::json::parse(p.metadata("policy"))["reselect_every"], 2);
}

TEST(PolicyBundle, RefusesBadFilesNamingTheFileAndWhatWasExpected) {
  FistPolicyOptions o;
  o.horizon = 0;
  const std::string good = test_path("good.safetensors");
  write_policy_bundle(good, bundle_with(o));
  const std::string bytes = read_text_file(good);
  const std::string bad = test_path("bad.safetensors");
  const auto load_bytes = [&](const std::string& b) {
    write_bytes_atomically(bad, b);
    load_policy(bad);
  };
  expect_error([&] { load_bytes(bytes.substr(0, bytes.size() / 2)); }, {bad, "truncated"});
  expect_error([&] { load_bytes(bytes.substr(0, 3)); }, {bad, "too short"});
  expect_error([&] { load_bytes("GIF89a" + bytes); }, {bad, "truncated file, or not a safetensors file"});
  expect_error([&] { load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) { h["__metadata__"]["format"] = "other"; })); },
               {bad, "not a fist policy bundle", "'other'"});
  expect_error([&] { load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) { h["__metadata__"].erase("format"); })); },
               {bad, "not a fist policy bundle"});
  expect_error(
      [&] { load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) { h["__metadata__"]["format_version"] = "2"; })); },
      {bad, "format version 2", "reads version 1"});
  // A tensor whose size disagrees with the header's shape, and one whose shape disagrees with the settings.
  expect_error([&] { load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) { h["demos.states"]["shape"] = {15, 5}; })); },
               {bad, "tensor 'demos.states'", "bytes of data", "[15, 5]"});
  expect_error([&] {
    load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) {
      auto policy = nlohmann::json::parse(h["__metadata__"]["policy"].get<std::string>());
      policy["state_dim"] = 3;
      h["__metadata__"]["policy"] = policy.dump();
    }));
  }, {bad, "the distance encoder reads 4 inputs, the state has 3"});
  expect_error([&] {
    load_bytes(with_safetensors_header(bytes, [](nlohmann::json& h) {
      auto policy = nlohmann::json::parse(h["__metadata__"]["policy"].get<std::string>());
      policy.erase("horizon");
      h["__metadata__"]["policy"] = policy.dump();
    }));
  }, {bad, "no 'horizon'"});
  // An embedding altered after writing (the last value of the file's data is demos.states'; alter
  // one embedding byte in place instead).
  {
    const SafetensorsFile f = SafetensorsFile::parse(bytes, "x");
    uint64_t n = 0;
    std::memcpy(&n, bytes.data(), 8);
    uint64_t begin = 0;
    const auto header = nlohmann::json::parse(bytes.substr(8, n));
    begin = header["demos.embeddings"]["data_offsets"][0].get<uint64_t>();
    std::string altered = bytes;
    altered[8 + n + begin + 1] ^= 0x10;
    expect_error([&] { load_bytes(altered); }, {bad, "embedding of demo state 0", "altered"});
  }
  Policy p = load_policy(good);
  double obs[S] = {0, 0, 0, 0}, action[A];
  expect_error([&] { p.act(obs, S - 1, action, A); }, {good, "3 observation values, expected 1 x 4"});
  expect_error([&] { p.act(obs, S, action, A + 1); }, {good, "3 action values, expected 1 x 2"});
  obs[2] = std::numeric_limits<double>::quiet_NaN();
  expect_error([&] { p.act(obs, S, action, A); }, {good, "index 2 is not finite"});
  expect_error([&] { p.reset(0, 1); }, {good, "slot 1 outside 0..0"});
  expect_error([&] { load_policy(test_path("missing.safetensors")); }, {"missing.safetensors", "cannot open"});
}

}  // namespace fist
