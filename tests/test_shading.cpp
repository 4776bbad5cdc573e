// Blinn-Phong against hand-computed values, and the cases where a naive implementation breaks.
#include <cmath>

#include "shading/shading.h"
#include "test_support.h"

using namespace obscura;

namespace {
ShadingLight point_light(vec3 position, vec3 radiance, float range = 0.0f) {
    ShadingLight l;
    l.type = LightType::Point;
    l.position = position;
    l.radiance = radiance;
    l.range = range;
    return l;
}
SurfacePoint floor_point(vec3 p) {
    SurfacePoint s;
    s.position = p;
    s.normal = vec3(0, 1, 0);
    s.diffuse = vec3(0.5f, 0.25f, 1.0f);
    s.specular = vec3(0.2f);
    s.shininess = 8.0f;
    return s;
}
bool finite(const ShadingTerms& t) {
    return all_finite(t.ambient) && all_finite(t.diffuse) && all_finite(t.specular);
}
}  // namespace

TEST(BlinnPhong, PointLightOverheadMatchesHandComputation) {
    // Eye at the origin (camera-relative space), surface point 2 units below... the eye is at
    // (0,0,0), point at (0,-2,-2): v = (0, 1, 1)/sqrt2. Light 3 units above the point.
    SurfacePoint s = floor_point(vec3(0, -2, -2));
    std::vector<ShadingLight> lights = {point_light(vec3(0, 1, -2), vec3(9.0f))};
    ShadingTerms t = shade_blinn_phong(s, vec3(0.1f), 0.25f, lights);
    // Ambient: k_a L_a (1 - O) with k_a = k_d.
    EXPECT_FLOAT_EQ(t.ambient.x, 0.5f * 0.1f * 0.75f);
    EXPECT_FLOAT_EQ(t.ambient.z, 1.0f * 0.1f * 0.75f);
    // Diffuse: l = (0,1,0), l.n = 1, L = 9 / 3^2 = 1.
    EXPECT_NEAR(t.diffuse.x, 0.5f, 1e-6f);
    EXPECT_NEAR(t.diffuse.y, 0.25f, 1e-6f);
    // Specular: h = normalize(l + v) = normalize(0, 1 + 1/sqrt2, 1/sqrt2); (h.n)^8 * k_s * L.
    double vy = 1.0 / std::sqrt(2.0), hy = 1.0 + vy, hz = vy;
    double hn = hy / std::sqrt(hy * hy + hz * hz);
    EXPECT_NEAR(t.specular.x, 0.2 * std::pow(hn, 8.0), 1e-6);
}

TEST(BlinnPhong, DirectionalLightAtAnAngleAndFromBehind) {
    SurfacePoint s = floor_point(vec3(0, -1, -3));
    ShadingLight sun;
    sun.type = LightType::Directional;
    sun.radiance = vec3(2.0f);
    sun.to_light = glm::normalize(vec3(1, 1, 0));
    ShadingTerms t = shade_blinn_phong(s, vec3(0.0f), 0.0f, {sun});
    EXPECT_NEAR(t.diffuse.x, 0.5f * 2.0f * std::sqrt(0.5f), 1e-6f);
    sun.to_light = vec3(0, -1, 0);  // below the surface: no light
    t = shade_blinn_phong(s, vec3(0.0f), 0.0f, {sun});
    EXPECT_EQ(t.diffuse, vec3(0.0f));
    EXPECT_EQ(t.specular, vec3(0.0f));
}

TEST(BlinnPhong, RangeWindowReachesExactlyZeroAtTheRange) {
    ShadingLight l = point_light(vec3(0), vec3(1.0f), 4.0f);
    EXPECT_EQ(light_attenuation(l, 4.0f, vec3(0, 1, 0)), 0.0f);
    // (1 - (2/4)^4)^2 / 2^2
    EXPECT_NEAR(light_attenuation(l, 2.0f, vec3(0, 1, 0)), std::pow(1.0f - 1.0f / 16.0f, 2.0f) / 4.0f, 1e-7f);
    SurfacePoint s = floor_point(vec3(0, -5, 0));
    EXPECT_EQ(shade_blinn_phong(s, vec3(0), 0, {l}).diffuse, vec3(0.0f));
}

TEST(BlinnPhong, SpotConeFallsOffBetweenInnerAndOuter) {
    ShadingLight spot = point_light(vec3(0), vec3(1.0f));
    spot.type = LightType::Spot;
    spot.spot_direction = vec3(0, -1, 0);
    spot.cos_inner = std::cos(0.2f);
    spot.cos_outer = std::cos(0.4f);
    vec3 inside = glm::normalize(vec3(0, 1, 0));  // l points from the surface to the light
    EXPECT_NEAR(light_attenuation(spot, 1.0f, inside), 1.0f, 1e-6f);
    vec3 outside = glm::normalize(vec3(std::sin(0.5f), std::cos(0.5f), 0));
    EXPECT_EQ(light_attenuation(spot, 1.0f, outside), 0.0f);
    float mid_angle = 0.3f;
    vec3 mid(std::sin(mid_angle), std::cos(mid_angle), 0);
    float t = (std::cos(mid_angle) - spot.cos_outer) / (spot.cos_inner - spot.cos_outer);
    EXPECT_NEAR(light_attenuation(spot, 1.0f, mid), t * t, 1e-5f);
}

// Hard cases: every output finite and non-negative.
TEST(BlinnPhongStability, LightAtTheShadedPoint) {
    SurfacePoint s = floor_point(vec3(1, -1, -1));
    ShadingTerms t = shade_blinn_phong(s, vec3(0.1f), 0.0f, {point_light(s.position, vec3(5.0f))});
    EXPECT_TRUE(finite(t));
    EXPECT_EQ(t.diffuse, vec3(0.0f));
}

TEST(BlinnPhongStability, ZeroHalfVector) {
    // l = -v: the light is exactly opposite the eye as seen from the point.
    SurfacePoint s = floor_point(vec3(0, -1, 0));
    s.normal = glm::normalize(vec3(0, 1, 0));
    ShadingLight l;
    l.type = LightType::Directional;
    l.radiance = vec3(1.0f);
    l.to_light = vec3(0, -1, 0);  // v = (0, 1, 0), so l = -v
    s.normal = vec3(0, -1, 0);    // facing the light so l.n > 0
    ShadingTerms t = shade_blinn_phong(s, vec3(0), 0, {l});
    EXPECT_TRUE(finite(t));
    EXPECT_EQ(t.specular, vec3(0.0f));
}

TEST(BlinnPhongStability, ExtremeShininessAndBadNormals) {
    std::vector<ShadingLight> lights = {point_light(vec3(0, 2, -2), vec3(3.0f))};
    for (float shininess : {0.0f, 1.0f, 10000.0f, 1e30f, NAN, -5.0f}) {
        SurfacePoint s = floor_point(vec3(0, -1, -2));
        s.shininess = shininess;
        ShadingTerms t = shade_blinn_phong(s, vec3(0.2f), 0.5f, lights);
        EXPECT_TRUE(finite(t)) << shininess;
        EXPECT_GE(t.specular.x, 0.0f);
    }
    for (vec3 n : {vec3(0.0f), vec3(NAN, 0, 0), vec3(INFINITY, 1, 0), vec3(1e-30f)}) {
        SurfacePoint s = floor_point(vec3(0, -1, -2));
        s.normal = n;
        EXPECT_TRUE(finite(shade_blinn_phong(s, vec3(0.2f), NAN, lights)));
    }
}

TEST(Tonemap, MonotoneAndInRange) {
    float prev = 0.0f;
    for (float x = 0.0f; x < 100.0f; x += 0.05f) {
        float y = tonemap_to_display(x);
        EXPECT_GE(y, prev);
        EXPECT_LE(y, 1.0f);
        prev = y;
    }
    EXPECT_EQ(tonemap_to_display(NAN), 0.0f);
    EXPECT_EQ(tonemap_to_display(INFINITY), 1.0f);
}
