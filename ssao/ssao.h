#pragma once
// Screen-space estimators of the course's ambient occlusion integral
//   AO(p, n) = 1/pi * Integral_Omega V(p, w) (n . w) dw, V = 1 if w is blocked within distance d,
// reading only G-buffer planes and the camera (never the scene). The result is the occluded
// fraction O in [0, 1] (0 = open); shading uses k_a L_a (1 - O).
#include <cstdint>
#include <string>
#include <vector>

#include "core/plane.h"
#include "rasterizer/view.h"
#include "ssao/ao_settings.h"

namespace obscura {
struct GBuffer;

// Per-frame constants of a pass, built once from the settings and the view and shared by every
// tile: the sample tables and the 4x4 noise tile. Each method's use is described beside its
// estimator (point_estimators.cpp, horizon_estimators.cpp).
struct AoFrameConstants {
    AoMethod method = AoMethod::None;
    int taps = 0;        // depth reads per pixel actually made (AoStats::samples_per_pixel)
    int directions = 0;  // hbao: screen directions over 2 pi; gtao: slices over pi; else 0
    int steps = 0;       // hbao: steps per direction; gtao: steps per side of a slice; else 0
    float radius = 0.f;  // d; 0 when the pass is disabled (radius <= 0 or not finite): O = 0
    // The method's self-occlusion guard (AoSettings), 0 for the other methods: depth_bias (crytek)
    // and height_bias (hemisphere, ssdo) in world units (the setting times the radius), angle_bias
    // (hbao) a sine.
    float depth_bias = 0.f, height_bias = 0.f, angle_bias = 0.f;
    int blur_radius = 0;
    // AoSettings::layers (2 only with a second-layer depth plane, AoInputs::depth2) and thickness
    // (0 = off).
    int layers = 1;
    float thickness = 0.f;
    bool skip_planar_tiles = true;  // AoSettings::skip_planar_tiles
    // Point kernels (crytek: unit ball in view space; hemisphere, ssdo: unit hemisphere in tangent
    // space, z along the normal), structure of arrays, padded with zero-weight entries to a multiple of 8.
    std::vector<float> kernel_x, kernel_y, kernel_z, kernel_weight;
    // 4x4 tiled noise, cell (y & 3) * 4 + (x & 3): crytek reflection vector (a, b, c); hemisphere and
    // ssdo rotation about the normal (a = cos, b = sin).
    float noise_a[16] = {}, noise_b[16] = {}, noise_c[16] = {};
    // hbao/gtao: per cell and direction k, the view-space direction (cos, sin) at [cell * directions + k];
    // per cell, direction and step j, the step's distance as a fraction of the screen radius at
    // [(cell * directions + k) * steps + j].
    std::vector<float> dir_cos, dir_sin, step_fraction;
};
AoFrameConstants make_ao_frame_constants(const AoSettings& settings, const View& view);

// The estimate_ao stage's planes, at the input's size (valid over the window grown by the blur's
// reach), and its per-tile state, which blur_ao does not need: kept between calls so a pass on
// same-sized frames allocates nothing per pixel.
struct AoEstimate {
    Plane<float> raw;                       // O before the blur
    Plane<float> direct[3], indirect[3];    // ssdo only (empty otherwise): its colour terms before the blur
    AoStats stats;                          // the estimator's: pixels inside the window, tiles, taps
    std::vector<uint8_t> tile_state;        // scratch: per tile 0 no covered pixel, 1 estimated, 2 planar
    std::vector<uint64_t> tile_pixels;      // scratch: covered pixels per tile inside the window
    std::vector<float> blocks;              // scratch: per-8x8-block plane summaries (planar_tiles.cpp)
};

struct AoOutput {
    Plane<float> ao;      // O after the blur
    Plane<float> ao_raw;  // O before the blur
    // SSDO only (empty otherwise): directional occlusion of the ambient light and one indirect bounce.
    Plane<float> ssdo_direct[3];
    Plane<float> ssdo_indirect[3];
    // compute_screen_space_ao's estimate, and blur_ao's input-sized planes when its window is not
    // the whole input ([0] O, [1 + c] / [4 + c] SSDO's direct / indirect colour), kept between calls.
    AoEstimate estimate;
    Plane<float> scratch_blurred[7];
};

// What the screen-space stages read: the G-buffer's Z and N (ssdo: albedo), and for SSDO its
// direct light and L_a; with two layers, the second layer's Z.
struct AoInputs {
    const GBuffer* gb = nullptr;  // Z, N (ssdo: albedo); compute_screen_space_ao sets it from its gb
    const Plane<float>* direct_radiance[3] = {nullptr, nullptr, nullptr};  // ssdo: direct diffuse light per pixel
    vec3 ambient{0.0f};                                                     // L_a
    // AoSettings::layers = 2: the second depth layer's view depth (Z2; View::zfar where there is none).
    const Plane<float>* depth2 = nullptr;
};

// A stage's output rectangle in its input's pixel coordinates: output pixel (x, y) is input pixel
// (x0 + x, y0 + y), and the stage writes width x height planes.
struct AoWindow {
    int x0 = 0, y0 = 0, width = 0, height = 0;
    static AoWindow whole(const GBuffer& gb);                  // the input itself
    static AoWindow inside_band(const GBuffer& extended, int g);  // the screen inside a guard band of g pixels
};

// The screen-space estimator of kernel.method (not None, Raytraced or Hybrid) over `window` grown
// by the blur's reach (clipped to the input), into out at the input's size; the planar-tile skip
// (rule 10) is inside it. XeGTAO's "main pass".
void estimate_ao(const AoFrameConstants& kernel, const View& view, const AoInputs& inputs, AoWindow window, AoEstimate& out);
// The depth-aware blur of estimate's O (and SSDO's colour terms) over `window`, written at the
// window's size into out.ao (out.ao_raw: the window of the estimate; SSDO's planes). Blur radius 0:
// copies. XeGTAO's "denoise pass". When the window is the whole input, estimate.raw and out.ao_raw
// trade places (no copy): estimate.raw then holds a plane for estimate_ao to overwrite.
void blur_ao(const AoFrameConstants& kernel, const View& view, const AoInputs& inputs, AoEstimate& estimate, AoWindow window,
             AoOutput& out);
// estimate_ao into out.estimate, then blur_ao into out. Over the whole input the estimate is
// written straight into AO.raw's plane, which stays the same allocation from frame to frame.
void estimate_and_blur_ao(const AoFrameConstants& kernel, const View& view, const AoInputs& inputs, AoWindow window,
                          AoOutput& out);

// The two stages over gb with settings' constants: the whole of gb (guard_band 0) or, for a
// guard band of g pixels (ao_guard_band_pixels' result), the window inside it. The band:
// screen-space AO sees no occluder off screen; with a band of g pixels the frame rasterises depth
// and normals over an extended view (extend_view: g more pixels beyond every edge, the same pixel
// rays inside), and `out` is the inner (gb.width - 2g) x (gb.height - 2g) window: output pixel
// (x, y) is extended pixel (x + g, y + g).
void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb,
                             const AoInputs& inputs, AoOutput& out, AoStats& stats, int guard_band = 0);
// The band a pass uses for `requested` pixels: 0 stays 0; else rounded up to a multiple of 8 (so
// the planar-tile rule's 8x8 blocks and the 4x4 noise tile keep their phase with the output
// pixels), to at least the blur radius rounded likewise (the blur's reach beyond the edge), and at
// most kAoGuardBandMax.
int ao_guard_band_pixels(int requested, const AoSettings& settings);
// --ao-guard-band auto, before rounding: how far beyond the nearest screen edge the method's taps
// reach from any covered pixel of `depth` (the frame's Z, view's size): the maximum over covered
// pixels of ceil(R(z) - distance to the edge), R the screen radius of d at depth z as the pass
// computes it (ssao_internal.h screen_radius: the horizon methods' march), and for the point
// kernels (crytek, hemisphere, ssdo) that radius widened by the projection's off-axis stretch
// sqrt(1 + tan^2) (the planar-tile rule's bound). At most kAoGuardBandMax; 0 when nothing reaches
// off screen, for raytraced, or when the radius disables the pass.
int ao_guard_band_auto(const AoSettings& settings, const View& view, const Plane<float>& depth, float background_depth);
// Hybrid AO's confidence plane (confidence.cpp, where the rules are): per pixel 1 where gtao's
// search with these settings (samples, radius, step power) found the depth buffer holding what
// it needs, 0 where a tap left the screen or the depth buffer hid part of the AO ball behind a
// nearer surface. Uncovered pixels and pixels without a usable normal read 1. second_depth: the
// deep G-buffer's Z2 (gb's size) with its layer_separation (world units), or null for one layer;
// with it, a segment hidden by the first layer counts as seen where Z2 shows it empty or occupied,
// and stays low-confidence where it begins in the gap between the layers (confidence.cpp, (c)).
void compute_ao_confidence(const AoSettings& settings, const View& view, const GBuffer& gb, Plane<float>& confidence,
                           const Plane<float>* second_depth = nullptr, float layer_separation = 0.0f);
// Lower-resolution AO (AoSettings::resolution = k > 1; ssao/resolution.cpp). The estimator and its
// blur run on ceil(w / k) x ceil(h / k) planes seen through low_resolution_view (the same eye, axes
// and field of view), then a joint bilateral upsampler (Kopf et al. 2007) guided by the full Z and
// N brings AO, AO.raw and SSDO's terms back to w x h.
struct AoLowResolution {  // the low-resolution planes, kept between calls like AoOutput's scratch
    View view;
    GBuffer* gb = nullptr;          // depth and normal (and albedo for ssdo) at view's size; caller-owned
    Plane<float> direct[3];         // ssdo: direct light at the low resolution
    AoOutput* out = nullptr;        // the estimator's planes at view's size; caller-owned
};
View low_resolution_view(const View& full, int k);
// Low pixel (X, Y) stands for the full pixels whose centres fall in its footprint; of those it
// takes the covered one nearest the camera (first in row order on ties), and that pixel's depth
// moved along its own tangent plane to the low pixel's centre, so a plane stays that plane.
void downsample_for_ao(const View& full_view, const GBuffer& full, const AoInputs& ssdo, bool ssdo_planes, int k,
                       AoLowResolution& low);
// Joint bilateral upsampling of `count` low planes src (low.view's size) into dst (full size):
// per full pixel the 2 x 2 bilinear taps, each weighted by its depth similarity (the full pixel's
// surface point within tau of the tap's tangent plane, tau = 0.1 radius + 2 low pixel footprints)
// and normal similarity (max(0, N . N_tap)^4); when every weight is 0, the low pixel nearest in
// depth among the 3 x 3 around the pixel's own.
// Background pixels get 0. A constant input comes out as that constant, bit for bit.
void upsample_ao_planes(const View& full_view, const GBuffer& full, const View& low_view, const GBuffer& low, float radius,
                        const Plane<float>* const* src, Plane<float>* const* dst, int count);
// The frame composes them: downsample_for_ao, estimate_ao and blur_ao on the low planes, then
// upsample_ao_planes of AO.raw, AO (and SSDO's terms) (frame/passes_lighting.cpp).
}  // namespace obscura
