// The AO guard band (--ao-guard-band): depth and normals rasterised beyond the screen's edges so the
// screen-space AO sees occluders just off screen, while every other plane stays as without it.
//
// The scene: builtin:wall (a floor y = 0 for z in [0, size], a wall at z = 0 facing +z) seen from
// 4 units up, looking towards the wall and down at tests/test_ssao.cpp's angle (its
// WallDistanceLimitClosedForm camera: from (-2.5, 4, 0) at (1, 0, 0)), but further back, so the
// image's top edge meets the floor 0.1 in front of the wall: the whole wall lies beyond the top
// edge (its foot projects past it, and higher points of the wall project further out). Without a band every screen-space method
// sees an open floor there; with one, the floor points near the top edge see the wall, and gtao
// must match the closed form a floor point at distance h from an infinite wall has with distance
// limit d: O = (acos c - c sqrt(1 - c^2)) / pi, c = h / d (derived at wall_occlusion, tests/ao_test_support.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "apps/cli/args.h"
#include "apps/cli/checks.h"
#include "frame/frame.h"
#include "golden/golden_frames.h"
#include "report/report.h"
#include "scene/scene.h"
#include "ao_test_support.h"

namespace obscura {
namespace {
using namespace obscura::testing;  // wall_occlusion, kScreenSpaceMethods
constexpr double kEdgeGap = 0.1;  // the top edge's floor point, this far in front of the wall
constexpr float kYfov = 1.0471975512f;  // 60 degrees

// pitch: radians below the horizon; 90 degrees looks straight down.
Scene wall_scene(double pitch = std::atan2(4.0, 3.5), double height = 4.0, double gap = kEdgeGap) {
    Scene scene = make_builtin("wall?H=20&size=40");
    Camera c;
    const double p = pitch, top = p - 0.5 * double(kYfov);
    c.position = {0.0, height, (top >= 0.5 * M_PI - 1e-9 ? 0.0 : height / std::tan(top)) + gap};
    c.forward = {0, float(-std::sin(p)), float(-std::cos(p))};
    c.up = {0, float(std::cos(p)), float(-std::sin(p))};  // the top of the image points at the wall
    c.right = glm::cross(c.forward, c.up);
    c.yfov = kYfov;
    c.znear = 0.01f;
    scene.cameras = {c};
    return scene;
}

FrameSettings settings(AoMethod method, int band, int samples = 16, float radius = 1.0f) {
    FrameSettings s;
    s.width = 256;
    s.height = 256;
    s.ao.method = method;
    s.ao.samples = samples;
    s.ao.radius = radius;
    s.ao.guard_band = band;
    s.buffers = {"P", "N", "AO", "AO.raw"};
    return s;
}

struct Stat {
    size_t n = 0;
    double mean = 0, mean_abs = 0, ref = 0;
};
// Floor pixels whose distance h to the wall is in [0.05 d, 0.95 d]: every one of them is within d
// of the wall, which is all off screen.
Stat against_wall(const Frame& f, const Plane<float>& ao, double d) {
    Stat st;
    for (int y = 0; y < f.gb.height; ++y)
        for (int x = 0; x < f.gb.width; ++x) {
            if (!f.gb.covered(size_t(y) * size_t(f.gb.width) + size_t(x)) || std::abs(f.gb.normal[1].at(x, y) - 1.f) > 1e-6f) continue;
            const double h = f.gb.position[2].at(x, y);  // the wall is z = 0
            if (h < 0.05 * d || h > 0.95 * d) continue;
            const double e = double(ao.at(x, y)) - wall_occlusion(h, d);
            st.mean += e; st.mean_abs += std::abs(e); st.ref += wall_occlusion(h, d); ++st.n;
        }
    if (st.n) { st.mean /= double(st.n); st.mean_abs /= double(st.n); st.ref /= double(st.n); }
    return st;
}

tbb::global_control& allow_threads() {
    static tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 8);
    return allow;
}

const auto& kScreenSpace = kScreenSpaceMethods;

// (1) and (2): the off-screen wall darkens the top rows only with the band, and gtao then matches
// the closed form within the on-screen wall test's tolerances (tests/test_ssao.cpp,
// WallDistanceLimitClosedForm: mean |error| 0.045, 0.03, 0.015 at 16, 64, 256 samples, raw and
// blurred). Measured (printed): 0.024 / 0.035, 0.014 / 0.018, 0.008 / 0.009. Seen straight from
// above, gtao's bias is larger with the wall on screen as well as through the band (0.07 on screen,
// 0.05 through the band at 16 samples), which is why the test keeps test_ssao's viewing angle.
TEST(GuardBand, OffScreenWallOccludesOnlyWithTheBand) {
    const Scene scene = wall_scene();
    const double d = 1.0;
    for (AoMethod m : kScreenSpace) {
        Frame off(scene, settings(m, 0));
        off.render();
        Frame on(scene, settings(m, kAoGuardBandAuto));
        on.render();
        ASSERT_GT(on.ao_guard_band(), 0) << ao_method_name(m);
        const Stat s_off = against_wall(off, off.ao.ao, d), s_on = against_wall(on, on.ao.ao, d);
        const Stat raw_on = against_wall(on, on.ao.ao_raw, d);
        std::printf("%-10s band %3d px: %zu px, closed-form mean %.4f; AO mean without band %.4f, with %.4f (raw %.4f)\n",
                    ao_method_name(m), on.ao_guard_band(), s_on.n, s_on.ref, s_off.mean + s_off.ref, s_on.mean + s_on.ref,
                    raw_on.mean + raw_on.ref);
        ASSERT_GT(s_on.n, 1000u);
        ASSERT_GT(s_on.ref, 0.1);
        // Without the band the floor reads open (the open-floor bounds of test_ssao: mean O < 0.01, 0.02 crytek).
        EXPECT_LT(s_off.mean + s_off.ref, m == AoMethod::Crytek ? 0.02 : 0.01) << ao_method_name(m);
        // With it, occlusion appears (gtao: the closed form below; the others estimate other
        // quantities, so at least 5% of the closed form's mean, as test_ssao asks of them).
        EXPECT_GT(s_on.mean + s_on.ref, 0.05 * s_on.ref) << ao_method_name(m);
        if (m == AoMethod::Gtao)
            for (int n : {16, 64, 256}) {
                Frame f(scene, settings(m, kAoGuardBandAuto, n));
                f.render();
                const Stat blurred = against_wall(f, f.ao.ao, d), raw = against_wall(f, f.ao.ao_raw, d);
                const double tol = n <= 16 ? 0.045 : n <= 64 ? 0.03 : 0.015;
                std::printf("gtao N=%3d band %d px: mean |error| %.4f blurred, %.4f raw (bias %+.4f)\n", n, f.ao_guard_band(),
                            blurred.mean_abs, raw.mean_abs, blurred.mean);
                EXPECT_LT(blurred.mean_abs, tol) << n;
                EXPECT_LT(raw.mean_abs, tol) << n;
            }
        for (float v : on.ao.ao.data) ASSERT_TRUE(v >= 0.f && v <= 1.f) << ao_method_name(m);
    }
}

bool has_pass(const Frame& f, const std::string& name) {
    const std::vector<std::string> order = f.graph.execution_order();
    return std::find(order.begin(), order.end(), name) != order.end();
}

// (3) The band off (0) never enters the band's code: no rasterize.band pass is live, and the AO
// planes are what the screen-space estimator gives when the test calls it without a band on the
// frame's own G-buffer. With the band on, every plane but AO's is bit-identical to the frame
// without it, and beauty differs exactly where AO does (the ambient term is per pixel).
TEST(GuardBand, OffIsTheEstimatorWithoutABand) {
    const Scene scene = wall_scene();
    for (AoMethod m : {AoMethod::Gtao, AoMethod::Hbao, AoMethod::Crytek}) {
        Frame off(scene, settings(m, 0)), on(scene, settings(m, 64));
        off.render();
        on.render();
        EXPECT_FALSE(has_pass(off, "rasterize.band")) << ao_method_name(m);
        EXPECT_TRUE(has_pass(on, "rasterize.band")) << ao_method_name(m) << ": the check must see the pass when it runs";
        AoOutput direct;
        AoStats stats;
        compute_screen_space_ao(off.settings.ao, off.view, off.gb, AoInputs{}, direct, stats);
        EXPECT_EQ(direct.ao.data, off.ao.ao.data) << ao_method_name(m);
        EXPECT_EQ(direct.ao_raw.data, off.ao.ao_raw.data) << ao_method_name(m);
        EXPECT_NE(direct.ao.data, on.ao.ao.data) << ao_method_name(m) << ": the band must move the AO here";
    }
}

TEST(GuardBand, OnlyAoChanges) {
    const Scene scene = wall_scene();
    auto planes = [](const Frame& f) {
        std::vector<golden::PlaneBytes> p = golden::live_planes(f);
        return p;
    };
    for (AoMethod m : {AoMethod::Gtao, AoMethod::Ssdo}) {
        FrameSettings plain = settings(m, 0);
        plain.buffers = {"all"};
        FrameSettings band = plain;
        band.ao.guard_band = 64;
        Frame a(scene, plain), c(scene, band);
        a.render();
        c.render();
        EXPECT_EQ(c.ao_guard_band(), 64);
        EXPECT_EQ(a.ao_guard_band(), 0);
        const auto pa = planes(a), pc = planes(c);
        ASSERT_EQ(pa.size(), pc.size());
        int differing = 0;
        for (size_t i = 0; i < pa.size(); ++i) {
            ASSERT_EQ(pa[i].name, pc[i].name);
            ASSERT_EQ(pa[i].bytes, pc[i].bytes) << pa[i].name;
            const bool ao_plane = pa[i].name.rfind("AO", 0) == 0 || pa[i].name.rfind("SSDO", 0) == 0 || pa[i].name.rfind("beauty", 0) == 0;
            const bool equal = std::memcmp(pa[i].data, pc[i].data, pa[i].bytes) == 0;
            if (!ao_plane) EXPECT_TRUE(equal) << pa[i].name << " moved with the band (" << ao_method_name(m) << ")";
            differing += equal ? 0 : 1;
        }
        EXPECT_GT(differing, 0) << "the band changed no AO plane";
        // Beauty: a pixel moves only where the AO terms it reads moved.
        const size_t n = a.beauty[0].data.size();
        size_t moved = 0;
        for (size_t i = 0; i < n; ++i) {
            bool ao_same = a.ao.ao.data[i] == c.ao.ao.data[i];
            for (int k = 0; k < 3 && m == AoMethod::Ssdo; ++k)
                ao_same = ao_same && a.ao.ssdo_direct[k].data[i] == c.ao.ssdo_direct[k].data[i] &&
                          a.ao.ssdo_indirect[k].data[i] == c.ao.ssdo_indirect[k].data[i];
            for (int k = 0; k < 3; ++k) {
                const bool beauty_same = std::memcmp(&a.beauty[k].data[i], &c.beauty[k].data[i], sizeof(float)) == 0;
                if (ao_same) EXPECT_TRUE(beauty_same) << "beauty moved at pixel " << i << " where AO did not";
                moved += beauty_same ? 0 : 1;
            }
        }
        EXPECT_GT(moved, 0u);
    }
}

// (4) Bit-identical for any thread count, every screen-space method, with the band on, and from
// one render of a frame to the next.
TEST(GuardBand, ThreadCountDeterminism) {
    allow_threads();
    const Scene scene = wall_scene();
    for (AoMethod m : kScreenSpace) {
        std::vector<std::vector<float>> results[2];  // copies of the planes
        auto copy = [](const Plane<float>& p) { return std::vector<float>(p.data.begin(), p.data.end()); };
        int bands[2] = {};
        for (int run = 0; run < 2; ++run) {
            tbb::task_arena arena(run == 0 ? 1 : 3);
            arena.execute([&] {
                Frame f(scene, settings(m, kAoGuardBandAuto));
                f.render();
                bands[run] = f.ao_guard_band();
                results[run].push_back(copy(f.ao.ao));
                results[run].push_back(copy(f.ao.ao_raw));
                for (int k = 0; k < 3 && m == AoMethod::Ssdo; ++k) {
                    results[run].push_back(copy(f.ao.ssdo_direct[k]));
                    results[run].push_back(copy(f.ao.ssdo_indirect[k]));
                }
                results[run].push_back(copy(f.beauty[0]));
                // A warm frame (the band's planes kept from the first render) gives the same bits.
                const std::vector<float> first = copy(f.ao.ao);
                f.render();
                EXPECT_EQ(std::memcmp(first.data(), f.ao.ao.data.data(), first.size() * sizeof(float)), 0) << ao_method_name(m);
            });
        }
        EXPECT_GT(bands[0], 0);
        EXPECT_EQ(bands[0], bands[1]);
        ASSERT_EQ(results[0].size(), results[1].size());
        for (size_t i = 0; i < results[0].size(); ++i)
            EXPECT_EQ(std::memcmp(results[0][i].data(), results[1][i].data(), results[0][i].size() * sizeof(float)), 0)
                << ao_method_name(m) << " plane " << i;
    }
}

// (5) auto: the reach past the edge as the pass computes it, rounded up to 8 and capped. Seen
// straight from above, every floor pixel has view depth 6, so with d = 1 the march's screen radius
// is the same everywhere, pixel_scale d / (z - d) (ssao_internal.h screen_radius), and the top row,
// half a pixel from the edge, reaches furthest out: auto = ceil(radius - 0.5), rounded up to 8. A
// radius that projects to thousands of pixels is capped at kAoGuardBandMax.
TEST(GuardBand, AutoIsTheProjectedRadiusCapped) {
    const double kCameraHeight = 6.0;
    const Scene scene = wall_scene(0.5 * M_PI, kCameraHeight);
    Frame f(scene, settings(AoMethod::Gtao, kAoGuardBandAuto));
    f.render();
    const double pixel_scale = 256.0 / (2.0 * std::tan(0.5 * double(kYfov)));
    const double radius = pixel_scale * 1.0 / (kCameraHeight - 1.0);
    const int expected = (int(std::ceil(radius - 0.5)) + 7) / 8 * 8;
    std::printf("screen radius %.3f px: auto band %d px (expected %d)\n", radius, f.ao_guard_band(), expected);
    EXPECT_EQ(f.ao_guard_band(), expected);

    Frame big(scene, settings(AoMethod::Gtao, kAoGuardBandAuto, 16, 50.0f));
    big.render();
    EXPECT_EQ(big.ao_guard_band(), kAoGuardBandMax);

    // An explicit band is rounded up to 8 and to at least the blur's reach.
    AoSettings s;
    EXPECT_EQ(ao_guard_band_pixels(0, s), 0);
    EXPECT_EQ(ao_guard_band_pixels(1, s), 8);
    EXPECT_EQ(ao_guard_band_pixels(9, s), 16);
    EXPECT_EQ(ao_guard_band_pixels(kAoGuardBandMax, s), kAoGuardBandMax);
    s.blur_radius = 12;
    EXPECT_EQ(ao_guard_band_pixels(1, s), 16);

    // stats.json records the band used; the plan's AO line names it; raytraced ignores it.
    const nlohmann::json j = frame_stats(f, 1, 0.0);
    EXPECT_EQ(j["ao"]["guard_band"].get<int>(), f.ao_guard_band());
    EXPECT_NE(ao_radius_line(f).find("guard band auto"), std::string::npos) << ao_radius_line(f);
    Frame plain(scene, settings(AoMethod::Gtao, 0));
    EXPECT_EQ(ao_radius_line(plain).find("guard band"), std::string::npos);
    EXPECT_FALSE(frame_stats(plain, 1, 0.0)["ao"].contains("guard_band"));
    FrameSettings rt = settings(AoMethod::Raytraced, 32, 4);
    rt.buffers = {"AO"};
    Frame ray(scene, rt);
    ray.render();
    EXPECT_EQ(ray.ao_guard_band(), 0);
    EXPECT_THROW(ray.graph.find("band"), Error);  // not declared without a screen-space method
}

// Hybrid takes no band (is_screen_space): its confidence test sends every pixel with a gtao tap
// off screen to the rays (ssao/confidence.cpp, test (a)), and the rays see the off-screen wall
// that the band exists to show. So with --ao-guard-band the frame is the frame without it, bit for
// bit, the floor next to the wall still matches the closed form, and the AO line (render's stderr
// and `plan`), the plan's rules and stats.json say the band was ignored, and why.
TEST(GuardBand, HybridIgnoresTheBandItsRaysSeeOffScreen) {
    const Scene scene = wall_scene();
    const double d = 1.0;
    FrameSettings with = settings(AoMethod::Hybrid, 16);
    with.ao.hybrid_rays = 64;
    with.buffers.push_back("AO.rays");
    FrameSettings without = with;
    without.ao.guard_band = 0;
    Frame banded(scene, with), plain(scene, without);
    banded.render();
    plain.render();
    EXPECT_EQ(banded.ao_guard_band(), 0);
    EXPECT_FALSE(has_pass(banded, "rasterize.band"));
    const std::vector<golden::PlaneBytes> pb = golden::live_planes(banded), pp = golden::live_planes(plain);
    ASSERT_EQ(pb.size(), pp.size());
    ASSERT_GE(pb.size(), 5u) << "P, N, AO, AO.raw, AO.rays and beauty";
    for (size_t i = 0; i < pb.size(); ++i)
        EXPECT_TRUE(pb[i].name == pp[i].name && pb[i].bytes == pp[i].bytes && std::memcmp(pb[i].data, pp[i].data, pb[i].bytes) == 0)
            << pb[i].name;

    // The floor within d of the off-screen wall: traced, and the rays' mean matches the closed form
    // (64 rays: per-pixel noise about sqrt(O (1 - O) / 64) < 0.07, so over > 1000 pixels the mean
    // is within 0.01 unless the estimate is biased; gtao alone reads the open floor there, O < 0.01).
    const Stat st = against_wall(banded, banded.ao.ao, d);
    size_t traced = 0, n = 0;
    for (int y = 0; y < banded.gb.height; ++y)
        for (int x = 0; x < banded.gb.width; ++x) {
            const size_t i = size_t(y) * size_t(banded.gb.width) + size_t(x);
            if (!banded.gb.covered(i) || std::abs(banded.gb.normal[1].data[i] - 1.f) > 1e-6f) continue;
            const double h = banded.gb.position[2].data[i];
            if (h < 0.05 * d || h > 0.95 * d) continue;
            ++n;
            traced += banded.ao_rays.data[i] > 0.f ? 1 : 0;
        }
    std::printf("hybrid: %zu of %zu floor pixels within d of the wall traced; mean O %.4f, closed form %.4f\n", traced, n,
                st.mean + st.ref, st.ref);
    ASSERT_GT(st.n, 1000u);
    ASSERT_GT(st.ref, 0.1);
    EXPECT_EQ(traced, n);
    EXPECT_LT(std::abs(st.mean), 0.01);

    const std::string line = ao_radius_line(banded);
    EXPECT_NE(line.find("guard band ignored (hybrid traces rays at every pixel whose gtao taps leave the screen)"), std::string::npos) << line;
    EXPECT_NE(plan_text(banded).find(line), std::string::npos);
    const std::vector<std::string> rules = frame_rules();
    EXPECT_TRUE(std::any_of(rules.begin(), rules.end(), [](const std::string& r) {
        return r.rfind("--ao-guard-band 0", 0) == 0 && r.find("hybrid") != std::string::npos;
    }));
    const nlohmann::json j = frame_stats(banded, 1, 0.0);
    EXPECT_EQ(j["ao"]["guard_band"].get<int>(), 0) << "pixels used";

    // The banded estimator refuses what is not screen-space, as the plain one does.
    for (AoMethod m : {AoMethod::None, AoMethod::Raytraced, AoMethod::Hybrid}) {
        AoSettings s = with.ao;
        s.method = m;
        AoOutput out;
        AoStats stats;
        try {
            compute_screen_space_ao(s, banded.view, banded.gb, AoInputs{}, out, stats, 16);
            ADD_FAILURE() << ao_method_name(m) << " was not refused";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("'") + ao_method_name(m) + "' is not a screen-space AO method"), std::string::npos)
                << e.what();
        }
    }
}

TEST(GuardBand, Flag) {
    EXPECT_EQ(parse_ao_guard_band("auto"), kAoGuardBandAuto);
    EXPECT_EQ(parse_ao_guard_band("0"), 0);
    EXPECT_EQ(parse_ao_guard_band("256"), 256);
    for (const char* bad : {"257", "-1", "", "8px", "Auto", "1.5"}) EXPECT_THROW(parse_ao_guard_band(bad), UsageError) << bad;
    FrameSettings s = settings(AoMethod::Gtao, 300);
    EXPECT_THROW(Frame(wall_scene(), s), Error);
}
}  // namespace
}  // namespace obscura
