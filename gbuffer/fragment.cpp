#include "gbuffer/fragment.h"

#include <algorithm>
#include <cmath>

namespace obscura {
namespace {
// Texture level of detail from the ratio of texel area to pixel area of the triangle at this
// depth (a per-pixel version of the per-triangle LOD): lod = 1/2 log2(texels per pixel).
float texture_lod(const Scene& scene, const View& view, uint32_t t, const Texture& tex, float depth) {
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    vec3 e1 = vec3(scene.positions[v[1]] - scene.positions[v[0]]), e2 = vec3(scene.positions[v[2]] - scene.positions[v[0]]);
    vec3 cr = glm::cross(e1, e2);
    float world_area2 = glm::length(cr);
    vec2 u1 = scene.uvs[v[1]] - scene.uvs[v[0]], u2 = scene.uvs[v[2]] - scene.uvs[v[0]];
    float uv_area2 = std::abs(u1.x * u2.y - u1.y * u2.x) * float(tex.levels[0].width) * float(tex.levels[0].height);
    vec3 centre = vec3(scene.positions[v[0]] - view.eye);
    float facing = world_area2 > 0.0f ? std::abs(glm::dot(cr / world_area2, safe_normalize(centre, view.forward))) : 1.0f;
    float ppu = view.pixels_per_unit(depth);
    float pixel_area2 = world_area2 * ppu * ppu * std::max(facing, 0.05f);
    if (!(pixel_area2 > 0.0f) || !(uv_area2 > 0.0f)) return 0.0f;
    return 0.5f * std::log2(uv_area2 / pixel_area2);
}
}  // namespace

vec2 interpolate_uv(const Scene& scene, uint32_t t, float b0, float b1, float b2) {
    if (scene.uvs.empty()) return vec2(0.0f);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    return b0 * scene.uvs[v[0]] + b1 * scene.uvs[v[1]] + b2 * scene.uvs[v[2]];
}

vec3 fragment_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, bool back_facing) {
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    vec3 geometric = safe_normalize(glm::cross(vec3(scene.positions[v[1]] - scene.positions[v[0]]),
                                               vec3(scene.positions[v[2]] - scene.positions[v[0]])),
                                    -view.forward);
    vec3 n = safe_normalize(b0 * scene.normals[v[0]] + b1 * scene.normals[v[1]] + b2 * scene.normals[v[2]], geometric);
    return back_facing ? -n : n;
}

vec3 fragment_albedo(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, float depth,
                     float& alpha) {
    const Material& m = scene.materials[scene.triangle_material[t]];
    vec3 a = m.diffuse;
    alpha = m.opacity;
    if (m.base_color_texture >= 0 && !scene.uvs.empty()) {
        const Texture& tex = scene.textures[size_t(m.base_color_texture)];
        vec4 texel = tex.sample(interpolate_uv(scene, t, b0, b1, b2), texture_lod(scene, view, t, tex, depth));
        a *= vec3(texel);
        alpha *= texel.w;
    }
    alpha = std::isfinite(alpha) ? clamp01(alpha) : 1.0f;
    for (int k = 0; k < 3; ++k) a[k] = std::isfinite(a[k]) ? std::max(a[k], 0.0f) : 0.0f;
    return a;
}

FragmentAttributes fragment_attributes(const Scene& scene, const View& view, uint32_t t, float b1, float b2,
                                       float inv_w, bool back_facing, float background_depth) {
    FragmentAttributes a;
    float b0 = 1.0f - b1 - b2;
    a.depth = fragment_depth(inv_w, background_depth);
    a.normal = fragment_normal(scene, view, t, b0, b1, b2, back_facing);
    // The texture's level of detail uses the unclamped depth, as it always has.
    a.albedo = fragment_albedo(scene, view, t, b0, b1, b2, 1.0f / inv_w, a.alpha);
    const Material& m = scene.materials[scene.triangle_material[t]];
    a.specular = m.specular;
    a.shininess = m.shininess;
    return a;
}
}  // namespace obscura
