// Ray-traced ambient occlusion: the ground truth for the screen-space estimators.
//
// Self-intersection. A ray leaving a surface must not hit that surface again because of rounding
// in its origin. Two errors matter here: the G-buffer depth (and so the reconstructed position)
// is off the true surface by the rasterizer's interpolation error, and the position is then
// rounded to float. We handle both:
//  1. One primary ray per pixel through the pixel centre finds the triangle Embree sees there.
//     If its depth agrees with the G-buffer's (the same surface, not a silhouette neighbour) and
//     its geometric normal agrees with the shading normal, the reconstructed position is
//     projected onto that triangle's plane in double. That removes the depth error along the
//     normal, the only direction in which it can cause self-hits; the move is at most the
//     depth error, far below a pixel.
//  2. The origin is then pushed off the plane along the geometric normal (facing the viewer)
//     by Waechter & Binder's integer-ULP offset (Ray Tracing Gems, ch. 6, "A Fast and Robust
//     Method for Avoiding Self-Intersection", 2019): 256 ULPs of each coordinate scaled by the
//     normal's component, or 1/65536 units absolute for coordinates within 1/32 of zero, where
//     ULPs are too small to cover absolute rounding. The offset scales with the position's
//     magnitude, and positions are camera-relative, so it is as tight a million units from the
//     world origin as at it. tnear = 0.
// Where the primary ray disagrees (a silhouette, a crease, a pixel the rasterizer covered but the
// ray missed) the shading normal takes the geometric normal's place in step 2 and step 1 is
// skipped. The hemisphere itself is always around the shading normal, as for the screen-space
// methods; a direction below the true surface therefore hits it and counts as occluded, as the
// geometry says.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "reference/low_discrepancy.h"
#include "reference/reference.h"

namespace obscura {
namespace {
// Waechter & Binder 2019, listing 6-1, with their constants.
vec3 offset_ray_origin(vec3 p, vec3 n) {
    constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
    vec3 out;
    for (int i = 0; i < 3; ++i) {
        int32_t of = int32_t(kIntScale * n[i]);
        int32_t bits = std::bit_cast<int32_t>(p[i]);
        float p_int = std::bit_cast<float>(bits + (p[i] < 0.0f ? -of : of));
        out[i] = std::fabs(p[i]) < kOrigin ? p[i] + kFloatScale * n[i] : p_int;
    }
    return out;
}

// Streams of the per-pixel scramble seeds (random.h's "stream" argument).
constexpr uint32_t kSeedStream0 = 0x414f5230u, kSeedStream1 = 0x414f5231u;  // "AOR0", "AOR1"

struct PassInputs {
    const RayScene* rays;
    const View* view;
    const GBuffer* gb;
    vec3 eye_offset;  // view.eye - rays.origin(), in float: zero when the scene is built at the eye
    int samples;
    float radius;
    const uint32_t* sobol1_reversed;  // ld::sobol_dim1_reversed_table of `samples` entries
};

// One pixel's local directions (structure of arrays, for the vector loop), at least `samples` long.
struct DirectionScratch {
    std::vector<float> x, y, z;
};

// What a tile's task works in: the occlusion rays of up to batch_pixels pixels, those pixels'
// indices, and one pixel's directions. Kept per worker thread from tile to tile and frame to frame
// (it only grows), so a warm frame allocates none of it: a tile's task runs start to end on one
// thread (it waits on nothing, so TBB never runs another task inside it), which makes a worker's
// scratch its current tile's alone. Every ray is written before it is traced, so what a previous
// tile left there is never read.
struct TileScratch {
    std::vector<OcclusionRay, tbb::cache_aligned_allocator<OcclusionRay>> rays;
    std::vector<size_t> pixels;
    DirectionScratch directions;

    void reserve(int batch_pixels, int samples) {
        const size_t n = size_t(samples);
        if (rays.size() < size_t(batch_pixels) * n) rays.resize(size_t(batch_pixels) * n);
        pixels.clear();
        pixels.reserve(size_t(batch_pixels));
        for (std::vector<float>* v : {&directions.x, &directions.y, &directions.z})
            if (v->size() < n) v->resize(n);
    }
};

TileScratch& worker_tile_scratch() {
    thread_local TileScratch scratch;
    return scratch;
}

// Writes the `samples` occlusion rays of covered pixel (x, y) to out, after tracing its primary ray.
void make_pixel_rays(const PassInputs& in, int x, int y, DirectionScratch& scratch, OcclusionRay* out) {
    const View& view = *in.view;
    const GBuffer& gb = *in.gb;
    size_t i = size_t(y) * size_t(gb.width) + size_t(x);
    float depth = gb.depth.data[i];
    vec3 v = view.unproject(float(x) + 0.5f, float(y) + 0.5f, depth);
    vec3 p = view.right * v.x + view.up * v.y + view.forward * v.z + in.eye_offset;
    vec3 to_eye = view.orthographic ? -view.forward : safe_normalize(in.eye_offset - p, -view.forward);
    vec3 n = safe_normalize(vec3(gb.normal[0].data[i], gb.normal[1].data[i], gb.normal[2].data[i]), to_eye);

    vec3 offset_normal = n;
    float hit_depth;
    uint32_t tri;
    if (in.rays->primary_hit(view, float(x) + 0.5f, float(y) + 0.5f, hit_depth, tri) &&
        std::fabs(hit_depth - depth) <= 1e-3f * depth) {
        vec3 ng = in.rays->geometric_normal(tri);
        if (glm::dot(ng, to_eye) < 0.0f) ng = -ng;
        if (glm::dot(ng, n) > 0.5f) {  // within 60 degrees: the same surface, not a crease partner
            dvec3 nd(ng), pd(p), v0(in.rays->vertex(tri, 0));
            pd -= nd * glm::dot(pd - v0, nd);
            p = vec3(pd);
            offset_normal = ng;
        }
    }
    vec3 origin = offset_ray_origin(p, offset_normal);

    vec3 t, b;
    orthonormal_basis(n, t, b);
    uint32_t pixel_key = hash_combine(uint32_t(x), uint32_t(y));
    uint32_t seed0 = hash_combine(pixel_key, kSeedStream0), seed1 = hash_combine(pixel_key, kSeedStream1);
    // = ld::cosine_hemisphere(ld::owen_sobol_2d(k, seed0, seed1)), vectorized.
    ld::cosine_hemisphere_samples(in.samples, in.sobol1_reversed, seed0, seed1, scratch.x.data(), scratch.y.data(), scratch.z.data());
    for (int k = 0; k < in.samples; ++k) {
        vec3 dir = t * scratch.x[size_t(k)] + b * scratch.y[size_t(k)] + n * scratch.z[size_t(k)];
        OcclusionRay& r = out[k];
        r.org_x = origin.x;
        r.org_y = origin.y;
        r.org_z = origin.z;
        r.tnear = 0.0f;
        r.dir_x = dir.x;
        r.dir_y = dir.y;
        r.dir_z = dir.z;
        r.time = 0.0f;
        r.tfar = in.radius;  // a hit at exactly t = d counts as occluded (Embree: t <= tfar)
        r.mask = 0xffffffffu;
        r.id = uint32_t(k);
        r.flags = 0;
    }
}

PassInputs validate(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb, std::vector<uint32_t>& sobol1) {
    if (s.samples < 1) throw Error("ray-traced AO: samples must be at least 1");
    if (!(s.radius > 0.0f)) throw Error("ray-traced AO: radius must be positive");
    if (gb.width != view.width || gb.height != view.height || gb.depth.width != gb.width || gb.depth.height != gb.height)
        throw Error("ray-traced AO: G-buffer and view sizes differ");
    for (const auto& plane : gb.normal)
        if (plane.width != gb.width || plane.height != gb.height) throw Error("ray-traced AO: needs the G-buffer's normal planes");
    sobol1.resize(size_t(s.samples));
    ld::sobol_dim1_reversed_table(s.samples, sobol1.data());
    return {&rays, &view, &gb, vec3(view.eye - rays.origin()), s.samples, s.radius, sobol1.data()};
}

// Whole pixels per rtcOccluded1M call: as many as fit in kOcclusionRaysPerCall, at least one.
int pixels_per_call(int samples) { return samples >= kOcclusionRaysPerCall ? 1 : kOcclusionRaysPerCall / samples; }
}  // namespace

void compute_raytraced_ao(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb,
                          Plane<float>& ao, Plane<float>& ao_stderr, AoStats& stats, RayCounts* counts,
                          const Plane<float>* trace_where) {
    Stopwatch clock;
    std::vector<uint32_t> sobol1;
    PassInputs in = validate(rays, s, view, gb, sobol1);
    if (trace_where && (trace_where->width != gb.width || trace_where->height != gb.height))
        throw Error("ray-traced AO: the mask of pixels to trace differs in size from the G-buffer");
    // Uncovered pixels read 0; the storage is kept from frame to frame.
    ao.resize(gb.width, gb.height, 0.0f);
    ao_stderr.resize(gb.width, gb.height, 0.0f);
    const int n = s.samples;
    const int batch_pixels = pixels_per_call(n);
    const float inv_n = 1.0f / float(n);
    // sqrt(p (1 - p) / (N - 1)): the sample standard error of N independent Bernoulli samples.
    const float inv_n_minus_1 = n > 1 ? 1.0f / float(n - 1) : 0.0f;

    TileGrid grid(gb.width, gb.height);
    std::vector<uint64_t> tile_pixels(size_t(grid.count()), 0);
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        TileScratch& work = worker_tile_scratch();
        work.reserve(batch_pixels, n);
        OcclusionRay* const buffer = work.rays.data();
        std::vector<size_t>& pixels = work.pixels;
        DirectionScratch& scratch = work.directions;
        auto flush = [&] {
            if (pixels.empty()) return;
            rays.occluded(buffer, pixels.size() * size_t(n));
            for (size_t j = 0; j < pixels.size(); ++j) {
                const OcclusionRay* pr = buffer + j * size_t(n);
                int occluded = 0;
                for (int k = 0; k < n; ++k) occluded += pr[k].tfar < 0.0f ? 1 : 0;
                float o = float(occluded) * inv_n;
                ao.data[pixels[j]] = o;
                ao_stderr.data[pixels[j]] = n > 1 ? std::sqrt(o * (1.0f - o) * inv_n_minus_1) : 0.5f;
            }
            pixels.clear();
        };
        uint64_t covered = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                size_t i = size_t(y) * size_t(gb.width) + size_t(x);
                if (!gb.covered(i)) continue;  // background: O = 0, stderr 0 from the fill
                if (trace_where && trace_where->data[i] == 0.0f) continue;  // not asked for: 0 from the fill
                make_pixel_rays(in, x, y, scratch, buffer + pixels.size() * size_t(n));
                pixels.push_back(i);
                ++covered;
                if (int(pixels.size()) == batch_pixels) flush();
            }
        flush();
        tile_pixels[size_t(tile)] = covered;
    });
    rays.check_errors();

    uint64_t covered = 0;
    for (uint64_t c : tile_pixels) covered += c;
    stats.samples_per_pixel = n;
    stats.pixels = covered;
    stats.tiles_skipped = 0;
    stats.ms = clock.ms();
    if (counts) {
        counts->occlusion = covered * uint64_t(n);
        counts->primary = covered;
    }
}

AoRayBatch generate_ao_rays(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb) {
    std::vector<uint32_t> sobol1;
    PassInputs in = validate(rays, s, view, gb, sobol1);
    TileGrid grid(gb.width, gb.height);
    std::vector<std::vector<OcclusionRay, tbb::cache_aligned_allocator<OcclusionRay>>> per_tile(size_t(grid.count()));
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        auto& out = per_tile[size_t(tile)];
        const size_t n = size_t(s.samples);
        DirectionScratch scratch{std::vector<float>(n), std::vector<float>(n), std::vector<float>(n)};
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                if (!gb.covered(size_t(y) * size_t(gb.width) + size_t(x))) continue;
                size_t first = out.size();
                out.resize(first + size_t(s.samples));
                make_pixel_rays(in, x, y, scratch, out.data() + first);
            }
    });
    AoRayBatch batch;
    batch.samples_per_pixel = s.samples;
    batch.tile_begin.push_back(0);
    for (const auto& t : per_tile) batch.tile_begin.push_back(batch.tile_begin.back() + t.size());
    batch.rays.resize(batch.tile_begin.back());
    for (size_t t = 0; t < per_tile.size(); ++t)
        if (!per_tile[t].empty()) std::memcpy(&batch.rays[batch.tile_begin[t]], per_tile[t].data(), per_tile[t].size() * sizeof(OcclusionRay));
    batch.tfar.resize(batch.rays.size());
    for (size_t k = 0; k < batch.rays.size(); ++k) batch.tfar[k] = batch.rays[k].tfar;
    rays.check_errors();
    return batch;
}

void reset_ao_rays(AoRayBatch& batch) {
    for (size_t k = 0; k < batch.rays.size(); ++k) batch.rays[k].tfar = batch.tfar[k];
}

uint64_t count_occluded(const AoRayBatch& batch) {
    uint64_t occluded = 0;
    for (const OcclusionRay& r : batch.rays) occluded += r.tfar < 0.0f ? 1 : 0;
    return occluded;
}

void trace_ao_rays_raw(const RayScene& rays, AoRayBatch& batch, int rays_per_call) {
    size_t per_call = rays_per_call > 0 ? size_t(rays_per_call)
                                        : size_t(pixels_per_call(batch.samples_per_pixel)) * size_t(batch.samples_per_pixel);
    int tiles = int(batch.tile_begin.size()) - 1;
    parallel_for_each_index(tiles, [&](int t) {
        size_t end = batch.tile_begin[size_t(t) + 1];
        for (size_t first = batch.tile_begin[size_t(t)]; first < end; first += per_call)
            rays.occluded(batch.rays.data() + first, end - first < per_call ? end - first : per_call);
    });
}

double raw_occlusion_rays_per_second(const RayScene& rays, AoRayBatch& batch, int repetitions) {
    double best = 0.0;
    for (int rep = 0; rep < (repetitions > 0 ? repetitions : 1); ++rep) {
        reset_ao_rays(batch);
        Stopwatch clock;
        trace_ao_rays_raw(rays, batch, 0);
        double seconds = clock.ms() * 1e-3;
        if (seconds > 0.0) best = std::max(best, double(batch.rays.size()) / seconds);
    }
    rays.check_errors();
    return best;
}
}  // namespace obscura
