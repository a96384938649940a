#pragma once
// Pictures of the Kitchen rendered by MuJoCo's own renderer, offscreen in software (OSMesa), so
// they work on machines without a display or GPU: frames of an episode at chosen steps, side by
// side in one PNG with their captions.
#include <array>
#include <memory>
#include <string>
#include <vector>

namespace fist {

class KitchenModel;

struct KitchenFrame {
  std::array<double, 30> qpos{};  // the simulator's (robot, then objects)
  std::string caption;
};

struct KitchenRenderOptions {
  int width = 480, height = 360;  // of each frame
  std::string title;
};

// Throws fist::Error when no offscreen OpenGL context can be made, or naming `path` when it
// cannot be written (written atomically).
void render_kitchen_frames_png(const std::shared_ptr<const KitchenModel>& model, const std::vector<KitchenFrame>& frames,
                               const KitchenRenderOptions& options, const std::string& path);

}  // namespace fist
