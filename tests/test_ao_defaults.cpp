// Where a frame's AO radius came from (a flag, the scene's extras, the default: a fraction of the
// scene's bounding-sphere radius) and the warnings when it does not fit the scene: a scene in
// millimetres under a radius of 0.5 gets screen-space AO whose radius is far under a pixel, and a
// fitting radius (the default among them) gets no warning.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>
#include <string>
#include <vector>

#include "frame/ao_warnings.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "report/report.h"
#include "scene/scene.h"
#include "study/study.h"
#include "ao_test_support.h"

using namespace obscura;

namespace {
constexpr int kWidth = 160, kHeight = 120;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// The colonnade (metres) in millimetres, framed by frame_bounds (its own camera dropped, so the
// bounds below hold for the view).
Scene millimetre_colonnade() {
    Scene s = load_scene("builtin:colonnade");
    for (dvec3& p : s.positions) p *= 1000.0;
    for (Light& l : s.lights) {
        l.position *= 1000.0;
        l.range *= 1000.0f;
    }
    s.cameras.clear();
    s.name = "colonnade-in-mm";
    return s;
}

struct SphereView {
    double radius = 0, distance = 0, tan_half_y = 0;
};
// frame_bounds looks at the centre of the bounding sphere from `distance`: every covered point's
// view depth lies in [distance - radius, distance + radius], so View::pixels_per_unit(z) lies in
// [H / (2 tan(yfov/2) (distance + radius)), H / (2 tan(yfov/2) (distance - radius))].
SphereView sphere_view(const Scene& s) {
    dvec3 lo, hi;
    s.bounds(lo, hi);
    const Camera cam = frame_bounds(s, float(kWidth) / float(kHeight));
    SphereView v;
    v.radius = 0.5 * glm::length(hi - lo);
    v.distance = glm::length(cam.position - 0.5 * (lo + hi));
    v.tan_half_y = std::tan(0.5 * double(cam.yfov));
    return v;
}
// The default radius the resolution should give the scene, from its bounds and the documented fraction.
float expected_default_radius(const Scene& s) {
    dvec3 lo, hi;
    s.bounds(lo, hi);
    return float(kDefaultAoRadiusFraction * 0.5 * glm::length(hi - lo));
}
std::string expected_default_source(const Scene& s) {
    dvec3 lo, hi;
    s.bounds(lo, hi);
    char buf[128];
    std::snprintf(buf, sizeof buf, "default (%g%% of the bounding-sphere radius %.4g)", 100.0 * kDefaultAoRadiusFraction,
                  0.5 * glm::length(hi - lo));
    return buf;
}
// The warnings' "AO radius R (source)".
std::string radius_words(float radius, const std::string& source) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "AO radius %g (", double(radius));
    return buf + source + ")";
}
constexpr float kMetre = 0.5f;  // the fixed default before the scene-fitted one: far under a pixel in millimetres

double most_pixels_per_unit(const SphereView& v) { return kHeight / (2.0 * v.tan_half_y * (v.distance - v.radius)); }
double fewest_pixels_per_unit(const SphereView& v) { return kHeight / (2.0 * v.tan_half_y * (v.distance + v.radius)); }

struct Rendered {
    std::unique_ptr<Frame> frame;
    nlohmann::json stats;
};
Rendered render(const Scene& scene, AoMethod method, const EffectOverrides& given = {}) {
    EffectOverrides o = given;
    o.ao = method;
    FrameSettings fs;
    fs.width = kWidth;
    fs.height = kHeight;
    if (method != AoMethod::None) fs.buffers = {"AO"};  // live whatever the scene's ambient light
    resolve_scene_effects(scene, o).apply_to(fs);
    Rendered r;
    r.frame = std::make_unique<Frame>(scene, fs);
    r.frame->render();
    r.stats = frame_stats(*r.frame, 1, 0.0);
    return r;
}
}  // namespace

TEST(AoDefaults, RadiusSourceIsFlagSceneExtrasOrDefault) {
    Scene scene = load_scene("builtin:cornell");
    SceneEffects e = resolve_scene_effects(scene, {});
    EXPECT_EQ(e.ao_radius_source, expected_default_source(scene));
    EXPECT_EQ(e.ao_radius_source, "default (5% of the bounding-sphere radius 1.732)") << "the Cornell box is a 2-unit cube";
    EXPECT_EQ(e.ao_radius, expected_default_radius(scene));
    EXPECT_NEAR(e.ao_radius, 0.05 * std::sqrt(3.0), 1e-6);
    // A scene of no size has nothing to take a fraction of: the fixed default.
    const Scene empty;
    EXPECT_EQ(resolve_scene_effects(empty, {}).ao_radius, AoSettings{}.radius);
    EXPECT_EQ(resolve_scene_effects(empty, {}).ao_radius_source, "default");
    // Only the resolution fits the radius: FrameSettings built directly (the golden frames) keep 0.5.
    EXPECT_EQ(FrameSettings{}.ao.radius, 0.5f);
    scene.extras_json = R"({"obscura": {"ao_radius": 0.25}})";
    e = resolve_scene_effects(scene, {});
    EXPECT_EQ(e.ao_radius_source, "scene extras");
    EXPECT_EQ(e.ao_radius, 0.25f);
    EffectOverrides o;
    o.ao_radius = 0.125f;
    e = resolve_scene_effects(scene, o);
    EXPECT_EQ(e.ao_radius_source, "flag") << "the caller's value wins over the extras";
    EXPECT_EQ(e.ao_radius, 0.125f);
    o.ao_radius.reset();
    o.ao_samples = 4;  // another override says nothing about the radius
    EXPECT_EQ(resolve_scene_effects(scene, o).ao_radius_source, "scene extras");

    // stats.json and the plan carry the value with its source.
    scene.extras_json = "";
    const std::string fitted_source = expected_default_source(scene);
    const float fitted = expected_default_radius(scene);
    for (const auto& [extras, given, source, radius] :
         {std::tuple<const char*, float, const char*, float>{"", 0.f, fitted_source.c_str(), fitted},
          {R"({"obscura": {"ao_radius": 0.25}})", 0.f, "scene extras", 0.25f},
          {R"({"obscura": {"ao_radius": 0.25}})", 0.75f, "flag", 0.75f}}) {
        SCOPED_TRACE(source);
        scene.extras_json = extras;
        EffectOverrides g;
        if (given > 0.f) g.ao_radius = given;
        Rendered r = render(scene, AoMethod::Gtao, g);
        EXPECT_EQ(r.stats["ao_radius"].get<float>(), radius);
        EXPECT_EQ(r.stats["ao_radius_source"], source);
        EXPECT_EQ(r.stats["ao"]["radius"].get<float>(), radius) << "the existing key stays";
        char line[160];
        std::snprintf(line, sizeof line, "radius %g (%s)", double(radius), source);
        EXPECT_TRUE(contains(plan_text(*r.frame), line)) << plan_text(*r.frame);
        EXPECT_TRUE(contains(ao_radius_line(*r.frame), line)) << ao_radius_line(*r.frame);
    }
}

TEST(AoDefaults, SuggestedRadiusIsAFractionOfTheBoundingSphere) {
    const Scene scene = millimetre_colonnade();
    const double r = 0.05 * sphere_view(scene).radius;
    const double s = suggested_ao_radius(scene);
    EXPECT_NEAR(s, r, 0.05 * r) << "two significant digits are within 5%";
    const double unit = std::pow(10.0, std::floor(std::log10(s)) - 1.0);
    EXPECT_NEAR(s / unit, std::round(s / unit), 1e-6) << s << " has more than two significant digits";
}

TEST(AoDefaults, MillimetreSceneUnderAMetreRadiusIsWarnedAbout) {
    const Scene scene = millimetre_colonnade();
    const SphereView v = sphere_view(scene);
    // Even at the nearest point half a unit is far under a pixel.
    ASSERT_LT(most_pixels_per_unit(v) * kMetre, 1.0);
    EffectOverrides metre;
    metre.ao_radius = kMetre;
    for (AoMethod m : obscura::testing::kScreenSpaceMethods) {
        SCOPED_TRACE(ao_method_name(m));
        Rendered r = render(scene, m, metre);
        const AoRadiusCoverage c = ao_radius_coverage(r.frame->gb, r.frame->view, r.frame->settings.ao.radius);
        ASSERT_GT(c.covered, 0u);
        EXPECT_EQ(c.under_one_pixel, c.covered) << "every covered pixel lies within the bounding sphere";
        const std::vector<std::string> w = ao_warnings(*r.frame);
        ASSERT_FALSE(w.empty());
        const std::string& first = w.front();
        EXPECT_TRUE(contains(first, "under one pixel at " + std::to_string(c.covered) + " of the " + std::to_string(c.covered)))
            << first;
        for (const std::string& part : {scene.name, std::string("--ao ") + ao_method_name(m), std::string("0.5 (flag)"),
                                        std::string("--ao-radius ")})
            EXPECT_TRUE(contains(first, part)) << part << " in: " << first;
        EXPECT_EQ(r.stats["warnings"], nlohmann::json(w));
        EXPECT_EQ(ao_warnings(*r.frame), w) << "deterministic";
    }
}

TEST(AoDefaults, FittingRadiusGetsNoWarning) {
    Scene scene = millimetre_colonnade();
    const SphereView v = sphere_view(scene);
    const float fitting = float(suggested_ao_radius(scene));
    // Even at the farthest point the suggested radius covers more than a pixel.
    ASSERT_GE(fewest_pixels_per_unit(v) * fitting, 1.0);
    EffectOverrides flag;
    flag.ao_radius = fitting;
    Rendered by_flag = render(scene, AoMethod::Gtao, flag);
    EXPECT_EQ(by_flag.stats["ao_radius_source"], "flag");
    EXPECT_TRUE(ao_warnings(*by_flag.frame).empty()) << ao_warnings(*by_flag.frame).front();
    EXPECT_TRUE(by_flag.stats["warnings"].empty());
    const AoRadiusCoverage c = ao_radius_coverage(by_flag.frame->gb, by_flag.frame->view, fitting);
    EXPECT_EQ(c.under_one_pixel, 0u);

    char extras[96];
    std::snprintf(extras, sizeof extras, R"({"obscura": {"ao_radius": %.9g}})", double(fitting));
    scene.extras_json = extras;
    Rendered by_extras = render(scene, AoMethod::Hbao);
    EXPECT_EQ(by_extras.stats["ao_radius_source"], "scene extras");
    EXPECT_EQ(by_extras.stats["ao_radius"].get<float>(), fitting);
    EXPECT_TRUE(by_extras.stats["warnings"].empty()) << by_extras.stats["warnings"].dump();
    // The default radius fits the scene in either unit: a fraction of its size, 1000 times
    // larger in millimetres, and no warning.
    const Scene metre_scene = load_scene("builtin:colonnade");
    scene.extras_json = "";
    for (const Scene* sc : {&metre_scene, static_cast<const Scene*>(&scene)}) {
        SCOPED_TRACE(sc->name);
        Rendered d = render(*sc, AoMethod::Gtao);
        EXPECT_EQ(d.stats["ao_radius_source"], expected_default_source(*sc));
        EXPECT_EQ(d.stats["ao_radius"].get<float>(), expected_default_radius(*sc));
        EXPECT_TRUE(d.stats["warnings"].empty()) << d.stats["warnings"].dump();
    }
    EXPECT_NEAR(expected_default_radius(scene), 1000.0 * expected_default_radius(metre_scene), 1e-3 * expected_default_radius(scene));
    EXPECT_GE(fewest_pixels_per_unit(v) * expected_default_radius(scene), 1.0) << "the default covers a pixel even at the far end";
}

// A frame under the fitted default radius is the same at any thread count.
TEST(AoDefaults, DefaultRadiusFrameIsDeterministic) {
    const Scene scene = millimetre_colonnade();
    Rendered one, three;
    tbb::task_arena(1).execute([&] { one = render(scene, AoMethod::Gtao); });
    tbb::task_arena(3).execute([&] { three = render(scene, AoMethod::Gtao); });
    EXPECT_EQ(one.frame->settings.ao.radius, expected_default_radius(scene));
    ASSERT_EQ(one.frame->ao.ao.data.size(), three.frame->ao.ao.data.size());
    EXPECT_TRUE(one.frame->ao.ao.data == three.frame->ao.ao.data);
}

// An open floor reads exactly open under gtao (its horizons start at the tangent plane): O is 0
// at every covered pixel, which is worth a warning whatever the cause.
TEST(AoDefaults, AoThatIsZeroEverywhereIsWarnedAbout) {
    const Scene scene = load_scene("builtin:plane");
    Rendered r = render(scene, AoMethod::Gtao);
    ASSERT_TRUE(ao_is_zero_where_covered(r.frame->ao.ao, r.frame->gb));
    const std::vector<std::string> w = ao_warnings(*r.frame);
    ASSERT_FALSE(w.empty());
    EXPECT_TRUE(contains(w.back(), "identically 0")) << w.back();
    EXPECT_TRUE(contains(w.back(), "builtin:plane: --ao gtao, " + radius_words(expected_default_radius(scene), expected_default_source(scene))))
        << w.back();
    EXPECT_TRUE(contains(w.back(), "--ao-radius ")) << w.back();
}

// The warnings are about screen-space AO: the ray-traced estimate and no AO get none, however
// small the radius.
TEST(AoDefaults, RaytracedAndNoAoAreNotWarnedAbout) {
    const Scene scene = millimetre_colonnade();
    EffectOverrides metre;
    metre.ao_radius = kMetre;
    for (AoMethod m : {AoMethod::None, AoMethod::Raytraced}) {
        Rendered r = render(scene, m, metre);
        EXPECT_TRUE(ao_warnings(*r.frame).empty()) << ao_method_name(m);
        EXPECT_TRUE(r.stats["warnings"].empty()) << ao_method_name(m);
    }
}

// The study reports the radius's source and the same warnings, in study.json and on stderr: once
// for the radius against the pixels, once per screen-space method whose O is 0 at every pixel.
TEST(AoDefaults, StudyReportsTheSourceAndTheWarnings) {
    const Scene scene = millimetre_colonnade();
    const std::filesystem::path out = std::filesystem::temp_directory_path() / ("obscura_test_ao_defaults_" + std::to_string(::getpid()));
    StudySettings s;
    s.width = kWidth;
    s.height = kHeight;
    s.methods = {AoMethod::Gtao, AoMethod::Raytraced};
    s.samples = {4};
    s.raytraced_samples = {1};
    s.reference_samples = 4;
    s.runs = 1;
    s.progress = false;
    s.out = out.string();
    s.radius = kMetre;
    ::testing::internal::CaptureStderr();
    const StudyResult by_default = run_study(scene, s);
    const std::string said = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(by_default.radius_source, "flag");
    ASSERT_FALSE(by_default.warnings.empty());
    EXPECT_TRUE(contains(by_default.warnings.front(), scene.name + ": study of gtao, AO radius 0.5 (flag): the radius projects"))
        << by_default.warnings.front();
    for (const std::string& w : by_default.warnings) EXPECT_TRUE(contains(said, "obscura: warning: " + w)) << said;
    std::ifstream in(out / "study.json");
    std::stringstream text;
    text << in.rdbuf();
    const nlohmann::json j = nlohmann::json::parse(text.str());
    EXPECT_EQ(j["radius_source"], "flag");
    EXPECT_EQ(j["warnings"], nlohmann::json(by_default.warnings));

    // No option: the study takes render's default, fitted to the scene, and it fits.
    s.radius.reset();
    const StudyResult fitted = run_study(scene, s);
    EXPECT_EQ(fitted.radius, expected_default_radius(scene));
    EXPECT_EQ(fitted.radius_source, expected_default_source(scene));
    EXPECT_TRUE(fitted.warnings.empty()) << fitted.warnings.front();

    s.radius = float(suggested_ao_radius(scene));
    const StudyResult fitting = run_study(scene, s);
    EXPECT_EQ(fitting.radius_source, "flag");
    EXPECT_TRUE(fitting.warnings.empty()) << fitting.warnings.front();
    std::filesystem::remove_all(out);
}
