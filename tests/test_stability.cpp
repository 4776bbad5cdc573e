// Numerical stability of every kernel, through whole frames (the hard cases): shading with degenerate
// lights, every AO method and SSDO at radius 0, tiny and huge radii on scenes with sky pixels and
// partial screen-edge tiles, the Embree reference at grazing rays and zero distances. Every
// output must be finite and in range, with --check-finite (FrameSettings::check_finite) on, and
// that check must name the pass and the first bad pixel. The per-kernel closed-form hard cases
// live beside each kernel (test_shading, test_ssao, test_reference); these run the kernels as the
// frame graph composes them.
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "frame/frame.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "shading/light_culling.h"
#include "test_support.h"

using namespace obscura;

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();

FrameSettings settings(AoMethod method, float radius, int width = 100, int height = 70) {
    FrameSettings s;
    s.width = width;  // 100 x 70: partial 64-pixel tiles on the right and bottom edges
    s.height = height;
    s.buffers = {"all"};
    s.check_finite = true;
    s.ao.method = method;
    s.ao.radius = radius;
    s.ao.samples = 8;
    return s;
}

std::unique_ptr<Frame> render(const Scene& scene, const FrameSettings& s) {
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}

// Counts values outside [lo, hi] or not finite.
size_t out_of_range(const Plane<float>& p, float lo, float hi) {
    size_t bad = 0;
    for (float v : p.data) bad += (std::isfinite(v) && v >= lo && v <= hi) ? 0 : 1;
    return bad;
}

// A floor quad of half-size `half` at height y, facing +y, one material.
void add_floor(Scene& scene, double y, double half, uint32_t object = 0) {
    if (scene.materials.empty()) scene.materials.push_back(Material{});
    append_mesh(scene, {{-half, y, -half}, {half, y, -half}, {half, y, half}, {-half, y, half}}, {}, {}, {0, 2, 1, 0, 3, 2}, 0, object);
}
Camera camera_at(dvec3 eye, dvec3 target, float yfov = 1.0f) {
    Camera c;
    c.position = eye;
    c.forward = glm::normalize(vec3(target - eye));
    c.right = glm::normalize(glm::cross(c.forward, vec3(0, 1, 0)));
    c.up = glm::cross(c.right, c.forward);
    c.yfov = yfov;
    c.znear = 0.01f;
    return c;
}

const AoMethod kMethods[] = {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo, AoMethod::Raytraced};
}  // namespace

// Every AO method (and SSDO's direct and indirect planes) at radius 0 (screen space: exactly open;
// ray traced: refused), tiny, moderate and huge radii, on scenes with sky and screen edges: AO and
// AO.raw in [0, 1], exactly 0 on sky pixels, stderr in [0, 0.5], beauty finite and >= 0. In the
// deferred pipeline and in forward-zprepass (whose AO comes from the pre-pass's planes and whose
// shading is the second geometry pass); plain forward, which takes no AO, once per scene.
TEST(Stability, EveryAoMethodAtExtremeRadiiOnSkyAndEdges) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    int frames = 0;
    // A floor to the horizon seen from 1 unit up: sky above, floor cut by every screen edge.
    Scene horizon;
    add_floor(horizon, 0.0, 200.0);
    horizon.cameras.push_back(camera_at(dvec3(0.0, 1.0, 0.0), dvec3(0.0, 0.8, -10.0)));
    horizon.name = "horizon";
    for (const char* spec : {"horizon", "builtin:plane", "builtin:colonnade", "builtin:cornell"}) {
        Scene scene = std::string(spec) == "horizon" ? horizon : load_scene(spec);
        {
            FrameSettings s = settings(AoMethod::None, 0.5f);
            s.pipeline = Pipeline::Forward;
            std::unique_ptr<Frame> f;
            ASSERT_NO_THROW(f = render(scene, s)) << spec << " forward";
            ++frames;
            for (int k = 0; k < 3; ++k) EXPECT_EQ(out_of_range(f->beauty[k], 0.0f, 1e30f), 0u) << spec << " forward";
        }
        for (Pipeline pipeline : {Pipeline::Deferred, Pipeline::ForwardZPrepass})
        for (AoMethod m : kMethods)
            for (float radius : {0.0f, 1e-30f, 1e-6f, 0.5f, 1e6f, 1e30f}) {
                const std::string what = std::string(spec) + " " + pipeline_name(pipeline) + " " + ao_method_name(m) +
                                         " radius " + std::to_string(radius);
                FrameSettings s = settings(m, radius);
                s.pipeline = pipeline;
                if (radius == 0.0f) {
                    // A zero distance limit is outside --ao-radius's range (R > 0) for every method:
                    // the frame refuses it as the flag does.
                    EXPECT_THROW(render(scene, s), Error) << what;
                    continue;
                }
                std::unique_ptr<Frame> f;
                ASSERT_NO_THROW(f = render(scene, s)) << what;
                ++frames;
                const GBuffer& gb = f->gb;
                EXPECT_EQ(out_of_range(f->ao.ao, 0.0f, 1.0f), 0u) << what;
                if (!f->ao.ao_raw.empty()) EXPECT_EQ(out_of_range(f->ao.ao_raw, 0.0f, 1.0f), 0u) << what;
                if (m == AoMethod::Raytraced) EXPECT_EQ(out_of_range(f->ao_stderr, 0.0f, 0.5f), 0u) << what;
                for (int k = 0; k < 3; ++k) {
                    EXPECT_EQ(out_of_range(f->beauty[k], 0.0f, 1e30f), 0u) << what;
                    if (m == AoMethod::Ssdo) {
                        EXPECT_EQ(out_of_range(f->ao.ssdo_direct[k], 0.0f, 1e30f), 0u) << what;
                        EXPECT_EQ(out_of_range(f->ao.ssdo_indirect[k], 0.0f, 1e30f), 0u) << what;
                    }
                }
                size_t sky = 0, edge_covered = 0;
                for (size_t i = 0; i < f->ao.ao.data.size(); ++i) {
                    const int x = int(i % size_t(s.width)), y = int(i / size_t(s.width));
                    if (!gb.covered(i)) {
                        ++sky;
                        ASSERT_EQ(f->ao.ao.data[i], 0.0f) << what << " sky pixel " << x << "," << y;
                    } else if (x == 0 || y == 0 || x == s.width - 1 || y == s.height - 1) {
                        ++edge_covered;
                    }
                    if (radius == 0.0f) ASSERT_EQ(f->ao.ao.data[i], 0.0f) << what;
                }
                if (std::string(spec) == "horizon") {
                    EXPECT_GT(sky, 0u) << what;
                    EXPECT_GT(edge_covered, 0u) << what;
                }
            }
    }
    std::printf("AO stability: %d frames, every AO/AO.raw/stderr/SSDO/beauty value finite and in range\n", frames);
    // docs/testing.md: "244 whole frames": 4 scenes x 2 pipelines x 6 methods x the 5 positive
    // radii (0 is refused), plus plain forward once per scene.
    EXPECT_EQ(frames, 4 * (2 * 6 * 5 + 1));
    EXPECT_EQ(frames, 244);
}

// Degenerate lights through the shade pass: a point light exactly at a surface vertex and on the
// surface, a spot with equal inner and outer cones and one with a zero outer cone, a zero-length
// directional direction, a tiny range, zero and enormous intensities. Finite and >= 0 everywhere,
// in every pipeline, unculled and with clustered light lists.
TEST(Stability, DegenerateLightsShadeFinite) {
    Scene base;
    add_floor(base, 0.0, 2.0);
    base.materials[0].specular = vec3(0.5f);
    base.materials[0].shininess = 10000.0f;
    base.cameras.push_back(camera_at(dvec3(0.0, 1.0, 3.0), dvec3(0.0, 0.0, 0.0)));
    struct Case { const char* name; Light light; };
    std::vector<Case> cases;
    auto point = [](dvec3 p) {
        Light l;
        l.type = LightType::Point;
        l.position = p;
        l.intensity = 5.0f;
        return l;
    };
    cases.push_back({"point at a vertex", point(dvec3(2.0, 0.0, 2.0))});
    cases.push_back({"point on the surface", point(dvec3(0.0, 0.0, 0.0))});
    Light spot = point(dvec3(0.0, 1.0, 0.0));
    spot.type = LightType::Spot;
    spot.direction = vec3(0, -1, 0);
    spot.inner_cone = spot.outer_cone = 0.5f;
    cases.push_back({"spot inner == outer", spot});
    spot.inner_cone = spot.outer_cone = 0.0f;
    cases.push_back({"spot zero cone", spot});
    spot.direction = vec3(0.0f);
    cases.push_back({"spot zero direction", spot});
    Light dir;
    dir.type = LightType::Directional;
    dir.direction = vec3(0.0f);
    cases.push_back({"directional zero direction", dir});
    dir.direction = vec3(0, 1, 0);  // pointing away from the lit side: the floor is lit from below
    cases.push_back({"directional from below", dir});
    Light ranged = point(dvec3(0.0, 0.5, 0.0));
    ranged.range = 1e-30f;
    cases.push_back({"range 1e-30", ranged});
    Light dark = point(dvec3(0.0, 0.5, 0.0));
    dark.intensity = 0.0f;
    cases.push_back({"zero intensity", dark});
    Light bright = point(dvec3(0.0, 0.5, 0.0));
    bright.intensity = 1e30f;
    cases.push_back({"intensity 1e30", bright});
    // The largest float 1e-5 above the floor (1e10 x 3.4e38 would overflow), and an infinite one
    // (what 0.6 range^2 of --lights gave on a scene 1e20 across): shading caps the radiance.
    Light brightest = point(dvec3(0.0, 1e-5, 0.0));
    brightest.intensity = std::numeric_limits<float>::max();
    cases.push_back({"intensity FLT_MAX 1e-5 above the floor", brightest});
    Light infinite = point(dvec3(0.0, 0.5, 0.0));
    infinite.intensity = kInf;
    cases.push_back({"infinite intensity", infinite});
    for (const Case& c : cases)
        for (Pipeline pipeline : {Pipeline::Deferred, Pipeline::Forward, Pipeline::ForwardZPrepass})
            for (LightCulling culling : {LightCulling::None, LightCulling::Clustered}) {
                const std::string what = std::string(c.name) + ", " + pipeline_name(pipeline) + ", culling " + light_culling_name(culling);
                Scene scene = base;
                scene.lights = {c.light};
                FrameSettings s = settings(pipeline == Pipeline::Forward ? AoMethod::None : AoMethod::Gtao, 0.5f, 70, 50);
                s.pipeline = pipeline;
                s.light_culling = culling;
                std::unique_ptr<Frame> f;
                try {
                    f = render(scene, s);
                } catch (const Error& e) {
                    ADD_FAILURE() << what << ": " << e.what();
                    continue;
                }
                for (int k = 0; k < 3; ++k) EXPECT_EQ(out_of_range(f->beauty[k], 0.0f, kInf), 0u) << what;
            }
}

// --check-finite names the pass and the first pixel (row-major) of a non-finite value. Material
// colours are sanitised where they are resolved (albedo) and shading is finite by construction, so
// the values a pass can still write raw are the material's specular colour and shininess: a NaN
// there is caught by the pass that resolves that channel, naming channel and pixel.
TEST(Stability, CheckFiniteNamesThePassAndThePixel) {
    Scene scene;
    add_floor(scene, 0.0, 1.0);
    scene.materials[0].specular = vec3(0.5f);
    scene.materials[0].shininess = 20.0f;
    scene.cameras.push_back(camera_at(dvec3(0.0, 2.0, 2.0), dvec3(0.0, 0.0, 0.0)));
    FrameSettings s = settings(AoMethod::None, 0.5f, 64, 48);
    s.buffers = {};
    // The first covered pixel, from a clean frame.
    std::unique_ptr<Frame> clean = render(scene, s);
    size_t first = 0;
    while (first < clean->gb.depth.data.size() && !clean->gb.covered(first)) ++first;
    ASSERT_LT(first, clean->gb.depth.data.size());
    const std::string pixel = "at pixel (" + std::to_string(first % 64) + ", " + std::to_string(first / 64) + ")";
    struct Case { const char* pass; const char* channel; Material m; };
    Material nan_specular = scene.materials[0], nan_shininess = scene.materials[0];
    nan_specular.specular = vec3(std::nanf(""), 0.5f, 0.5f);
    nan_shininess.shininess = std::numeric_limits<float>::infinity();
    for (const Case& c : {Case{"gbuffer.specular", "specular.R", nan_specular}, Case{"gbuffer.shininess", "shininess", nan_shininess}}) {
        Scene bad = scene;
        bad.materials[0] = c.m;
        try {
            render(bad, s);
            ADD_FAILURE() << c.channel << " was not flagged";
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(std::string("pass '") + c.pass + "'"), std::string::npos) << what;
            EXPECT_NE(what.find(std::string(c.channel) + " " + pixel), std::string::npos) << what;
        }
        // Without the check the same frame renders, and shading keeps the image finite.
        FrameSettings unchecked = s;
        unchecked.check_finite = false;
        std::unique_ptr<Frame> f = render(bad, unchecked);
        for (int k = 0; k < 3; ++k) EXPECT_EQ(out_of_range(f->beauty[k], 0.0f, kInf), 0u) << c.channel;
    }
}

// The Embree reference at grazing rays and zero distances: a camera a hair above a floor looking
// along it, a camera exactly in the floor's plane, coincident duplicate floors, and degenerate
// ray queries. Depths are finite and positive or +inf; AO finite in [0, 1].
TEST(Stability, ReferenceAtGrazingRaysAndZeroDistances) {
    for (double height : {1e-3, 1e-6, 0.0}) {
        Scene scene;
        add_floor(scene, 0.0, 1e3);
        add_floor(scene, 0.0, 1e3, 1);  // coincident duplicate: zero distance between surfaces
        scene.cameras.push_back(camera_at(dvec3(0.0, height, 0.0), dvec3(0.0, height, -10.0)));
        FrameSettings s = settings(AoMethod::Raytraced, 0.5f, 96, 64);
        std::unique_ptr<Frame> f;
        ASSERT_NO_THROW(f = render(scene, s)) << "camera height " << height;
        EXPECT_EQ(out_of_range(f->ao.ao, 0.0f, 1.0f), 0u) << height;
        EXPECT_EQ(out_of_range(f->ao_stderr, 0.0f, 0.5f), 0u) << height;
        RayScene rays(scene, f->view);
        size_t hits = 0;
        for (int y = 0; y < s.height; ++y)
            for (int x = 0; x < s.width; ++x) {
                float d = rays.primary_depth(f->view, float(x) + 0.5f, float(y) + 0.5f);
                ASSERT_TRUE(d == kInf || (std::isfinite(d) && d >= f->view.znear)) << x << "," << y << " depth " << d;
                hits += d < kInf ? 1 : 0;
            }
        // Below 1e-2 the floor is nearer than the near plane wherever it is on screen.
        if (height >= 1e-3) EXPECT_GT(hits, 0u) << height;
        // Degenerate queries: zero direction, zero interval, interval at t = 0, reversed interval.
        RayScene::Hit hit;
        for (auto [dir, tnear, tfar] : std::initializer_list<std::tuple<vec3, float, float>>{
                 {vec3(0.0f), 0.0f, kInf}, {vec3(0, -1, 0), 0.0f, 0.0f}, {vec3(0, -1, 0), 0.0f, 1e-30f}, {vec3(0, -1, 0), 1.0f, 0.5f},
                 {vec3(1, 0, 0), 0.0f, kInf}}) {
            if (rays.intersect(vec3(0.0f), dir, tnear, tfar, hit)) {
                EXPECT_TRUE(std::isfinite(hit.t) && hit.t >= tnear && hit.t <= tfar) << hit.t;
            }
        }
        EXPECT_NO_THROW(rays.check_errors());
    }
}

// Clustered slices over an extreme depth range (the fuzzer found a far plane of ~1e38 over a near
// plane of 1e-6, whose ratio overflowed to infinity and divided 0 by 0 in the slice bounds): the
// slice scale stays finite and positive, slices stay in [0, slices) and never decrease with depth,
// and every cell's list is the one light that covers the whole screen.
TEST(Stability, ClusteredSlicesOverExtremeDepthRanges) {
    View view;
    view.width = 64;
    view.height = 32;
    ShadingLight sun;  // directional: in every list
    sun.type = LightType::Directional;
    sun.to_light = vec3(0, 0, 1);
    const float kMax = std::numeric_limits<float>::max();
    const std::pair<float, float> ranges[] = {{1e-6f, kMax}, {1e-30f, kInf}, {0.0f, 1e38f},        {kMax, kMax},
                                              {1e30f, kInf},  {1.0f, 1.0f},  {std::nanf(""), 10.0f}, {0.1f, 100.0f}};
    for (auto [z_near, z_far] : ranges) {
        const std::string what = "z_near " + std::to_string(z_near) + ", z_far " + std::to_string(z_far);
        CullStats stats;
        LightLists lists = build_clustered_light_lists(view, {sun}, z_near, z_far, stats);
        EXPECT_TRUE(std::isfinite(lists.slice_scale) && lists.slice_scale > 0.0f) << what << ": scale " << lists.slice_scale;
        int previous = 0;
        for (float z : {0.0f, 1e-20f, 1e-6f, 1e-3f, 1.0f, 1e3f, 1e10f, 1e30f, kMax, kInf}) {
            const int slice = lists.slice_of(z);
            EXPECT_GE(slice, previous) << what << ", z " << z;
            EXPECT_LT(slice, lists.slices) << what << ", z " << z;
            previous = slice;
            const LightSubset at = lists.at(63, 31, z);
            EXPECT_EQ(at.count, 1u) << what << ", z " << z;
        }
    }
}
