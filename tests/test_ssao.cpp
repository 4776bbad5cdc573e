// Screen-space AO estimators against closed forms on synthetic G-buffers.
//
// Every G-buffer here is made by ray casting analytic geometry (planes, boxes, spheres) through the
// pixel centres of a View, in double, so depth and normals are exact to float rounding.
//
// What screen space can see: the depth buffer is a heightfield seen from the eye. Cases whose
// occluders are visible from the eye are testable: the open floor (O = 0), a
// floor point at distance h from a wall whose face the camera sees (O = (acos c - c sqrt(1-c^2))/pi,
// c = h/d). A ceiling over the floor point is not: from a camera below the ceiling looking down at
// the floor the ceiling is behind the camera, so every screen-space method reads ~0 instead of
// max(0, 1 - h^2/d^2) (checked below as a documented limitation). Only gtao estimates the cosine
// integral; hemisphere and crytek estimate an occluded volume fraction, hbao an attenuated solid
// angle and ssdo a point-sampled (distance lambda d < d) cosine visibility, so for them the wall
// case only checks that occlusion appears and stays in range; their errors are printed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <vector>

#include <cstring>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "core/error.h"
#include "gbuffer/gbuffer.h"
#include "ssao/ssao.h"
#include "ao_test_support.h"
#include "test_support.h"

namespace obscura {
namespace {

// The synthetic G-buffers (look_at, Prim, render, floor_plane) and the wall closed form.
using namespace obscura::testing;

struct AoRun {
    AoOutput out;
    AoStats stats;
};
AoRun run_ao(const Synthetic& s, AoMethod m, int samples, float radius, int blur = 2, bool with_direct = false,
             bool skip_planar = true) {
    AoSettings st;
    st.method = m; st.samples = samples; st.radius = radius; st.blur_radius = blur;
    st.skip_planar_tiles = skip_planar;
    AoInputs in;
    in.ambient = vec3(1.0f, 0.5f, 0.25f);
    if (with_direct)
        for (int c = 0; c < 3; ++c) in.direct_radiance[c] = &s.direct[c];
    AoRun r;
    compute_screen_space_ao(st, s.view, s.gb, in, r.out, r.stats);
    return r;
}

// Every value of every output plane finite and in [0, 1] (colour planes: finite, >= 0); background 0.
void expect_sane(const Synthetic& s, const AoRun& r, const char* what) {
    const GBuffer& gb = s.gb;
    size_t bad = 0, bg_nonzero = 0;
    for (size_t i = 0; i < gb.depth.data.size(); ++i) {
        for (const Plane<float>* p : {&r.out.ao, &r.out.ao_raw}) {
            float v = p->data[i];
            if (!(v >= 0.f && v <= 1.f)) ++bad;
            if (!gb.covered(i) && v != 0.f) ++bg_nonzero;
        }
        for (int c = 0; c < 3; ++c)
            for (const Plane<float>* p : {&r.out.ssdo_direct[c], &r.out.ssdo_indirect[c]})
                if (!p->empty() && !(std::isfinite(p->data[i]) && p->data[i] >= 0.f)) ++bad;
    }
    EXPECT_EQ(bad, 0u) << what;
    EXPECT_EQ(bg_nonzero, 0u) << what;
}

struct Stat { double mean = 0, max = 0, mean_abs = 0, rms = 0, ref = 0; size_t n = 0; };

const auto& kAll = kScreenSpaceMethods;

// ---- tests ------------------------------------------------------------------------------------
TEST(Ssao, ParseAndName) {
    for (AoMethod m : {AoMethod::None, AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao,
                       AoMethod::Ssdo, AoMethod::Raytraced, AoMethod::Hybrid})
        EXPECT_EQ(parse_ao_method(ao_method_name(m)), m);
    EXPECT_THROW(parse_ao_method("ssao2"), Error);
    try {
        parse_ao_method("bogus");
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("gtao"), std::string::npos);  // lists the valid names
    }
}

// The method families (ao_settings.h) against the lists they stand for: kAoMethods holds every
// method once, in the enum's order; is_screen_space is kScreenSpaceMethods; hybrid adds its gtao
// estimate to those; raytraced and hybrid trace rays.
TEST(Ssao, MethodFamilies) {
    for (size_t i = 0; i < std::size(kAoMethods); ++i) {
        const AoMethod m = kAoMethods[i];
        EXPECT_EQ(size_t(m), i);
        EXPECT_EQ(parse_ao_method(ao_method_name(m)), m);
        const bool listed = std::find(std::begin(kScreenSpaceMethods), std::end(kScreenSpaceMethods), m) != std::end(kScreenSpaceMethods);
        EXPECT_EQ(is_screen_space(m), listed) << ao_method_name(m);
        EXPECT_EQ(uses_screen_space_estimate(m), listed || m == AoMethod::Hybrid) << ao_method_name(m);
        EXPECT_EQ(traces_rays(m), m == AoMethod::Raytraced || m == AoMethod::Hybrid) << ao_method_name(m);
    }
    EXPECT_EQ(kAoMethods[std::size(kAoMethods) - 1], AoMethod::Hybrid);
}

TEST(Ssao, RejectsNonScreenSpaceMethods) {
    Synthetic s = render(look_at({0, 5, 0}, {0, 0, 0}, 32, 32, 60, {0, 0, -1}), {floor_plane()});
    EXPECT_THROW(run_ao(s, AoMethod::None, 8, 0.5f), Error);
    EXPECT_THROW(run_ao(s, AoMethod::Raytraced, 8, 0.5f), Error);
    EXPECT_THROW(run_ao(s, AoMethod::Hybrid, 8, 0.5f), Error);
}

// A G-buffer without its normal planes is a programmer error: the pass aborts with the check's
// message rather than throwing the bad-input Error (which the command line would report as exit 2).
TEST(SsaoDeathTest, MissingPlanesAbort) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    Synthetic s = render(look_at({0, 5, 0}, {0, 0, 0}, 16, 16, 60, {0, 0, -1}), {floor_plane()});
    for (int c = 0; c < 3; ++c) s.gb.normal[c] = Plane<float>();
    EXPECT_DEATH(run_ao(s, AoMethod::Gtao, 8, 0.5f), "check failed.*depth and normal planes");
}

// Open floor, O = 0: seen from above and at a grazing angle (about 8 degrees), with the sky above the
// horizon in the grazing view. Bounds (mean / max over floor pixels, after the blur):
//   hemisphere, gtao, hbao, ssdo: exactly 0 to float rounding (tangent-plane tests) -> 0.01 / 0.02;
//   crytek after the remap: 0.02 / 0.1 (depth test without normals; pixel-centre rounding at grazing);
//   hbao at grazing: max 0.06 (measured 0.046 on the farthest rows, where V.N < 0.05 and the slide of a
//   rounded sample back into its slice is clamped; mean 1e-4).
TEST(Ssao, OpenFloorIsUnoccluded) {
    const View views[] = {look_at({0, 5, 0}, {0, 0, 0}, 128, 128, 60, {0, 0, -1}),
                          look_at({0, 1, 0}, {0, 0, -7}, 160, 120, 60, {0, 1, 0})};
    for (int vi = 0; vi < 2; ++vi) {
        Synthetic s = render(views[vi], {floor_plane()});
        for (AoMethod m : kAll) {
            AoRun r = run_ao(s, m, 16, 0.5f);
            expect_sane(s, r, ao_method_name(m));
            Stat st;
            for (size_t i = 0; i < s.gb.depth.data.size(); ++i)
                if (s.gb.covered(i)) {
                    st.mean += r.out.ao.data[i]; st.max = std::max(st.max, double(r.out.ao.data[i])); ++st.n;
                    st.max = std::max(st.max, double(r.out.ao_raw.data[i]));
                }
            st.mean /= double(st.n);
            const bool crytek = m == AoMethod::Crytek;
            std::printf("open floor %-8s %-10s mean O %.5f max O %.5f\n", vi ? "grazing" : "above", ao_method_name(m), st.mean, st.max);
            EXPECT_LT(st.mean, crytek ? 0.02 : 0.01) << ao_method_name(m) << " view " << vi;
            const double max_bound = crytek ? 0.1 : (m == AoMethod::Hbao && vi == 1) ? 0.06 : 0.02;
            EXPECT_LT(st.max, max_bound) << ao_method_name(m) << " view " << vi;
        }
    }
}

// Floor point at distance h from an infinite wall (x = 1.5, facing -x), distance limit d = 1:
// O = (acos c - c sqrt(1 - c^2)) / pi, c = h / d. The camera 6 above the floor, looking down, sees the
// wall's face. Floor pixels with 0.05 <= h <= 0.95 and |z| <= 2 (so the wall within d is on screen).
// The camera at (-2.5, 4, 0) looks down towards the wall, so it sees the wall's face and the floor
// in front of it. gtao mean |error|, raw and blurred (measured, printed): 0.036 / 0.031 at 16 samples
// (2 slices x 2 sides x 4 steps), 0.021 / 0.021 at 64 (60 taps), 0.0105 / 0.010 at 256 (264 taps),
// 0.0054 at 1024; tolerances 0.045, 0.03, 0.015. The error is a bias (O too small): the highest
// sample within d is below the exact horizon by up to one step, so it falls like 1/steps.
TEST(Ssao, WallDistanceLimitClosedForm) {
    const float d = 1.0f;
    const double wall_x = 1.5;
    Synthetic s = render(look_at({-2.5, 4, 0}, {1.0, 0, 0}, 256, 256, 60, {0, 1, 0}),
                         {floor_plane(), {Prim::Plane, dvec3(wall_x, 0, 0), dvec3(1, 0, 0)}});
    auto closed_form = [&](double hdist) { return wall_occlusion(hdist, d); };
    auto measure = [&](const Plane<float>& ao) {
        Stat st;
        for (int y = 0; y < s.gb.height; ++y)
            for (int x = 0; x < s.gb.width; ++x) {
                if (std::abs(s.gb.normal[1].at(x, y) - 1.f) > 1e-6f) continue;  // floor only
                double px = s.gb.position[0].at(x, y), pz = s.gb.position[2].at(x, y);
                double hd = wall_x - px;
                if (hd < 0.05 * d || hd > 0.95 * d || std::abs(pz) > 2.0) continue;
                double e = double(ao.at(x, y)) - closed_form(hd);
                st.ref += closed_form(hd);
                st.mean += e; st.mean_abs += std::abs(e); st.rms += e * e; st.max = std::max(st.max, std::abs(e)); ++st.n;
            }
        st.mean /= double(st.n); st.ref /= double(st.n); st.mean_abs /= double(st.n); st.rms = std::sqrt(st.rms / double(st.n));
        return st;
    };
    for (AoMethod m : kAll)
        for (int n : {16, 64, 256}) {
            AoRun r = run_ao(s, m, n, d);
            expect_sane(s, r, ao_method_name(m));
            Stat raw = measure(r.out.ao_raw), blur = measure(r.out.ao);
            std::printf("wall d=1 %-10s N=%3d (taps %3d): raw bias %+.4f mae %.4f rmse %.4f max %.3f | blurred bias %+.4f mae %.4f rmse %.4f max %.3f (%zu px)\n",
                        ao_method_name(m), n, r.stats.samples_per_pixel, raw.mean, raw.mean_abs, raw.rms, raw.max, blur.mean,
                        blur.mean_abs, blur.rms, blur.max, raw.n);
            ASSERT_GT(raw.n, 1000u);
            if (m == AoMethod::Gtao) {
                const double tol = n <= 16 ? 0.045 : n <= 64 ? 0.03 : 0.015;
                EXPECT_LT(raw.mean_abs, tol) << n;
                EXPECT_LT(blur.mean_abs, tol) << n;
            } else {
                // Occlusion is found near the wall (the estimate's mean is at least 5% of the
                // closed form's mean; these methods estimate other quantities, see the file comment).
                EXPECT_GT(raw.mean + raw.ref, 0.05 * raw.ref) << ao_method_name(m);
            }
        }
}

// The ceiling case is not visible to screen space: camera between floor (y = 0) and ceiling
// (y = 0.8), looking down at the floor; the closed form with d = 1 is 1 - 0.64 = 0.36, every method
// reads ~0 because the ceiling is behind the camera (documented limitation, not a target).
TEST(Ssao, CeilingIsInvisibleToScreenSpace) {
    Synthetic s = render(look_at({0, 0.7, 0}, {0, 0, 0}, 96, 96, 60, {0, 0, -1}), {floor_plane(), floor_plane(0.8)});
    for (AoMethod m : kAll) {
        AoRun r = run_ao(s, m, 16, 1.0f);
        expect_sane(s, r, ao_method_name(m));
        double mean = 0;
        for (float v : r.out.ao.data) mean += v;
        mean /= double(r.out.ao.data.size());
        EXPECT_LT(mean, 0.02) << ao_method_name(m) << " (true O = 0.36, invisible to screen space)";
    }
}

// A box standing in front of a far wall (5 d behind it): wall pixels next to the box's silhouette
// are open (the box is out of range), and so are the box's own front-face pixels. Bound: max O on
// wall pixels within 6 px of the silhouette <= 0.02, after the blur too (range checks and the
// distance limit reject the foreground; the blur's plane test does not mix the two depths).
TEST(Ssao, NoHaloAtDepthDiscontinuity) {
    Synthetic s = render(look_at({0, 0, 6}, {0, 0, 0}, 128, 128, 60, {0, 1, 0}),
                         {{Prim::Plane, dvec3(0, 0, -2.5), dvec3(0, 0, 1)}, {Prim::Box, dvec3(-1, -1, -0.5), dvec3(1, 1, 0.5)}});
    for (AoMethod m : kAll) {
        AoRun r = run_ao(s, m, 32, 0.5f);
        expect_sane(s, r, ao_method_name(m));
        double halo = 0, front = 0;
        for (int y = 2; y < 126; ++y)
            for (int x = 2; x < 126; ++x) {
                const bool wall = s.gb.depth.at(x, y) > 7.f;
                bool near_edge = false;
                for (int o = -6; o <= 6 && !near_edge; ++o)
                    near_edge = (x + o >= 0 && x + o < 128 && s.gb.depth.at(x + o, y) < 7.f) ||
                                (y + o >= 0 && y + o < 128 && s.gb.depth.at(x, y + o) < 7.f);
                if (wall && near_edge) halo = std::max({halo, double(r.out.ao.at(x, y)), double(r.out.ao_raw.at(x, y))});
                if (!wall && s.gb.normal[2].at(x, y) > 0.5f)
                    front = std::max({front, double(r.out.ao.at(x, y)), double(r.out.ao_raw.at(x, y))});
            }
        std::printf("halo %-10s wall-by-silhouette max O %.4f, box front max O %.4f\n", ao_method_name(m), halo, front);
        EXPECT_LE(halo, 0.02) << ao_method_name(m);
        EXPECT_LE(front, 0.02) << ao_method_name(m);
    }
}

// Spheres on a floor with sky and screen edges: every output finite, in range, background 0, and
// the contact regions occluded.
Synthetic spheres_scene(int w, int h) {
    return render(look_at({0, 2.5, 5}, {0, 0.3, 0}, w, h, 60, {0, 1, 0}),
                  {floor_plane(), {Prim::Sphere, dvec3(0, 0.6, 0), dvec3(0.6, 0, 0), vec3(0.9f, 0.1f, 0.1f), vec3(2.f, 0.f, 0.f)},
                   {Prim::Sphere, dvec3(-1.5, 0.4, 1), dvec3(0.4, 0, 0)},
                   {Prim::Box, dvec3(1.0, 0, -0.5), dvec3(2.0, 1.2, 0.5), vec3(0.2f, 0.8f, 0.2f), vec3(0.f, 1.f, 0.f)}});
}

// The stages' window is the output rectangle in the input's coordinates (ssao.h): estimate_ao and
// blur_ao over a window give the whole input's result cropped to it, bit for bit, because a pixel's
// taps, noise cell and blur taps depend on its input coordinates alone (and the skipped tiles are
// the ones that provably read O = 0), whatever the window's offset.
TEST(Ssao, WindowIsTheWholeResultCropped) {
    const Synthetic s = spheres_scene(160, 120);
    const AoWindow window{13, 7, 101, 83};
    auto same_at = [](const Plane<float>& part, const Plane<float>& whole, const AoWindow& w) {
        if (part.width != w.width || part.height != w.height) return false;
        for (int y = 0; y < w.height; ++y)
            if (std::memcmp(part.row(y), whole.row(y + w.y0) + w.x0, sizeof(float) * size_t(w.width)) != 0) return false;
        return true;
    };
    for (AoMethod m : kScreenSpaceMethods) {
        AoSettings st;
        st.method = m;
        st.samples = 16;
        st.radius = 0.5f;
        AoInputs in;
        in.gb = &s.gb;
        in.ambient = vec3(1.0f, 0.5f, 0.25f);
        const AoFrameConstants k = make_ao_frame_constants(st, s.view);
        AoOutput whole, part;
        estimate_ao(k, s.view, in, AoWindow::whole(s.gb), whole.estimate);
        blur_ao(k, s.view, in, whole.estimate, AoWindow::whole(s.gb), whole);
        estimate_ao(k, s.view, in, window, part.estimate);
        blur_ao(k, s.view, in, part.estimate, window, part);
        EXPECT_TRUE(same_at(part.ao, whole.ao, window)) << ao_method_name(m);
        EXPECT_TRUE(same_at(part.ao_raw, whole.ao_raw, window)) << ao_method_name(m);
        for (int c = 0; c < 3 && m == AoMethod::Ssdo; ++c)
            EXPECT_TRUE(same_at(part.ssdo_direct[c], whole.ssdo_direct[c], window) &&
                        same_at(part.ssdo_indirect[c], whole.ssdo_indirect[c], window));
        // Its statistics count the covered pixels inside the window only.
        uint64_t covered = 0;
        for (int y = window.y0; y < window.y0 + window.height; ++y)
            for (int x = window.x0; x < window.x0 + window.width; ++x) covered += s.gb.covered(size_t(y) * 160 + size_t(x)) ? 1 : 0;
        EXPECT_EQ(part.estimate.stats.pixels, covered) << ao_method_name(m);
    }
}

TEST(Ssao, SceneWithBackgroundAndEdgesStaysInRange) {
    Synthetic s = spheres_scene(160, 120);
    for (AoMethod m : kAll)
        for (float radius : {0.25f, 1.0f, 1e6f}) {
            AoRun r = run_ao(s, m, 16, radius, 2, true);
            expect_sane(s, r, ao_method_name(m));
            EXPECT_EQ(r.stats.pixels, uint64_t(std::count_if(s.gb.depth.data.begin(), s.gb.depth.data.end(),
                                                             [](float z) { return z < 1e30f; })));
            if (radius == 1.0f) {  // the floor at the contact of the big sphere is occluded
                vec2 p = s.view.project(s.view.to_view(s.view.relative(dvec3(0.0, 0.0, 0.3))));
                EXPECT_GT(r.out.ao.at(int(p.x), int(p.y)), 0.1f) << ao_method_name(m);
            }
        }
}

TEST(Ssao, DegenerateInputs) {
    Synthetic s = spheres_scene(96, 72);
    // Zero, NaN and infinite normals; NaN, infinite, negative depths; a depth in the background.
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (int x = 0; x < 12; ++x) {
        s.gb.normal[0].at(x, 40) = s.gb.normal[1].at(x, 40) = s.gb.normal[2].at(x, 40) = 0.f;
        s.gb.normal[1].at(x, 41) = nan;
        s.gb.normal[2].at(x, 42) = inf;
    }
    s.gb.depth.at(50, 50) = nan;
    s.gb.depth.at(51, 50) = inf;
    s.gb.depth.at(52, 50) = -1.f;
    s.gb.depth.at(53, 50) = 0.f;
    for (AoMethod m : kAll) {
        for (int samples : {1, 2, 3, 1024})
            for (float radius : {0.f, -1.f, nan, inf, 1e-6f, 0.5f, 1e30f, 3e38f}) {
                if (samples == 1024 && radius != 0.5f) continue;
                AoRun r = run_ao(s, m, samples, radius, samples == 3 ? 0 : 2, true);
                size_t bad = 0;
                for (size_t i = 0; i < r.out.ao.data.size(); ++i)
                    for (float v : {r.out.ao.data[i], r.out.ao_raw.data[i]}) bad += v >= 0.f && v <= 1.f ? 0 : 1;
                for (int c = 0; c < 3; ++c)
                    for (const Plane<float>* p : {&r.out.ssdo_direct[c], &r.out.ssdo_indirect[c]})
                        for (float v : p->data) bad += std::isfinite(v) ? 0 : 1;
                EXPECT_EQ(bad, 0u) << ao_method_name(m) << " samples " << samples << " radius " << radius;
                EXPECT_GE(r.stats.samples_per_pixel, 1);
                if (!(radius > 0.f) || !std::isfinite(radius)) {
                    for (float v : r.out.ao.data) ASSERT_EQ(v, 0.f) << ao_method_name(m) << " radius " << radius;
                }
                for (int x = 0; x < 12; ++x)
                    for (int y = 40; y < 43; ++y) ASSERT_EQ(r.out.ao_raw.at(x, y), 0.f) << ao_method_name(m);
            }
    }
}

TEST(Ssao, SkipsEmptyTilesAndCountsThem) {
    // 200 x 150 = 4 x 3 tiles; only a small sphere in the top-left tile.
    View v = look_at({0, 0, 10}, {0, 0, 0}, 200, 150, 60, {0, 1, 0});
    vec3 ray = v.unproject(20.f, 20.f, 10.f);
    Synthetic s = render(v, {{Prim::Sphere, dvec3(ray.x, ray.y, 0), dvec3(0.3, 0, 0)}});
    for (AoMethod m : kAll) {
        AoRun r = run_ao(s, m, 8, 0.5f);
        EXPECT_EQ(r.stats.tiles_skipped, 11u) << ao_method_name(m);
        EXPECT_GT(r.stats.pixels, 0u);
        expect_sane(s, r, ao_method_name(m));
    }
}

// The blur removes the 4x4 noise tile: along a floor row parallel to the wall (constant exact O)
// the raw estimate has the tile's pattern; blur_radius 2 must cut its standard deviation by >= 3x.
TEST(Ssao, BlurRemovesNoisePattern) {
    Synthetic s = render(look_at({0, 6, 0}, {0, 0, 0}, 128, 128, 60, {0, 0, -1}),
                         {floor_plane(), {Prim::Plane, dvec3(1.5, 0, 0), dvec3(1, 0, 0)}});
    for (AoMethod m : {AoMethod::Hemisphere, AoMethod::Gtao, AoMethod::Crytek, AoMethod::Hbao}) {
        AoRun r = run_ao(s, m, 8, 1.0f);
        vec2 p = s.view.project(s.view.to_view(s.view.relative(dvec3(1.2, 0.0, 0.0))));
        const int x = int(p.x);
        auto stddev = [&](const Plane<float>& a) {
            double m1 = 0, m2 = 0; int n = 0;
            for (int y = 40; y < 88; ++y) { m1 += a.at(x, y); m2 += double(a.at(x, y)) * a.at(x, y); ++n; }
            m1 /= n;
            return std::sqrt(std::max(0.0, m2 / n - m1 * m1));
        };
        double sr = stddev(r.out.ao_raw), sb = stddev(r.out.ao);
        std::printf("blur %-10s column std raw %.4f blurred %.4f\n", ao_method_name(m), sr, sb);
        EXPECT_LT(sb, sr / 3.0 + 1e-4) << ao_method_name(m);
    }
}

// SSDO: ssdo_direct = albedo L_a (1 - O); a lit red sphere bleeds red (and no blue) onto the floor;
// without direct radiance the indirect term is 0.
TEST(Ssao, SsdoDirectAndIndirect) {
    Synthetic s = spheres_scene(160, 120);
    AoRun r = run_ao(s, AoMethod::Ssdo, 32, 1.0f, 0, true);
    for (size_t i = 0; i < s.gb.depth.data.size(); i += 7) {
        if (!s.gb.covered(i)) continue;
        const float a = 1.f - r.out.ao_raw.data[i];
        EXPECT_NEAR(r.out.ssdo_direct[0].data[i], s.gb.albedo[0].data[i] * 1.0f * a, 1e-5f);
        EXPECT_NEAR(r.out.ssdo_direct[2].data[i], s.gb.albedo[2].data[i] * 0.25f * a, 1e-5f);
    }
    double red = 0, blue = 0;
    for (int y = 0; y < s.gb.height; ++y)
        for (int x = 0; x < s.gb.width; ++x) {
            double px = s.gb.position[0].at(x, y), pz = s.gb.position[2].at(x, y);
            if (s.gb.normal[1].at(x, y) > 0.99f && std::hypot(px, pz) < 0.9 && std::hypot(px, pz) > 0.3) {
                red += r.out.ssdo_indirect[0].at(x, y); blue += r.out.ssdo_indirect[2].at(x, y);
            }
        }
    EXPECT_GT(red, 1.0);
    EXPECT_EQ(blue, 0.0);
    AoRun none = run_ao(s, AoMethod::Ssdo, 32, 1.0f, 2, false);
    for (int c = 0; c < 3; ++c)
        for (float v : none.out.ssdo_indirect[c].data) ASSERT_EQ(v, 0.f);
}

TEST(Ssao, IdenticalForOneAndTwoThreads) {
    Synthetic s = spheres_scene(200, 150);
    for (AoMethod m : kAll) {
        AoRun a, b;
        {
            tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
            a = run_ao(s, m, 16, 0.7f, 2, true);
        }
        {
            tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
            b = run_ao(s, m, 16, 0.7f, 2, true);
        }
        EXPECT_TRUE(a.out.ao.data == b.out.ao.data) << ao_method_name(m);
        EXPECT_TRUE(a.out.ao_raw.data == b.out.ao_raw.data) << ao_method_name(m);
        for (int c = 0; c < 3; ++c) {
            EXPECT_TRUE(a.out.ssdo_direct[c].data == b.out.ssdo_direct[c].data) << ao_method_name(m);
            EXPECT_TRUE(a.out.ssdo_indirect[c].data == b.out.ssdo_indirect[c].data) << ao_method_name(m);
        }
    }
}

TEST(Ssao, SampleCountMapping) {
    View v = look_at({0, 5, 0}, {0, 0, 0}, 16, 16, 60, {0, 0, -1});
    auto taps = [&](AoMethod m, int n) {
        AoSettings st; st.method = m; st.samples = n;
        return make_ao_frame_constants(st, v).taps;
    };
    EXPECT_EQ(taps(AoMethod::Gtao, 16), 16);  // 2 slices x 2 sides x 4 steps
    EXPECT_EQ(taps(AoMethod::Gtao, 18), 18);  // 3 x 2 x 3, XeGTAO High
    EXPECT_EQ(taps(AoMethod::Gtao, 1), 2);
    EXPECT_EQ(taps(AoMethod::Hbao, 16), 16);  // 4 directions x 4 steps
    EXPECT_EQ(taps(AoMethod::Hemisphere, 16), 16);
    EXPECT_EQ(taps(AoMethod::Crytek, 5), 5);
    // The kernel runs what it is asked up to its range's top, and refuses more (never clamps).
    EXPECT_EQ(taps(AoMethod::Ssdo, kAoSamplesRange.hi), kAoSamplesRange.hi);
    EXPECT_THROW(taps(AoMethod::Ssdo, kAoSamplesRange.hi + 1), Error);
    EXPECT_THROW(taps(AoMethod::Gtao, 0), Error);
}
// The planar-tile rule (ssao/planar_tiles.cpp) must change no pixel: every output plane is
// bit-identical with the rule disabled, for every method, on scenes with planar regions next to
// occluders (wall, spheres, box) and on an open floor. It must also fire where it should: on the
// open floor seen from above (every tile one plane) every covered tile is skipped for hemisphere,
// hbao, gtao and ssdo, and never for crytek (excluded by the rule).
TEST(Ssao, PlanarTileSkipChangesNoPixel) {
    const Synthetic scenes[] = {
        render(look_at({0, 5, 0}, {0, 0, 0}, 256, 192, 60, {0, 0, -1}), {floor_plane()}),
        render(look_at({0, 1, 0}, {0, 0, -7}, 256, 192, 60, {0, 1, 0}), {floor_plane()}),
        render(look_at({0, 9, 0}, {0, 0, 0}, 320, 256, 60, {0, 0, -1}), {floor_plane(), {Prim::Plane, dvec3(1.5, 0, 0), dvec3(1, 0, 0)}}),
        spheres_scene(320, 240),
    };
    for (int si = 0; si < 4; ++si) {
        const Synthetic& s = scenes[si];
        for (AoMethod m : kAll)
            for (float radius : {0.25f, 0.5f}) {
                AoRun on = run_ao(s, m, 16, radius, 2, true, true), off = run_ao(s, m, 16, radius, 2, true, false);
                std::printf("planar skip scene %d %-10s d=%.2f: %llu of %d tiles planar\n", si, ao_method_name(m), radius,
                            (unsigned long long)on.stats.tiles_planar, ((s.gb.width + 63) / 64) * ((s.gb.height + 63) / 64));
                EXPECT_EQ(off.stats.tiles_planar, 0u);
                EXPECT_TRUE(on.out.ao.data == off.out.ao.data) << ao_method_name(m) << " scene " << si;
                EXPECT_TRUE(on.out.ao_raw.data == off.out.ao_raw.data) << ao_method_name(m) << " scene " << si;
                for (int c = 0; c < 3; ++c) {
                    EXPECT_TRUE(on.out.ssdo_direct[c].data == off.out.ssdo_direct[c].data) << ao_method_name(m) << " scene " << si;
                    EXPECT_TRUE(on.out.ssdo_indirect[c].data == off.out.ssdo_indirect[c].data) << ao_method_name(m) << " scene " << si;
                }
                EXPECT_EQ(on.stats.tiles_skipped, off.stats.tiles_skipped + on.stats.tiles_planar);
                if (m == AoMethod::Crytek) EXPECT_EQ(on.stats.tiles_planar, 0u);
                else if (si == 0) EXPECT_EQ(on.stats.tiles_planar, 12u) << ao_method_name(m);  // 4 x 3 tiles, all floor
                else if (si >= 2) EXPECT_GT(on.stats.tiles_planar, 0u) << ao_method_name(m);
            }
    }
}

// Each self-occlusion guard belongs to one method: raising it changes that method's raw O near the
// wall's contact line and leaves every other method's planes bit-identical (gtao has none).
TEST(Ssao, EachBiasActsOnItsMethodOnly) {
    Synthetic s = render(look_at({-2.5, 4, 0}, {1.0, 0, 0}, 96, 96, 60, {0, 1, 0}),
                         {floor_plane(), {Prim::Plane, dvec3(1.5, 0, 0), dvec3(1, 0, 0)}});
    struct Guard { float AoSettings::*field; AoMethod method; };
    const Guard guards[] = {{&AoSettings::crytek_depth_bias, AoMethod::Crytek},
                            {&AoSettings::hemisphere_height_bias, AoMethod::Hemisphere},
                            {&AoSettings::ssdo_height_bias, AoMethod::Ssdo},
                            {&AoSettings::hbao_angle_bias, AoMethod::Hbao}};
    auto run = [&](AoMethod m, const Guard* raised) {
        AoSettings st;
        st.method = m; st.samples = 16; st.radius = 1.0f;
        if (raised) st.*(raised->field) = 0.2f;
        AoRun r;
        compute_screen_space_ao(st, s.view, s.gb, AoInputs{}, r.out, r.stats);
        return r;
    };
    for (AoMethod m : kAll) {
        const AoRun base = run(m, nullptr);
        for (const Guard& g : guards) {
            const AoRun raised = run(m, &g);
            if (g.method == m) {
                EXPECT_FALSE(raised.out.ao_raw.data == base.out.ao_raw.data) << ao_method_name(m);
            } else {
                EXPECT_TRUE(raised.out.ao_raw.data == base.out.ao_raw.data) << ao_method_name(m) << " moved by "
                                                                             << ao_method_name(g.method) << "'s bias";
                EXPECT_TRUE(raised.out.ao.data == base.out.ao.data) << ao_method_name(m);
            }
        }
    }
}

// Bottom centre of a cylinder well (radius R, depth D, opening in the ground y = 0), no distance
// limit: O = D^2 / (R^2 + D^2) (by the Nusselt analog, the disk the opening's cone projects to).
// Seen from straight above the axis the depth buffer is a heightfield (ground, the inner wall at
// grazing angles, the bottom disk) that represents the well exactly as far as occlusion goes: from
// the bottom centre every slice's horizon is the rim, so screen space can see this case. d = 1.5
// sqrt(R^2 + D^2) puts the whole rim within the limit, where the limited closed form equals the
// unlimited one.
//  * gtao estimates the cosine integral with horizons: tested against the closed form (the pixel
//    on the axis, raw and blurred). Its error is a bias from the step spacing (the first step past
//    the rim sets the horizon, lower than the rim, so O reads low) and falls with the step count;
//    measured |error| at 16 / 64 / 256 / 1024 samples: D = 1: 0.17 / 0.11 / 0.066 / 0.03,
//    D = 2: 0.26 / 0.07 / 0.04 / 0.02 (the whole rim must be within d, so the march spans about
//    twice the rim's distance). Tolerances 0.3 / 0.13 / 0.08 / 0.045.
//  * hbao (attenuated solid angle, horizons too) sees the rim: checked for clear occlusion (> 0.1;
//    measured 0.27-0.65). Hemisphere (centre-weighted volume fraction) and ssdo (cosine directions but
//    point samples at lambda d, lambda in [0.1, 1]) mostly sample the well's open column and read
//    0-0.35; crytek's ball volume fraction happens to read near 0.5. Those three: range only, printed.
TEST(Ssao, CylinderWellClosedForm) {
    const int size = 129;  // odd: the centre pixel's centre is on the axis
    for (double D : {1.0, 2.0}) {
        const double R = 1.0;
        Synthetic s = render(look_at({0, 3, 0}, {0, 0, 0}, size, size, 60, {0, 0, -1}), {{Prim::Well, dvec3(0, 0, 0), dvec3(R, D, 0)}});
        const double exact = D * D / (R * R + D * D);
        const float d = float(1.5 * std::sqrt(R * R + D * D));
        const int c = size / 2;
        ASSERT_NEAR(s.gb.position[1].at(c, c), -D, 1e-5);
        for (AoMethod m : kAll)
            for (int n : {16, 64, 256, 1024}) {
                if (n == 1024 && m != AoMethod::Gtao) continue;
                AoRun r = run_ao(s, m, n, d);
                expect_sane(s, r, ao_method_name(m));
                const double raw = r.out.ao_raw.at(c, c), blurred = r.out.ao.at(c, c);
                std::printf("well R=1 D=%.0f %-10s N=%3d: O raw %.4f blurred %.4f (closed form %.4f)\n", D, ao_method_name(m), n, raw,
                            blurred, exact);
                if (m == AoMethod::Gtao) {
                    const double tol = n <= 16 ? 0.3 : n <= 64 ? 0.13 : n <= 256 ? 0.08 : 0.045;
                    EXPECT_NEAR(raw, exact, tol) << "D " << D << " N " << n;
                    EXPECT_NEAR(blurred, exact, tol) << "D " << D << " N " << n;
                } else if (m == AoMethod::Hbao) {
                    EXPECT_GT(blurred, 0.1) << ao_method_name(m) << " D " << D;
                }
            }
    }
}

// Floor point at distance h from a wall of finite height H (a box 0.2 thick, x in [1.5, 1.7], y in
// [0, H]), no limit: O = (1 - h / sqrt(h^2 + H^2)) / 2 (the view factor from a strip to a
// perpendicular strip, by the string rule; with exact horizons the GTAO slice integral reproduces
// it exactly). d = 2 with H = 0.5 and 0.05 <= h <= 0.6: the limited
// integral differs from the closed form by at most 0.0025, checked below by direct quadrature
// (cosine-weighted midpoint grid, blocked iff the ray meets the wall within d). gtao only (the other
// methods estimate other quantities, see the file comment). The error is a bias (O low: the highest
// sample within d is below the wall's top edge by up to one step) that falls like 1/steps; mean
// |error| measured at 16 / 64 / 256 / 1024 samples: 0.149 / 0.093 / 0.041 / (printed), tolerances
// 0.18 / 0.11 / 0.05 / 0.03. d = 2 makes the march span 4 H, so it is coarser than the d = 1 wall case.
TEST(Ssao, FiniteWallGtaoClosedForm) {
    const double H = 0.5, wall_x = 1.5;
    const float d = 2.0f;
    auto closed_form = [&](double h) { return 0.5 * (1.0 - h / std::sqrt(h * h + H * H)); };
    for (double h : {0.05, 0.2, 0.4, 0.6}) {  // the limit changes nothing that matters
        const int N = 200;
        double blocked = 0;
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < 2 * N; ++j) {
                double u1 = (i + 0.5) / N, u2 = (j + 0.5) / (2 * N), rr = std::sqrt(u1), phi = 2 * M_PI * u2;
                double wx = rr * std::cos(phi), wy = std::sqrt(1 - u1);
                if (wx <= 0) continue;
                double t = h / wx;
                blocked += t <= d && t * wy <= H ? 1 : 0;
            }
        EXPECT_NEAR(blocked / (2.0 * N * N), closed_form(h), 0.0025) << h;
    }
    Synthetic s = render(look_at({-2.5, 4, 0}, {1.0, 0, 0}, 256, 256, 60, {0, 1, 0}),
                         {floor_plane(), {Prim::Box, dvec3(wall_x, 0, -50), dvec3(wall_x + 0.2, H, 50)}});
    for (int n : {16, 64, 256, 1024}) {
        AoRun r = run_ao(s, AoMethod::Gtao, n, d);
        expect_sane(s, r, "gtao");
        Stat raw, blur;
        for (int y = 0; y < s.gb.height; ++y)
            for (int x = 0; x < s.gb.width; ++x) {
                if (std::abs(s.gb.normal[1].at(x, y) - 1.f) > 1e-6f || s.gb.position[1].at(x, y) > 1e-4f) continue;  // floor only
                double hd = wall_x - s.gb.position[0].at(x, y), pz = s.gb.position[2].at(x, y);
                if (hd < 0.05 || hd > 0.6 || std::abs(pz) > 1.5) continue;
                const double ref = closed_form(hd);
                for (auto [st, v] : {std::pair<Stat*, double>{&raw, r.out.ao_raw.at(x, y)}, {&blur, r.out.ao.at(x, y)}}) {
                    double e = v - ref;
                    st->mean += e; st->mean_abs += std::abs(e); st->max = std::max(st->max, std::abs(e)); st->ref += ref; ++st->n;
                }
            }
        ASSERT_GT(raw.n, 500u);
        for (Stat* st : {&raw, &blur}) { st->mean /= double(st->n); st->mean_abs /= double(st->n); st->ref /= double(st->n); }
        std::printf("finite wall H=0.5 d=2 gtao N=%3d: raw bias %+.4f mae %.4f max %.3f | blurred bias %+.4f mae %.4f (mean O %.3f, %zu px)\n",
                    n, raw.mean, raw.mean_abs, raw.max, blur.mean, blur.mean_abs, raw.ref, raw.n);
        const double tol = n <= 16 ? 0.18 : n <= 64 ? 0.11 : n <= 256 ? 0.05 : 0.03;
        EXPECT_LT(raw.mean_abs, tol) << n;
        EXPECT_LT(blur.mean_abs, tol) << n;
    }
}
}  // namespace
}  // namespace obscura
