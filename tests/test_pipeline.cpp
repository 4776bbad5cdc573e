// Whole frames through the frame graph: determinism across thread counts, the rasterizer's
// visibility against Embree primary rays, culling that changes no pixel, and the pass and channel
// sets the scene rules promise.
#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "frame/frame.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;

namespace {
std::unique_ptr<Frame> render(const Scene& scene, FrameSettings s, int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}
FrameSettings small(std::vector<std::string> buffers = {"all"}) {
    FrameSettings s;
    s.width = 160;
    s.height = 112;
    s.buffers = std::move(buffers);
    s.check_finite = true;
    return s;
}
std::vector<std::string> live_passes(const Frame& f) {
    std::vector<std::string> out;
    for (const PassReport& r : f.graph.pass_reports())
        if (r.live) out.push_back(r.name);
    return out;
}
bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

void expect_identical(const Frame& a, const Frame& b, const std::string& what) {
    EXPECT_EQ(a.gb.depth.data, b.gb.depth.data) << what;
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(a.gb.position[k].data, b.gb.position[k].data) << what;
        EXPECT_EQ(a.gb.normal[k].data, b.gb.normal[k].data) << what;
        EXPECT_EQ(a.gb.albedo[k].data, b.gb.albedo[k].data) << what;
        EXPECT_EQ(a.gb.specular[k].data, b.gb.specular[k].data) << what;
        EXPECT_EQ(a.beauty[k].data, b.beauty[k].data) << what;
    }
    EXPECT_EQ(a.gb.shininess.data, b.gb.shininess.data) << what;
    EXPECT_EQ(a.gb.id.data, b.gb.id.data) << what;
    EXPECT_EQ(a.gb.overdraw.data, b.gb.overdraw.data) << what;
    EXPECT_EQ(a.ao.ao.data, b.ao.ao.data) << what;
    EXPECT_EQ(a.ao.ao_raw.data, b.ao.ao_raw.data) << what;
    EXPECT_EQ(a.ao_stderr.data, b.ao_stderr.data) << what;
}
}  // namespace

TEST(Determinism, EveryBufferBitIdenticalWithOneTwoAndFiveThreads) {
    for (const char* spec : {"builtin:cornell", "builtin:spheres?n=4&seg=24", "builtin:colonnade"}) {
        Scene scene = load_scene(spec);
        for (AoMethod m : {AoMethod::None, AoMethod::Hemisphere, AoMethod::Gtao, AoMethod::Raytraced}) {
            FrameSettings s = small();
            s.ao.method = m;
            s.ao.samples = 8;
            auto one = render(scene, s, 1);
            auto two = render(scene, s, 2);
            auto five = render(scene, s, 5);
            std::string what = std::string(spec) + " ao " + ao_method_name(m);
            expect_identical(*one, *two, what + " 1 vs 2 threads");
            expect_identical(*one, *five, what + " 1 vs 5 threads");
        }
    }
}

// The scene without its BLEND triangles: those are not in the opaque depth (the transparent pass
// composites them over the shaded image without writing Z), so the oracle traces the rest.
Scene opaque_part(const Scene& scene) {
    Scene o = scene;
    o.indices.clear();
    o.triangle_material.clear();
    o.triangle_object.clear();
    for (size_t t = 0; t < scene.triangle_count(); ++t) {
        if (scene.materials[scene.triangle_material[t]].alpha_mode == AlphaMode::Blend) continue;
        o.indices.insert(o.indices.end(), scene.indices.begin() + 3 * t, scene.indices.begin() + 3 * t + 3);
        o.triangle_material.push_back(scene.triangle_material[t]);
        o.triangle_object.push_back(scene.triangle_object[t]);
    }
    return o;
}

// The rasterizer's nearest opaque surface against Embree primary rays through pixel centres.
void check_against_embree(const Scene& full_scene, int width, int height) {
    const Scene scene = opaque_part(full_scene);
    FrameSettings s;
    s.width = width;
    s.height = height;
    s.buffers = {"Z"};
    auto f = render(full_scene, s, 2);
    RayScene rays(scene, f->view);
    size_t covered = 0, agree = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            size_t i = size_t(y) * width + x;
            float ray_depth = rays.primary_depth(f->view, float(x) + 0.5f, float(y) + 0.5f);
            bool raster_hit = f->gb.covered(i);
            bool ray_hit = std::isfinite(ray_depth);
            if (!raster_hit && !ray_hit) continue;
            ++covered;
            if (raster_hit && ray_hit && std::abs(f->gb.depth.data[i] - ray_depth) <= 1e-3f * ray_depth) ++agree;
        }
    ASSERT_GT(covered, size_t(width * height / 20)) << scene.name;
    double fraction = double(agree) / double(covered);
    EXPECT_GE(fraction, 0.999) << scene.name << ": " << covered - agree << " of " << covered << " pixels disagree";
}

TEST(Visibility, AgreesWithEmbreePrimaryRaysOnBuiltinScenes) {
    check_against_embree(load_scene("builtin:colonnade"), 320, 180);
    check_against_embree(load_scene("builtin:spheres?n=6&seg=32"), 320, 180);
}

TEST(Visibility, AgreesWithEmbreePrimaryRaysOnRealScenes) {
    OBSCURA_REQUIRE_SHARED();
    std::string dir = obscura::testing::shared_dir() + "/scenes/";
    check_against_embree(load_scene(dir + "DamagedHelmet/glTF/DamagedHelmet.gltf"), 320, 240);
    check_against_embree(load_scene(dir + "FZKHaus/" + "FZKHaus.glb"), 320, 240);
}

TEST(Culling, ChangesNoPixelAndAllocatesLess) {
    Scene scene = load_scene("builtin:cornell");
    FrameSettings planned = small({});
    planned.ao.method = AoMethod::Gtao;
    FrameSettings forced = planned;
    forced.no_cull = true;
    auto a = render(scene, planned, 2);
    auto b = render(scene, forced, 2);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a->beauty[k].data, b->beauty[k].data);
    EXPECT_LT(a->total_bytes(), b->total_bytes());
    EXPECT_LT(live_passes(*a).size(), live_passes(*b).size());
}

TEST(Plan, PassesAndChannelsFollowTheScene) {
    // Cornell: lights, no specular material (all matte), ambient on.
    Scene cornell = load_scene("builtin:cornell");
    {
        Frame f(cornell, small({}));
        auto live = live_passes(f);
        EXPECT_TRUE(has(live, "rasterize"));
        EXPECT_TRUE(has(live, "gbuffer.N"));
        EXPECT_FALSE(has(live, "gbuffer.P")) << "nobody reads world positions for the beauty image";
        EXPECT_FALSE(has(live, "gbuffer.id"));
        EXPECT_FALSE(f.is_live("overdraw"));
        bool specular = false;
        for (const Material& m : cornell.materials) specular = specular || m.specular != vec3(0.0f);
        EXPECT_EQ(f.is_live("specular"), specular);
    }
    // No lights (and no default light): no normal channel.
    {
        FrameSettings s = small({});
        s.default_light = false;
        Scene dark = cornell;
        dark.lights.clear();
        Frame f(dark, s);
        EXPECT_FALSE(f.is_live("N"));
        EXPECT_FALSE(f.is_live("specular"));
        EXPECT_TRUE(f.is_live("albedo"));
    }
    // Zero ambient: no AO pass unless its plane is asked for.
    {
        FrameSettings s = small({});
        s.ao.method = AoMethod::Gtao;
        s.ambient = vec3(0.0f);
        Frame f(cornell, s);
        EXPECT_FALSE(has(live_passes(f), "ao.gtao"));
        s.buffers = {"AO"};
        Frame g(cornell, s);
        EXPECT_TRUE(has(live_passes(g), "ao.gtao"));
        EXPECT_TRUE(g.is_live("AO"));
    }
    // Specular spheres keep the specular channels.
    {
        Frame f(load_scene("builtin:spheres?n=3&seg=16"), small({}));
        EXPECT_TRUE(f.is_live("specular"));
        EXPECT_TRUE(f.is_live("shininess"));
    }
    // Buffers on request, and bad names refused.
    {
        Frame f(cornell, small({"P", "overdraw"}));
        EXPECT_TRUE(f.is_live("P"));
        EXPECT_TRUE(f.is_live("overdraw"));
        EXPECT_THROW(Frame(cornell, small({"nope"})), obscura::Error);
        EXPECT_THROW(Frame(cornell, small({"AO.stderr"})), obscura::Error);
    }
}

TEST(Precision, SceneAMillionUnitsFromTheOriginGivesTheSameBuffers) {
    Scene near = load_scene("builtin:colonnade");
    Scene far = near;
    const dvec3 offset(1e6, 2e5, -1e6);
    for (dvec3& p : far.positions) p += offset;
    for (Light& l : far.lights) l.position += offset;
    for (Camera& c : far.cameras) c.position += offset;
    FrameSettings s = small({"Z", "N", "albedo", "id"});
    auto a = render(near, s, 2);
    auto b = render(far, s, 2);
    // Camera-relative transforms: positions stay in double until the rasterizer subtracts the eye
    // (ARCHITECTURE.md, "World"), and this offset and the colonnade's coordinates are exact in
    // double, so the camera-relative vertices are the near scene's exactly, and so is every buffer
    // (docs/testing.md: "bit-identical"). Compared word for word, every pixel, sky included.
    auto same_words = [](const auto& x, const auto& y) {
        return x.data.size() == y.data.size() && std::memcmp(x.data.data(), y.data.data(), x.data.size() * sizeof x.data[0]) == 0;
    };
    ASSERT_FALSE(a->gb.depth.empty());
    EXPECT_TRUE(same_words(a->gb.depth, b->gb.depth)) << "Z";
    EXPECT_TRUE(same_words(a->gb.id, b->gb.id)) << "id";
    for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(same_words(a->gb.normal[k], b->gb.normal[k])) << "N " << k;
        EXPECT_TRUE(same_words(a->gb.albedo[k], b->gb.albedo[k])) << "albedo " << k;
        EXPECT_TRUE(same_words(a->beauty[k], b->beauty[k])) << "beauty " << k;
    }
}
