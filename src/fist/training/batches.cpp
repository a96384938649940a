#include "fist/training/batches.h"

namespace fist {
namespace {

SkillBatch allocate(const WindowSampler& sampler, int64_t batch_size) {
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  return {torch::empty({batch_size, sampler.horizon() + 1, sampler.state_dim()}, f32),
          torch::empty({batch_size, sampler.horizon(), sampler.action_dim()}, f32)};
}

}  // namespace

SkillBatch sample_skill_batch(const WindowSampler& sampler, Rng& rng, int64_t batch_size,
                              std::vector<int64_t>* starts) {
  auto batch = allocate(sampler, batch_size);
  if (starts) starts->resize(static_cast<size_t>(batch_size));
  sampler.sample_batch(rng, batch_size, batch.states.data_ptr<float>(), batch.actions.data_ptr<float>(),
                       starts ? starts->data() : nullptr);
  return batch;
}

SkillBatch skill_batch_of_windows(const WindowSampler& sampler, int64_t first, int64_t count) {
  auto batch = allocate(sampler, count);
  sampler.copy_windows(first, count, batch.states.data_ptr<float>(), batch.actions.data_ptr<float>());
  return batch;
}

DistanceBatch sample_distance_batch(const DistancePairSampler& sampler, Rng& rng, int64_t batch_size) {
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  DistanceBatch batch{torch::empty({batch_size, sampler.state_dim()}, f32),
                      torch::empty({batch_size, sampler.state_dim()}, f32)};
  sampler.sample_pairs(rng, batch_size, batch.anchors.data_ptr<float>(), batch.positives.data_ptr<float>());
  return batch;
}

}  // namespace fist
