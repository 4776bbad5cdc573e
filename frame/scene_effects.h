#pragma once
// The effects a scene asks for through glTF extras on the scene,
//   {"obscura": {"ao": "gtao", "ao_radius": 0.5, "ao_samples": 16, "ambient": 0.2}},
// under what the caller set (a flag, a Python keyword, a study's option). One resolution for
// every caller, so `render`, `plan`, `study` and the Python module read the same extras the same
// way and refuse the same malformed ones.
#include <optional>
#include <string>

#include "core/math.h"
#include "ssao/ssao.h"

namespace obscura {
struct Scene;
struct FrameSettings;

// What the caller gave; an unset value comes from the scene's extras, else from the default.
struct EffectOverrides {
    std::optional<AoMethod> ao;
    std::optional<int> ao_samples;
    std::optional<float> ao_radius;
    std::optional<vec3> ambient;
};

struct SceneEffects {
    AoMethod ao = AoSettings{}.method;
    int ao_samples = AoSettings{}.samples;
    float ao_radius = AoSettings{}.radius;
    // Where ao_radius came from, for stats.json, `obscura plan`, the study and the AO warnings:
    // kFromFlag (the caller's override: a flag, a Python keyword, a study option), kFromExtras, or
    // the default: fitted to the scene, "default (5% of the bounding-sphere radius 12.3)"
    // (default_ao_radius_source), or plain kFromDefault (AoSettings' 0.5) for a scene of no size.
    std::string ao_radius_source = kFromDefault;
    static constexpr const char* kFromFlag = "flag";
    static constexpr const char* kFromExtras = "scene extras";
    static constexpr const char* kFromDefault = "default";
    std::optional<vec3> ambient;  // unset: the scene's own ambient light

    // Writes these into the frame's AO method, samples, radius (and its source) and its ambient light.
    void apply_to(FrameSettings& settings) const;
};

// The default AO radius, with neither a caller's value nor extras: this fraction of the scene's
// bounding-sphere radius. Chosen by measurement (bench/README.md, "Measurements behind defaults":
// the ray-traced O over the built-in and shared scenes at several fractions). Only this resolution
// applies it: a FrameSettings built directly keeps AoSettings' fixed 0.5 (the golden frames do).
constexpr double kDefaultAoRadiusFraction = 0.05;
// Half the diagonal of the scene's axis-aligned bounds: the radius of the sphere about the box's
// centre through its corners. It encloses the scene and is at most sqrt(3) times the smallest
// enclosing sphere's radius (a cube's worst case); exact enough to scale a default. 0 for an empty scene.
double scene_bounding_sphere_radius(const Scene& scene);
// kDefaultAoRadiusFraction of it, as a float; 0 when the scene has no size (empty, a point) or
// non-finite bounds, where the fixed AoSettings default applies instead.
float scene_fitted_ao_radius(const Scene& scene);
std::string default_ao_radius_source(double bounding_sphere_radius);  // "default (5% of the bounding-sphere radius 12.3)"

// Overrides first, then extras.obscura, then the defaults (the AO radius: scene_fitted_ao_radius). Error naming the scene when
// extras.obscura is not an object, a value has the wrong type, the method is unknown, the radius
// is not a positive finite number, the ambient light is negative or ao_samples lies outside
// kAoRaysRange (the frame holds it to the method's range). Extras that are not JSON, or have no
// "obscura" key, ask for nothing.
SceneEffects resolve_scene_effects(const Scene& scene, const EffectOverrides& overrides);
}  // namespace obscura
