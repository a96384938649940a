#include "fist/tasks/kitchen/kitchen_render.h"

#include <GL/osmesa.h>
#include <cairo.h>
#include <mujoco/mujoco.h>

#include <algorithm>

#include "fist/common/error.h"
#include "fist/evaluation/png_file.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

void render_kitchen_frames_png(const std::shared_ptr<const KitchenModel>& model, const std::vector<KitchenFrame>& frames,
                               const KitchenRenderOptions& o, const std::string& path) {
  if (frames.empty()) throw Error(path + ": no frames to render");
  const int w = o.width, h = o.height;
  std::vector<unsigned char> buffer(static_cast<size_t>(w) * h * 4);
  std::unique_ptr<osmesa_context, void (*)(OSMesaContext)> context(
      OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr), OSMesaDestroyContext);
  if (!context || !OSMesaMakeCurrent(context.get(), buffer.data(), GL_UNSIGNED_BYTE, w, h))
    throw Error("cannot make an offscreen OpenGL context (OSMesa) to render the Kitchen");

  // MuJoCo's renderer reads the model (it does not change it); data is our own copy.
  mjModel* m = const_cast<mjModel*>(model->model());
  std::unique_ptr<mjData, void (*)(mjData*)> data(mj_makeData(m), mj_deleteData);
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext gl;
  mjv_defaultScene(&scene);
  mjv_defaultCamera(&camera);
  mjv_defaultOption(&option);
  mjr_defaultContext(&gl);
  mjv_makeScene(m, &scene, 2000);
  mjr_makeContext(m, &gl, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &gl);
  const RenderCamera view = Kitchen::camera();
  camera.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) camera.lookat[k] = view.lookat[k];
  camera.distance = view.distance;
  camera.azimuth = view.azimuth;
  camera.elevation = view.elevation;

  const double caption_h = 24, title_h = o.title.empty() ? 0 : 30;
  const int width = w * static_cast<int>(frames.size()), height = h + static_cast<int>(caption_h + title_h);
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), cairo_surface_destroy);
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> owned(cairo_create(surface.get()), cairo_destroy);
  cairo_t* cr = owned.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

  std::vector<unsigned char> rgb(static_cast<size_t>(w) * h * 3);
  const mjrRect viewport = {0, 0, w, h};
  for (size_t f = 0; f < frames.size(); ++f) {
    mj_resetData(m, data.get());
    std::copy(frames[f].qpos.begin(), frames[f].qpos.end(), data->qpos);
    mj_forward(m, data.get());
    mjv_updateScene(m, data.get(), &option, nullptr, &camera, mjCAT_ALL, &scene);
    mjr_render(viewport, &scene, &gl);
    mjr_readPixels(rgb.data(), nullptr, viewport, &gl);
    // OpenGL's rows run bottom-up; Cairo's top-down, as BGRx words.
    cairo_surface_flush(surface.get());
    unsigned char* out = cairo_image_surface_get_data(surface.get());
    const int stride = cairo_image_surface_get_stride(surface.get());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const unsigned char* p = &rgb[3 * (static_cast<size_t>(h - 1 - y) * w + x)];
        unsigned char* q = out + (y + static_cast<int>(title_h)) * stride + 4 * (static_cast<int>(f) * w + x);
        q[0] = p[2];
        q[1] = p[1];
        q[2] = p[0];
        q[3] = 255;
      }
    cairo_surface_mark_dirty(surface.get());
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_font_size(cr, 13);
    cairo_move_to(cr, static_cast<double>(f) * w + 8, title_h + h + 17);
    cairo_show_text(cr, frames[f].caption.c_str());
  }
  if (!o.title.empty()) {
    cairo_set_font_size(cr, 15);
    cairo_move_to(cr, 8, 21);
    cairo_show_text(cr, o.title.c_str());
  }
  mjr_freeContext(&gl);
  mjv_freeScene(&scene);

  write_png_atomically(surface.get(), path);
}

}  // namespace fist
