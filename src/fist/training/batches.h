#pragma once
// Torch conveniences over the torch-free samplers of fist/training/window_sampler.h: batches come
// back as contiguous float32 CPU tensors filled in place by the sampler (no intermediate copies).
#include <torch/torch.h>

#include "fist/models/distance_model.h"
#include "fist/models/skill_model.h"
#include "fist/training/window_sampler.h"

namespace fist {

// states [B, H+1, S], actions [B, H, A]; `starts` (optional) receives the B start rows.
SkillBatch sample_skill_batch(const WindowSampler& sampler, Rng& rng, int64_t batch_size,
                              std::vector<int64_t>* starts = nullptr);
// Windows first..first+count-1 in index order (validation passes).
SkillBatch skill_batch_of_windows(const WindowSampler& sampler, int64_t first, int64_t count);
// anchors and positives [B, S].
DistanceBatch sample_distance_batch(const DistancePairSampler& sampler, Rng& rng, int64_t batch_size);

}  // namespace fist
