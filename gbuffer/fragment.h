#pragma once
// The attributes of one fragment: what the G-buffer holds at a pixel for a given triangle and
// barycentrics. resolve_gbuffer writes these into the planes; forward shading (frame/) calls
// them per fragment. One implementation for both is what makes forward and deferred beauty
// images bit-identical (tests/test_forward.cpp asserts it).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "rasterizer/view.h"
#include "scene/scene.h"

namespace obscura {
struct FragmentAttributes {
    float depth;        // Z channel: min(1/(1/w), background_depth / 2)
    vec3 normal;        // N channel: world shading normal facing the viewer (back faces reversed)
    vec3 albedo;        // albedo channel: k_d, texture applied, finite, non-negative
    vec3 specular;      // specular channel
    float shininess;    // shininess channel
    float alpha;        // coverage for BLEND: baseColorFactor.a x texture alpha (same sample as albedo)
};

// Texture coordinates of triangle t at barycentrics (b0, b1, b2); 0 when the scene has none.
vec2 interpolate_uv(const Scene& scene, uint32_t t, float b0, float b1, float b2);
// The Z channel's value for a fragment with this 1/w.
inline float fragment_depth(float inv_w, float background_depth) {
    float depth = 1.0f / inv_w;
    return depth < background_depth * 0.5f ? depth : background_depth * 0.5f;
}
// The shading normal: interpolated vertex normals, the geometric normal where they cancel,
// reversed for the back face of a double-sided triangle (glTF).
vec3 fragment_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, bool back_facing);
// Whether the material's albedo needs a per-fragment texture lookup (else it is constant over
// the triangle: finite_albedo(m.diffuse), finite_alpha(m.opacity)).
inline bool samples_texture(const Scene& scene, const Material& m) { return m.base_color_texture >= 0 && !scene.uvs.empty(); }
// The albedo and alpha rules every writer of the channel follows: k_d made finite and
// non-negative, alpha clamped to [0, 1] (1 where not finite).
inline vec3 finite_albedo(vec3 a) {
    for (int k = 0; k < 3; ++k) a[k] = std::isfinite(a[k]) ? std::max(a[k], 0.0f) : 0.0f;
    return a;
}
inline float finite_alpha(float alpha) { return std::isfinite(alpha) ? clamp01(alpha) : 1.0f; }
// k_d with the base-colour texture applied (per-pixel level of detail at view depth `depth`),
// made finite and non-negative; `alpha` receives baseColorFactor.a x the texture's alpha.
vec3 fragment_albedo(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, float depth,
                     float& alpha);
FragmentAttributes fragment_attributes(const Scene& scene, const View& view, uint32_t triangle, float b1, float b2,
                                       float inv_w, bool back_facing, float background_depth);
}  // namespace obscura
