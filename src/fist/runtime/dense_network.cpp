#include "fist/runtime/dense_network.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <immintrin.h>

#include "fist/common/error.h"

namespace fist {
namespace {

inline float activate(float v, Activation act, float slope) {
  if (act == Activation::Relu) return v > 0.f ? v : 0.f;
  if (act == Activation::LeakyRelu) return v > 0.f ? v : slope * v;
  return v;
}

// y[r, :] = act(b + sum_i x[r, i] * Wt[i, :]), a tile of outputs at a time accumulated in vector
// registers. Every output is one chain of operations in input order whose rounding is written out
// here, not left to the compiler, so that a policy's actions are the same to the bit with every
// kernel below and every build (docs/cpp.md, Numerics):
//   outputs in tiles of 32 or more: b, then fused multiply-adds x[0] w[0], x[1] w[1], ...;
//   the last (out % 32) outputs: b, then products rounded and added, except the last (in % 4)
//   inputs, fused (in < 4: all fused); the arithmetic the compiler chose for them in earlier
//   releases, kept so that their results stand.
// CPUs without FMA take dense_rows_plain: products rounded and added everywhere.

// An optimisation barrier: `v` is rounded where it stands (a product is not fused into the add after it).
template <typename T>
inline void keep_rounded(T& v) {
  asm("" : "+x"(v));
}

// 8 x J outputs of one row: the bias, then fused multiply-adds in input order.
template <int J>
__attribute__((target("avx2,fma"))) inline void fma_tile(const float* xr, int64_t in, int64_t out, const float* w,
                                                         const float* b, Activation act, float slope, float* yr) {
  __m256 a[J];
  for (int j = 0; j < J; ++j) a[j] = _mm256_loadu_ps(b + 8 * j);
  for (int64_t i = 0; i < in; ++i, w += out) {
    const __m256 xi = _mm256_set1_ps(xr[i]);
    for (int j = 0; j < J; ++j) a[j] = _mm256_fmadd_ps(xi, _mm256_loadu_ps(w + 8 * j), a[j]);
  }
  for (int j = 0; j < J; ++j) _mm256_storeu_ps(yr + 8 * j, a[j]);
  for (int j = 0; j < 8 * J; ++j) yr[j] = activate(yr[j], act, slope);
}

__attribute__((target("avx2,fma")))
void dense_rows_fma(const float* x, int64_t rows, int64_t in, int64_t out, const float* wt, const float* b,
                    Activation act, float slope, float* y, int64_t first) {
  const int64_t fused_from = in >= 4 ? in - in % 4 : 0;  // the remainder's fused inputs
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float* yr = y + r * out;
    int64_t o0 = first;
    // 64 outputs at a time (eight independent accumulators hide the FMA latency), then 32.
    for (; o0 + 64 <= out; o0 += 64) fma_tile<8>(xr, in, out, wt + o0, b + o0, act, slope, yr + o0);
    for (; o0 + 32 <= out; o0 += 32) fma_tile<4>(xr, in, out, wt + o0, b + o0, act, slope, yr + o0);
    if (o0 == out) continue;
    // The remainder (a Gaussian head, an action): up to three groups of eight and up to seven
    // single outputs, their chains run side by side so that their latencies overlap.
    const int64_t groups = (out - o0) / 8, singles = (out - o0) % 8;
    __m256 a[3];
    float s[8];
    for (int64_t g = 0; g < groups; ++g) a[g] = _mm256_loadu_ps(b + o0 + 8 * g);
    for (int64_t k = 0; k < singles; ++k) s[k] = b[o0 + 8 * groups + k];
    const float* w = wt + o0;
    int64_t i = 0;
    for (; i < fused_from; ++i, w += out) {
      const __m256 xi = _mm256_set1_ps(xr[i]);
      for (int64_t g = 0; g < groups; ++g) {
        __m256 p = _mm256_mul_ps(xi, _mm256_loadu_ps(w + 8 * g));
        keep_rounded(p);
        a[g] = _mm256_add_ps(a[g], p);
      }
      for (int64_t k = 0; k < singles; ++k) {
        float p = xr[i] * w[8 * groups + k];
        keep_rounded(p);
        s[k] += p;
      }
    }
    for (; i < in; ++i, w += out) {
      const __m256 xi = _mm256_set1_ps(xr[i]);
      for (int64_t g = 0; g < groups; ++g) a[g] = _mm256_fmadd_ps(xi, _mm256_loadu_ps(w + 8 * g), a[g]);
      for (int64_t k = 0; k < singles; ++k) s[k] = std::fma(xr[i], w[8 * groups + k], s[k]);
    }
    for (int64_t g = 0; g < groups; ++g) _mm256_storeu_ps(yr + o0 + 8 * g, a[g]);
    for (int64_t k = 0; k < singles; ++k) yr[o0 + 8 * groups + k] = s[k];
    for (int64_t j = o0; j < out; ++j) yr[j] = activate(yr[j], act, slope);
  }
}

// The same, 128 outputs at a time in AVX-512 registers (each output the same chain of fused
// multiply-adds as in a 64-wide tile above), the rest left to dense_rows_fma: about 40% less time
// on a batch-1 step of 128-wide layers.
__attribute__((target("avx512f,avx2,fma")))
void dense_rows_avx512(const float* x, int64_t rows, int64_t in, int64_t out, const float* wt, const float* b,
                       Activation act, float slope, float* y) {
  const int64_t wide = out - out % 128;
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float* yr = y + r * out;
    for (int64_t o0 = 0; o0 < wide; o0 += 128) {
      __m512 a[8];
      for (int j = 0; j < 8; ++j) a[j] = _mm512_loadu_ps(b + o0 + 16 * j);
      const float* w = wt + o0;
      for (int64_t i = 0; i < in; ++i, w += out) {
        const __m512 xi = _mm512_set1_ps(xr[i]);
        for (int j = 0; j < 8; ++j) a[j] = _mm512_fmadd_ps(xi, _mm512_loadu_ps(w + 16 * j), a[j]);
      }
      for (int j = 0; j < 8; ++j) _mm512_storeu_ps(yr + o0 + 16 * j, a[j]);
      for (int64_t j = o0; j < o0 + 128; ++j) yr[j] = activate(yr[j], act, slope);
    }
  }
  if (wide < out) dense_rows_fma(x, rows, in, out, wt, b, act, slope, y, wide);
}

// CPUs without FMA: every product rounded, then added, in input order.
void dense_rows_plain(const float* x, int64_t rows, int64_t in, int64_t out, const float* wt, const float* b,
                      Activation act, float slope, float* y) {
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float* yr = y + r * out;
    for (int64_t o = 0; o < out; ++o) {
      float acc = b[o];
      for (int64_t i = 0; i < in; ++i) {
        float p = xr[i] * wt[i * out + o];
        keep_rounded(p);
        acc += p;
      }
      yr[o] = acc;
    }
    for (int64_t j = 0; j < out; ++j) yr[j] = activate(yr[j], act, slope);
  }
}

bool cpu_has_fma() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}

bool cpu_has_avx512() {
  static const bool yes = cpu_has_fma() && __builtin_cpu_supports("avx512f");
  return yes;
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
    if (!half_ && cpu_has_avx512())
      dense_rows_avx512(in, rows, l.in, l.out, l.weight_t.data(), l.bias.data(), l.activation, l.leaky_slope, out);
    else if (!half_ && cpu_has_fma())
      dense_rows_fma(in, rows, l.in, l.out, l.weight_t.data(), l.bias.data(), l.activation, l.leaky_slope, out, 0);
    else if (!half_)
      dense_rows_plain(in, rows, l.in, l.out, l.weight_t.data(), l.bias.data(), l.activation, l.leaky_slope, out);
    else if (cpu_has_f16c_avx2())
      dense_rows_half_avx2(in, rows, l.in, l.out, l.weight_t_half.data(), l.bias.data(), l.activation, l.leaky_slope, out);
    else
      dense_rows_half_portable(in, rows, l.in, l.out, l.weight_t_half.data(), l.bias.data(), l.activation,
                               l.leaky_slope, out);
    in = out;
  }
}

}  // namespace fist
