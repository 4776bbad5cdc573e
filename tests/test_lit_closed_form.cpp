// The lit image against the Blinn-Phong formula, computed here in double from the light's
// parameters as glTF states them (KHR_lights_punctual: candela with inverse-square falloff, lux,
// the smooth cone), the material, the shaded position and normal, and the camera position:
//
//   L = k_a L_a + sum over lights of [k_d (l.n) L_i + k_s (h.n)^alpha L_i], k_a = k_d,
//   L_i = colour x intensity x (1/d^2 for point and spot) x (spot: t^2,
//         t = clamp((cos angle to axis - cos outer) / (cos inner - cos outer), 0, 1)),
//
// with the diffuse and specular terms present where l.n > 0 (and the specular where h.n > 0).
// The shaded position is the one the shader reconstructs from the Z plane at the pixel centre
// (docs/materials.md, "Shading"): the test rebuilds it with the same stated formula and shades
// it independently. A tessellated plane under a point light, a spot whose cone edge crosses the
// frame, and a directional light; every covered pixel of the beauty image (the linear image
// beauty.exr holds, before the display transform) must match to a relative 1e-6.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "frame/frame.h"
#include "scene/scene.h"

using namespace obscura;

namespace {

constexpr int kWidth = 160, kHeight = 120;
const vec3 kDiffuse(0.6f, 0.5f, 0.4f), kSpecular(0.25f, 0.3f, 0.35f);
const float kShininess = 6.0f, kAmbient = 0.1f;

// A 16 x 16 grid of quads over [-4, 4]^2 on the floor (y = 0), normal +y.
Scene floor_scene() {
    Scene s;
    s.name = "lit closed form";
    Material m;
    m.diffuse = kDiffuse;
    m.specular = kSpecular;
    m.shininess = kShininess;
    s.materials.push_back(m);
    const int n = 16;
    std::vector<dvec3> pos;
    std::vector<vec3> nrm;
    std::vector<uint32_t> idx;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            pos.push_back(dvec3(-4.0 + 8.0 * i / n, 0.0, -4.0 + 8.0 * j / n));
            nrm.push_back(vec3(0, 1, 0));
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
            idx.insert(idx.end(), {a, c, b, b, c, d});  // counter-clockwise seen from above (+y)
        }
    append_mesh(s, pos, nrm, {}, idx, 0, 0);
    Camera cam;
    cam.position = dvec3(0.3, 3.0, 5.0);
    cam.forward = glm::normalize(vec3(dvec3(0, 0, -0.5) - cam.position));
    cam.up = glm::normalize(vec3(0, 1, 0) - glm::dot(vec3(0, 1, 0), cam.forward) * cam.forward);
    cam.right = glm::cross(cam.forward, cam.up);
    cam.yfov = 0.9f;
    s.cameras.push_back(cam);
    return s;
}

// Blinn-Phong at camera-relative point p (double) with normal n, for the light as glTF gives it.
dvec3 expected_radiance(const Light& light, const dvec3& eye, const dvec3& p_rel, const dvec3& n) {
    dvec3 l;
    double attenuation = 1.0;
    if (light.type == LightType::Directional) {
        l = -glm::normalize(dvec3(light.direction));
    } else {
        const dvec3 to = (light.position - eye) - p_rel;
        const double d2 = glm::dot(to, to);
        l = to / std::sqrt(d2);
        attenuation = 1.0 / d2;
        if (light.type == LightType::Spot) {
            const double cd = glm::dot(glm::normalize(dvec3(light.direction)), -l);
            const double ci = std::cos(double(light.inner_cone)), co = std::cos(double(light.outer_cone));
            const double t = std::clamp((cd - co) / (ci - co), 0.0, 1.0);
            attenuation *= t * t;
        }
    }
    const double ndotl = glm::dot(n, l);
    dvec3 out(double(kAmbient) * dvec3(kDiffuse));
    if (ndotl <= 0.0) return out;
    const dvec3 li = dvec3(light.color) * double(light.intensity) * attenuation;
    out += dvec3(kDiffuse) * ndotl * li;
    const dvec3 v = glm::normalize(-p_rel);
    const dvec3 h = glm::normalize(l + v);
    const double nh = glm::dot(n, h);
    if (nh > 0.0) out += dvec3(kSpecular) * std::pow(nh, double(kShininess)) * li;
    return out;
}

// Renders the floor under one light and compares every covered pixel; returns how many pixels
// the light reaches (l.n > 0 and, for a spot, inside the outer cone) and how many it does not.
void check_light(const Light& light, const char* what, int& reached, int& unreached) {
    Scene scene = floor_scene();
    scene.lights = {light};
    FrameSettings s;
    s.width = kWidth;
    s.height = kHeight;
    s.camera = 0;
    s.ambient = vec3(kAmbient);
    s.default_light = false;
    s.buffers = {"Z"};
    Frame f(scene, s);
    f.render();
    const View& view = f.view;
    // The view is the camera's: the test checks the numbers it then uses.
    ASSERT_EQ(view.tan_half_y, std::tan(0.5f * scene.cameras[0].yfov));
    ASSERT_EQ(view.tan_half_x, view.tan_half_y * float(kWidth) / float(kHeight));
    ASSERT_EQ(view.eye, scene.cameras[0].position);
    int covered = 0, worst_x = -1, worst_y = -1;
    double worst = 0.0;
    reached = unreached = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const size_t i = size_t(y) * kWidth + size_t(x);
            const float z = f.gb.depth.data[i];
            if (!(z < view.zfar)) continue;  // background
            ++covered;
            // The stated reconstruction: View::unproject at the pixel centre and depth Z, in float,
            // then the camera basis (camera-relative).
            const float px = float(x) + 0.5f, py = float(y) + 0.5f;
            const float vx = (px / float(kWidth) * 2.0f - 1.0f) * view.tan_half_x * z;
            const float vy = (1.0f - py / float(kHeight) * 2.0f) * view.tan_half_y * z;
            dvec3 p_rel;
            for (int c = 0; c < 3; ++c) p_rel[c] = double(view.right[c] * vx + view.up[c] * vy + view.forward[c] * z);
            const dvec3 want = expected_radiance(light, view.eye, p_rel, dvec3(0, 1, 0));
            const bool lit = !(want == dvec3(double(kAmbient) * dvec3(kDiffuse)));
            (lit ? reached : unreached)++;
            for (int c = 0; c < 3; ++c) {
                const double got = f.beauty[c].data[i];
                const double rel = std::abs(got - want[c]) / want[c];
                if (rel > worst) {
                    worst = rel;
                    worst_x = x;
                    worst_y = y;
                }
            }
        }
    std::printf("%s: %d covered pixels (%d lit, %d not), worst relative difference %.3g at (%d, %d)\n", what, covered, reached,
                unreached, worst, worst_x, worst_y);
    EXPECT_GT(covered, kWidth * kHeight / 4) << what;
    EXPECT_LE(worst, 1e-6) << what << " at pixel (" << worst_x << ", " << worst_y << ")";
}

}  // namespace

TEST(LitClosedForm, PointLightOverATessellatedPlane) {
    Light l;
    l.type = LightType::Point;
    l.color = vec3(1.0f, 0.9f, 0.8f);
    l.intensity = 6.0f;  // candela
    l.position = dvec3(0.5, 1.5, 0.8);
    int reached, unreached;
    check_light(l, "point", reached, unreached);
    EXPECT_GT(reached, 1000);
}

TEST(LitClosedForm, SpotLightWhoseConeEdgeCrossesTheFrame) {
    Light l;
    l.type = LightType::Spot;
    l.color = vec3(0.9f, 1.0f, 0.7f);
    // The cone factor t^2 is ill-conditioned in float near the edge: cos(angle) carries an
    // absolute error of about 1e-7 (the float light position and unit vector), which moves t by
    // dt = 1e-7 / (cos inner - cos outer). With S the spot's full-cone term and A the ambient
    // term, the relative error of S t^2 + A peaks at t = sqrt(A / S), at dt sqrt(S / A). The
    // cone (span cos 0.1 - cos 0.9 = 0.373) and a 1 cd spot over ambient 0.1 (S / A about 1)
    // keep that under 1e-6 (measured: dt = 6.8e-7; 1.0e-6 with 2 cd, 1.5e-6 with a span of 0.215);
    // a brighter spot over less ambient would exceed it by float alone, not by a wrong formula.
    l.intensity = 1.0f;
    l.position = dvec3(0.2, 2.5, 0.0);
    l.direction = glm::normalize(vec3(0.2f, -1.0f, 0.1f));
    l.inner_cone = 0.1f;
    l.outer_cone = 0.9f;
    int reached, unreached;
    check_light(l, "spot", reached, unreached);
    // The cone's edge is inside the frame: pixels on both sides of it.
    EXPECT_GT(reached, 1000);
    EXPECT_GT(unreached, 1000);
}

TEST(LitClosedForm, DirectionalLight) {
    Light l;
    l.type = LightType::Directional;
    l.color = vec3(1.0f, 0.95f, 0.9f);
    l.intensity = 2.0f;  // lux
    l.direction = glm::normalize(vec3(-0.3f, -1.0f, -0.5f));
    int reached, unreached;
    check_light(l, "directional", reached, unreached);
    EXPECT_GT(reached, 1000);
}
