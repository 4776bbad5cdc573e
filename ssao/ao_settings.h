#pragma once
// What a caller sets and reads back of an ambient occlusion pass, screen-space (ssao.h) or
// ray-traced (reference/reference.h): the method, its settings and the pass's statistics.
#include <cmath>
#include <cstdint>
#include <string>

namespace obscura {
// Hybrid: gtao with `samples`, and ray-traced AO (hybrid_rays rays) at the pixels where the
// confidence test (ssao/confidence.cpp) says the depth buffer did not see what matters.
enum class AoMethod { None, Crytek, Hemisphere, Hbao, Gtao, Ssdo, Raytraced, Hybrid };
// The method families, decided here once for every caller (frame, report, warnings, study, CLI):
// - screen-space (crytek, hemisphere, hbao, gtao, ssdo): the estimate reads only the frame's planes
//   (Z and N; ssdo also albedo and direct light) around each pixel, so it sees nothing off screen
//   or behind the depth buffer. Only these take the guard band and --ao-resolution, and only these
//   run through compute_screen_space_ao.
// - traced (raytraced): occlusion rays against the scene's triangles from each pixel's point.
// - hybrid: a screen-space estimate (gtao) where its confidence test trusts the depth buffer, rays
//   elsewhere; every pixel whose taps would leave the screen is traced, so a guard band would add
//   nothing the rays do not already see (ssao/confidence.cpp, test (a)).
inline bool is_screen_space(AoMethod m) {
    return m == AoMethod::Crytek || m == AoMethod::Hemisphere || m == AoMethod::Hbao || m == AoMethod::Gtao || m == AoMethod::Ssdo;
}
// A screen-space estimate runs (the method's own, or hybrid's gtao): the pass reads Z and N around
// each pixel, writes AO.raw, blurs, and can read the second depth layer; needs a perspective view.
inline bool uses_screen_space_estimate(AoMethod m) { return is_screen_space(m) || m == AoMethod::Hybrid; }
// Rays are traced against the scene (the pass reads the scene's triangles).
inline bool traces_rays(AoMethod m) { return m == AoMethod::Raytraced || m == AoMethod::Hybrid; }
// Every method, in the enum's order (the study's and the benchmarks' lists filter it).
inline constexpr AoMethod kAoMethods[] = {AoMethod::None, AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao,
                                          AoMethod::Gtao, AoMethod::Ssdo, AoMethod::Raytraced, AoMethod::Hybrid};
AoMethod parse_ao_method(const std::string& name);  // throws Error listing the valid names
const char* ao_method_name(AoMethod m);

struct AoSettings {
    AoMethod method = AoMethod::None;
    int samples = 16;       // per pixel; meaning per method (see ARCHITECTURE.md); ao_samples_range(method)
    float radius = 0.5f;    // world units: the distance limit d of the integral
    int blur_radius = 2;    // pixels of the depth-aware blur (0 = none)
    // Self-occlusion guards, one per method that has one (each clamped to 0..0.25; not finite: 0).
    // Larger values mean less acne on flat or noisy surfaces, but contact shadows thinner by that much.
    // Crytek: how far in front of a sample point, in view depth, the depth buffer must lie to
    // occlude it; a fraction of `radius`.
    float crytek_depth_bias = 0.02f;
    // Hemisphere, ssdo: how far above a sample point, along the pixel's normal, the depth buffer's
    // surface point must lie to occlude it; a fraction of `radius`.
    float hemisphere_height_bias = 0.02f;
    float ssdo_height_bias = 0.02f;
    // Hbao: Bavoil & Sainz's angle bias, added to the sine of the tangent's elevation (no unit: a sine).
    // Gtao has none: its horizons start at the tangent plane, so a flat surface reads exactly open.
    float hbao_angle_bias = 0.02f;
    // Hbao, gtao: the j-th of S steps lies at ((j + jitter) / S)^step_power of the screen radius,
    // 1..3. 1 (uniform) finds far horizons best (gtao against the wall closed form: bench/README.md,
    // "Measurements behind defaults"); larger powers spend steps near the pixel (contact detail,
    // small creases) at the cost of far horizons.
    float step_power = 1.0f;
    // Skip the estimator (and the blur) on tiles where every method but crytek provably reads exactly
    // O = 0: the tile, its blur halo and every pixel a sample can reach lie on one plane (the rule
    // is in ssao/planar_tiles.cpp). Changes no pixel; false runs every covered tile (for tests).
    bool skip_planar_tiles = true;
    // --ao-guard-band: pixels of depth and normals rasterised beyond each screen edge for the
    // screen-space methods' taps (kAoGuardBandAuto: the projected radius, ao_guard_band_auto);
    // 0 = none, the pass exactly as without the option. Ignored unless is_screen_space: raytraced
    // and hybrid trace what lies off screen.
    int guard_band = 0;
    // Ray-traced only: adaptive sampling (reference/raytraced_ao.cpp). With target_error E > 0 each
    // covered pixel traces kAdaptiveReplicates independently scrambled Sobol sequences, extending
    // each by kAdaptiveStep points at a time, until the standard error of the replicate means is
    // <= E, or max_samples rays (whole steps) are traced; `samples` is then the minimum (rounded
    // up to whole steps). 0: off, `samples` rays per pixel.
    float target_error = 0.0f;
    int max_samples = 1024;
    // Hybrid: occlusion rays per low-confidence pixel (the raytraced method's samples), kAoHybridRaysRange.
    int hybrid_rays = 64;
    // Depth layers the screen-space methods read (1 or 2). 2: a second layer, the nearest surface at
    // least layer_separation (world units along the view axis; <= 0 or not finite: radius / 4) behind
    // the first (Mara et al. 2016's deep G-buffer), whose points occlude as the first layer's do.
    int layers = 1;
    float layer_separation = 0.0f;
    // Occluder thickness T, world units (<= 0 or not finite: off, every depth-buffer surface is
    // infinitely thick). A depth-buffer surface at view depth z is taken to occupy [z, z + T]:
    // hemisphere and ssdo samples deeper than z + T are not occluded by it; hbao and gtao drop taps
    // whose surface lies more than T in front of the pixel (see the estimators).
    float thickness = 0.0f;
    // --ao-resolution: the screen-space estimator (and its blur) runs on planes k times smaller per
    // side, k = 1 (full: the pass as it always was), 2 (half) or 4 (quarter), and its result is
    // upsampled to the frame's size (ssao/resolution.cpp). The ray-traced reference ignores it.
    int resolution = 1;
};
constexpr int kAoGuardBandAuto = -1;
constexpr int kAoGuardBandMax = 256;  // pixels: the cap of PIXELS and of auto

// A whole-number option's flag and range, inclusive: the one definition that the flag, the Python
// keyword, the frame's check of its settings and the kernel all read, so a value is never accepted
// by one and clamped by another (as pbrt's ParameterDictionary keeps one entry per parameter).
struct IntRange {
    const char* flag;
    int lo, hi;
    bool contains(long long v) const { return v >= lo && v <= hi; }
};
// Screen-space samples: the kernels' tables (make_ao_frame_constants) hold at most 1024 taps.
inline constexpr IntRange kAoSamplesRange{"--ao-samples", 1, 1024};
// Ray-traced samples (and the study's reference): rays per pixel.
inline constexpr IntRange kAoRaysRange{"--ao-samples", 1, 65536};
inline constexpr IntRange kAoHybridRaysRange{"--ao-hybrid-rays", 1, 65536};  // AoSettings::hybrid_rays
static_assert(kAoHybridRaysRange.hi <= kAoRaysRange.hi, "hybrid's rays run the ray-traced kernel");
inline constexpr IntRange kAoLayersRange{"--ao-layers", 1, 2};
inline constexpr IntRange kAoGuardBandRange{"--ao-guard-band", 0, kAoGuardBandMax};  // and kAoGuardBandAuto
// Adaptive ray-traced AO: independent scrambles per pixel (the replicates whose means give the
// standard error), and the points each adds per step; a step, and the minimum, is their product.
inline constexpr int kAdaptiveReplicates = 4;
inline constexpr int kAdaptiveStep = 8;
// Adaptive ray-traced AO's cap: at least one step (kAdaptiveStep rays in each of kAdaptiveReplicates).
inline constexpr IntRange kAoMaxSamplesRange{"--ao-max-samples", kAdaptiveReplicates * kAdaptiveStep, 65536};
// The range of AoSettings::samples for method m: rays for raytraced, taps for the others (hybrid:
// its gtao's; its rays are hybrid_rays).
inline const IntRange& ao_samples_range(AoMethod m) { return m == AoMethod::Raytraced ? kAoRaysRange : kAoSamplesRange; }
// The length and error options (--ao-radius, --ao-thickness, --ao-layer-separation,
// --ao-target-error) are positive finite numbers when given; in AoSettings 0 stands for not given
// (the default: off, or radius / 4), except the radius, which an AO method always needs.
inline bool positive_finite(float v) { return std::isfinite(v) && v > 0.0f; }
// "FLAG: expected a positive number (WHAT), got 'VALUE'": their one wording of a refusal.
std::string not_positive_message(const char* flag, const char* what, const std::string& value);
// "FLAG: expected a whole number from LO to HI[ for CONTEXT], got 'VALUE'": the one wording of an
// out-of-range value, for the command line's UsageError and the frame's Error alike.
std::string out_of_range_message(const IntRange& r, const std::string& value, const std::string& context = "");
// Error naming the setting's flag and range when an AoSettings value lies outside its range (what
// every kernel relies on; the command line and the Python module refuse it earlier, with the same words).
void check_ao_settings(const AoSettings& s);
// "full" -> 1, "half" -> 2, "quarter" -> 4; throws Error listing the valid names.
int parse_ao_resolution(const std::string& name);
const char* ao_resolution_name(int k);  // the reverse; "full" for anything but 2 and 4

// tiles_skipped: tiles whose estimator and blur did not run (no covered pixel, or planar);
// tiles_planar: how many of those were skipped by the planar rule (AoSettings::skip_planar_tiles).
struct AoStats {
    double ms = 0.0; int samples_per_pixel = 0; uint64_t pixels = 0; uint64_t tiles_skipped = 0; uint64_t tiles_planar = 0;
};
}  // namespace obscura
