// plan_ao (frame/ao_plan.h): each combination rule and refusal of ARCHITECTURE.md's "Which options
// combine", with the expected value written from the rule's text, not from running the code.
#include <gtest/gtest.h>

#include "frame/ao_plan.h"
#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura {
namespace {
AoFrameFacts deferred_running() {
    AoFrameFacts f;
    f.pipeline = Pipeline::Deferred;
    f.ambient = true;
    f.runs = true;
    return f;
}
AoSettings with(AoMethod m) {
    AoSettings s;
    s.method = m;
    return s;
}
// The live passes whose names are AO steps, in execution order (what `obscura plan` lists).
std::vector<std::string> live_ao_passes(const AoSettings& ao) {
    const Scene scene = load_scene("builtin:colonnade");
    FrameSettings fs;
    fs.width = 160;
    fs.height = 90;
    fs.ao = ao;
    Frame f(scene, fs);
    std::vector<std::string> out;
    for (const PassReport& r : f.graph.pass_reports())
        if (r.live && (r.name.rfind("ao.", 0) == 0 || r.name == "rasterize.band" || r.name == "direct_light")) out.push_back(r.name);
    return out;
}
const AoMethod kScreenSpace[] = {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo};
}  // namespace

TEST(AoPlan, FamiliesAreTheMethodsOwn) {
    for (AoMethod m : kScreenSpace) EXPECT_EQ(plan_ao(with(m), deferred_running()).family, AoFamily::ScreenSpace) << ao_method_name(m);
    EXPECT_EQ(plan_ao(with(AoMethod::Raytraced), deferred_running()).family, AoFamily::Traced);
    EXPECT_EQ(plan_ao(with(AoMethod::Hybrid), deferred_running()).family, AoFamily::Hybrid);
    EXPECT_EQ(plan_ao(with(AoMethod::None), deferred_running()).family, AoFamily::None);
    EXPECT_STREQ(ao_family_name(AoFamily::ScreenSpace), "screen-space");
}

// Rule 6: --ao none: no AO pass and no AO planes. Rule 5: no pass unless it feeds shading or a target.
TEST(AoPlan, NoneAndUnusedRunNothing) {
    const AoPlan none = plan_ao(with(AoMethod::None), deferred_running());
    EXPECT_FALSE(none.runs);
    EXPECT_FALSE(none.producible.ao || none.producible.raw || none.producible.rays || none.producible.second_layer);
    AoFrameFacts idle = deferred_running();
    idle.runs = false;
    const AoPlan gtao = plan_ao(with(AoMethod::Gtao), idle);
    EXPECT_FALSE(gtao.runs);
    EXPECT_TRUE(gtao.producible.ao);  // producible: a --buffers target would make it run
}

// The planes each method can produce ("Planes" in ARCHITECTURE.md).
TEST(AoPlan, PlanesPerMethod) {
    for (AoMethod m : kScreenSpace) {
        const AoProducible p = plan_ao(with(m), deferred_running()).producible;
        EXPECT_TRUE(p.ao && p.raw) << ao_method_name(m);
        EXPECT_FALSE(p.stderr_plane || p.rays || p.confidence) << ao_method_name(m);
        EXPECT_EQ(p.ssdo, m == AoMethod::Ssdo);
    }
    const AoProducible rt = plan_ao(with(AoMethod::Raytraced), deferred_running()).producible;
    EXPECT_TRUE(rt.ao && rt.stderr_plane);
    EXPECT_FALSE(rt.raw || rt.rays || rt.confidence || rt.ssdo);
    AoSettings adaptive = with(AoMethod::Raytraced);
    adaptive.target_error = 0.01f;
    EXPECT_TRUE(plan_ao(adaptive, deferred_running()).producible.rays);
    EXPECT_TRUE(plan_ao(adaptive, deferred_running()).adaptive);
    const AoProducible hy = plan_ao(with(AoMethod::Hybrid), deferred_running()).producible;
    EXPECT_TRUE(hy.ao && hy.raw && hy.rays && hy.confidence);
    EXPECT_FALSE(hy.stderr_plane || hy.ssdo);
    // Adaptive sampling is of the ray-traced AO only: hybrid with a target error is still uniform.
    AoSettings hybrid_target = with(AoMethod::Hybrid);
    hybrid_target.target_error = 0.01f;
    EXPECT_FALSE(plan_ao(hybrid_target, deferred_running()).adaptive);
}

// Rule 20: the band for the screen-space methods only; raytraced and hybrid ignore it and say why.
TEST(AoPlan, GuardBandScreenSpaceOnly) {
    for (AoMethod m : kScreenSpace) {
        AoSettings s = with(m);
        s.guard_band = 16;
        const AoPlan p = plan_ao(s, deferred_running());
        EXPECT_TRUE(p.guard_band) << ao_method_name(m);
        EXPECT_FALSE(p.guard_band_auto);
        EXPECT_EQ(p.guard_band_ignored, "");
    }
    AoSettings hybrid = with(AoMethod::Hybrid);
    hybrid.guard_band = kAoGuardBandAuto;
    EXPECT_FALSE(plan_ao(hybrid, deferred_running()).guard_band);
    EXPECT_EQ(plan_ao(hybrid, deferred_running()).guard_band_ignored,
              "hybrid traces rays at every pixel whose gtao taps leave the screen");
    AoSettings rt = with(AoMethod::Raytraced);
    rt.guard_band = 8;
    EXPECT_FALSE(plan_ao(rt, deferred_running()).guard_band);
    EXPECT_EQ(plan_ao(rt, deferred_running()).guard_band_ignored, "screen-space methods only");
    AoSettings gtao = with(AoMethod::Gtao);
    gtao.guard_band = kAoGuardBandAuto;
    EXPECT_TRUE(plan_ao(gtao, deferred_running()).guard_band_auto);
    AoFrameFacts idle = deferred_running();
    idle.runs = false;
    EXPECT_FALSE(plan_ao(gtao, idle).guard_band);  // "or no AO pass"
    EXPECT_FALSE(plan_ao(with(AoMethod::Gtao), deferred_running()).guard_band);  // 0: none
}

// Rule 21: two layers for a screen-space estimate (hybrid's gtao too) with a depth pass.
TEST(AoPlan, SecondLayer) {
    for (AoMethod m : {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo, AoMethod::Hybrid}) {
        AoSettings s = with(m);
        s.layers = 2;
        EXPECT_EQ(plan_ao(s, deferred_running()).layers, 2) << ao_method_name(m);
        EXPECT_TRUE(plan_ao(s, deferred_running()).producible.second_layer);
        AoFrameFacts zprepass = deferred_running();
        zprepass.pipeline = Pipeline::ForwardZPrepass;
        EXPECT_EQ(plan_ao(s, zprepass).layers, 2);
    }
    AoSettings rt = with(AoMethod::Raytraced);
    rt.layers = 2;
    EXPECT_EQ(plan_ao(rt, deferred_running()).layers, 1);  // raytraced draws no second layer
    EXPECT_EQ(plan_ao(with(AoMethod::Gtao), deferred_running()).layers, 1);
    // The separation: the setting, or radius / 4 when not given.
    AoSettings g = with(AoMethod::Gtao);
    g.radius = 2.0f;
    EXPECT_EQ(plan_ao(g, deferred_running()).layer_separation, 0.5f);
    g.layer_separation = 0.3f;
    EXPECT_EQ(plan_ao(g, deferred_running()).layer_separation, 0.3f);
}

// Rule 22: --ao-resolution for the screen-space methods; raytraced ignores it.
TEST(AoPlan, Resolution) {
    for (AoMethod m : kScreenSpace) {
        AoSettings s = with(m);
        s.resolution = 4;
        EXPECT_EQ(plan_ao(s, deferred_running()).resolution, 4) << ao_method_name(m);
        EXPECT_EQ(plan_ao(s, deferred_running()).refusal, "");
    }
    AoSettings rt = with(AoMethod::Raytraced);
    rt.resolution = 2;
    EXPECT_EQ(plan_ao(rt, deferred_running()).resolution, 1);
    EXPECT_EQ(plan_ao(rt, deferred_running()).refusal, "");
}

TEST(AoPlan, RefusesForwardShadingWithAo) {
    AoFrameFacts forward = deferred_running();
    forward.pipeline = Pipeline::Forward;
    EXPECT_EQ(plan_ao(with(AoMethod::Hbao), forward).refusal,
              "--pipeline forward cannot shade with --ao hbao (asked for by the flag or the scene's glTF extras): AO reads "
              "the depth and normal planes, which a single forward pass has only after it has shaded; use --pipeline "
              "forward-zprepass (AO from the depth pre-pass) or deferred, or --ao none");
    forward.ambient = false;  // no ambient term: AO would not shade, so forward may still make AO planes
    EXPECT_EQ(plan_ao(with(AoMethod::Hbao), forward).refusal, "");
    forward.ambient = true;
    EXPECT_EQ(plan_ao(with(AoMethod::None), forward).refusal, "");
}

TEST(AoPlan, RefusesTwoLayersWithPlainForward) {
    AoFrameFacts forward = deferred_running();
    forward.pipeline = Pipeline::Forward;
    forward.ambient = false;
    AoSettings s = with(AoMethod::Hybrid);
    s.layers = 2;
    EXPECT_EQ(plan_ao(s, forward).refusal,
              "--ao-layers 2 needs a depth pass to draw the second layer in: use --pipeline deferred or forward-zprepass");
    s.method = AoMethod::Raytraced;  // no second layer to draw
    EXPECT_EQ(plan_ao(s, forward).refusal, "");
}

TEST(AoPlan, RefusesLowResolutionWithFullResolutionReaders) {
    const std::string tail = ": the low-resolution pass reads one full-size depth layer and nothing beyond the screen; use one of them";
    AoSettings band = with(AoMethod::Gtao);
    band.resolution = 2;
    band.guard_band = 8;
    EXPECT_EQ(plan_ao(band, deferred_running()).refusal, "--ao-resolution half with --ao-guard-band" + tail);
    AoSettings layers = with(AoMethod::Hemisphere);
    layers.resolution = 4;
    layers.layers = 2;
    EXPECT_EQ(plan_ao(layers, deferred_running()).refusal, "--ao-resolution quarter with --ao-layers 2" + tail);
    AoSettings hybrid = with(AoMethod::Hybrid);
    hybrid.resolution = 2;
    EXPECT_EQ(plan_ao(hybrid, deferred_running()).refusal, "--ao-resolution half with --ao hybrid" + tail);
}

TEST(AoPlan, RefusesScreenSpaceWithOrthographicCamera) {
    AoFrameFacts ortho = deferred_running();
    ortho.orthographic = true;
    ortho.camera = "camera 1 'top' is orthographic";
    EXPECT_EQ(plan_ao(with(AoMethod::Hybrid), ortho).refusal,
              "--ao hybrid: camera 1 'top' is orthographic, and the screen-space AO methods support only perspective "
              "cameras; use --ao raytraced or --ao none (or a perspective --camera)");
    EXPECT_EQ(plan_ao(with(AoMethod::Raytraced), ortho).refusal, "");
    ortho.runs = false;  // refused only when an AO pass runs
    EXPECT_EQ(plan_ao(with(AoMethod::Gtao), ortho).refusal, "");
}

// The AO steps are passes of their own (frame/passes_ao.cpp; ARCHITECTURE.md's AO section), each
// timed by the graph: hybrid's four; gtao at half resolution and with a guard band keep the
// interface's names, rasterize.band and ao.gtao (stats.json and the Python tests read them).
TEST(AoPlan, AoStepsArePasses) {
    AoSettings hybrid = with(AoMethod::Hybrid);
    EXPECT_EQ(live_ao_passes(hybrid), (std::vector<std::string>{"ao.hybrid", "ao.confidence", "ao.trace", "ao.merge"}));
    AoSettings half = with(AoMethod::Gtao);
    half.resolution = 2;
    EXPECT_EQ(live_ao_passes(half), (std::vector<std::string>{"ao.gtao"}));
    AoSettings band = with(AoMethod::Gtao);
    band.guard_band = 16;
    EXPECT_EQ(live_ao_passes(band), (std::vector<std::string>{"rasterize.band", "ao.gtao"}));
    AoSettings ssdo = with(AoMethod::Ssdo);
    EXPECT_EQ(live_ao_passes(ssdo), (std::vector<std::string>{"direct_light", "ao.ssdo"}));
}

// frame_rules() takes its AO rules from the plan, as rules 20 to 22.
TEST(AoPlan, RulesAreFrameRules20To22) {
    const std::vector<std::string> rules = frame_rules(), ao = ao_plan_rules();
    ASSERT_EQ(ao.size(), 3u);
    ASSERT_GE(rules.size(), 22u);
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(rules[19 + i], ao[i]);
    EXPECT_EQ(rules[19].rfind("--ao-guard-band 0", 0), 0u);
    EXPECT_EQ(rules[20].rfind("--ao-layers 1", 0), 0u);
    EXPECT_EQ(rules[21].rfind("--ao-resolution full", 0), 0u);
}
}  // namespace obscura
