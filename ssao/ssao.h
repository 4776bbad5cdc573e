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

namespace obscura {
struct GBuffer;

enum class AoMethod { None, Crytek, Hemisphere, Hbao, Gtao, Ssdo, Raytraced };
AoMethod parse_ao_method(const std::string& name);  // throws Error listing the valid names
const char* ao_method_name(AoMethod m);

struct AoSettings {
    AoMethod method = AoMethod::None;
    int samples = 16;       // per pixel; meaning per method (see ARCHITECTURE.md); 1..1024
    float radius = 0.5f;    // world units: the distance limit d of the integral
    int blur_radius = 2;    // pixels of the depth-aware blur (0 = none)
    // Self-occlusion guard, 0..0.25. Crytek, hemisphere, ssdo: a fraction of `radius` by which the
    // depth-buffer surface must lie above a sample point to occlude it (larger = less acne on flat
    // or noisy surfaces, but contact shadows thinner by that much). Hbao: added to the sine of the
    // tangent angle (Bavoil & Sainz's angle bias). Gtao: unused (its horizons start at the tangent
    // plane, so a flat surface reads exactly open without a bias).
    float bias = 0.02f;
    // Hbao, gtao: the j-th of S steps lies at ((j + jitter) / S)^step_power of the screen radius,
    // 1..3. 1 (uniform) finds far horizons best (gtao's error against the wall closed form at 16
    // samples: 0.036 mean abs at 1, 0.073 at XeGTAO's 2); larger powers spend steps near the pixel
    // (contact detail, small creases) at the cost of far horizons.
    float step_power = 1.0f;
    // Skip the estimator (and the blur) on tiles where every method but crytek provably reads exactly
    // O = 0: the tile, its blur halo and every pixel a sample can reach lie on one plane (the rule
    // is in ssao.cpp, "Planar tiles"). Changes no pixel; false runs every covered tile (for tests).
    bool skip_planar_tiles = true;
};

// Per-frame constants of a pass, built once from the settings and the view and shared by every
// tile: the sample tables and the 4x4 noise tile. See ssao.cpp for each method's use.
struct AoFrameConstants {
    AoMethod method = AoMethod::None;
    int taps = 0;        // depth reads per pixel actually made (AoStats::samples_per_pixel)
    int directions = 0;  // hbao: screen directions over 2 pi; gtao: slices over pi; else 0
    int steps = 0;       // hbao: steps per direction; gtao: steps per side of a slice; else 0
    float radius = 0.f;  // d; 0 when the pass is disabled (radius <= 0 or not finite): O = 0
    float bias = 0.f;    // as AoSettings::bias, made absolute (world units) for point kernels
    int blur_radius = 0;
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

struct AoOutput {
    Plane<float> ao;      // O after the blur
    Plane<float> ao_raw;  // O before the blur
    // SSDO only (empty otherwise): directional occlusion of the ambient light and one indirect bounce.
    Plane<float> ssdo_direct[3];
    Plane<float> ssdo_indirect[3];
    // Per-frame scratch kept between calls so a pass on same-sized frames allocates nothing
    // per pixel: per-tile state and per-8x8-block plane summaries (opaque to callers).
    std::vector<uint8_t> scratch_tiles;
    std::vector<uint64_t> scratch_pixels;
    std::vector<float> scratch_blocks;
    Plane<float> scratch_ssdo[6];  // SSDO's colour terms before the blur
};

// tiles_skipped: tiles whose estimator and blur did not run (no covered pixel, or planar);
// tiles_planar: how many of those were skipped by the planar rule (AoSettings::skip_planar_tiles).
struct AoStats {
    double ms = 0.0; int samples_per_pixel = 0; uint64_t pixels = 0; uint64_t tiles_skipped = 0; uint64_t tiles_planar = 0;
};

// Inputs besides the G-buffer for SSDO's direct and indirect terms (may be null for other methods).
struct SsdoInputs {
    const Plane<float>* direct_radiance[3] = {nullptr, nullptr, nullptr};  // direct diffuse light per pixel
    vec3 ambient{0.0f};                                                     // L_a
};

// Runs the screen-space method in `settings` (not None or Raytraced) over gb.
void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb,
                             const SsdoInputs& ssdo, AoOutput& out, AoStats& stats);
}  // namespace obscura
