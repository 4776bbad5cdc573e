// Screen-space AO against closed forms on real geometry through the whole pipeline: builtin:wall,
// builtin:ceiling and builtin:plane rasterized by Frame (settings.ao, buffers {"AO", "P", "N"}),
// the G-buffer's own positions picking each floor pixel's distance h from the occluder. Unlike
// tests/test_ssao.cpp (ray-cast G-buffers, exact to float rounding) the depth and normals here come
// from the rasterizer and the G-buffer resolve, so this checks that the estimators hold up on
// rasterized depth (interpolation rounding, near/far planes, the scene's own camera).
//
// What screen space sees (the depth plane is a heightfield from the eye):
//  * builtin:wall (floor z >= 0 in front of a wall at z = 0, H = 100, the camera in front of it):
//    the wall face is on screen, so a floor point at distance h sees it; with limit d,
//    O = (acos c - c sqrt(1 - c^2)) / pi, c = h / d. Only gtao estimates the cosine integral
//    (tested); the others estimate other quantities (test_ssao.cpp's file comment): occlusion
//    must appear near the wall, values printed.
//  * builtin:ceiling (floor and ceiling h apart, the camera between them looking forward and down):
//    O = max(0, 1 - h^2/d^2). Screen space sees only the part of the ceiling in front of the camera,
//    and from the floor point the ceiling pixels lie on the screen's upper side only, so each slice
//    gets one of its two horizons at most: every method reads far below the closed form. Checked
//    as a documented limitation (below the closed form, finite, in range), values printed.
//  * builtin:plane: an open floor, O = 0 exactly for hemisphere, hbao, gtao, ssdo (tangent-plane
//    tests with ssao_internal.h's kPlaneTol); crytek below a small bound.
// Every frame also checks: no NaN/Inf in any AO plane (FrameSettings::check_finite), O in [0, 1],
// background pixels 0.
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "frame/frame.h"
#include "scene/scene.h"
#include "ao_test_support.h"
#include "test_support.h"

using namespace obscura;

namespace {
const auto& kScreenSpace = obscura::testing::kScreenSpaceMethods;

std::unique_ptr<Frame> render_ao(const Scene& scene, AoMethod m, int samples, float radius, int w = 320, int h = 240) {
    FrameSettings s;
    s.width = w;
    s.height = h;
    s.ao.method = m;
    s.ao.samples = samples;
    s.ao.radius = radius;
    s.buffers = {"AO", "P", "N"};
    s.check_finite = true;
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}

// O in [0, 1] everywhere, 0 on background pixels (screen edges and sky included).
void expect_sane(const Frame& f, const char* what) {
    size_t bad = 0, bg = 0;
    for (size_t i = 0; i < f.ao.ao.data.size(); ++i) {
        const float v = f.ao.ao.data[i];
        bad += v >= 0.f && v <= 1.f ? 0 : 1;
        bg += !f.gb.covered(i) && v != 0.f ? 1 : 0;
    }
    EXPECT_EQ(bad, 0u) << what;
    EXPECT_EQ(bg, 0u) << what;
}

struct Err { double mean = 0, mean_abs = 0, ref = 0; size_t n = 0; };
}  // namespace

// Wall, d = 1: floor pixels with 0.05 <= h <= 0.95 and |x| <= 2, the blurred AO plane (what shading
// reads). gtao mean |error| measured (printed): 0.034 at 16 samples, 0.024 at 64, a bias (O low, the
// horizon step); tolerances 0.045 and 0.03, as for the ray-cast wall in test_ssao.cpp. Measured
// ceiling case (16 samples, closed form 0.75): gtao 0.13, hbao 0.05, the point kernels below 0.015.
TEST(AoPipeline, WallClosedForm) {
    const Scene scene = load_scene("builtin:wall?H=100&size=50");
    const float d = 1.0f;
    for (AoMethod m : kScreenSpace)
        for (int n : {16, 64}) {
            auto f = render_ao(scene, m, n, d);
            expect_sane(*f, ao_method_name(m));
            const GBuffer& gb = f->gb;
            Err e;
            for (size_t i = 0; i < gb.depth.data.size(); ++i) {
                if (!gb.covered(i) || gb.normal[1].data[i] < 0.9999f) continue;  // floor only
                const double hd = gb.position[2].data[i], x = gb.position[0].data[i];
                if (hd < 0.05 * d || hd > 0.95 * d || std::abs(x) > 2.0) continue;
                const double ref = obscura::testing::wall_occlusion(hd, d);
                const double err = double(f->ao.ao.data[i]) - ref;
                e.mean += err; e.mean_abs += std::abs(err); e.ref += ref; ++e.n;
            }
            ASSERT_GT(e.n, 1000u) << ao_method_name(m);
            e.mean /= double(e.n); e.mean_abs /= double(e.n); e.ref /= double(e.n);
            std::printf("pipeline wall d=1 %-10s N=%2d: bias %+.4f mae %.4f (closed-form mean %.3f, %zu px)\n", ao_method_name(m), n,
                        e.mean, e.mean_abs, e.ref, e.n);
            if (m == AoMethod::Gtao) EXPECT_LT(e.mean_abs, n <= 16 ? 0.045 : 0.03) << n;
            else EXPECT_GT(e.mean + e.ref, 0.05 * e.ref) << ao_method_name(m);  // occlusion appears near the wall
        }
}

// Ceiling h = 1, d = 2: the closed form is 0.75 on every floor point; screen space misses most of it.
TEST(AoPipeline, CeilingIsMostlyInvisibleToScreenSpace) {
    const Scene scene = load_scene("builtin:ceiling?h=1&size=50");
    const double d = 2.0, exact = 1.0 - 1.0 / (d * d);
    for (AoMethod m : kScreenSpace) {
        auto f = render_ao(scene, m, 16, float(d));
        expect_sane(*f, ao_method_name(m));
        const GBuffer& gb = f->gb;
        double sum = 0;
        size_t n = 0;
        for (size_t i = 0; i < gb.depth.data.size(); ++i)
            if (gb.covered(i) && gb.normal[1].data[i] > 0.9999f && gb.position[1].data[i] < 1e-3f) { sum += f->ao.ao.data[i]; ++n; }
        ASSERT_GT(n, 1000u);
        std::printf("pipeline ceiling h=1 d=2 %-10s: mean O on the floor %.4f (closed form %.2f)\n", ao_method_name(m), sum / double(n), exact);
        EXPECT_LT(sum / double(n), 0.5 * exact) << ao_method_name(m);
    }
}

// Open floor: exactly 0 for the tangent-plane methods; crytek (depth test without normals) mean
// below 0.02 and max below 0.1, as in test_ssao.cpp.
TEST(AoPipeline, OpenPlaneReadsZero) {
    const Scene scene = load_scene("builtin:plane?size=100");
    for (AoMethod m : kScreenSpace) {
        auto f = render_ao(scene, m, 16, 0.5f);
        expect_sane(*f, ao_method_name(m));
        double sum = 0, mx = 0;
        size_t n = 0;
        for (size_t i = 0; i < f->gb.depth.data.size(); ++i)
            if (f->gb.covered(i)) {
                sum += f->ao.ao.data[i]; mx = std::max({mx, double(f->ao.ao.data[i]), double(f->ao.ao_raw.data[i])}); ++n;
            }
        ASSERT_GT(n, 1000u);
        std::printf("pipeline plane %-10s: mean O %.6f max %.6f\n", ao_method_name(m), sum / double(n), mx);
        if (m == AoMethod::Crytek) {
            EXPECT_LT(sum / double(n), 0.02);
            EXPECT_LT(mx, 0.1);
        } else {
            EXPECT_EQ(mx, 0.0) << ao_method_name(m);
        }
    }
}
