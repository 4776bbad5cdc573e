#pragma once
// Blinn-Phong as in the course material, one function for every pipeline:
//   L = k_a L_a (1 - O) + sum over lights [ k_d (l.n) L_d + k_s (h.n)^alpha L_s ]
// with k_a = k_d, L_d = L_s = the light's colour x intensity x attenuation x cone falloff.
// Point and spot lights fall off with the inverse square of distance, windowed by
// (1 - (d/range)^4)^2 (KHR_lights_punctual's recommended window), so that a light with a range
// contributes exactly zero beyond it. Spots use glTF's smooth cone: t^2 with
// t = clamp((cos angle - cos outer) / (cos inner - cos outer), 0, 1).
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/plane.h"
#include "rasterizer/view.h"
#include "scene/scene.h"

namespace obscura {
struct GBuffer;

// A light prepared for shading: positions camera-relative (precise far from the origin).
struct ShadingLight {
    LightType type = LightType::Point;
    vec3 radiance{0.0f};    // colour x intensity
    vec3 position{0.0f};    // camera-relative
    vec3 to_light{0, 1, 0}; // directional: unit vector toward the light
    vec3 spot_direction{0, 0, -1};
    float range = 0.0f;     // 0 = infinite
    float cos_outer = -1.0f, cos_inner = -1.0f;
    // range^2 (1 + 1e-4): at or beyond it sqrt(d^2) >= range for sure, so the light is skipped
    // before the square root, exactly where the exact test below would skip it (no bit changes).
    float skip_d2 = 0.0f;   // 0 = never skipped early
};
std::vector<ShadingLight> prepare_lights(const std::vector<Light>& lights, const View& view);

// Attenuation (distance window and cone) of a point or spot light at distance d along unit l.
float light_attenuation(const ShadingLight& light, float distance, vec3 l);

struct SurfacePoint {
    vec3 position;  // camera-relative
    vec3 normal;    // unit (non-finite or zero normals are replaced by the view direction)
    vec3 diffuse, specular;
    float shininess;
};
struct ShadingTerms { vec3 ambient{0.0f}, diffuse{0.0f}, specular{0.0f}; };
struct ShadingFlags { bool specular = true; bool spot = true; };

// Which lights a point evaluates: all of them, or a list of indices into the light array in
// ascending (global) order, as light culling produces. Same loop, same order, so a culled list
// that only omits lights contributing exactly zero gives the same bits as the full loop.
struct LightSubset {
    const uint32_t* indices = nullptr;
    uint32_t count = 0;
    bool all = true;
    uint32_t size(size_t light_count) const { return all ? uint32_t(light_count) : count; }
};

// The course's Blinn-Phong for one point. Always finite: a light at the shaded point, a zero half
// vector (l = -v), shininess 0 or 10,000 and bad normals are all defined (see shading.cpp).
ShadingTerms shade_blinn_phong(const SurfacePoint& s, vec3 ambient_light, float occlusion,
                               const std::vector<ShadingLight>& lights, ShadingFlags flags = {}, LightSubset subset = {});

struct ShadeStats { double ms = 0; uint64_t pixels_shaded = 0, light_evaluations = 0, tiles_skipped = 0; };

struct LightLists;
// Deferred shading over the G-buffer into the beauty planes (R, G, B). `occlusion` may be null
// (then O = 0). Background pixels get `background`. Tiles with no covered pixel are skipped.
// `lists` (may be null: every light everywhere) are tiled or clustered light lists.
void shade_deferred(const GBuffer& gb, const View& view, const std::vector<ShadingLight>& lights, vec3 ambient_light,
                    const Plane<float>* occlusion, vec3 background, ShadingFlags flags, Plane<float> beauty[3],
                    ShadeStats& stats, const LightLists* lists = nullptr);

// The colour a pass stores for shading terms: their sum, with any non-finite component as 0.
inline vec3 shaded_colour(const ShadingTerms& t) {
    vec3 c = t.ambient + t.diffuse + t.specular;
    for (int k = 0; k < 3; ++k) c[k] = std::isfinite(c[k]) ? c[k] : 0.0f;
    return c;
}

// Display transform for beauty.png: ACES filmic fit (Narkowicz 2015) then the sRGB curve.
float tonemap_to_display(float linear);
}  // namespace obscura
