#include "fist/runtime/dense_network.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "fist/common/rng.h"

namespace fist {
namespace {

// One output as dense_network.cpp documents its arithmetic: on CPUs with FMA, fused multiply-adds
// in input order for outputs in tiles of 32 or more, and for the last (out % 32) outputs products
// rounded and added but for the last (in % 4) inputs (in < 4: all fused); without FMA, products
// rounded and added everywhere.
float documented_output(const std::vector<float>& x, const std::vector<float>& w, const std::vector<float>& b, int64_t in,
                        int64_t out, int64_t o, bool fma) {
  float acc = b[static_cast<size_t>(o)];
  const bool tiled = o < out - out % 32;
  const int64_t fused_from = !fma ? in : tiled ? 0 : in >= 4 ? in - in % 4 : 0;
  for (int64_t i = 0; i < in; ++i) {
    const float xi = x[static_cast<size_t>(i)], wi = w[static_cast<size_t>(o * in + i)];
    if (i >= fused_from) {
      acc = std::fma(xi, wi, acc);
    } else {
      volatile float p = xi * wi;  // rounded before the add
      acc = acc + p;
    }
  }
  return acc;
}

}  // namespace

// Every kernel (AVX-512, AVX2 with FMA, or the plain one, whichever this CPU runs) gives the
// documented arithmetic to the bit, on layer shapes that exercise every tile and remainder, so a
// policy's actions do not depend on which kernel ran or on how a compiler fused its operations.
TEST(DenseNetwork, EveryOutputIsTheDocumentedChainOfOperationsToTheBit) {
  const bool fma = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  Rng rng(9);
  for (const int64_t in : {1, 3, 4, 5, 14, 128, 131})
    for (const int64_t out : {1, 2, 7, 20, 31, 32, 64, 100, 128, 229, 300}) {
      std::vector<float> w(static_cast<size_t>(in * out)), b(static_cast<size_t>(out)), x(static_cast<size_t>(in));
      for (auto& v : w) v = static_cast<float>(rng.normal());
      for (auto& v : b) v = static_cast<float>(rng.normal());
      for (auto& v : x) v = static_cast<float>(rng.normal());
      DenseNetwork net;
      net.add_layer(in, out, w.data(), b.data(), Activation::None);
      std::vector<float> y(static_cast<size_t>(out)), scratch(static_cast<size_t>(net.scratch_floats(1)));
      net.forward(x.data(), 1, y.data(), scratch.data());
      for (int64_t o = 0; o < out; ++o) {
        const float expected = documented_output(x, w, b, in, out, o, fma);
        ASSERT_EQ(std::memcmp(&expected, &y[static_cast<size_t>(o)], sizeof expected), 0)
            << "in " << in << ", out " << out << ", output " << o << ": " << y[static_cast<size_t>(o)] << " vs "
            << expected;
      }
    }
}

// A batch gives each row what the row alone gives.
TEST(DenseNetwork, ARowOfABatchIsTheRowAlone) {
  Rng rng(10);
  DenseNetwork net;
  for (const auto& [in, out] : std::vector<std::pair<int64_t, int64_t>>{{6, 128}, {128, 70}, {70, 3}}) {
    std::vector<float> w(static_cast<size_t>(in * out)), b(static_cast<size_t>(out));
    for (auto& v : w) v = static_cast<float>(rng.normal(0, 0.3));
    for (auto& v : b) v = static_cast<float>(rng.normal());
    net.add_layer(in, out, w.data(), b.data(), out == 3 ? Activation::None : Activation::LeakyRelu);
  }
  std::vector<float> x(5 * 6), batch(5 * 3), one(3), scratch(static_cast<size_t>(net.scratch_floats(5)));
  for (auto& v : x) v = static_cast<float>(rng.normal());
  net.forward(x.data(), 5, batch.data(), scratch.data());
  for (int r = 0; r < 5; ++r) {
    net.forward(x.data() + r * 6, 1, one.data(), scratch.data());
    EXPECT_EQ(std::memcmp(one.data(), batch.data() + r * 3, sizeof(float) * 3), 0) << "row " << r;
  }
}

}  // namespace fist
