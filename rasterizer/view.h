#pragma once
// The camera as the rasterizer and every screen-space pass see it. View space here is the
// camera's frame with depth positive: x right, y up, z = distance along the viewing direction.
// Positions are made camera-relative in double before they become float, so a scene a million
// units from the origin is drawn with the precision of one at the origin.
#include <cmath>

#include "core/math.h"
#include "scene/scene.h"

namespace obscura {
struct View {
    int width = 0, height = 0;
    dvec3 eye{0.0};
    vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
    float tan_half_x = 1.0f, tan_half_y = 1.0f;  // tangents of the half field of view (perspective)
    // Orthographic (a parallel projection): the view is the box |x| <= half_x, |y| <= half_y (world
    // units) beyond znear, every ray is `forward`, and w = 1, so view depth z is affine on screen.
    bool orthographic = false;
    float half_x = 1.0f, half_y = 1.0f;
    float znear = 0.01f;
    float zfar = 1e30f;  // finite: from the camera, or past the scene bounds for an infinite one

    // World point relative to the eye, rounded to float only after the subtraction.
    vec3 relative(dvec3 world) const { return vec3(world - eye); }
    vec3 to_view(vec3 rel) const { return {glm::dot(rel, right), glm::dot(rel, up), glm::dot(rel, forward)}; }
    // Continuous pixel coordinates (x right, y down; pixel centres at +0.5) of a view-space point.
    vec2 project(vec3 v) const {
        if (orthographic) return {(v.x / half_x * 0.5f + 0.5f) * float(width), (0.5f - v.y / half_y * 0.5f) * float(height)};
        return {(v.x / (v.z * tan_half_x) * 0.5f + 0.5f) * float(width),
                (0.5f - v.y / (v.z * tan_half_y) * 0.5f) * float(height)};
    }
    // View-space x at continuous pixel column px and depth z, and y at row py: the one projection
    // back from the screen (unproject, shading's position reconstruction, the screen-space AO).
    // Templates over float and the lane vectors of core/simd.h, so one fragment and eight pixels
    // get the same operations in the same order, hence the same bits. The form px / W * 2 is
    // kept: px * (2 / W) rounds differently.
    template <class F> F unproject_x(F px, F z) const {
        if (orthographic) return (px / float(width) * 2.0f - 1.0f) * half_x;  // x does not scale with depth
        return (px / float(width) * 2.0f - 1.0f) * tan_half_x * z;
    }
    template <class F> F unproject_y(F py, F z) const {
        if (orthographic) return (1.0f - py / float(height) * 2.0f) * half_y;
        return (1.0f - py / float(height) * 2.0f) * tan_half_y * z;
    }
    // The view-space point at continuous pixel coordinates (px, py) and depth z.
    vec3 unproject(float px, float py, float z) const { return {unproject_x(px, z), unproject_y(py, z), z}; }
    // Pixels per world unit at depth z (vertical), for screen-space radii.
    float pixels_per_unit(float z) const {
        if (orthographic) return float(height) / (2.0f * half_y);
        return float(height) / (2.0f * tan_half_y * z);
    }
    // The primary ray through continuous pixel (px, py), in view space: it starts at ray_origin and
    // reaches depth z at ray_origin + z * ray_direction (perspective: from the eye, direction with
    // z = 1; orthographic: from the eye plane, along the view axis).
    vec3 ray_origin(float px, float py) const { return orthographic ? unproject(px, py, 0.0f) : vec3(0.0f); }
    vec3 ray_direction(float px, float py) const { return orthographic ? vec3(0, 0, 1) : unproject(px, py, 1.0f); }
    // Unit vector from a view-space point toward the camera.
    vec3 to_camera(vec3 v) const { return orthographic ? vec3(0, 0, -1) : safe_normalize(-v, vec3(0, 0, -1)); }
    // Whether a view-space point lies in the view volume (no far limit).
    bool sees(vec3 v) const {
        if (orthographic) return v.z > znear && std::abs(v.x) <= half_x && std::abs(v.y) <= half_y;
        return v.z > znear && std::abs(v.x) <= v.z * tan_half_x && std::abs(v.y) <= v.z * tan_half_y;
    }
};
View make_view(const Camera& camera, const Scene& scene, int width, int height);
// The view g pixels wider on every side (perspective): the same eye and axes, the half-field
// tangents scaled by (width + 2g) / width and (height + 2g) / height, so extended pixel
// (x + g, y + g) is view's pixel (x, y) (its ray up to the tangents' rounding). The AO guard band.
View extend_view(const View& view, int g);
}  // namespace obscura
