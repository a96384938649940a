#include "fist/envs/offscreen_renderer.h"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <cstring>

#include "fist/common/error.h"

namespace fist {

struct OffscreenRenderer::Gl {
  std::vector<unsigned char> buffer;  // OSMesa's colour buffer
  OSMesaContext context = nullptr;
  mjvScene scene;
  mjvOption option;
  mjrContext mjr;
  std::unique_ptr<mjData, void (*)(mjData*)> data{nullptr, mj_deleteData};  // the scene's copy of the state
  ~Gl() {
    mjr_freeContext(&mjr);
    mjv_freeScene(&scene);
    if (context) OSMesaDestroyContext(context);
  }
};

OffscreenRenderer::OffscreenRenderer(const mjModel_* model, int width, int height)
    : width_(width), height_(height), model_(model), gl_(std::make_unique<Gl>()) {
  if (width < 1 || height < 1 || width > 4096 || height > 4096)
    throw Error("render: a frame of " + std::to_string(width) + " x " + std::to_string(height) +
                " pixels (expected 1..4096 each)");
  gl_->buffer.resize(static_cast<size_t>(width) * height * 4);
  mjv_defaultScene(&gl_->scene);
  mjv_defaultOption(&gl_->option);
  mjr_defaultContext(&gl_->mjr);
  gl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!gl_->context || !OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, width, height))
    throw Error("render: cannot make an offscreen OpenGL context (OSMesa)");
  mjModel* m = const_cast<mjModel*>(model);  // MuJoCo's renderer reads the model, never changes it
  mjv_makeScene(m, &gl_->scene, 2000);
  mjr_makeContext(m, &gl_->mjr, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &gl_->mjr);
  gl_->data.reset(mj_makeData(m));
  bottom_up_.resize(static_cast<size_t>(width) * height * 3);
}

OffscreenRenderer::~OffscreenRenderer() = default;

void OffscreenRenderer::render(const mjData_* data, const RenderCamera& c, uint8_t* rgb) {
  mjModel* m = const_cast<mjModel*>(model_);
  // Contexts are per thread: make ours current, since another renderer may have been used since.
  if (!OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, width_, height_))
    throw Error("render: cannot make the offscreen OpenGL context current");
  mj_copyData(gl_->data.get(), m, data);
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) camera.lookat[k] = c.lookat[k];
  camera.distance = c.distance;
  camera.azimuth = c.azimuth;
  camera.elevation = c.elevation;
  const mjrRect viewport = {0, 0, width_, height_};
  mjv_updateScene(m, gl_->data.get(), &gl_->option, nullptr, &camera, mjCAT_ALL, &gl_->scene);
  mjr_render(viewport, &gl_->scene, &gl_->mjr);
  mjr_readPixels(bottom_up_.data(), nullptr, viewport, &gl_->mjr);
  // OpenGL's rows run bottom-up.
  const size_t row = static_cast<size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y)
    std::memcpy(rgb + static_cast<size_t>(y) * row, bottom_up_.data() + static_cast<size_t>(height_ - 1 - y) * row, row);
}

void render_frame(std::unique_ptr<OffscreenRenderer>& renderer, const mjModel_* model, const mjData_* data,
                  const RenderCamera& camera, int width, int height, uint8_t* rgb) {
  if (!renderer || renderer->width() != width || renderer->height() != height)
    renderer = std::make_unique<OffscreenRenderer>(model, width, height);
  renderer->render(data, camera, rgb);
}

}  // namespace fist
