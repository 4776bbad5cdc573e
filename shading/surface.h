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
// The camera-relative position at pixel centre (px, py) = (x + 0.5, y + 0.5) and view depth z:
// View::unproject_x / unproject_y, then the camera basis. A template over float and the 8-lane
// float vector, like those: forward (one fragment, float) and deferred (8 pixels) compute the
// same bits.
template <class F>
inline void camera_relative_position(const View& view, F px, F py, F z, F out[3]) {
    const F vx = view.unproject_x(px, z), vy = view.unproject_y(py, z);
    for (int c = 0; c < 3; ++c) out[c] = view.right[c] * vx + view.up[c] * vy + view.forward[c] * z;
}

// The SurfacePoint shade_deferred builds at pixel (x, y) from those channel values.
// has_normal / has_specular: whether the frame has those channels (see shade_deferred).
SurfacePoint surface_point(const View& view, int x, int y, const FragmentAttributes& a, bool has_normal,
                           bool has_specular);
}  // namespace obscura
