#pragma once
// Warnings about a frame's screen-space AO that the numbers alone do not show: a radius that is
// wrong for the scene's units (a millimetre scene under the default 0.5) makes every estimator
// read the pixel's own depth, so O is 0 everywhere and the AO silently does nothing. Computed
// from the rendered frame's planes (read only, in pixel order: deterministic), for `obscura
// render` and `obscura study` on stderr, stats.json's "warnings" and the Python module.
#include <cstdint>
#include <string>
#include <vector>

#include "core/plane.h"
#include "ssao/ao_settings.h"

namespace obscura {
class Frame;
struct GBuffer;
struct Scene;
struct View;

// The covered pixels (GBuffer::covered) and how many of them see the radius under one pixel
// (View::pixels_per_unit(z) * radius < 1, z their depth).
struct AoRadiusCoverage {
    uint64_t covered = 0, under_one_pixel = 0;
    bool mostly_under_one_pixel() const { return under_one_pixel * 2 > covered; }  // more than half
};
AoRadiusCoverage ao_radius_coverage(const GBuffer& gb, const View& view, float radius);

// True when O is exactly 0 at every covered pixel (false when none is covered).
bool ao_is_zero_where_covered(const Plane<float>& ao, const GBuffer& gb);

// A radius to suggest: the default's fraction (kDefaultAoRadiusFraction, scene_effects.h) of the
// scene's bounding-sphere radius (half the diagonal of Scene::bounds), rounded to two significant digits; 0 for an empty or flat-to-a-point scene.
double suggested_ao_radius(const Scene& scene);

// The warnings' text (without the "obscura: warning: " the printers put before it). `methods`
// names what was run ("gtao", or a list for the study); `source` is where the radius came from.
std::string ao_radius_under_pixel_warning(const Scene& scene, const std::string& methods, float radius,
                                          const std::string& source, const AoRadiusCoverage& coverage);
std::string ao_zero_warning(const Scene& scene, const std::string& methods, float radius, const std::string& source,
                            uint64_t covered);

// After Frame::render(): both checks for a frame whose AO is a screen-space method and live (no
// warning for none, raytraced or a frame whose AO pass was culled), in that order.
std::vector<std::string> ao_warnings(const Frame& frame);
}  // namespace obscura
