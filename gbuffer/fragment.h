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
    vec3 normal;        // N channel: world shading normal facing the viewer (back faces reversed), normal map applied
    vec3 albedo;        // albedo channel: k_d, textures applied, finite, non-negative
    vec3 specular;      // specular channel
    float shininess;    // shininess channel
    float alpha;        // coverage for BLEND: baseColorFactor.a x texture alpha x COLOR_0 alpha (same sample as albedo)
    vec3 emission;      // emission channel: emissiveFactor x strength x emissiveTexture (unlit: the base colour)
    float occlusion;    // occlusion channel: baked ambient occlusion, 1 + strength (texel.r - 1); 1 = open
};

// Texture coordinates of uv set `set` (0: TEXCOORD_0, 1: TEXCOORD_1) of triangle t at
// barycentrics (b0, b1, b2); 0 when the scene has none.
vec2 interpolate_uv(const Scene& scene, uint32_t t, float b0, float b1, float b2, int set = 0);
// The Z channel's value for a fragment with this 1/w.
inline float fragment_depth(float inv_w, float background_depth) {
    float depth = 1.0f / inv_w;
    return depth < background_depth * 0.5f ? depth : background_depth * 0.5f;
}
// The interpolated normal: interpolated vertex normals, the geometric normal where they cancel,
// reversed for the back face of a double-sided triangle (glTF). The Ng channel; N before the
// normal map.
vec3 fragment_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, bool back_facing);
// Whether the material's attributes vary inside a triangle beyond what the lane code
// interpolates (a texture the scene has uvs for, or vertex colours): such fragments take the
// scalar path, fragment_attributes; else k_d, k_s, alpha are the material's constants
// (finite_albedo(m.diffuse), finite_alpha(m.opacity)).
inline bool samples_texture(const Scene& scene, const Material& m) {
    const bool any_texture = m.base_color_texture.present() || m.metallic_roughness_texture.present() ||
                             m.normal_texture.present() || m.occlusion_texture.present() || m.emissive_texture.present();
    return (any_texture && !scene.uvs.empty()) || !scene.colors.empty() || m.unlit;
}
// Whether the material's normal map is read (N differs from Ng).
bool maps_normals(const Scene& scene, const Material& m);
// The albedo and alpha rules every writer of the channel follows: k_d made finite and
// non-negative, alpha clamped to [0, 1] (1 where not finite).
inline vec3 finite_albedo(vec3 a) {
    for (int k = 0; k < 3; ++k) a[k] = std::isfinite(a[k]) ? std::max(a[k], 0.0f) : 0.0f;
    return a;
}
inline float finite_alpha(float alpha) { return std::isfinite(alpha) ? clamp01(alpha) : 1.0f; }

// d uv / d pixel of one uv set at a fragment: the screen-space derivatives of the texture
// coordinates, from the triangle's plane (see fragment.cpp).
struct UvFootprint { vec2 ddx{0.0f}, ddy{0.0f}; };
UvFootprint uv_footprint(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, int set);
// The level of detail of `slot`'s texture for that footprint: log2 rho, with rho the OpenGL 4.6
// scale factor (section 8.14.1, equation 8.7) in texels of level 0, after the slot's transform.
float texture_lod(const Texture& tex, const TextureSlot& slot, const UvFootprint& footprint);

// Everything the material gives a fragment, per pixel: the textures' inputs and the Blinn-Phong
// mapping of them (ARCHITECTURE.md, "Materials"). What fragment_attributes stores and what
// --pixel prints.
struct MaterialSample {
    vec2 uv{0.0f};            // TEXCOORD_0 at the fragment
    float lod = 0.0f;         // base-colour texture's level of detail (0 without one)
    vec4 base_texel{1.0f};    // the base-colour texture's sample (1 without one)
    vec4 base_color{1.0f};    // baseColorFactor x texture x COLOR_0 (linear rgb, alpha)
    vec4 mr_texel{1.0f};      // the metallic-roughness texture's sample (1 without one)
    float metallic = 0.0f, roughness = 1.0f;  // factors x texture
    vec3 diffuse{0.0f}, specular{0.0f};
    float shininess = 1.0f;
    float alpha = 1.0f;
    vec3 emission{0.0f};
    float occlusion = 1.0f;
};
MaterialSample sample_material(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2);
// The shading normal (N): the interpolated normal `ng` (fragment_normal, front-facing side)
// turned by the material's normal map, in the tangent frame of the TANGENT attribute or, without
// one, the frame the uv derivatives give (fragment.cpp). `texel` receives the normal map's
// tangent-space normal (for --pixel). Without a normal map: ng.
vec3 mapped_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, vec3 ng,
                   vec3* tangent_space = nullptr);
// The alpha the MASK test compares with the cutoff: the same alpha as sample_material's, at the
// finest level (the rasterizer has no depth-dependent footprint yet at the test).
float fragment_mask_alpha(const Scene& scene, uint32_t t, float b0, float b1, float b2);

FragmentAttributes fragment_attributes(const Scene& scene, const View& view, uint32_t triangle, float b1, float b2,
                                       float inv_w, bool back_facing, float background_depth);
}  // namespace obscura
