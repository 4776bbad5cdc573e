#pragma once
// The attributes of one fragment, computed exactly as the G-buffer resolve computes them
// (gbuffer/gbuffer.cpp, resolve_gbuffer) and then read back by deferred shading (shade_deferred):
// stored depth, camera-relative position rebuilt from that depth at the pixel centre, the
// interpolated shading normal, textured albedo with the same per-pixel level of detail, the
// material's k_s and alpha. Forward shading calls this per fragment, deferred shading reads the
// same numbers from the G-buffer's float planes, so both hand shade_blinn_phong identical inputs
// and the beauty images are bit-identical (tests/test_forward.cpp asserts it).
//
// NOTE: this duplicates the per-pixel arithmetic of resolve_gbuffer (which gbuffer/ owns). If
// resolve_gbuffer changes, this must change with it; the forward/deferred equality tests fail
// otherwise. The better arrangement is for resolve_gbuffer to call these functions.
#include <cstdint>

#include "rasterizer/view.h"
#include "scene/scene.h"
#include "shading/shading.h"

namespace obscura {
// What the G-buffer would hold at the pixel for this fragment (full-precision channels).
struct FragmentAttributes {
    float depth;        // Z channel: min(1/(1/w), background_depth / 2)
    vec3 normal;        // N channel: world shading normal facing the viewer (back faces reversed)
    vec3 albedo;        // albedo channel: k_d, texture applied, finite, non-negative
    vec3 specular;      // specular channel
    float shininess;    // shininess channel
    float alpha;        // coverage for BLEND: baseColorFactor.a x texture alpha (same sample as albedo)
};
FragmentAttributes fragment_attributes(const Scene& scene, const View& view, uint32_t triangle, float b1, float b2,
                                       float inv_w, bool back_facing, float background_depth);

// The SurfacePoint shade_deferred builds at pixel (x, y) from those channel values.
// has_normal / has_specular: whether the frame has those channels (see shade_deferred).
SurfacePoint surface_point(const View& view, int x, int y, const FragmentAttributes& a, bool has_normal,
                           bool has_specular);
}  // namespace obscura
