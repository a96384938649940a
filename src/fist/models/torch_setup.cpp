#include "fist/models/torch_setup.h"

#include <torch/torch.h>

#include "fist/common/error.h"

namespace fist {

void set_torch_threads(int threads) {
  if (threads < 1) throw Error("threads must be at least 1, got " + std::to_string(threads));
  torch::set_num_threads(threads);
  static bool interop_set = false;  // libtorch allows setting inter-op threads only once
  if (!interop_set) {
    try {
      torch::set_num_interop_threads(1);
    } catch (const std::exception&) {
    }
    interop_set = true;
  }
}

int torch_threads() { return torch::get_num_threads(); }

void seed_torch(uint64_t seed) { torch::manual_seed(seed); }

}  // namespace fist
