#pragma once
// Frames of a MuJoCo model drawn by MuJoCo's own renderer offscreen, in software (OSMesa), so they
// work on machines without a display or GPU: what an environment's render() returns.
#include <cstdint>
#include <memory>
#include <vector>

struct mjModel_;
struct mjData_;

namespace fist {

// A free camera: the point it looks at, its distance, and its azimuth and elevation in degrees.
struct RenderCamera {
  double lookat[3] = {0, 0, 0};
  double distance = 1, azimuth = 90, elevation = -90;
};

class OffscreenRenderer {
 public:
  // Throws fist::Error when no offscreen OpenGL context can be made. `model` must outlive it.
  OffscreenRenderer(const mjModel_* model, int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  // `data`'s state seen from `camera`, as RGB rows top-down: [height][width][3] bytes into `rgb`.
  // Allocates nothing after the first call.
  void render(const mjData_* data, const RenderCamera& camera, uint8_t* rgb);

 private:
  struct Gl;
  int width_, height_;
  const mjModel_* model_;
  std::unique_ptr<Gl> gl_;
  std::vector<uint8_t> bottom_up_;
};

// Draws `data` into `rgb` with `renderer`, made first (or made again for another frame size).
void render_frame(std::unique_ptr<OffscreenRenderer>& renderer, const mjModel_* model, const mjData_* data,
                  const RenderCamera& camera, int width, int height, uint8_t* rgb);

}  // namespace fist
