#include "rasterizer/view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace obscura {
View make_view(const Camera& camera, const Scene& scene, int width, int height) {
    if (width <= 0 || height <= 0) throw Error("image size must be positive");
    View v;
    v.width = width;
    v.height = height;
    v.eye = camera.position;
    v.forward = safe_normalize(camera.forward, vec3(0, 0, -1));
    v.up = safe_normalize(camera.up - glm::dot(camera.up, v.forward) * v.forward, vec3(0, 1, 0));
    v.right = glm::cross(v.forward, v.up);
    if (camera.orthographic) {
        // As for yfov, the image decides the aspect ratio and ymag is kept: half_x = ymag * aspect
        // (glTF: "aspect ratio mismatch" is the renderer's to resolve; xmag equals it for a file
        // authored for this image's aspect).
        if (!(std::isfinite(camera.ymag) && camera.ymag != 0.0f)) throw Error("orthographic camera: ymag must be finite and non-zero");
        v.orthographic = true;
        v.half_y = std::abs(camera.ymag);
        v.half_x = v.half_y * float(width) / float(height);
    } else {
        // The image decides the aspect ratio; the camera's yfov is kept (glTF's aspectRatio is a hint).
        float yfov = std::clamp(camera.yfov, 1e-3f, 3.1f);
        v.tan_half_y = std::tan(0.5f * yfov);
        v.tan_half_x = v.tan_half_y * float(width) / float(height);
    }
    v.znear = std::max(camera.znear, 1e-5f);
    {
        // Depth is 1/w with no far clipping, so zfar is only the background's depth: put it past
        // the scene (and past the camera's own zfar) so that "covered" is simply depth < zfar.
        dvec3 lo, hi;
        scene.bounds(lo, hi);
        double far2 = 0.0;
        for (int i = 0; i < 8; ++i) {
            dvec3 c((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
            far2 = std::max(far2, glm::dot(c - v.eye, c - v.eye));
        }
        // Clamped to the largest float: past it (a scene near float's range) the conversion would
        // be undefined and give an infinite background depth.
        const double past_scene = std::min(std::sqrt(far2) * 2.0 + 1.0, double(std::numeric_limits<float>::max()));
        v.zfar = std::max(camera.zfar, float(past_scene));
    }
    return v;
}
}  // namespace obscura

namespace obscura {
View extend_view(const View& view, int g) {
    View v = view;
    v.width = view.width + 2 * g;
    v.height = view.height + 2 * g;
    v.tan_half_x = float(double(view.tan_half_x) * double(v.width) / double(view.width));
    v.tan_half_y = float(double(view.tan_half_y) * double(v.height) / double(view.height));
    return v;
}
}  // namespace obscura
