// KHR_lights_punctual import: a glTF the test writes, with a point, a spot and a directional light
// and one with every property left at its default, read back exactly as the extension defines
// them (color default [1,1,1], intensity 1 in candela or lux, range undefined = infinite, spot
// innerConeAngle 0 and outerConeAngle pi/4; the light shines along its node's local -Z, placed
// at the node's world origin, and only the rotation orients it: a scaled node does not tilt it).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "scene/scene.h"
#include "shading/shading.h"
#include "rasterizer/view.h"

namespace fs = std::filesystem;
using namespace obscura;

namespace {

struct Quat { double x, y, z, w; };
Quat axis_angle(double ax, double ay, double az, double angle) {
    const double n = std::sqrt(ax * ax + ay * ay + az * az), s = std::sin(angle / 2);
    return {ax / n * s, ay / n * s, az / n * s, std::cos(angle / 2)};
}
Quat mul(Quat a, Quat b) {
    return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}
dvec3 rotate(Quat q, dvec3 v) {
    const Quat r = mul(mul(q, Quat{v.x, v.y, v.z, 0}), Quat{-q.x, -q.y, -q.z, q.w});
    return {r.x, r.y, r.z};
}
std::string num(double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}
std::string arr(dvec3 v) { return "[" + num(v.x) + "," + num(v.y) + "," + num(v.z) + "]"; }
std::string arr(Quat q) { return "[" + num(q.x) + "," + num(q.y) + "," + num(q.z) + "," + num(q.w) + "]"; }

// The spot hangs under a rotated, uniformly scaled, translated parent; its own node is rotated
// and scaled non-uniformly, so its world matrix's columns are scaled by (2, 0.5, 3) times the
// parent's 1.5: only the rotations may orient the light.
const Quat kParentRotation = axis_angle(0.3, 1, -0.2, 0.9);
const Quat kSpotRotation = axis_angle(1, 0.4, 0.1, -0.7);
const Quat kSunRotation = axis_angle(-1, 0.2, 0.5, 1.1);
const dvec3 kParentTranslation{4, -1, 2.5}, kSpotTranslation{0.5, 1.25, -2};
const double kParentScale = 1.5;

std::string lights_gltf() {
    std::ostringstream s;
    s << R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],)"
      << R"("extensions":{"KHR_lights_punctual":{"lights":[)"
      << R"({"type":"point","name":"bulb","color":[0.9,0.5,0.25],"intensity":12.5,"range":7.5},)"
      << R"({"type":"spot","color":[0.2,0.4,1.0],"intensity":40,"spot":{"innerConeAngle":0.3,"outerConeAngle":0.6}},)"
      << R"({"type":"directional","intensity":3.25},)"
      << R"({"type":"spot","spot":{}}]}},)"
      << R"("scene":0,"scenes":[{"nodes":[0,2,3]}],"nodes":[)"
      << R"({"translation":[1,2,3],"extensions":{"KHR_lights_punctual":{"light":0}},"children":[1]},)"
      << R"({"translation":[0,0,0]},)"  // a plain child: the hierarchy is walked, nothing added
      << R"({"translation":)" << arr(kParentTranslation) << R"(,"rotation":)" << arr(kParentRotation) << R"(,"scale":[)"
      << num(kParentScale) << "," << num(kParentScale) << "," << num(kParentScale) << R"(],"children":[4]},)"
      << R"({"rotation":)" << arr(kSunRotation) << R"(,"scale":[5,1,0.25],"extensions":{"KHR_lights_punctual":{"light":2}},"children":[5]},)"
      << R"({"translation":)" << arr(kSpotTranslation) << R"(,"rotation":)" << arr(kSpotRotation)
      << R"(,"scale":[2,0.5,3],"extensions":{"KHR_lights_punctual":{"light":1}}},)"
      << R"({"extensions":{"KHR_lights_punctual":{"light":3}}}]})";
    return s.str();
}

void expect_direction(vec3 got, dvec3 want, const char* what) {
    EXPECT_NEAR(glm::length(got), 1.0, 1e-6) << what;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-6) << what << " component " << c;
}

}  // namespace

TEST(Lights, PunctualLightsReadBackAsTheExtensionDefinesThem) {
    const fs::path dir = fs::temp_directory_path() / ("obscura_lights_test_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir);
    const fs::path file = dir / "lights.gltf";
    std::ofstream(file) << lights_gltf();
    const Scene scene = load_scene(file.string());
    // Scene order is node traversal order: node 0 (light 0), node 4 under node 2 (light 1),
    // node 3 (light 2), its child node 5 (light 3).
    ASSERT_EQ(scene.lights.size(), 4u);

    const Light& point = scene.lights[0];
    EXPECT_EQ(point.type, LightType::Point);
    EXPECT_EQ(point.color, vec3(0.9f, 0.5f, 0.25f));
    EXPECT_EQ(point.intensity, 12.5f);
    EXPECT_EQ(point.range, 7.5f);
    EXPECT_EQ(point.position, dvec3(1, 2, 3));

    // The sun: rotation only (its node's scale (5, 1, 0.25) must not tilt it), 3.25 lux, white.
    const Light& sun = scene.lights[2];
    EXPECT_EQ(sun.type, LightType::Directional);
    EXPECT_EQ(sun.color, vec3(1.0f));
    EXPECT_EQ(sun.intensity, 3.25f);
    EXPECT_EQ(sun.range, 0.0f);  // undefined: infinite
    expect_direction(sun.direction, rotate(kSunRotation, dvec3(0, 0, -1)), "directional");

    // A spot with every property at its default, under the sun's node: it inherits the
    // rotation (the scale again must not matter).
    const Light& plain = scene.lights[3];
    EXPECT_EQ(plain.type, LightType::Spot);
    EXPECT_EQ(plain.color, vec3(1.0f));
    EXPECT_EQ(plain.intensity, 1.0f);
    EXPECT_EQ(plain.range, 0.0f);
    EXPECT_EQ(plain.inner_cone, 0.0f);
    EXPECT_EQ(plain.outer_cone, float(std::acos(-1.0) / 4));
    expect_direction(plain.direction, rotate(kSunRotation, dvec3(0, 0, -1)), "default spot");

    // The spot on the rotated, scaled node: position = parent T + parent R (parent s x child T);
    // direction = (parent R x child R) applied to -Z.
    const Light& spot = scene.lights[1];
    EXPECT_EQ(spot.type, LightType::Spot);
    EXPECT_EQ(spot.color, vec3(0.2f, 0.4f, 1.0f));
    EXPECT_EQ(spot.intensity, 40.0f);
    EXPECT_EQ(spot.range, 0.0f);
    EXPECT_EQ(spot.inner_cone, 0.3f);
    EXPECT_EQ(spot.outer_cone, 0.6f);
    const dvec3 want_position = kParentTranslation + rotate(kParentRotation, kSpotTranslation * kParentScale);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(spot.position[c], want_position[c], 1e-12) << "spot position " << c;
    expect_direction(spot.direction, rotate(mul(kParentRotation, kSpotRotation), dvec3(0, 0, -1)), "spot on a scaled node");

    // What shading prepares from it: the cone's cosines and the radiance colour x intensity.
    View view;
    const std::vector<ShadingLight> prepared = prepare_lights(scene.lights, view);
    ASSERT_EQ(prepared.size(), 4u);
    EXPECT_EQ(prepared[1].cos_inner, std::cos(0.3f));
    EXPECT_EQ(prepared[1].cos_outer, std::cos(0.6f));
    EXPECT_EQ(prepared[1].radiance, vec3(0.2f, 0.4f, 1.0f) * 40.0f);
    EXPECT_EQ(prepared[0].range, 7.5f);
    fs::remove_all(dir);
}
