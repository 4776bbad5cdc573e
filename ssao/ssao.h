#pragma once
// Screen-space estimators of the course's ambient occlusion integral
//   AO(p, n) = 1/pi * Integral_Omega V(p, w) (n . w) dw, V = 1 if w is blocked within distance d,
// reading only G-buffer planes and the camera (never the scene). The result is the occluded
// fraction O in [0, 1] (0 = open); shading uses k_a L_a (1 - O).
#include <cstdint>
#include <string>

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
};

struct AoOutput {
    Plane<float> ao;      // O after the blur
    Plane<float> ao_raw;  // O before the blur
    // SSDO only (empty otherwise): directional occlusion of the ambient light and one indirect bounce.
    Plane<float> ssdo_direct[3];
    Plane<float> ssdo_indirect[3];
};

struct AoStats { double ms = 0.0; int samples_per_pixel = 0; uint64_t pixels = 0; uint64_t tiles_skipped = 0; };

// Inputs besides the G-buffer for SSDO's direct and indirect terms (may be null for other methods).
struct SsdoInputs {
    const Plane<float>* direct_radiance[3] = {nullptr, nullptr, nullptr};  // direct diffuse light per pixel
    vec3 ambient{0.0f};                                                     // L_a
};

// Runs the screen-space method in `settings` (not None or Raytraced) over gb.
void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb,
                             const SsdoInputs& ssdo, AoOutput& out, AoStats& stats);
}  // namespace obscura
