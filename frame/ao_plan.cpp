// The one decision of a frame's AO (ao_plan.h).
#include "frame/ao_plan.h"

#include <cmath>

#include "frame/frame.h"

namespace obscura {
namespace {
AoFamily family_of(AoMethod m) {
    if (m == AoMethod::None) return AoFamily::None;
    if (m == AoMethod::Hybrid) return AoFamily::Hybrid;
    if (m == AoMethod::Raytraced) return AoFamily::Traced;
    return AoFamily::ScreenSpace;
}

// Why --ao-guard-band does nothing for this method ("" when it is used or not given).
std::string guard_band_ignored(const AoSettings& s) {
    if (s.guard_band == 0 || is_screen_space(s.method)) return "";
    if (s.method == AoMethod::Hybrid) return "hybrid traces rays at every pixel whose gtao taps leave the screen";
    return "screen-space methods only";
}

// The refusals, in the order the frame has always checked them.
std::string refusal(const AoSettings& s, const AoFrameFacts& f) {
    const AoMethod m = s.method;
    const std::string method = ao_method_name(m);
    if (f.pipeline == Pipeline::Forward && m != AoMethod::None && f.ambient)
        return "--pipeline forward cannot shade with --ao " + method +
               " (asked for by the flag or the scene's glTF extras): AO reads the depth and normal planes, which a "
               "single forward pass has only after it has shaded; use --pipeline forward-zprepass (AO from the depth "
               "pre-pass) or deferred, or --ao none";
    if (s.layers == 2 && f.pipeline == Pipeline::Forward && uses_screen_space_estimate(m))
        return "--ao-layers 2 needs a depth pass to draw the second layer in: use --pipeline deferred or forward-zprepass";
    // The low-resolution pass downsamples one full-size layer: the guard band's extended planes, the
    // second layer and hybrid's confidence test all read full-resolution depth, so none of them is
    // combined with it yet.
    if (s.resolution != 1 && uses_screen_space_estimate(m)) {
        const char* other = s.guard_band != 0 ? "--ao-guard-band"
                            : s.layers == 2 ? "--ao-layers 2"
                            : m == AoMethod::Hybrid ? "--ao hybrid" : nullptr;
        if (other)
            return std::string("--ao-resolution ") + ao_resolution_name(s.resolution) + " with " + other +
                   ": the low-resolution pass reads one full-size depth layer and nothing beyond the screen; use one of them";
    }
    // Screen-space footprints and unprojection are written for a perspective view.
    if (f.orthographic && f.runs && uses_screen_space_estimate(m))
        return "--ao " + method + ": " + f.camera + ", and the screen-space AO methods support only "
               "perspective cameras; use --ao raytraced or --ao none (or a perspective --camera)";
    return "";
}
}  // namespace

const char* ao_family_name(AoFamily f) {
    switch (f) {
        case AoFamily::ScreenSpace: return "screen-space";
        case AoFamily::Traced: return "traced";
        case AoFamily::Hybrid: return "hybrid";
        default: return "none";
    }
}

AoPlan plan_ao(const AoSettings& s, const AoFrameFacts& f) {
    AoPlan p;
    const AoMethod m = s.method;
    p.method = m;
    p.family = family_of(m);
    p.runs = f.runs && m != AoMethod::None;
    p.estimate = uses_screen_space_estimate(m);
    p.traces = traces_rays(m);
    p.adaptive = m == AoMethod::Raytraced && s.target_error > 0.0f;
    p.blur = p.estimate && s.blur_radius > 0;
    p.ssdo = m == AoMethod::Ssdo;
    p.guard_band = p.runs && s.guard_band != 0 && is_screen_space(m);
    p.guard_band_auto = p.guard_band && s.guard_band == kAoGuardBandAuto;
    p.guard_band_ignored = guard_band_ignored(s);
    p.layers = s.layers == 2 && p.estimate && f.pipeline != Pipeline::Forward ? 2 : 1;
    p.layer_separation = std::isfinite(s.layer_separation) && s.layer_separation > 0.0f ? s.layer_separation : 0.25f * s.radius;
    p.resolution = is_screen_space(m) ? s.resolution : 1;
    p.producible.ao = m != AoMethod::None;
    p.producible.raw = p.estimate;
    p.producible.stderr_plane = m == AoMethod::Raytraced;
    p.producible.rays = p.adaptive || m == AoMethod::Hybrid;
    p.producible.confidence = m == AoMethod::Hybrid;
    p.producible.ssdo = p.ssdo;
    p.producible.second_layer = p.layers == 2;
    p.refusal = refusal(s, f);
    return p;
}

std::vector<std::string> ao_plan_rules() {
    return {
        "--ao-guard-band 0 (or --ao raytraced or hybrid, whose rays see off screen, or no AO pass): no rasterize.band pass and no extended planes; with auto, the band is the reach of the AO taps past the screen's edge, decided from Z.",
        "--ao-layers 1 (or no screen-space AO method): no second depth layer is rasterized and no Z2 or N2 plane allocated; 2: the rasterizing pass also draws it and the AO pass reads Z2.",
        "--ao-resolution full: no low-resolution AO planes; half or quarter: the screen-space AO pass downsamples Z and N to ao_low.gbuffer, runs its estimator and blur there into ao_low.planes, and upsamples them to AO and AO.raw (ssao/resolution.cpp).",
    };
}
}  // namespace obscura
