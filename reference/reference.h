#pragma once
// Ground truth from Embree 3 (Wald et al. 2014, "Embree: A Kernel Framework for Efficient CPU Ray
// Tracing"): a primary-visibility oracle for the rasterizer and a ray-traced estimate of the AO
// integral that the screen-space methods approximate,
//   O(p, n) = 1/pi * Integral_Omega V_d(p, w) (n . w) dw,  V_d = 1 if w hits geometry within d.
// This is the only stage that includes Embree; the header does not, so callers need not link it.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <tbb/cache_aligned_allocator.h>

#include "core/math.h"
#include "core/plane.h"
#include "rasterizer/view.h"
#include "ssao/ao_settings.h"

namespace obscura {
struct GBuffer;
struct Scene;

struct RaySceneOptions {
    // RTC_BUILD_QUALITY_MEDIUM by default: HIGH builds several times slower and traces AO rays no
    // faster (bench/README.md, "Measurements behind defaults"), so it does not pay.
    bool high_quality_bvh = false;
    // RTC_SCENE_FLAG_ROBUST: watertight triangle tests, so no ray slips through the shared edge
    // of two triangles (a closed room reads exactly O = 1). It costs throughput (bench/README.md);
    // a reference should not leak, so it is on by default.
    bool robust = true;
};

// One occlusion ray, laid out exactly as Embree 3's RTCRay (static_assert'ed in reference.cpp),
// so a benchmark can hand the reference pass's own rays to raw Embree without including it.
// Embree marks an occluded ray by setting tfar to -inf.
struct alignas(16) OcclusionRay {
    float org_x, org_y, org_z, tnear;
    float dir_x, dir_y, dir_z, time;
    float tfar;
    uint32_t mask, id, flags;
};

// An Embree device and scene built from a Scene's triangles. Positions are made relative to
// `origin` in double and only then rounded to float, as the rasterizer does with the eye, so a
// scene a million units from the world origin traces with the precision of one at the origin.
// Every ray of this class is in that origin-relative space. Move-only; releases Embree on
// destruction. Embree's errors are turned into obscura::Error.
class RayScene {
  public:
    RayScene(const Scene& scene, dvec3 origin, const RaySceneOptions& options = {});
    // Origin at the view's eye: ray space is then the rasterizer's camera-relative space.
    RayScene(const Scene& scene, const View& view, const RaySceneOptions& options = {})
        : RayScene(scene, view.eye, options) {}
    ~RayScene();
    RayScene(RayScene&&) noexcept;
    RayScene& operator=(RayScene&&) noexcept;
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;

    dvec3 origin() const;
    size_t triangle_count() const;

    struct Hit {
        float t = 0.0f;
        uint32_t triangle = 0xffffffffu;  // index into the Scene's triangles
    };
    // Closest hit of org + t dir with t in [tnear, tfar] (org relative to origin()); false on a miss.
    bool intersect(vec3 org, vec3 dir, float tnear, float tfar, Hit& hit) const;
    // Any-hit queries for a stream of rays (rtcOccluded1M, the fastest of Embree 3's APIs for
    // incoherent AO rays on the sphere scenes, bench/README.md); each occluded ray gets
    // tfar = -inf. Safe to call concurrently.
    void occluded(OcclusionRay* rays, size_t count) const;

    // The float vertex k (0..2) of a triangle as Embree holds it (origin-relative).
    vec3 vertex(uint32_t triangle, int k) const;
    // Unit geometric normal (v1 - v0) x (v2 - v0) of those float vertices, computed in double;
    // zero for a degenerate triangle.
    vec3 geometric_normal(uint32_t triangle) const;

    // View-space depth of the first surface through continuous pixel (px, py) (pixel centres at
    // +0.5), searched over [view.znear, view.zfar] as the rasterizer clips; +inf on a miss.
    float primary_depth(const View& view, float px, float py) const;
    // The Scene triangle index that primary_depth hits, or 0xffffffff.
    uint32_t primary_triangle(const View& view, float px, float py) const;
    // Both at once; returns false on a miss (depth = +inf, triangle = 0xffffffff).
    bool primary_hit(const View& view, float px, float py, float& depth, uint32_t& triangle) const;

    // Throws the first error Embree reported through its error callback since the last check.
    void check_errors() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Ray counts of one reference pass (AoStats has no field for them).
struct RayCounts {
    uint64_t occlusion = 0;  // hemisphere rays (pixels x samples; adaptive: the sum of AO.rays)
    uint64_t primary = 0;    // one per covered pixel, to find the surface's triangle
};

// Ray-traced AO for every covered G-buffer pixel; the reference the screen-space methods are
// measured against. For a covered pixel the ray origin is the camera-relative position
// reconstructed from depth, p = right v.x + up v.y + forward v.z with v = view.unproject(x + 0.5,
// y + 0.5, depth), and the hemisphere is around the G-buffer's shading normal. s.samples
// cosine-weighted rays with tfar = s.radius are traced and the occluded fraction is stored in ao,
// an unbiased estimate of O. Samples are a 2D Sobol (0,2)-sequence with per-pixel hash-based Owen
// scrambling, so the error falls faster than N^-1/2 and is a pure function of the pixel: the
// result is bit-identical for any thread count. ao_stderr holds sqrt(p (1 - p) / (N - 1)), the
// standard error the same count of independent samples would have; scrambled-net samples do
// better, so it is a conservative bound (0.5 when N = 1). Background pixels get O = 0, stderr 0.
// Self-intersection: see raytraced_ao.cpp (primary ray to the exact triangle, Waechter & Binder
// offset along its geometric normal).
// Adaptive mode, s.target_error = E > 0: each covered pixel traces kAdaptiveReplicates
// independently scrambled Sobol sequences, kAdaptiveStep points each per step, at least s.samples
// rays, until the replicate means' standard error is <= E or s.max_samples rays are traced;
// ao_stderr then holds that standard error (randomized QMC's estimate; where the replicates agree
// exactly, a binomial bound: raytraced_ao.cpp) and stats.samples_per_pixel the cap. ao_rays, when given, gets each covered pixel's occlusion ray count.
void compute_raytraced_ao(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb,
                          Plane<float>& ao, Plane<float>& ao_stderr, AoStats& stats, RayCounts* counts = nullptr,
                          Plane<float>* ao_rays = nullptr);

// The occlusion rays compute_raytraced_ao traces for these inputs, generated by the same code,
// grouped per screen tile, for timing raw Embree on identical rays.
struct AoRayBatch {
    std::vector<OcclusionRay, tbb::cache_aligned_allocator<OcclusionRay>> rays;
    std::vector<float> tfar;          // each ray's original tfar (Embree overwrites it)
    std::vector<size_t> tile_begin;   // rays of tile t are [tile_begin[t], tile_begin[t + 1])
    int samples_per_pixel = 0;
};
AoRayBatch generate_ao_rays(const RayScene& rays, const AoSettings& s, const View& view, const GBuffer& gb);
// Restores every ray's tfar so the batch can be traced again (not part of the timed work).
void reset_ao_rays(AoRayBatch& batch);
// Raw Embree and nothing else: rtcOccluded1M over the batch in calls of rays_per_call rays
// (0 = the reference pass's own call size), tile-parallel with the reference pass's partition.
void trace_ao_rays_raw(const RayScene& rays, AoRayBatch& batch, int rays_per_call = 0);
// Rays whose tfar Embree set to -inf.
uint64_t count_occluded(const AoRayBatch& batch);
// Rays per second of trace_ao_rays_raw (after a reset each time), the best of `repetitions` runs.
double raw_occlusion_rays_per_second(const RayScene& rays, AoRayBatch& batch, int repetitions = 3);

// Rays per rtcOccluded1M call in the reference pass (whole pixels are never split; the stream
// figures in bench/README.md were measured at this call size).
constexpr int kOcclusionRaysPerCall = 256;
}  // namespace obscura
