#include "gbuffer/fragment.h"

#include "gbuffer/fragment_lanes.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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
    if (samples_texture(scene, m)) {
        const Texture& tex = scene.textures[size_t(m.base_color_texture)];
        vec4 texel = tex.sample(interpolate_uv(scene, t, b0, b1, b2), texture_lod(scene, view, t, tex, depth));
        a *= vec3(texel);
        alpha *= texel.w;
    }
    alpha = finite_alpha(alpha);
    return finite_albedo(a);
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

void fragment_attributes_lanes(const Scene& scene, const View& view, int count, const uint32_t (&triangle)[kFragmentLanes],
                               const float (&b1)[kFragmentLanes], const float (&b2)[kFragmentLanes],
                               const float (&inv_w)[kFragmentLanes], const uint8_t (&back_facing)[kFragmentLanes],
                               float background_depth, FragmentAttributes (&out)[kFragmentLanes]) {
    const uint32_t active = count >= kFragmentLanes ? 0xffu : (1u << count) - 1u;
    const __m256i tri = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(triangle));
    const __m256 zero = _mm256_setzero_ps();
    // Per-triangle inputs broadcast into the lanes of each distinct triangle; the material's
    // constants go straight to `out`.
    __m256 nrm[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};  // [vertex][axis]
    uint32_t fallback = 0;
    for (uint32_t pending = active; pending;) {
        const uint32_t t = triangle[__builtin_ctz(pending)];
        const __m256 in = _mm256_castsi256_ps(_mm256_cmpeq_epi32(tri, _mm256_set1_epi32(int(t))));
        const uint32_t lanes = uint32_t(_mm256_movemask_ps(in)) & active;
        pending &= ~lanes;
        const uint32_t* v = &scene.indices[3 * size_t(t)];
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) nrm[j][k] = pick(nrm[j][k], scene.normals[v[j]][k], in);
        const Material& m = scene.materials[scene.triangle_material[t]];
        if (samples_texture(scene, m)) {
            fallback |= lanes;
            continue;
        }
        const vec3 albedo = finite_albedo(m.diffuse);  // fragment_albedo without a texture
        const float alpha = finite_alpha(m.opacity);
        for (uint32_t bits = lanes; bits; bits &= bits - 1) {
            FragmentAttributes& a = out[__builtin_ctz(bits)];
            a.albedo = albedo;
            a.alpha = alpha;
            a.specular = m.specular;
            a.shininess = m.shininess;
        }
    }
    const __m256 vb1 = _mm256_loadu_ps(b1), vb2 = _mm256_loadu_ps(b2);
    const __m256 vb0 = _mm256_sub_ps(_mm256_sub_ps(_mm256_set1_ps(1.0f), vb1), vb2);
    __m256 n[3];
    fallback |= fragment_normal_lanes(vb0, vb1, vb2, nrm, back_face_flip(back_facing), n) & active;
    float depth[kFragmentLanes], nx[kFragmentLanes], ny[kFragmentLanes], nz[kFragmentLanes];
    _mm256_storeu_ps(depth, fragment_depth_lanes(_mm256_loadu_ps(inv_w), background_depth));
    _mm256_storeu_ps(nx, n[0]);
    _mm256_storeu_ps(ny, n[1]);
    _mm256_storeu_ps(nz, n[2]);
    for (int j = 0; j < count; ++j) {
        if (fallback >> j & 1u) {
            out[j] = fragment_attributes(scene, view, triangle[j], b1[j], b2[j], inv_w[j], back_facing[j] != 0, background_depth);
            continue;
        }
        out[j].depth = depth[j];
        out[j].normal = vec3(nx[j], ny[j], nz[j]);
    }
}
}  // namespace obscura
