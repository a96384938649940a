#include "fist/models/torch_setup.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "fist/common/error.h"
#include "fist/common/test_support.h"

namespace fist {

TEST(TorchSetup, ThreadsAreASetting) {
  set_torch_threads(1);
  EXPECT_EQ(torch_threads(), 1);
  expect_error([] { set_torch_threads(0); }, {"threads must be at least 1", "got 0"});
}

TEST(TorchSetup, SeedMakesSamplingRepeatable) {
  seed_torch(3);
  const auto a = torch::randn({8});
  seed_torch(3);
  const auto b = torch::randn({8});
  EXPECT_TRUE(torch::equal(a, b));
}

}  // namespace fist
