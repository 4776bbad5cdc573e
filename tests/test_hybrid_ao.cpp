// Hybrid AO (--ao hybrid): gtao where the confidence test trusts the depth buffer, the ray tracer
// where it does not. The merge is checked bit for bit against a gtao and a raytraced frame of the
// same settings; the confidence test against G-buffers built here by ray casting planes; the
// frame across thread counts; and the error against a 1024-ray reference on a scene whose
// occluder is partly off screen.
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "apps/cli/render_command.h"
#include "core/error.h"
#include "frame/frame.h"
#include "gbuffer/gbuffer.h"
#include "scene/scene.h"
#include "ssao/ssao.h"
#include "study/study.h"
#include "ao_test_support.h"

using namespace obscura;

namespace {
bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

FrameSettings settings(AoMethod m, int samples, int w = 160, int h = 90) {
    FrameSettings s;
    s.width = w;
    s.height = h;
    s.ao.method = m;
    s.ao.samples = samples;
    s.buffers = {"AO"};
    if (m != AoMethod::Raytraced) s.buffers.push_back("AO.raw");
    if (m == AoMethod::Hybrid) s.buffers.insert(s.buffers.end(), {"AO.confidence", "AO.rays"});
    return s;
}

std::unique_ptr<Frame> render(const Scene& scene, const FrameSettings& s) {
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}

TEST(HybridAo, RaytracedWhereLowConfidenceGtaoElsewhereBitForBit) {
    for (const char* name : {"builtin:cornell", "builtin:spheres?n=4&seg=16"}) {
        const Scene scene = load_scene(name);
        FrameSettings hs = settings(AoMethod::Hybrid, 8);
        hs.ao.hybrid_rays = 16;
        const auto hybrid = render(scene, hs);
        const auto gtao = render(scene, settings(AoMethod::Gtao, 8));
        const auto rt = render(scene, settings(AoMethod::Raytraced, 16));
        const GBuffer& gb = hybrid->gb;
        size_t traced = 0, confident = 0;
        for (size_t i = 0; i < gb.depth.data.size(); ++i) {
            const float c = hybrid->ao_confidence.data[i];
            ASSERT_TRUE(c == 0.f || c == 1.f) << name << " pixel " << i;
            ASSERT_TRUE(same_bits(hybrid->ao.ao_raw.data[i], gtao->ao.ao_raw.data[i])) << name << " AO.raw, pixel " << i;
            if (gb.covered(i) && c == 0.f) {
                ++traced;
                EXPECT_TRUE(same_bits(hybrid->ao.ao.data[i], rt->ao.ao.data[i])) << name << " traced pixel " << i;
                EXPECT_EQ(hybrid->ao_rays.data[i], 16.f) << name << " pixel " << i;
            } else {
                confident += gb.covered(i) ? 1 : 0;
                EXPECT_TRUE(same_bits(hybrid->ao.ao.data[i], gtao->ao.ao.data[i])) << name << " gtao pixel " << i;
                EXPECT_EQ(hybrid->ao_rays.data[i], 0.f) << name << " pixel " << i;
            }
        }
        // Both branches of the merge were exercised.
        EXPECT_GT(traced, 100u) << name;
        EXPECT_GT(confident, 100u) << name;
        const std::vector<PassStats> stats = hybrid->graph.stats();  // stats() returns a copy: keep it alive
        const PassStats* ps = nullptr;
        for (const PassStats& p : stats)
            if (p.name == "ao.trace") ps = &p;
        ASSERT_NE(ps, nullptr);
        EXPECT_EQ(ps->counters.at("pixels_traced").integer, traced) << name;
        EXPECT_EQ(ps->counters.at("rays").integer, traced * 17u) << name;  // 16 occlusion rays and one primary
    }
}

// Its screen-space half (gtao's footprints and the confidence test) is written for a perspective
// view, so it refuses a parallel projection as the screen-space methods do.
TEST(HybridAo, RefusesAnOrthographicCamera) {
    Scene scene = load_scene("builtin:cornell");
    ASSERT_FALSE(scene.cameras.empty());
    scene.cameras[0].orthographic = true;
    scene.cameras[0].name = "ortho";
    FrameSettings s = settings(AoMethod::Hybrid, 8);
    s.camera = 0;
    try {
        Frame bad(scene, s);
        ADD_FAILURE() << "hybrid accepted an orthographic camera";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--ao hybrid: camera 0 'ortho' is orthographic"), std::string::npos) << e.what();
    }
}

TEST(HybridAo, CommandLine) {
    const RenderCommand c = parse_render_command("render", {"builtin:cornell", "--ao", "hybrid", "--ao-hybrid-rays", "16"});
    ASSERT_TRUE(c.effects.ao.has_value());
    EXPECT_EQ(*c.effects.ao, AoMethod::Hybrid);
    EXPECT_EQ(c.frame.ao.hybrid_rays, 16);
    EXPECT_EQ(parse_render_command("render", {"builtin:cornell"}).frame.ao.hybrid_rays, 64);
    for (const char* bad : {"0", "65537", "x", "1.5"})
        EXPECT_THROW(parse_render_command("render", {"builtin:cornell", "--ao-hybrid-rays", bad}), UsageError) << bad;
    EXPECT_NE(render_help().find("--ao-hybrid-rays"), std::string::npos);
    EXPECT_EQ(parse_ao_method("hybrid"), AoMethod::Hybrid);
    EXPECT_STREQ(ao_method_name(AoMethod::Hybrid), "hybrid");
}

// ---- the confidence test on G-buffers cast here -------------------------------------------------
struct PlaneGeom { dvec3 point, normal; double x_max = 1e300; };  // x_max: the plane exists only where x < x_max

// ao_test_support.h's view, 60 degrees, with an up hint that also works looking straight down.
View look_at(dvec3 eye, dvec3 target, int w, int h) {
    const vec3 forward = glm::normalize(vec3(target - eye));
    return obscura::testing::look_at(eye, target, w, h, 60.0f, std::fabs(forward.y) > 0.99f ? vec3(0, 0, -1) : vec3(0, 1, 0));
}

// Depth (view-space z) and normal of the nearest plane through each pixel centre.
GBuffer cast(const View& v, const std::vector<PlaneGeom>& planes) {
    GBuffer gb;
    gb.width = v.width; gb.height = v.height;
    gb.depth.resize(v.width, v.height, gb.background_depth);
    for (auto& n : gb.normal) n.resize(v.width, v.height, 0.f);
    for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x) {
            const double sx = ((x + 0.5) * 2.0 / v.width - 1.0) * v.tan_half_x, sy = (1.0 - (y + 0.5) * 2.0 / v.height) * v.tan_half_y;
            const dvec3 dir = dvec3(v.right) * sx + dvec3(v.up) * sy + dvec3(v.forward);  // view z = 1 per unit t
            double best = 1e300;
            dvec3 bn(0.0);
            for (const PlaneGeom& p : planes) {
                const double dn = glm::dot(dir, p.normal);
                if (std::fabs(dn) < 1e-15) continue;
                const double t = glm::dot(p.point - v.eye, p.normal) / dn;
                if (t <= 0 || t >= best || (v.eye + dir * t).x >= p.x_max) continue;
                best = t;
                bn = p.normal;
            }
            if (best == 1e300) continue;
            const size_t i = size_t(y) * size_t(v.width) + size_t(x);
            gb.depth.data[i] = float(best);
            for (int c = 0; c < 3; ++c) gb.normal[c].data[i] = float(bn[c]);
        }
    return gb;
}

AoSettings gtao_settings(float radius) {
    AoSettings s;
    s.method = AoMethod::Gtao;
    s.samples = 16;
    s.radius = radius;
    return s;
}

TEST(HybridAo, ConfidenceFloorScreenEdgeAndDepthStep) {
    const int w = 160, h = 90;
    const float d = 0.5f;
    {
        // A floor filling the view: looking down from 3 m at 56 degrees, every pixel sees it.
        const View v = look_at({0, 3, 0}, {0, 0, -2}, w, h);
        const GBuffer gb = cast(v, {{{0, 0, 0}, {0, 1, 0}}});
        for (float z : gb.depth.data) ASSERT_LT(z, gb.background_depth);
        Plane<float> c;
        compute_ao_confidence(gtao_settings(d), v, gb, c);
        // The middle of the floor: its search footprint (about 12 pixels here) stays on the floor.
        const float z = gb.depth.at(w / 2, h / 2);
        const float radius_px = v.pixels_per_unit(1.f) * d / (z - d);
        ASSERT_LT(radius_px + 2.f, float(h / 2));
        EXPECT_EQ(c.at(w / 2, h / 2), 1.f);
        // Every pixel farther than the footprint from the border is confident: a flat floor hides nothing.
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float r = v.pixels_per_unit(1.f) * d / (gb.depth.at(x, y) - d) + 1.3f + 1.f;
                if (x > r && y > r && x + 1 + r < w && y + 1 + r < h) EXPECT_EQ(c.at(x, y), 1.f) << x << "," << y;
            }
        // A corner pixel: of the two sides of any slice at least one leaves the image (both
        // coordinates cannot stay within half a pixel when the offset is at least 1.3 pixels).
        for (auto [x, y] : {std::pair{0, 0}, std::pair{w - 1, 0}, std::pair{0, h - 1}, std::pair{w - 1, h - 1}})
            EXPECT_EQ(c.at(x, y), 0.f) << x << "," << y;
        // Without a radius gtao reads nothing and nothing is low-confidence.
        compute_ao_confidence(gtao_settings(0.f), v, gb, c);
        for (float x : c.data) EXPECT_EQ(x, 1.f);
    }
    {
        // A depth step: the near plane z = -2 covers x < 0, the far plane z = -4 is everywhere;
        // the step (2 m) is four radii. Seen head on from the origin, the edge is the middle column.
        const View v = look_at({0, 0, 0}, {0, 0, -1}, w, h);
        const GBuffer gb = cast(v, {{{0, 0, -2}, {0, 0, 1}, 0.0}, {{0, 0, -4}, {0, 0, 1}}});
        ASSERT_NEAR(gb.depth.at(w / 2 - 1, h / 2), 2.f, 1e-5f);
        ASSERT_NEAR(gb.depth.at(w / 2, h / 2), 4.f, 1e-5f);
        Plane<float> c;
        compute_ao_confidence(gtao_settings(d), v, gb, c);
        // On the far plane beside the edge (footprint ~11 px): the near plane hides the part of
        // its ball that lies in front of the far plane.
        for (int dx = 0; dx < 3; ++dx) EXPECT_EQ(c.at(w / 2 + dx, h / 2), 0.f) << dx;
        // On the near plane beside the edge: its taps see the far plane behind its ball, so the
        // ball's open side is known empty.
        for (int dx = 1; dx < 4; ++dx) EXPECT_EQ(c.at(w / 2 - dx, h / 2), 1.f) << dx;
        // On the far plane well away from the edge, and on the near plane well away: confident.
        EXPECT_EQ(c.at(w / 2 + 40, h / 2), 1.f);
        EXPECT_EQ(c.at(w / 2 - 40, h / 2), 1.f);
        // (c) A second layer: behind the near plane's pixels the far plane (depth 4), nothing
        // behind the far plane's. The far pixels' hidden segments lie within d = 0.5 of depth 4,
        // so they begin beyond 3.5: a separation of 0.1 (gap [2, 2.1)) shows them empty or
        // occupied by Z2, and the pixels become confident; a separation of 1.8 (gap [2, 3.8))
        // leaves their start in the gap, unseen, and they stay low-confidence.
        const GBuffer far = cast(v, {{{0, 0, -4}, {0, 0, 1}}});
        Plane<float> z2(w, h, gb.background_depth);
        for (size_t i = 0; i < z2.data.size(); ++i)
            if (gb.depth.data[i] < 3.f) z2.data[i] = far.depth.data[i];
        Plane<float> near_gap, wide_gap;
        compute_ao_confidence(gtao_settings(d), v, gb, near_gap, &z2, 0.1f);
        compute_ao_confidence(gtao_settings(d), v, gb, wide_gap, &z2, 1.8f);
        for (int dx = 0; dx < 3; ++dx) {
            EXPECT_EQ(near_gap.at(w / 2 + dx, h / 2), 1.f) << dx;
            EXPECT_EQ(wide_gap.at(w / 2 + dx, h / 2), 0.f) << dx;
        }
        // Z2 only removes flags: every pixel confident with one layer stays confident.
        for (size_t i = 0; i < c.data.size(); ++i) {
            if (c.data[i] == 1.f) ASSERT_EQ(near_gap.data[i], 1.f) << i;
            if (c.data[i] == 1.f) ASSERT_EQ(wide_gap.data[i], 1.f) << i;
        }
    }
    {
        // A floor meeting a wall (z = -3), no jump anywhere: the part of a floor pixel's ball
        // behind the wall is hidden, but only behind a surface joined to the floor, so the floor
        // beside the corner is confident, like the rest of the picture away from its border.
        const View v = look_at({0, 1.5, 0}, {0, 0.5, -3}, w, h);
        const GBuffer gb = cast(v, {{{0, 0, 0}, {0, 1, 0}}, {{0, 0, -3}, {0, 0, 1}}});
        Plane<float> c;
        compute_ao_confidence(gtao_settings(d), v, gb, c);
        int checked = 0;
        for (int y = 0; y < h; ++y) {
            const size_t i = size_t(y) * size_t(w) + size_t(w / 2);
            if (gb.normal[1].data[i] != 1.f) continue;  // the wall
            const float zv = gb.depth.data[i];
            // World distance of the floor point from the wall plane.
            const double sy = (1.0 - (y + 0.5) * 2.0 / h) * v.tan_half_y;
            const dvec3 p = v.eye + (dvec3(v.up) * sy + dvec3(v.forward)) * double(zv);
            if (p.z + 3.0 > 0.4 || p.z + 3.0 < 0.05) continue;
            const float r = v.pixels_per_unit(1.f) * d / (zv - d) + 2.3f;
            if (y + 1 + r >= h || y < r) continue;
            EXPECT_EQ(c.at(w / 2, y), 1.f) << "floor pixel " << y << ", " << p.z + 3.0 << " from the wall";
            ++checked;
        }
        EXPECT_GT(checked, 0);
    }
}

TEST(HybridAo, BitIdenticalForOneAndThreeThreads) {
    static tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 3);
    const Scene scene = load_scene("builtin:spheres?n=4&seg=16");
    FrameSettings s = settings(AoMethod::Hybrid, 8, 270, 150);  // tiles partial at the right and bottom
    s.ao.hybrid_rays = 8;
    std::vector<std::vector<float>> planes[2];
    for (int k = 0; k < 2; ++k) {
        tbb::task_arena arena(k == 0 ? 1 : 3);
        arena.execute([&] {
            const auto f = render(scene, s);
            for (const Plane<float>* p : {&f->ao.ao, &f->ao.ao_raw, &f->ao_confidence, &f->ao_rays, &f->beauty[0]})
                planes[k].emplace_back(p->data.begin(), p->data.end());
        });
    }
    for (size_t p = 0; p < planes[0].size(); ++p) {
        ASSERT_EQ(planes[0][p].size(), planes[1][p].size());
        EXPECT_EQ(std::memcmp(planes[0][p].data(), planes[1][p].data(), planes[0][p].size() * sizeof(float)), 0) << "plane " << p;
    }
}

// The floor under a ceiling, the camera between them looking forward and down: the ceiling over
// the nearest floor is behind the camera, where gtao cannot see it; the confidence test flags the
// bottom rows (their footprints leave the image), and the ray tracer sees the ceiling there.
TEST(HybridAo, LowerErrorThanGtaoWithAnOffScreenOccluder) {
    const Scene scene = load_scene("builtin:ceiling?h=1");
    auto with_radius = [](FrameSettings s) { s.ao.radius = 1.5f; return s; };
    FrameSettings hs = with_radius(settings(AoMethod::Hybrid, 16));
    hs.ao.hybrid_rays = 64;
    const auto hybrid = render(scene, hs);
    const auto gtao = render(scene, with_radius(settings(AoMethod::Gtao, 16)));
    const auto ref = render(scene, with_radius(settings(AoMethod::Raytraced, 1024)));
    std::vector<uint8_t> mask(ref->gb.depth.data.size());
    size_t traced = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
        mask[i] = ref->gb.covered(i) ? 1 : 0;
        traced += hybrid->ao_rays.data[i] > 0.f ? 1 : 0;
    }
    ASSERT_GT(traced, 0u);
    const AoErrorMetrics eh = ao_error_metrics(hybrid->ao.ao, ref->ao.ao, mask);
    const AoErrorMetrics eg = ao_error_metrics(gtao->ao.ao, ref->ao.ao, mask);
    std::printf("ceiling: traced %zu of %llu pixels; RMSE hybrid %.4f, gtao %.4f\n", traced, (unsigned long long)eh.pixels, eh.rmse, eg.rmse);
    EXPECT_LT(eh.rmse, eg.rmse);
}
}  // namespace
