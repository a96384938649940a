#include "fist/runtime/dense_network.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <immintrin.h>

#include "fist/common/error.h"

namespace fist {
namespace {

typedef float Vec8 __attribute__((vector_size(32)));  // 8 floats; one AVX register where available

inline Vec8 load8(const float* p) {
  Vec8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(float* p, Vec8 v) { std::memcpy(p, &v, sizeof v); }

inline float activate(float v, Activation act, float slope) {
  if (act == Activation::Relu) return v > 0.f ? v : 0.f;
  if (act == Activation::LeakyRelu) return v > 0.f ? v : slope * v;
  return v;
}

// y[r, :] = act(b + sum_i x[r, i] * Wt[i, :]), a tile of outputs at a time accumulated in vector
// registers. Compiled for AVX2+FMA and for the baseline, picked at run time, so one binary is fast
// on current CPUs and still runs on old ones.
__attribute__((target_clones("arch=x86-64-v3", "default")))
void dense_rows(const float* x, int64_t rows, int64_t in, int64_t out, const float* wt, const float* b,
                Activation act, float slope, float* y) {
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float* yr = y + r * out;
    int64_t o0 = 0;
    // 64 outputs at a time: eight independent accumulators hide the FMA latency.
    for (; o0 + 64 <= out; o0 += 64) {
      Vec8 a[8];
      for (int j = 0; j < 8; ++j) a[j] = load8(b + o0 + 8 * j);
      const float* w = wt + o0;
      for (int64_t i = 0; i < in; ++i, w += out) {
        const Vec8 xi = Vec8{} + xr[i];
        for (int j = 0; j < 8; ++j) a[j] += xi * load8(w + 8 * j);
      }
      for (int j = 0; j < 8; ++j) store8(yr + o0 + 8 * j, a[j]);
      for (int64_t j = o0; j < o0 + 64; ++j) yr[j] = activate(yr[j], act, slope);
    }
    for (; o0 + 32 <= out; o0 += 32) {
      Vec8 a[4];
      for (int j = 0; j < 4; ++j) a[j] = load8(b + o0 + 8 * j);
      const float* w = wt + o0;
      for (int64_t i = 0; i < in; ++i, w += out) {
        const Vec8 xi = Vec8{} + xr[i];
        for (int j = 0; j < 4; ++j) a[j] += xi * load8(w + 8 * j);
      }
      for (int j = 0; j < 4; ++j) store8(yr + o0 + 8 * j, a[j]);
      for (int64_t j = o0; j < o0 + 32; ++j) yr[j] = activate(yr[j], act, slope);
    }
    for (int64_t o = o0; o < out; ++o) {  // the remainder (narrow output layers)
      float acc = b[o];
      for (int64_t i = 0; i < in; ++i) acc += xr[i] * wt[i * out + o];
      yr[o] = activate(acc, act, slope);
    }
  }
}

// The same with half-precision weights. AVX2+FMA+F16C converts eight weights per instruction;
// other CPUs take the portable path below.
__attribute__((target("avx2,fma,f16c")))
void dense_rows_half_avx2(const float* x, int64_t rows, int64_t in, int64_t out, const uint16_t* wt, const float* b,
                          Activation act, float slope, float* y) {
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float* yr = y + r * out;
    int64_t o0 = 0;
    for (; o0 + 64 <= out; o0 += 64) {
      __m256 a[8];
      for (int j = 0; j < 8; ++j) a[j] = _mm256_loadu_ps(b + o0 + 8 * j);
      const uint16_t* w = wt + o0;
      for (int64_t i = 0; i < in; ++i, w += out) {
        const __m256 xi = _mm256_set1_ps(xr[i]);
        for (int j = 0; j < 8; ++j)
          a[j] = _mm256_fmadd_ps(xi, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w + 8 * j))), a[j]);
      }
      for (int j = 0; j < 8; ++j) _mm256_storeu_ps(yr + o0 + 8 * j, a[j]);
      for (int64_t j = o0; j < o0 + 64; ++j) yr[j] = activate(yr[j], act, slope);
    }
    for (; o0 + 8 <= out; o0 += 8) {
      __m256 a = _mm256_loadu_ps(b + o0);
      const uint16_t* w = wt + o0;
      for (int64_t i = 0; i < in; ++i, w += out)
        a = _mm256_fmadd_ps(_mm256_set1_ps(xr[i]), _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w))), a);
      _mm256_storeu_ps(yr + o0, a);
      for (int64_t j = o0; j < o0 + 8; ++j) yr[j] = activate(yr[j], act, slope);
    }
    for (int64_t o = o0; o < out; ++o) {
      float acc = b[o];
      for (int64_t i = 0; i < in; ++i) acc += xr[i] * _cvtsh_ss(wt[i * out + o]);
      yr[o] = activate(acc, act, slope);
    }
  }
}

float half_to_float(uint16_t h) {
  _Float16 v;
  std::memcpy(&v, &h, sizeof v);
  return static_cast<float>(v);
}

void dense_rows_half_portable(const float* x, int64_t rows, int64_t in, int64_t out, const uint16_t* wt, const float* b,
                              Activation act, float slope, float* y) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t o = 0; o < out; ++o) {
      float acc = b[o];
      for (int64_t i = 0; i < in; ++i) acc += x[r * in + i] * half_to_float(wt[i * out + o]);
      y[r * out + o] = activate(acc, act, slope);
    }
}

bool cpu_has_f16c_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("f16c");
  return yes;
}

}  // namespace

void DenseNetwork::use_half_precision_weights() {
  for (auto& l : layers_) {
    if (!l.weight_t_half.empty()) continue;
    l.weight_t_half.resize(l.weight_t.size());
    for (size_t k = 0; k < l.weight_t.size(); ++k) {
      if (!(std::fabs(l.weight_t[k]) <= 65504.f))
        throw Error("dense network: weight " + std::to_string(l.weight_t[k]) + " does not fit half precision");
      const _Float16 h = static_cast<_Float16>(l.weight_t[k]);
      std::memcpy(&l.weight_t_half[k], &h, sizeof h);
    }
    l.weight_t.clear();
    l.weight_t.shrink_to_fit();
  }
  half_ = true;
}

int64_t DenseNetwork::parameter_bytes() const {
  int64_t bytes = 0;
  for (const auto& l : layers_)
    bytes += static_cast<int64_t>(l.weight_t.size() * sizeof(float) + l.weight_t_half.size() * sizeof(uint16_t) +
                                  l.bias.size() * sizeof(float));
  return bytes;
}

void DenseNetwork::add_layer(int64_t in, int64_t out, const float* weight, const float* bias,
                             Activation activation, float leaky_slope) {
  if (!layers_.empty() && layers_.back().out != in)
    throw Error("dense network: layer input " + std::to_string(in) + " does not match the previous output " +
                std::to_string(layers_.back().out));
  if (half_) throw Error("dense network: add layers before switching to half-precision weights");
  DenseLayer l;
  l.in = in;
  l.out = out;
  l.weight_t.resize(static_cast<size_t>(in * out));
  for (int64_t o = 0; o < out; ++o)
    for (int64_t i = 0; i < in; ++i) l.weight_t[static_cast<size_t>(i * out + o)] = weight[o * in + i];
  l.bias.assign(bias ? bias : nullptr, bias ? bias + out : nullptr);
  if (!bias) l.bias.assign(static_cast<size_t>(out), 0.f);
  l.activation = activation;
  l.leaky_slope = leaky_slope;
  layers_.push_back(std::move(l));
}

int64_t DenseNetwork::max_width() const {
  int64_t w = 0;
  for (const auto& l : layers_) w = std::max({w, l.in, l.out});
  return w;
}

void DenseNetwork::forward(const float* x, int64_t rows, float* y, float* scratch) const {
  const int64_t width = max_width();
  float* buffers[2] = {scratch, scratch + rows * width};
  const float* in = x;
  for (size_t k = 0; k < layers_.size(); ++k) {
    const DenseLayer& l = layers_[k];
    float* out = (k + 1 == layers_.size()) ? y : buffers[k % 2];
    if (!half_)
      dense_rows(in, rows, l.in, l.out, l.weight_t.data(), l.bias.data(), l.activation, l.leaky_slope, out);
    else if (cpu_has_f16c_avx2())
      dense_rows_half_avx2(in, rows, l.in, l.out, l.weight_t_half.data(), l.bias.data(), l.activation, l.leaky_slope, out);
    else
      dense_rows_half_portable(in, rows, l.in, l.out, l.weight_t_half.data(), l.bias.data(), l.activation,
                               l.leaky_slope, out);
    in = out;
  }
}

}  // namespace fist
