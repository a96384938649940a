#include "fist/evaluation/png_file.h"

#include <cairo.h>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {

void write_png_atomically(cairo_surface_t* surface, const std::string& path) {
  cairo_surface_flush(surface);
  write_atomically(path, [&](const std::string& tmp) {
    const cairo_status_t status = cairo_surface_write_to_png(surface, tmp.c_str());
    if (status != CAIRO_STATUS_SUCCESS) throw Error(path + ": cannot write PNG: " + cairo_status_to_string(status));
  });
}

}  // namespace fist
