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

// Streams of the per-pixel scramble seeds (random.h's "stream" argument); the adaptive mode's
// replicates draw theirs from streams of their own.
constexpr uint32_t kSeedStream0 = 0x414f5230u, kSeedStream1 = 0x414f5231u;  // "AOR0", "AOR1"
constexpr uint32_t kReplicateStream0 = 0x414f4130u, kReplicateStream1 = 0x414f4131u;  // "AOA0", "AOA1"

struct PassInputs {
    const RayScene* rays;
    const View* view;
    const GBuffer* gb;
    vec3 eye_offset;  // view.eye - rays.origin(), in float: zero when the scene is built at the eye
    int samples;
    float radius;
    const uint32_t* sobol1_reversed;  // ld::sobol_dim1_reversed_table of `samples` entries
    // Adaptive mode (target_error > 0): points per replicate, from min_points to max_points (both
    // whole steps); sobol1_reversed then holds max_points entries.
    float target_error;
    int min_points, max_points;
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

// Where a covered pixel's occlusion rays start and the frame of its hemisphere.
struct PixelFrame {
    vec3 origin, t, b, n;
    uint32_t key;  // hash of the pixel's coordinates, the root of its scramble seeds
};

// Traces pixel (x, y)'s primary ray and places its ray origin (see the top of this file).
PixelFrame pixel_frame(const PassInputs& in, int x, int y) {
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
    PixelFrame f;
    f.origin = offset_ray_origin(p, offset_normal);
    f.n = n;
    orthonormal_basis(n, f.t, f.b);
    f.key = hash_combine(uint32_t(x), uint32_t(y));
    return f;
}

// Writes `count` occlusion rays of a pixel to out: Sobol points [first, first + count) Owen-scrambled by (seed0, seed1).
void write_rays(const PassInputs& in, const PixelFrame& f, uint32_t first, int count, const uint32_t* sobol1_reversed, uint32_t seed0,
                uint32_t seed1, DirectionScratch& scratch, OcclusionRay* out) {
    const vec3 origin = f.origin, t = f.t, b = f.b, n = f.n;
    // = ld::cosine_hemisphere(ld::owen_sobol_2d(k, seed0, seed1)), vectorized.
    if (first == 0)
        ld::cosine_hemisphere_samples(count, sobol1_reversed, seed0, seed1, scratch.x.data(), scratch.y.data(), scratch.z.data());
    else
        ld::cosine_hemisphere_samples_from(first, count, sobol1_reversed, seed0, seed1, scratch.x.data(), scratch.y.data(), scratch.z.data());
    for (int k = 0; k < count; ++k) {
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

// Writes the `samples` occlusion rays of covered pixel (x, y) to out, after tracing its primary ray.
void make_pixel_rays(const PassInputs& in, int x, int y, DirectionScratch& scratch, OcclusionRay* out) {
    const PixelFrame f = pixel_frame(in, x, y);
    uint32_t seed0 = hash_combine(f.key, kSeedStream0), seed1 = hash_combine(f.key, kSeedStream1);
    write_rays(in, f, 0, in.samples, in.sobol1_reversed, seed0, seed1, scratch, out);
}

int occluded_in(const OcclusionRay* rays, int n) {
    int occluded = 0;
    for (int k = 0; k < n; ++k) occluded += rays[k].tfar < 0.0f ? 1 : 0;
    return occluded;
}

// One pixel of the adaptive mode: randomized QMC with independent replicates (Owen 1997, "Monte
// Carlo variance of scrambled net quadrature", SIAM J. Numer. Anal. 34(5); L'Ecuyer & Lemieux
// 2002, "Recent advances in randomized quasi-Monte Carlo methods", sec. 3.3). The pixel traces
// R = kAdaptiveReplicates copies of the Sobol sequence, each under its own nested scramble seeded
// by hash(pixel, r), so after n points each the replicate means m_r are i.i.d. and unbiased, and
//   stderr^2 = sum_r (m_r - mean)^2 / (R (R - 1))
// estimates the variance of their mean without bias, which one scramble of one sequence cannot
// give (its points are not independent). Each step adds the next kAdaptiveStep points to every
// replicate, so each stays one growing low-discrepancy sequence and keeps its faster-than-N^-1/2
// rate. Independent batches of 8 (a fresh scramble per batch) were measured first: their mean
// converges only as (number of batches)^-1/2, and at E = 0.01 they traced 2x the rays on the
// cornell box (1.3x on the colonnade) for the same RMSE (bench/bench_adaptive_ao.cpp).
// No spread: where all R replicate counts are equal (every ray open on a flat open floor, but
// also a thin occluder each replicate's few points straddle alike) the spread is 0 although O
// need not be exact: trusting it (with the rule below for all-open and all-closed pixels only)
// stopped 18% of the cornell box's pixels at E = 0.02 with an RMSE of 0.030 there. So with no
// spread the claimed error is the binomial one of all the pixel's rays at the Jeffreys posterior
// mean (c + 1/2) / (n + 1) (Brown, Cai & DasGupta 2001, "Interval estimation for a binomial
// proportion", Statistical Science 16(2)). A flat open floor, where 0 is the truth, pays for that:
// it stops once sqrt(p (1 - p) / n) <= E at p = 1/2 / (n + 1), 64 rays at E = 0.02, 96 at 0.01.
// Counts are integers, so the sums are exact and the result a pure function of the pixel.
// The stopping time depends on the counts, so the mean can carry a bias small against stderr
// (test_adaptive_ao checks it against the closed form).
struct PixelEstimate {
    float ao, stderr_, rays;
};
PixelEstimate estimate_pixel_adaptive(const PassInputs& in, int x, int y, TileScratch& work) {
    const PixelFrame f = pixel_frame(in, x, y);
    constexpr int R = kAdaptiveReplicates;
    OcclusionRay* const buffer = work.rays.data();
    uint32_t seeds[R][2];
    for (int r = 0; r < R; ++r) {
        const uint32_t key = hash_combine(f.key, uint32_t(r));
        seeds[r][0] = hash_combine(key, kReplicateStream0);
        seeds[r][1] = hash_combine(key, kReplicateStream1);
    }
    uint64_t c[R] = {};  // occluded rays per replicate
    int n = 0;           // points per replicate so far
    auto extend = [&](int points) {
        for (int r = 0; r < R; ++r)
            write_rays(in, f, uint32_t(n), points, in.sobol1_reversed, seeds[r][0], seeds[r][1], work.directions,
                       buffer + size_t(r) * size_t(points));
        in.rays->occluded(buffer, size_t(R) * size_t(points));
        for (int r = 0; r < R; ++r) c[r] += uint64_t(occluded_in(buffer + size_t(r) * size_t(points), points));
        n += points;
    };
    uint64_t sum = 0;
    // sum_r (c_r/n - mean)^2 / (R (R - 1)) = (R sum c^2 - (sum c)^2) / (n^2 R^2 (R - 1)), exact up to the last division.
    auto standard_error = [&] {
        uint64_t sum2 = 0;
        sum = 0;
        for (int r = 0; r < R; ++r) {
            sum += c[r];
            sum2 += c[r] * c[r];
        }
        const uint64_t spread = uint64_t(R) * sum2 - sum * sum;
        const double rays = double(n) * R;
        if (spread == 0) {
            const double p = (double(sum) + 0.5) / (rays + 1.0);
            return float(std::sqrt(p * (1.0 - p) / rays));
        }
        return float(std::sqrt(double(spread) / (double(n) * n * double(R) * R * double(R - 1))));
    };
    extend(in.min_points);
    float se = standard_error();
    while (n < in.max_points && !(se <= in.target_error)) {
        extend(kAdaptiveStep);
        se = standard_error();
    }
    return {float(double(sum) / (double(n) * R)), se, float(n * R)};
}

PassInputs validate(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb, std::vector<uint32_t>& sobol1) {
    if (!kAoRaysRange.contains(s.samples)) throw Error("ray-traced AO: " + out_of_range_message(kAoRaysRange, std::to_string(s.samples)));
    if (!(s.target_error >= 0.0f) || !std::isfinite(s.target_error)) throw Error("ray-traced AO: the target error must be finite and >= 0");
    const bool adaptive = s.target_error > 0.0f;
    constexpr int kStepRays = kAdaptiveReplicates * kAdaptiveStep;
    static_assert(kAoMaxSamplesRange.lo == kStepRays, "the adaptive cap is at least one step");
    if (adaptive && !kAoMaxSamplesRange.contains(s.max_samples))
        throw Error("ray-traced AO: " + out_of_range_message(kAoMaxSamplesRange, std::to_string(s.max_samples),
                                                              "(whole steps of " + std::to_string(kAdaptiveReplicates) + " replicates of " +
                                                                  std::to_string(kAdaptiveStep) + " rays)"));
    if (!(s.radius > 0.0f)) throw Error("ray-traced AO: radius must be positive");
    if (gb.width != view.width || gb.height != view.height || gb.depth.width != gb.width || gb.depth.height != gb.height)
        throw Error("ray-traced AO: G-buffer and view sizes differ");
    for (const auto& plane : gb.normal)
        if (plane.width != gb.width || plane.height != gb.height) throw Error("ray-traced AO: needs the G-buffer's normal planes");
    PassInputs in{&rays, &view, &gb, vec3(view.eye - rays.origin()), s.samples, s.radius, nullptr, 0.0f, 0, 0};
    int table = s.samples;
    if (adaptive) {
        in.target_error = s.target_error;
        // Whole steps: at least one, and at least s.samples rays; at most s.max_samples rays.
        in.max_points = s.max_samples / kStepRays * kAdaptiveStep;
        in.min_points = std::min((s.samples + kStepRays - 1) / kStepRays * kAdaptiveStep, in.max_points);
        table = in.max_points;
    }
    sobol1.resize(size_t(table));
    ld::sobol_dim1_reversed_table(table, sobol1.data());
    in.sobol1_reversed = sobol1.data();
    return in;
}

// Whole pixels per rtcOccluded1M call: as many as fit in kOcclusionRaysPerCall, at least one.
int pixels_per_call(int samples) { return samples >= kOcclusionRaysPerCall ? 1 : kOcclusionRaysPerCall / samples; }

// The adaptive mode over every covered pixel: estimate_pixel_adaptive for each, tile-parallel.
void compute_adaptive(const PassInputs& in, Plane<float>& ao, Plane<float>& ao_stderr, Plane<float>* ao_rays,
                      AoStats& stats, RayCounts* counts) {
    const GBuffer& gb = *in.gb;
    TileGrid grid(gb.width, gb.height);
    std::vector<uint64_t> tile_pixels(size_t(grid.count()), 0), tile_rays(size_t(grid.count()), 0);
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        TileScratch& work = worker_tile_scratch();
        work.reserve(1, kAdaptiveReplicates * in.min_points);
        uint64_t covered = 0, traced = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                size_t i = size_t(y) * size_t(gb.width) + size_t(x);
                if (!gb.covered(i)) continue;
                const PixelEstimate e = estimate_pixel_adaptive(in, x, y, work);
                ao.data[i] = e.ao;
                ao_stderr.data[i] = e.stderr_;
                if (ao_rays) ao_rays->data[i] = e.rays;
                ++covered;
                traced += uint64_t(e.rays);
            }
        tile_pixels[size_t(tile)] = covered;
        tile_rays[size_t(tile)] = traced;
    });
    in.rays->check_errors();
    uint64_t covered = 0, traced = 0;
    for (size_t t = 0; t < tile_pixels.size(); ++t) {
        covered += tile_pixels[t];
        traced += tile_rays[t];
    }
    stats.samples_per_pixel = in.max_points * kAdaptiveReplicates;  // at most; the mean is traced / covered
    stats.pixels = covered;
    stats.tiles_skipped = 0;
    if (counts) {
        counts->occlusion = traced;
        counts->primary = covered;
    }
}
}  // namespace

void compute_raytraced_ao(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb,
                          Plane<float>& ao, Plane<float>& ao_stderr, AoStats& stats, RayCounts* counts, Plane<float>* ao_rays,
                          const Plane<float>* trace_where) {
    Stopwatch clock;
    std::vector<uint32_t> sobol1;
    PassInputs in = validate(rays, s, view, gb, sobol1);
    if (trace_where && (trace_where->width != gb.width || trace_where->height != gb.height))
        throw Error("ray-traced AO: the mask of pixels to trace differs in size from the G-buffer");
    // Uncovered pixels read 0; the storage is kept from frame to frame.
    ao.resize(gb.width, gb.height, 0.0f);
    ao_stderr.resize(gb.width, gb.height, 0.0f);
    if (ao_rays) ao_rays->resize(gb.width, gb.height, 0.0f);
    if (in.target_error > 0.0f) {
        compute_adaptive(in, ao, ao_stderr, ao_rays, stats, counts);
        stats.ms = clock.ms();
        return;
    }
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
                if (ao_rays) ao_rays->data[pixels[j]] = float(n);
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
