#include "shading/shading.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <span>
#include <limits>

#include "core/cpu_features.h"
#include "core/encoding.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "shading/lanes.h"
#include "shading/shade_avx512.h"
#include "shading/light_culling.h"
#include "shading/surface.h"

namespace obscura {
std::vector<ShadingLight> prepare_lights(const std::vector<Light>& lights, const View& view) {
    std::vector<ShadingLight> out;
    for (const Light& l : lights) {
        ShadingLight s;
        s.type = l.type;
        // Capped so that no sum of lights can overflow: with the light loop's floor of 1e-12 on
        // d^2, a light at kMaxLightRadiance gives at most 1e32, and 10^5 of them 1e37, below
        // float's 3.4e38, so beauty stays finite however large a file's or --lights' intensity is.
        // NaN (not finite) is capped too. Ordinary lights are far below the cap: no bit moves.
        for (int c = 0; c < 3; ++c) {
            const float v = l.color[c] * l.intensity;
            s.radiance[c] = v <= kMaxLightRadiance ? std::max(v, 0.0f) : kMaxLightRadiance;
        }
        s.position = view.relative(l.position);
        s.to_light = -safe_normalize(l.direction, vec3(0, 0, -1));
        s.spot_direction = safe_normalize(l.direction, vec3(0, 0, -1));
        s.range = l.range;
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

namespace {
using namespace lanes;
}  // namespace

float light_attenuation(const ShadingLight& light, float distance, vec3 l) {
    const float d2 = distance * distance;
    if (light.range > 0.0f && !(d2 < light.range * light.range)) return 0.0f;  // as the light loop masks it
    const f8 lanes_l[3] = {splat(l.x), splat(l.y), splat(l.z)};
    return falloff(light, splat(d2), 1.0f / splat(d2), lanes_l)[0];
}

ShadingTerms shade_blinn_phong(const SurfacePoint& s, vec3 ambient_light, float occlusion,
                               const std::vector<ShadingLight>& lights, ShadingFlags flags, LightSubset subset) {
    SurfaceLanes in;
    for (int j = 0; j < kShadeLanes; ++j) in.set(j, s, occlusion, subset);
    TermLanes t;
    shade_terms(in, 1u, ambient_light, lights, flags, t);
    ShadingTerms out;
    for (int c = 0; c < 3; ++c) {
        out.ambient[c] = t.ambient[c][0];
        out.diffuse[c] = t.diffuse[c][0];
        out.specular[c] = t.specular[c][0];
        out.emission[c] = t.emission[c][0];
    }
    return out;
}

void shade_lanes(const SurfaceLanes& s, uint32_t active, vec3 ambient_light, const std::vector<ShadingLight>& lights,
                 ShadingFlags flags, float colour[3][kShadeLanes]) {
    shade_batch(s, active, ambient_light, lights, flags, colour);
}

float specular_pow(float x, float e) {
    d4 e4 = splat_d(double(e));
    return pow_unit(splat(x), e4, e4)[0];
}

namespace {
// The compact channels of pixels i0..i0+n of a row into the N lanes, 8 at a time (padded as the
// float gather pads: lanes past n repeat lane 0's word, so they decode to lane 0's values).
template <int N>
void gather_compact(const GBuffer& gb, size_t i0, int n, bool has_normal, bool has_specular, SurfaceLanesN<N>& in) {
    for (int h = 0; h < N; h += kShadeLanes) {
        const int nh = std::clamp(n - h, 0, kShadeLanes);
        auto words = [&](const Plane<uint32_t>& p) {
            if (nh == kShadeLanes) return simd::load(p.data.data() + i0 + size_t(h));
            simd::i8 w = simd::splat_i(int32_t(p.data[i0]));
            for (int j = 0; j < nh; ++j) w[j] = int32_t(p.data[i0 + size_t(h + j)]);
            return w;
        };
        f8 v[3];
        compact::decode_rgb8_lanes(words(gb.albedo_srgb8), v);
        for (int c = 0; c < 3; ++c) store(in.diffuse[c] + h, v[c]);
        if (has_normal) {
            compact::decode_oct_lanes(words(gb.normal_oct), v);
            for (int c = 0; c < 3; ++c) store(in.normal[c] + h, v[c]);
        }
        if (has_specular) {
            const simd::i8 w = words(gb.specular_srgb8);
            compact::decode_rgb8_lanes(w, v);
            for (int c = 0; c < 3; ++c) store(in.specular[c] + h, v[c]);
            store(in.shininess + h, compact::decode_shininess8_lanes(w));
        }
    }
}
}  // namespace

void shade_deferred(const GBuffer& gb, const View& view, const std::vector<ShadingLight>& lights, vec3 ambient_light,
                    const Plane<float>* occlusion, vec3 background, ShadingFlags flags, Plane<float> beauty[3],
                    ShadeStats& stats, const LightLists* lists, const Plane<float>* emission,
                    const Plane<float>* baked_occlusion) {
    Stopwatch clock;
    for (int k = 0; k < 3; ++k)
        if (beauty[k].width != gb.width || beauty[k].height != gb.height || beauty[k].empty())
            beauty[k] = Plane<float>(gb.width, gb.height);
    TileGrid grid(gb.width, gb.height);
    std::vector<uint64_t> shaded(size_t(grid.count()), 0), evaluations(size_t(grid.count()), 0);
    // Compact (gbuffer/compact.h): the channels are decoded 8 lanes at a time from their words
    // into the same SurfaceLanes, so shade_lanes runs unchanged on what the codes stand for.
    const bool compact = gb.compact();
    const bool has_specular = flags.specular && (compact ? !gb.specular_srgb8.empty() : !gb.specular[0].empty() && !gb.shininess.empty());
    // Without lights the frame graph culls the normal channel; the ambient term does not need it.
    const bool has_normal = compact ? !gb.normal_oct.empty() : !gb.normal[0].empty();
    ShadingFlags f = flags;
    f.specular = has_specular;
    // One tile loop for both lane widths (N = 8: shade_lanes; N = 16: the AVX-512 kernel, where
    // simd_path() chose it). A batch is N pixels of a row, so the lanes and their inputs differ
    // only in how many points share a call; each point's inputs are built by the same expressions
    // (positions 8 pixels at a time, as the 8-lane batch starting there computes them).
    auto shade_tile = [&]<int N>(const TileRect& r, int tile) {
        uint64_t count = 0, evals = 0;
        SurfaceLanesN<N> in;
        // Channels the frame does not have read as these constants (what surface_point gives forward).
        for (int j = 0; j < N; ++j) {
            for (int c = 0; c < 3; ++c) in.normal[c][j] = in.specular[c][j] = 0.0f;
            in.shininess[j] = 1.0f;
            in.occlusion[j] = 0.0f;
            for (int c = 0; c < 3; ++c) in.emission[c][j] = 0.0f;
            in.baked_occlusion[j] = 1.0f;
        }
        const f8 lane_offset = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 5.5f, 6.5f, 7.5f};
        // The planes this pass reads. A tile row is only 4 cache lines of each, too short a run
        // for the hardware prefetcher to pick up before it ends, so the next row is prefetched.
        // (A fixed array: a vector here was the pass's one heap allocation per tile.)
        const Plane<float>* inputs[16];
        int input_count = 0;
        inputs[input_count++] = &gb.depth;
        for (int c = 0; c < 3 && !compact; ++c) {
            inputs[input_count++] = &gb.albedo[c];
            if (has_normal) inputs[input_count++] = &gb.normal[c];
            if (has_specular) inputs[input_count++] = &gb.specular[c];
        }
        if (has_specular && !compact) inputs[input_count++] = &gb.shininess;
        if (occlusion) inputs[input_count++] = occlusion;
        if (emission)
            for (int c = 0; c < 3; ++c) inputs[input_count++] = &emission[c];
        if (baked_occlusion) inputs[input_count++] = baked_occlusion;
        for (int y = r.y0; y < r.y1; ++y) {
            if (y + 1 < r.y1)
                for (const Plane<float>* plane : std::span(inputs, size_t(input_count)))
                    for (int x = r.x0; x < r.x1; x += 16)
                        __builtin_prefetch(plane->row(y + 1) + x, 0, 3);  // prefetcht0
            if (y + 1 < r.y1 && compact)
                for (const Plane<uint32_t>* plane : {&gb.albedo_srgb8, &gb.normal_oct, &gb.specular_srgb8})
                    if (!plane->empty())
                        for (int x = r.x0; x < r.x1; x += 16) __builtin_prefetch(plane->row(y + 1) + x, 0, 3);
            for (int x0 = r.x0; x0 < r.x1; x0 += N) {
                // N pixels of a row (fewer at a tile's right edge when the width is not a
                // multiple of N): their channels are contiguous in every plane. Lanes past n
                // repeat lane 0's inputs and are never written.
                const int n = std::min(N, r.x1 - x0);
                const size_t i0 = size_t(y) * size_t(gb.width) + size_t(x0);
                auto gather = [&](const Plane<float>& plane, float* lanes) {
                    if (n == N) {
                        std::memcpy(lanes, plane.data.data() + i0, sizeof(float) * N);
                        return;
                    }
                    for (int j = 0; j < n; ++j) lanes[j] = plane.data[i0 + size_t(j)];
                    for (int j = n; j < N; ++j) lanes[j] = lanes[0];
                };
                float depth[N];
                gather(gb.depth, depth);
                uint32_t covered = 0;
                for (int h = 0; h < N; h += kShadeLanes)
                    covered |= movemask(load(depth + h) < gb.background_depth) << h;
                covered &= (1u << n) - 1u;
                float colour[3][N];
                for (int c = 0; c < 3; ++c) std::fill_n(colour[c], N, background[c]);
                if (covered != 0) {
                    for (int h = 0; h < N; h += kShadeLanes) {
                        f8 px = splat(float(x0 + h)) + lane_offset;
                        f8 pos[3];
                        camera_relative_position(view, px, splat(float(y) + 0.5f), load(depth + h), pos);
                        for (int c = 0; c < 3; ++c) store(in.position[c] + h, pos[c]);
                    }
                    for (int c = 0; c < 3; ++c) {
                        if (compact) continue;
                        gather(gb.albedo[c], in.diffuse[c]);
                        if (has_normal) gather(gb.normal[c], in.normal[c]);
                        if (has_specular) gather(gb.specular[c], in.specular[c]);
                    }
                    if (has_specular && !compact) gather(gb.shininess, in.shininess);
                    if (compact) gather_compact(gb, i0, n, has_normal, has_specular, in);
                    if (occlusion) gather(*occlusion, in.occlusion);
                    if (emission)
                        for (int c = 0; c < 3; ++c) gather(emission[c], in.emission[c]);
                    if (baked_occlusion) gather(*baked_occlusion, in.baked_occlusion);
                    for (int j = 0; j < N; ++j) {
                        const bool on = (covered >> j) & 1u;
                        in.set_lights(j, on && lists ? lists->at(x0 + j, y, depth[j]) : LightSubset{});
                        if (on) evals += in.lights[j].size(lights.size());
                    }
                    if constexpr (N == kShadeLanes)
                        shade_lanes(in, covered, ambient_light, lights, f, colour);
                    else
                        shade_lanes_avx512(in, covered, ambient_light, lights, f, colour);
                    count += uint64_t(__builtin_popcount(covered));
                }
                for (int c = 0; c < 3; ++c) {
                    if (n == N)
                        std::memcpy(beauty[c].data.data() + i0, colour[c], sizeof(float) * N);
                    else
                        for (int j = 0; j < n; ++j) beauty[c].data[i0 + size_t(j)] = colour[c][j];
                }
            }
        }
        shaded[size_t(tile)] = count;
        evaluations[size_t(tile)] = evals;
    };
    static_assert(kWideShadeLanes % kShadeLanes == 0 && kWideShadeLanes <= 32);
    if (simd_path() == SimdPath::Avx512)
        parallel_for_tiles(grid, [&](const TileRect& r, int tile) { shade_tile.operator()<kWideShadeLanes>(r, tile); });
    else
        parallel_for_tiles(grid, [&](const TileRect& r, int tile) { shade_tile.operator()<kShadeLanes>(r, tile); });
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
    return srgb_encode(y);
}
}  // namespace obscura
