// The frame's screen-space AO checked against its radius (ao_warnings.h).
#include "frame/ao_warnings.h"

#include <cmath>
#include <cstdio>

#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "scene/scene.h"

namespace obscura {
namespace {
std::string fmt_g(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

// What to do about it, with a value that fits the scene's size when it has one.
std::string what_to_do(const Scene& scene) {
    const double r = suggested_ao_radius(scene);
    if (!(r > 0.0)) return "pass a larger --ao-radius or set extras.obscura.ao_radius";
    // The fraction the default takes (scene_effects.h), so the advice is the default's value.
    return "pass --ao-radius " + fmt_g("%g", r) + " (" + fmt_g("%g", 100.0 * kDefaultAoRadiusFraction) +
           "% of the scene's bounding-sphere radius " + fmt_g("%.4g", scene_bounding_sphere_radius(scene)) +
           ") or set extras.obscura.ao_radius";
}

std::string what_ran(const Scene& scene, const std::string& methods, float radius, const std::string& source) {
    return scene.name + ": " + methods + ", AO radius " + fmt_g("%g", double(radius)) + " (" + source + ")";
}
}  // namespace

AoRadiusCoverage ao_radius_coverage(const GBuffer& gb, const View& view, float radius) {
    AoRadiusCoverage c;
    const size_t n = size_t(gb.width) * size_t(gb.height);
    for (size_t i = 0; i < n; ++i) {
        if (!gb.covered(i)) continue;
        ++c.covered;
        if (view.pixels_per_unit(gb.depth.data[i]) * radius < 1.0f) ++c.under_one_pixel;
    }
    return c;
}

bool ao_is_zero_where_covered(const Plane<float>& ao, const GBuffer& gb) {
    const size_t n = size_t(gb.width) * size_t(gb.height);
    bool any = false;
    for (size_t i = 0; i < n; ++i) {
        if (!gb.covered(i)) continue;
        if (ao.data[i] != 0.0f) return false;
        any = true;
    }
    return any;
}

double suggested_ao_radius(const Scene& scene) {
    const double r = kDefaultAoRadiusFraction * scene_bounding_sphere_radius(scene);
    if (!(r > 0.0) || !std::isfinite(r)) return 0.0;
    // Two significant digits: a value to type, not a measurement.
    const double step = std::pow(10.0, std::floor(std::log10(r)) - 1.0);
    return std::round(r / step) * step;
}

std::string ao_radius_under_pixel_warning(const Scene& scene, const std::string& methods, float radius,
                                          const std::string& source, const AoRadiusCoverage& coverage) {
    return what_ran(scene, methods, radius, source) + ": the radius projects to under one pixel at " +
           std::to_string(coverage.under_one_pixel) + " of the " + std::to_string(coverage.covered) +
           " covered pixels, so the screen-space estimate there reads only the pixel itself (the radius may be in "
           "the wrong units for the scene); " + what_to_do(scene);
}

std::string ao_zero_warning(const Scene& scene, const std::string& methods, float radius, const std::string& source,
                            uint64_t covered) {
    return what_ran(scene, methods, radius, source) + ": O is identically 0 over the " + std::to_string(covered) +
           " covered pixels (nothing occludes within the radius: the scene is open there, or the radius is too small for it); " + what_to_do(scene);
}

std::vector<std::string> ao_warnings(const Frame& frame) {
    std::vector<std::string> out;
    const AoSettings& ao = frame.settings.ao;
    if (!frame.ao_plan().estimate || !frame.is_live("AO")) return out;
    const std::string methods = std::string("--ao ") + ao_method_name(ao.method);
    const AoRadiusCoverage c = ao_radius_coverage(frame.gb, frame.view, ao.radius);
    if (c.covered == 0) return out;
    if (c.mostly_under_one_pixel())
        out.push_back(ao_radius_under_pixel_warning(frame.scene, methods, ao.radius, frame.settings.ao_radius_source, c));
    if (ao_is_zero_where_covered(frame.ao.ao, frame.gb))
        out.push_back(ao_zero_warning(frame.scene, methods, ao.radius, frame.settings.ao_radius_source, c.covered));
    return out;
}
}  // namespace obscura
