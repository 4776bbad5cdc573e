#include "shading/shading.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "shading/light_culling.h"

namespace obscura {
std::vector<ShadingLight> prepare_lights(const std::vector<Light>& lights, const View& view) {
    std::vector<ShadingLight> out;
    for (const Light& l : lights) {
        ShadingLight s;
        s.type = l.type;
        s.radiance = l.color * l.intensity;
        s.position = view.relative(l.position);
        s.to_light = -safe_normalize(l.direction, vec3(0, 0, -1));
        s.spot_direction = safe_normalize(l.direction, vec3(0, 0, -1));
        s.range = l.range;
        s.skip_d2 = l.range > 0.0f ? l.range * l.range * 1.0001f : 0.0f;
        if (!std::isfinite(s.skip_d2)) s.skip_d2 = 0.0f;
        if (l.type == LightType::Spot) {
            float outer = std::clamp(l.outer_cone, 0.0f, 1.5707963f);
            float inner = std::clamp(l.inner_cone, 0.0f, outer);
            s.cos_outer = std::cos(outer);
            s.cos_inner = std::cos(inner);
        }
        out.push_back(s);
    }
    return out;
}

float light_attenuation(const ShadingLight& light, float distance, vec3 l) {
    float d2 = distance * distance;
    float a = 1.0f / d2;
    if (light.range > 0.0f) {
        float r = distance / light.range;
        float r4 = (r * r) * (r * r);
        float window = std::clamp(1.0f - r4, 0.0f, 1.0f);
        a *= window * window;
    }
    if (light.type == LightType::Spot) {
        float cd = glm::dot(light.spot_direction, -l);
        // When inner == outer the cone is a hard edge.
        float span = light.cos_inner - light.cos_outer;
        float t = span > 1e-6f ? std::clamp((cd - light.cos_outer) / span, 0.0f, 1.0f) : (cd >= light.cos_outer ? 1.0f : 0.0f);
        a *= t * t;
    }
    return a;
}

ShadingTerms shade_blinn_phong(const SurfacePoint& s, vec3 ambient_light, float occlusion,
                               const std::vector<ShadingLight>& lights, ShadingFlags flags, LightSubset subset) {
    ShadingTerms out;
    vec3 v = safe_normalize(-s.position, vec3(0, 0, 1));  // toward the eye
    vec3 n = safe_normalize(s.normal, v);
    float o = std::isfinite(occlusion) ? clamp01(occlusion) : 0.0f;
    out.ambient = s.diffuse * ambient_light * (1.0f - o);
    // alpha = 0 would make (h.n)^0 = 1 even at grazing h; the materials clamp to [1, 10000], and
    // so does shading, so the same numbers come out whatever produced the G-buffer.
    float alpha = std::clamp(std::isfinite(s.shininess) ? s.shininess : 1.0f, 1.0f, 10000.0f);
    const uint32_t n_lights = subset.size(lights.size());
    for (uint32_t j = 0; j < n_lights; ++j) {
        const ShadingLight& light = lights[subset.all ? j : subset.indices[j]];
        vec3 l;
        float attenuation;
        if (light.type == LightType::Directional) {
            l = light.to_light;
            attenuation = 1.0f;
        } else {
            vec3 to = light.position - s.position;
            float d2 = glm::dot(to, to);
            if (light.skip_d2 > 0.0f && d2 >= light.skip_d2) continue;  // beyond the range for sure
            // A light at the shaded point has no direction and infinite irradiance: it is skipped
            // (below 1e-12 squared units), rather than turned into NaN or Inf.
            if (!(d2 > 1e-12f) || !std::isfinite(d2)) continue;
            float d = std::sqrt(d2);
            l = to / d;
            if (light.range > 0.0f && d >= light.range) continue;  // the window is exactly 0 here
            attenuation = light_attenuation(light, d, l);
        }
        float ndotl = glm::dot(n, l);
        if (!(ndotl > 0.0f)) continue;
        vec3 li = light.radiance * attenuation;
        out.diffuse += s.diffuse * (ndotl * li);
        if (flags.specular) {
            vec3 h = l + v;
            float hl2 = glm::dot(h, h);
            // l = -v: the half vector vanishes; the specular lobe is undefined there and taken as 0.
            if (hl2 > 1e-12f) {
                float ndoth = glm::dot(n, h / std::sqrt(hl2));
                if (ndoth > 0.0f) out.specular += s.specular * (std::pow(ndoth, alpha) * li);
            }
        }
    }
    return out;
}

void shade_deferred(const GBuffer& gb, const View& view, const std::vector<ShadingLight>& lights, vec3 ambient_light,
                    const Plane<float>* occlusion, vec3 background, ShadingFlags flags, Plane<float> beauty[3],
                    ShadeStats& stats, const LightLists* lists) {
    Stopwatch clock;
    for (int k = 0; k < 3; ++k) beauty[k] = Plane<float>(gb.width, gb.height, background[k]);
    TileGrid grid(gb.width, gb.height);
    std::vector<uint64_t> shaded(size_t(grid.count()), 0), evaluations(size_t(grid.count()), 0);
    const bool has_specular = flags.specular && !gb.specular[0].empty() && !gb.shininess.empty();
    // Without lights the frame graph culls the normal channel; the ambient term does not need it.
    const bool has_normal = !gb.normal[0].empty();
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        uint64_t count = 0, evals = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                size_t i = size_t(y) * size_t(gb.width) + size_t(x);
                if (!gb.covered(i)) continue;
                SurfacePoint s;
                // Camera-relative position from depth: precise at any distance from the world origin.
                vec3 pv = view.unproject(float(x) + 0.5f, float(y) + 0.5f, gb.depth.data[i]);
                s.position = view.right * pv.x + view.up * pv.y + view.forward * pv.z;
                s.normal = has_normal ? vec3(gb.normal[0].data[i], gb.normal[1].data[i], gb.normal[2].data[i]) : vec3(0.0f);
                s.diffuse = vec3(gb.albedo[0].data[i], gb.albedo[1].data[i], gb.albedo[2].data[i]);
                s.specular = has_specular ? vec3(gb.specular[0].data[i], gb.specular[1].data[i], gb.specular[2].data[i]) : vec3(0.0f);
                s.shininess = has_specular ? gb.shininess.data[i] : 1.0f;
                float o = occlusion ? occlusion->data[i] : 0.0f;
                ShadingFlags f = flags;
                f.specular = has_specular;
                LightSubset subset = lists ? lists->at(x, y, gb.depth.data[i]) : LightSubset{};
                ShadingTerms t = shade_blinn_phong(s, ambient_light, o, lights, f, subset);
                vec3 c = shaded_colour(t);
                for (int k = 0; k < 3; ++k) beauty[k].data[i] = c[k];
                ++count;
                evals += subset.size(lights.size());
            }
        shaded[size_t(tile)] = count;
        evaluations[size_t(tile)] = evals;
    });
    uint64_t pixels = 0;
    for (uint64_t c : shaded) pixels += c;
    for (uint64_t c : shaded) stats.tiles_skipped += c == 0 ? 1 : 0;
    stats.pixels_shaded += pixels;
    for (uint64_t e : evaluations) stats.light_evaluations += e;
    stats.ms += clock.ms();
}

float tonemap_to_display(float x) {
    if (!(x > 0.0f)) return 0.0f;
    if (!std::isfinite(x)) return 1.0f;
    // Narkowicz's fit of the ACES RRT+ODT, with his 0.6 exposure pre-scale.
    x *= 0.6f;
    float y = std::clamp((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
    return y <= 0.0031308f ? 12.92f * y : 1.055f * std::pow(y, 1.0f / 2.4f) - 0.055f;
}
}  // namespace obscura
