#pragma once
// The SurfacePoint deferred shading builds at a pixel, built from a fragment's attributes
// (gbuffer/fragment.h, the same functions resolve_gbuffer uses), so forward shading hands
// shade_blinn_phong exactly the inputs deferred shading reads back from the G-buffer.
#include <cstdint>

#include "gbuffer/fragment.h"
#include "rasterizer/view.h"
#include "scene/scene.h"
#include "shading/shading.h"

namespace obscura {
// The SurfacePoint shade_deferred builds at pixel (x, y) from those channel values.
// has_normal / has_specular: whether the frame has those channels (see shade_deferred).
SurfacePoint surface_point(const View& view, int x, int y, const FragmentAttributes& a, bool has_normal,
                           bool has_specular);
}  // namespace obscura
