#pragma once
// Writing a Cairo image surface to a PNG file atomically, for every picture the project draws.
#include <string>

typedef struct _cairo_surface cairo_surface_t;

namespace fist {

// Flushes `surface` and writes it to `path` (a temporary, then a rename); throws fist::Error
// naming `path` and Cairo's reason when it cannot.
void write_png_atomically(cairo_surface_t* surface, const std::string& path);

}  // namespace fist
