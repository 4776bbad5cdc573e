// The deep G-buffer's second depth layer (--ao-layers 2; Mara, McGuire, Nowrouzezahrai & Luebke,
// "Deep G-Buffers for Stable Global Illumination Approximation", HPG 2016) and the occluder
// thickness assumption (--ao-thickness), through the whole frame.
//
// Scene: builtin:wall (a floor z >= 0 in front of a wall at z = 0, the camera at (0, 2, 4) looking at
// (0, 0.3, 0)) plus one thin slab, a single quad facing the camera. A floor point at distance h from
// the wall, distance limit d: O = (acos c - c sqrt(1 - c^2)) / pi, c = h / d (the closed form of
// tests/test_ssao.cpp and tests/test_reference.cpp), as long as nothing else lies within d of it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <tbb/task_arena.h>

#include "apps/cli/render_command.h"
#include "core/error.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "scene/scene.h"
#include "ao_test_support.h"
#include "test_support.h"

using namespace obscura;
using namespace obscura::testing;  // wall_occlusion

namespace {
const dvec3 kCamera(0.0, 2.0, 4.0);  // builtin:wall's camera

// builtin:wall with a quad at z = slab_z, x in [-0.4, 0.4], y in [y0, y1], facing +z (the camera).
Scene wall_with_slab(double slab_z, double y0, double y1) {
    Scene s = load_scene("builtin:wall?H=100&size=50");
    const std::vector<dvec3> p = {{-0.4, y0, slab_z}, {0.4, y0, slab_z}, {0.4, y1, slab_z}, {-0.4, y1, slab_z}};
    append_mesh(s, p, std::vector<vec3>(4, vec3(0, 0, 1)), {}, {0, 1, 2, 0, 2, 3}, 0, 7);
    s.validate();
    return s;
}

std::unique_ptr<Frame> render(const Scene& scene, AoMethod m, int layers, float thickness, float radius = 1.0f, int band = 0) {
    FrameSettings s;
    s.ao.guard_band = band;
    s.width = 320;
    s.height = 240;
    s.ao.method = m;
    s.ao.samples = 16;
    s.ao.radius = radius;
    s.ao.layers = layers;
    s.ao.thickness = thickness;
    s.buffers = {"AO", "AO.raw", "P", "N"};
    if (layers == 2 && m != AoMethod::Raytraced) s.buffers.push_back("Z2"), s.buffers.push_back("N2");
    s.check_finite = true;
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}


bool is_floor(const GBuffer& gb, size_t i) { return gb.covered(i) && gb.normal[1].data[i] > 0.9999f; }
bool is_slab(const GBuffer& gb, size_t i, double slab_z) {
    return gb.covered(i) && std::abs(gb.position[2].data[i] - slab_z) < 1e-3;
}

// Floor pixels with 0.05 d <= h <= 0.95 d, |x| <= 2, within `px` pixels (a square) of a slab pixel.
std::vector<size_t> floor_near_slab(const GBuffer& gb, double slab_z, double d, int px) {
    std::vector<size_t> out;
    for (int y = 0; y < gb.height; ++y)
        for (int x = 0; x < gb.width; ++x) {
            const size_t i = size_t(y) * size_t(gb.width) + size_t(x);
            if (!is_floor(gb, i)) continue;
            const double h = gb.position[2].data[i];
            if (h < 0.05 * d || h > 0.95 * d || std::abs(gb.position[0].data[i]) > 2.0) continue;
            bool near = false;
            for (int dy = -px; dy <= px && !near; ++dy)
                for (int dx = -px; dx <= px && !near; ++dx) {
                    const int u = x + dx, v = y + dy;
                    if (u < 0 || v < 0 || u >= gb.width || v >= gb.height) continue;
                    near = is_slab(gb, size_t(v) * size_t(gb.width) + size_t(u), slab_z);
                }
            if (near) out.push_back(i);
        }
    return out;
}

struct Err { double bias = 0, mae = 0; };
Err error_against(const std::vector<size_t>& pixels, const Plane<float>& ao, const std::vector<double>& ref) {
    Err e;
    for (size_t k = 0; k < pixels.size(); ++k) {
        const double err = double(ao.data[pixels[k]]) - ref[k];
        e.bias += err;
        e.mae += std::abs(err);
    }
    e.bias /= double(pixels.size());
    e.mae /= double(pixels.size());
    return e;
}
}  // namespace

// Slab at z = 2.5, y in [1, 1.45]: it hides floor and wall near the corner from the camera, and lies
// more than d = 1 from every measured floor point (at least sqrt(1.55^2 + 1) away), so the true AO
// there is the closed form. One layer: taps that land on the slab see only the slab (out of range)
// and miss the wall behind it, so O comes out low. Two layers: the wall and floor behind the slab
// are the second layer, and gtao meets the closed form within test_ssao's 16-sample tolerance (0.045).
TEST(DeepGBuffer, SecondLayerRestoresTheWallBehindASlab) {
    const double slab_z = 2.5, d = 1.0;
    const Scene scene = wall_with_slab(slab_z, 1.0, 1.45);
    auto one = render(scene, AoMethod::Gtao, 1, 0.0f);
    auto two = render(scene, AoMethod::Gtao, 2, 0.0f);
    const std::vector<size_t> pixels = floor_near_slab(one->gb, slab_z, d, 24);
    ASSERT_GT(pixels.size(), 500u);
    std::vector<double> ref;
    for (size_t i : pixels) ref.push_back(wall_occlusion(one->gb.position[2].data[i], d));
    // The first layer is the same with or without the second.
    for (size_t i = 0; i < one->gb.depth.data.size(); ++i) ASSERT_EQ(one->gb.depth.data[i], two->gb.depth.data[i]) << i;
    const Err e1 = error_against(pixels, one->ao.ao_raw, ref), e2 = error_against(pixels, two->ao.ao_raw, ref);
    const Err b1 = error_against(pixels, one->ao.ao, ref), b2 = error_against(pixels, two->ao.ao, ref);
    std::printf("slab, gtao 16, %zu floor px near the slab: 1 layer raw bias %+.4f mae %.4f (blurred %.4f) | 2 layers raw bias %+.4f mae %.4f (blurred %.4f)\n",
                pixels.size(), e1.bias, e1.mae, b1.mae, e2.bias, e2.mae, b2.mae);
    EXPECT_LT(e2.mae, 0.045);
    EXPECT_LT(b2.mae, 0.045);
    EXPECT_GT(e1.mae, 0.045);  // one layer does not match
    // hemisphere, hbao and ssdo estimate other quantities (test_ssao.cpp), but they too must find
    // more of the wall's occlusion with the second layer (measured: bias up by 0.003 hemisphere, 0.03 hbao,
    // 0.009 ssdo).
    for (AoMethod m : {AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Ssdo}) {
        auto a = render(scene, m, 1, 0.0f), b = render(scene, m, 2, 0.0f);
        const Err ea = error_against(pixels, a->ao.ao_raw, ref), eb = error_against(pixels, b->ao.ao_raw, ref);
        std::printf("slab, %-10s: 1 layer raw bias %+.4f | 2 layers %+.4f\n", ao_method_name(m), ea.bias, eb.bias);
        EXPECT_GT(eb.bias, ea.bias) << ao_method_name(m);
    }
}

// Z2 at a slab pixel is the view depth of the floor or wall point behind it, on the same eye ray:
// with P the slab point, the ray is C + t (P - C) and Z scales with t, so Z2 = Z t_hit for the
// nearest of the floor (y = 0, z >= 0) and wall (z = 0, y >= 0) hits; N2 is that surface's normal.
// Off the slab nothing lies behind the (single-sided) floor and wall: Z2 = View::zfar, N2 = 0.
TEST(DeepGBuffer, SecondLayerDepthIsTheSurfaceBehind) {
    const double slab_z = 2.5;
    const Scene scene = wall_with_slab(slab_z, 1.0, 1.45);
    auto f = render(scene, AoMethod::Gtao, 2, 0.0f);
    const GBuffer& gb = f->gb;
    size_t slab = 0, open = 0;
    for (size_t i = 0; i < gb.depth.data.size(); ++i) {
        if (!gb.covered(i)) {
            EXPECT_EQ(f->z2.data[i], gb.background_depth);
            continue;
        }
        if (!is_slab(gb, i, slab_z)) {
            ASSERT_EQ(f->z2.data[i], gb.background_depth) << i;
            ASSERT_EQ(f->n2[0].data[i], 0.f);
            ASSERT_EQ(f->n2[1].data[i], 0.f);
            ASSERT_EQ(f->n2[2].data[i], 0.f);
            ++open;
            continue;
        }
        const dvec3 p(gb.position[0].data[i], gb.position[1].data[i], gb.position[2].data[i]);
        const dvec3 dir = p - kCamera;
        const double t_floor = -kCamera.y / dir.y, t_wall = -kCamera.z / dir.z;
        const bool floor_first = kCamera.z + t_floor * dir.z >= 0.0;  // the floor hit lies in front of the wall
        const double t = floor_first ? t_floor : t_wall;
        const double expected = double(gb.depth.data[i]) * t;
        ASSERT_NEAR(f->z2.data[i], expected, 2e-5 * expected) << i;
        EXPECT_NEAR(f->n2[1].data[i], floor_first ? 1.0 : 0.0, 1e-5) << i;
        EXPECT_NEAR(f->n2[2].data[i], floor_first ? 0.0 : 1.0, 1e-5) << i;
        ++slab;
    }
    EXPECT_GT(slab, 1000u);
    EXPECT_GT(open, 10000u);
}

// The separation bounds the second layer from below: with 100 (more than the scene's depth range in
// view) nothing lies far enough behind the first layer, so Z2 is the background everywhere.
TEST(DeepGBuffer, SeparationBoundsTheSecondLayer) {
    const Scene scene = wall_with_slab(2.5, 1.0, 1.45);
    FrameSettings s;
    s.width = 160;
    s.height = 120;
    s.ao.method = AoMethod::Gtao;
    s.ao.layers = 2;
    s.ao.layer_separation = 100.0f;
    s.buffers = {"Z2"};
    Frame f(scene, s);
    f.render();
    for (float z : f.z2.data) ASSERT_EQ(z, f.gb.background_depth);
}

// Thickness T: slab at z = 1.3, y in [0.35, 0.6], within d of floor points near the wall, with open
// space under it. One layer treats it as a solid block down to the floor (gtao's horizon over it),
// so O comes out high. With T = 0.45 (less than the slab's view-depth offset from those floor
// points, at least 0.56, and more than the wall's within d, at most 0.34 in this view), its taps
// are dropped and O moves towards the ray-traced integral (1024 rays per pixel, the test's reference).
TEST(DeepGBuffer, ThicknessFreesTheSpaceUnderAThinSlab) {
    const double slab_z = 1.3, d = 1.0;
    const Scene scene = wall_with_slab(slab_z, 0.35, 0.6);
    auto thick = render(scene, AoMethod::Gtao, 1, 0.0f);
    auto thin = render(scene, AoMethod::Gtao, 1, 0.45f);
    FrameSettings rs;
    rs.width = 320;
    rs.height = 240;
    rs.ao.method = AoMethod::Raytraced;
    rs.ao.samples = 1024;
    rs.ao.radius = float(d);
    rs.buffers = {"AO", "P", "N"};
    Frame reference(scene, rs);
    reference.render();
    const std::vector<size_t> pixels = floor_near_slab(thick->gb, slab_z, d, 24);
    ASSERT_GT(pixels.size(), 500u);
    std::vector<double> ref;
    for (size_t i : pixels) ref.push_back(reference.ao.ao.data[i]);
    const Err e_thick = error_against(pixels, thick->ao.ao_raw, ref), e_thin = error_against(pixels, thin->ao.ao_raw, ref);
    std::printf("thin slab, gtao 16, %zu px: no thickness bias %+.4f mae %.4f | T = 0.45 bias %+.4f mae %.4f\n", pixels.size(),
                e_thick.bias, e_thick.mae, e_thin.bias, e_thin.mae);
    EXPECT_LT(e_thin.mae, 0.75 * e_thick.mae);
    EXPECT_LT(std::abs(e_thin.bias), std::abs(e_thick.bias));
    // Without the slab, T = 0.45 changes no floor pixel's raw O in this view (the wall within d of a
    // floor point lies at most 0.39 in front of it in view depth).
    const Scene plain_scene = load_scene("builtin:wall?H=100&size=50");
    auto plain = render(plain_scene, AoMethod::Gtao, 1, 0.0f);
    auto plain_thin = render(plain_scene, AoMethod::Gtao, 1, 0.45f);
    size_t floor = 0;
    for (size_t i = 0; i < plain->gb.depth.data.size(); ++i)
        if (is_floor(plain->gb, i) && plain->gb.position[2].data[i] <= 0.95 * d) {
            ASSERT_EQ(plain->ao.ao_raw.data[i], plain_thin->ao.ao_raw.data[i]) << i;
            ++floor;
        }
    EXPECT_GT(floor, 1000u);
}

// --ao-layers 1 and thickness off are today's frame, bit for bit (tests/golden covers the methods'
// frames; here the options set explicitly, to their defaults' values, against not setting them).
TEST(DeepGBuffer, OneLayerIsTheDefault) {
    const Scene scene = wall_with_slab(2.5, 1.0, 1.45);
    for (AoMethod m : {AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo}) {
        FrameSettings s;
        s.width = 160;
        s.height = 120;
        s.ao.method = m;
        s.buffers = {"AO", "AO.raw"};
        Frame a(scene, s);
        a.render();
        s.ao.layers = 1;
        s.ao.layer_separation = 0.3f;
        s.ao.thickness = 0.0f;
        Frame b(scene, s);
        b.render();
        EXPECT_EQ(a.ao.ao.data, b.ao.ao.data) << ao_method_name(m);
        EXPECT_EQ(a.ao.ao_raw.data, b.ao.ao_raw.data) << ao_method_name(m);
        EXPECT_FALSE(b.is_live("Z2"));
    }
}

// The second layer and both rules are the same bits on 1 and 3 threads.
TEST(DeepGBuffer, ThreadCountDeterminism) {
    const Scene scene = wall_with_slab(1.3, 0.35, 0.6);
    for (AoMethod m : {AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo}) {
        std::unique_ptr<Frame> f[2];
        int k = 0;
        for (int threads : {1, 3}) {
            tbb::task_arena arena(threads);
            arena.execute([&] { f[k] = render(scene, m, 2, 0.45f); });
            ++k;
        }
        EXPECT_EQ(f[0]->z2.data, f[1]->z2.data) << ao_method_name(m);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(f[0]->n2[c].data, f[1]->n2[c].data) << ao_method_name(m);
        EXPECT_EQ(f[0]->ao.ao.data, f[1]->ao.ao.data) << ao_method_name(m);
        EXPECT_EQ(f[0]->ao.ao_raw.data, f[1]->ao.ao_raw.data) << ao_method_name(m);
    }
}

// --ao-layers 2 needs a depth pass; plain forward refuses it, and so does a guard band (Error, exit 2 on
// the command line).
TEST(DeepGBuffer, ForwardPipelineRefusesTwoLayers) {
    const Scene scene = load_scene("builtin:wall?H=100&size=50");
    FrameSettings s;
    s.width = 64;
    s.height = 48;
    s.ao.method = AoMethod::Gtao;
    s.ao.layers = 2;
    s.pipeline = Pipeline::Forward;
    EXPECT_THROW(Frame(scene, s), Error);
    s.ao.layers = 3;
    s.pipeline = Pipeline::Deferred;
    EXPECT_THROW(Frame(scene, s), Error);
}

// Both layers beyond the screen: with the guard band, layer 2 is drawn over the extended view too,
// and the AO pass reads it there. The slab scene's floor pixels still meet the closed form, the
// second layer still changes AO against the band alone, and any thread count gives the same bits.
TEST(DeepGBuffer, SecondLayerWithTheGuardBand) {
    const double slab_z = 2.5, d = 1.0;
    const Scene scene = wall_with_slab(slab_z, 1.0, 1.45);
    auto band1 = render(scene, AoMethod::Gtao, 1, 0.0f, 1.0f, 16);
    auto band2 = render(scene, AoMethod::Gtao, 2, 0.0f, 1.0f, 16);
    ASSERT_EQ(band2->ao_guard_band(), 16);
    const std::vector<size_t> pixels = floor_near_slab(band2->gb, slab_z, d, 24);
    ASSERT_GT(pixels.size(), 500u);
    std::vector<double> ref;
    for (size_t i : pixels) ref.push_back(wall_occlusion(band2->gb.position[2].data[i], d));
    const Err e1 = error_against(pixels, band1->ao.ao_raw, ref), e2 = error_against(pixels, band2->ao.ao_raw, ref);
    std::printf("slab with a 16 px band, gtao 16: 1 layer raw mae %.4f | 2 layers %.4f\n", e1.mae, e2.mae);
    EXPECT_LT(e2.mae, 0.045);
    EXPECT_GT(e1.mae, 0.045);
    std::unique_ptr<Frame> one_thread;
    tbb::task_arena(1).execute([&] { one_thread = render(scene, AoMethod::Gtao, 2, 0.0f, 1.0f, 16); });
    ASSERT_EQ(one_thread->ao.ao.data, band2->ao.ao.data);
    ASSERT_EQ(one_thread->ao.ao_raw.data, band2->ao.ao_raw.data);
}

// The flags: --ao-layers 1|2, --ao-layer-separation D > 0, --ao-thickness T > 0; anything else is a
// bad command line (UsageError, exit 1).
TEST(DeepGBuffer, Flags) {
    const RenderCommand c = parse_render_command(
        "render", {"--ao", "gtao", "--ao-layers", "2", "--ao-layer-separation", "0.3", "--ao-thickness", "0.1", "builtin:wall"});
    EXPECT_EQ(c.frame.ao.layers, 2);
    EXPECT_EQ(c.frame.ao.layer_separation, 0.3f);
    EXPECT_EQ(c.frame.ao.thickness, 0.1f);
    const RenderCommand d = parse_render_command("render", {"builtin:wall"});
    EXPECT_EQ(d.frame.ao.layers, 1);
    EXPECT_EQ(d.frame.ao.thickness, 0.0f);
    for (std::vector<std::string> bad : {std::vector<std::string>{"--ao-layers", "0"}, {"--ao-layers", "3"}, {"--ao-layers", "two"},
                                         {"--ao-layer-separation", "0"}, {"--ao-layer-separation", "inf"},
                                         {"--ao-thickness", "-0.1"}, {"--ao-thickness", "nan"}}) {
        bad.push_back("builtin:wall");
        EXPECT_THROW(parse_render_command("render", bad), UsageError) << bad[0] << " " << bad[1];
    }
}
