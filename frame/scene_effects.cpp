// The scene's glTF extras under the caller's overrides (scene_effects.h).
#include "frame/scene_effects.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"
#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura {

void SceneEffects::apply_to(FrameSettings& settings) const {
    settings.ao.method = ao;
    settings.ao.samples = ao_samples;
    settings.ao.radius = ao_radius;
    settings.ao_radius_source = ao_radius_source;
    settings.ambient = ambient;
}

double scene_bounding_sphere_radius(const Scene& scene) {
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    return 0.5 * glm::length(hi - lo);
}

float scene_fitted_ao_radius(const Scene& scene) {
    const float r = float(kDefaultAoRadiusFraction * scene_bounding_sphere_radius(scene));
    return std::isfinite(r) && r > 0.0f ? r : 0.0f;
}

std::string default_ao_radius_source(double bounding_sphere_radius) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s (%g%% of the bounding-sphere radius %.4g)", SceneEffects::kFromDefault,
                  100.0 * kDefaultAoRadiusFraction, bounding_sphere_radius);
    return buf;
}

SceneEffects resolve_scene_effects(const Scene& scene, const EffectOverrides& overrides) {
    SceneEffects e;
    nlohmann::json ob = nlohmann::json::object();
    if (!scene.extras_json.empty()) {
        nlohmann::json extras = nlohmann::json::parse(scene.extras_json, nullptr, false);
        if (!extras.is_discarded() && extras.is_object() && extras.contains("obscura")) {
            ob = extras["obscura"];
            if (!ob.is_object()) fail(scene.name, "extras.obscura must be an object");
        }
    }
    // The value of one key of extras.obscura, with the scene and the key named in any error.
    auto number = [&](const char* key) {
        const nlohmann::json& v = ob[key];
        if (!v.is_number()) fail(scene.name, std::string("extras.obscura.") + key + " must be a number, got " + v.dump());
        return v.get<double>();
    };
    if (overrides.ao) {
        e.ao = *overrides.ao;
    } else if (ob.contains("ao")) {
        if (!ob["ao"].is_string()) fail(scene.name, "extras.obscura.ao must be a method name, got " + ob["ao"].dump());
        try {
            e.ao = parse_ao_method(ob["ao"].get<std::string>());
        } catch (const Error& err) {
            fail(scene.name, std::string("extras.obscura.ao: ") + err.what());
        }
    }
    if (overrides.ao_samples) {
        e.ao_samples = *overrides.ao_samples;
    } else if (ob.contains("ao_samples")) {
        const double n = number("ao_samples");
        if (std::floor(n) != n) fail(scene.name, "extras.obscura.ao_samples must be a whole number, got " + ob["ao_samples"].dump());
        // The widest range of any method; the frame checks it against the method's own.
        if (!kAoRaysRange.contains((long long)std::clamp(n, -1.0, 1e9)))
            fail(scene.name, "extras.obscura.ao_samples must be from " + std::to_string(kAoRaysRange.lo) + " to " +
                                 std::to_string(kAoRaysRange.hi) + ", got " + ob["ao_samples"].dump());
        e.ao_samples = int(n);
    }
    if (overrides.ao_radius) {
        e.ao_radius = *overrides.ao_radius;
        e.ao_radius_source = SceneEffects::kFromFlag;
    } else if (ob.contains("ao_radius")) {
        const float r = float(number("ao_radius"));
        // The rule of --ao-radius: the integral's distance limit is a positive length.
        if (!(std::isfinite(r) && r > 0.0f))
            fail(scene.name, "extras.obscura.ao_radius must be a positive number, got " + ob["ao_radius"].dump());
        e.ao_radius = r;
        e.ao_radius_source = SceneEffects::kFromExtras;
    } else if (const float fitted = scene_fitted_ao_radius(scene); fitted > 0.0f) {
        // A fixed length is wrong for most scenes: 0.5 is under a pixel in a millimetre model and
        // a whole room in a centimetre one. A fraction of the scene's size is right for both.
        e.ao_radius = fitted;
        e.ao_radius_source = default_ao_radius_source(scene_bounding_sphere_radius(scene));
    }
    if (overrides.ambient) {
        e.ambient = overrides.ambient;
    } else if (ob.contains("ambient")) {
        const float a = float(number("ambient"));
        if (!(std::isfinite(a) && a >= 0.0f))
            fail(scene.name, "extras.obscura.ambient must be a number >= 0, got " + ob["ambient"].dump());
        e.ambient = vec3(a);
    }
    return e;
}
}  // namespace obscura
