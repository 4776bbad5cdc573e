// Blinn-Phong against hand-computed values, and the cases where a naive implementation breaks.
#include <cmath>
#include <cstring>
#include <limits>

#include "core/random.h"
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

// The specular power against the double-precision std::pow, in units of the float spacing at the
// exact result (2^-149 below the normal range): over (0, 1] densely (every 2^-10 octave step
// from 2^-149 up, and the 4,096 floats just below 1, where (h.n)^alpha lives for large alpha),
// for exponents from 1/2 to 5000 (alpha 1 to 10,000).
TEST(SpecularPow, WithinOneUlpOfTheExactPower) {
    auto ulp_at = [](double r) {
        if (r < 0x1p-126) return 0x1p-149;
        return std::ldexp(1.0, std::ilogb(r) - 23);
    };
    std::vector<float> xs;
    for (int k = -149 * 1024; k <= 0; ++k) xs.push_back(float(std::exp2(double(k) / 1024.0)));
    for (int k = 1; k <= 4096; ++k) xs.push_back(1.0f - float(k) * 0x1p-24f);
    xs.push_back(std::numeric_limits<float>::denorm_min());
    xs.push_back(1e-40f);
    xs.push_back(1.0f + 0x1p-23f);  // (h.n)^2 / |h|^2 may round a few ulp above 1
    std::vector<float> es = {0.5f, 1.0f, 1.5f, 2.0f, 4.0f, 8.0f, 16.5f, 64.0f, 100.0f, 500.0f, 1234.5f, 5000.0f};
    for (int k = 0; k < 64; ++k) es.push_back(0.5f + 4999.5f * random01(uint32_t(k), 0, 0, 7));
    double worst = 0.0;
    float worst_x = 0, worst_e = 0;
    for (float e : es)
        for (float x : xs) {
            double exact = std::pow(double(x), double(e));
            float got = specular_pow(x, e);
            ASSERT_TRUE(std::isfinite(got)) << x << "^" << e;
            double err = std::abs(double(got) - exact) / ulp_at(exact);
            if (err > worst) {
                worst = err;
                worst_x = x;
                worst_e = e;
            }
        }
    EXPECT_LE(worst, 1.0) << "at x = " << worst_x << ", e = " << worst_e;
    EXPECT_EQ(specular_pow(0.0f, 1.0f), 0.0f);
    EXPECT_EQ(specular_pow(1.0f, 5000.0f), 1.0f);
}

namespace {
SurfacePoint random_point(uint32_t k) {
    auto r = [&](int c) { return random01(k, uint32_t(c), 0, 11); };
    SurfacePoint s;
    s.position = vec3(r(0) * 4 - 2, r(1) * 4 - 2, -1 - r(2) * 4);
    s.normal = glm::normalize(vec3(r(3) - 0.5f, r(4) - 0.2f, r(5) - 0.5f));
    s.diffuse = vec3(r(6), r(7), r(8));
    s.specular = vec3(r(9));
    s.shininess = 1.0f + r(10) * 300.0f;
    if (k % 7 == 3) s.normal = vec3(0.0f);      // a bad normal among them
    if (k % 11 == 5) s.shininess = 10000.0f;
    return s;
}
std::vector<ShadingLight> mixed_lights() {
    std::vector<ShadingLight> lights;
    for (uint32_t k = 0; k < 12; ++k) {
        auto r = [&](int c) { return random01(k, uint32_t(c), 0, 13); };
        ShadingLight l = point_light(vec3(r(0) * 6 - 3, r(1) * 6 - 3, -r(2) * 6), vec3(r(3), r(4), r(5)) * 5.0f,
                                     k % 3 == 0 ? 0.0f : 1.0f + r(6) * 4.0f);
        if (k % 4 == 1) {
            l.type = LightType::Spot;
            l.spot_direction = glm::normalize(vec3(r(7) - 0.5f, -1.0f, r(8) - 0.5f));
            l.cos_inner = std::cos(0.3f);
            l.cos_outer = std::cos(0.6f);
        }
        if (k == 6) {
            l.type = LightType::Directional;
            l.to_light = glm::normalize(vec3(0.3f, 1.0f, 0.2f));
        }
        lights.push_back(l);
    }
    return lights;
}
bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

// Eight points shaded together, with different light lists per lane (as clustered culling gives
// neighbouring pixels), give each point exactly the bits it gets alone: what makes forward ==
// deferred and a pixel's colour independent of the batch it is shaded in.
TEST(ShadeLanes, EachLaneGivesTheBitsOfThePointShadedAlone) {
    const std::vector<ShadingLight> lights = mixed_lights();
    const std::vector<uint32_t> list_a = {0, 2, 3, 6, 7, 11}, list_b = {1, 2, 5, 6, 9}, list_c = {};
    const LightSubset subsets[4] = {LightSubset{}, LightSubset{list_a.data(), uint32_t(list_a.size()), false},
                                    LightSubset{list_b.data(), uint32_t(list_b.size()), false},
                                    LightSubset{list_c.data(), 0, false}};
    for (uint32_t batch = 0; batch < 64; ++batch) {
        SurfaceLanes in{};
        SurfacePoint points[kShadeLanes];
        float occ[kShadeLanes];
        LightSubset sub[kShadeLanes];
        for (int j = 0; j < kShadeLanes; ++j) {
            points[j] = random_point(batch * 8u + uint32_t(j));
            occ[j] = random01(batch, uint32_t(j), 0, 17);
            sub[j] = subsets[batch % 2 ? (batch / 2 + uint32_t(j)) % 4 : batch / 2 % 4];  // mixed, or shared
            in.set(j, points[j], occ[j], sub[j]);
        }
        const uint32_t active = batch % 5 == 4 ? 0x5Bu : 0xFFu;
        float colour[3][kShadeLanes] = {};
        shade_lanes(in, active, vec3(0.1f), lights, ShadingFlags{}, colour);
        for (int j = 0; j < kShadeLanes; ++j) {
            vec3 alone = shaded_colour(shade_blinn_phong(points[j], vec3(0.1f), occ[j], lights, ShadingFlags{}, sub[j]));
            for (int c = 0; c < 3; ++c) {
                if ((active >> j) & 1u)
                    EXPECT_TRUE(same_bits(colour[c][j], alone[c])) << "batch " << batch << " lane " << j;
                else
                    EXPECT_EQ(colour[c][j], 0.0f) << "inactive lanes are left alone";
            }
        }
    }
}

// A light list that omits lights out of range gives the bits of the full loop.
TEST(ShadeLanes, OmittingLightsOutOfRangeChangesNoBit) {
    const std::vector<ShadingLight> lights = mixed_lights();
    for (uint32_t k = 0; k < 256; ++k) {
        SurfacePoint s = random_point(k);
        std::vector<uint32_t> reach;
        for (uint32_t li = 0; li < lights.size(); ++li) {
            const ShadingLight& l = lights[li];
            if (l.type == LightType::Directional || l.range == 0.0f ||
                glm::length(l.position - s.position) < l.range * 1.001f)
                reach.push_back(li);
        }
        vec3 all = shaded_colour(shade_blinn_phong(s, vec3(0.2f), 0.0f, lights));
        vec3 culled = shaded_colour(shade_blinn_phong(s, vec3(0.2f), 0.0f, lights, ShadingFlags{},
                                                      LightSubset{reach.data(), uint32_t(reach.size()), false}));
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(same_bits(all[c], culled[c])) << k;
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
