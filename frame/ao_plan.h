#pragma once
// The frame's AO, decided once: which method family runs, whether the guard band is rasterised,
// how many depth layers, at which resolution, which AO planes this frame can produce, and every
// refusal of a combination with its wording (ARCHITECTURE.md, "Which options combine"). frame.cpp,
// the AO passes, report/ (plan's AO line), ao_warnings.cpp and can_produce read the plan instead
// of testing the method themselves; a new AO variant is one entry here plus its passes.
//
// It lives in frame/, not ssao/, because it decides with what only the frame knows: the pipeline
// (plain forward has no depth pass for AO or a second layer), whether an AO pass feeds shading or
// a target, and the camera's projection; ssao/ao_settings.h keeps the method predicates it uses.
#include <cstdint>
#include <string>
#include <vector>

#include "ssao/ao_settings.h"

namespace obscura {
enum class Pipeline : uint8_t;  // frame/frame.h

// The method families (ssao/ao_settings.h says what each sees).
enum class AoFamily : uint8_t { None, ScreenSpace, Traced, Hybrid };
const char* ao_family_name(AoFamily f);

// What the frame knows when it plans its AO.
struct AoFrameFacts {
    Pipeline pipeline{};
    bool ambient = false;       // L_a > 0 (FrameNeeds::ambient): AO would shade
    bool runs = false;          // an AO pass feeds shading or a target (FrameNeeds::ao)
    bool orthographic = false;  // View::orthographic
    std::string camera;         // "camera 0 'name' is orthographic", for the refusal's wording
};

// The AO planes a frame with these settings can produce (PlaneWhen in frame/planes.h); whether it
// does depends on the targets. None of them depends on AoFrameFacts::runs.
struct AoProducible {
    bool ao = false;          // AO: any method
    bool raw = false;         // AO.raw: a screen-space estimate runs (the method's, or hybrid's gtao)
    bool stderr_plane = false;  // AO.stderr: raytraced
    bool rays = false;        // AO.rays: adaptive raytraced, or hybrid
    bool confidence = false;  // AO.confidence: hybrid
    bool ssdo = false;        // SSDO.direct, SSDO.indirect, direct: ssdo
    bool second_layer = false;  // Z2, N2: two layers, a screen-space estimate and a depth pass
};

struct AoPlan {
    AoMethod method = AoMethod::None;
    AoFamily family = AoFamily::None;
    bool runs = false;            // an AO pass is declared
    bool estimate = false;        // a screen-space estimate runs in it (screen-space methods, hybrid's gtao)
    bool traces = false;          // occlusion rays against the scene (raytraced, hybrid)
    bool adaptive = false;        // raytraced with --ao-target-error
    bool blur = false;            // the estimate is blurred (blur_radius > 0)
    bool ssdo = false;            // ssdo's colour terms and the direct_light pass
    // The guard band is rasterised (ao.band): a running screen-space method with --ao-guard-band;
    // auto: its size is decided from Z when the pass runs.
    bool guard_band = false;
    bool guard_band_auto = false;
    // --ao-guard-band given but not used: why, for plan's AO line and stats.json ("" otherwise).
    std::string guard_band_ignored;
    int layers = 1;               // 2: the rasterizing pass (and the band) also draw the second layer
    float layer_separation = 0;   // AoSettings::layer_separation, or radius / 4
    int resolution = 1;           // 1, 2, 4: the estimate's divisor (screen-space methods; else 1)
    AoProducible producible;
    // Why the frame cannot be made ("" when it can): the Error's text.
    std::string refusal;
};

AoPlan plan_ao(const AoSettings& settings, const AoFrameFacts& frame);

// frame_rules()'s AO rules (20, 21 and 22: the guard band, the layers, the resolution), from here
// so the rule and the decision sit side by side.
std::vector<std::string> ao_plan_rules();
}  // namespace obscura
