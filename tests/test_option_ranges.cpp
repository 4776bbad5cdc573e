// Each whole-number option has one range (ssao/ao_settings.h, frame/frame.h), read by the flag, the
// Python keyword (python/tests/test_module.py checks that side against the command line) and the
// kernel. Here, for each option: both ends are accepted by the command line and by the frame, one
// past either end is refused by both with the same words, and at the top of the range the kernel
// runs what stats.json reports (the taps, rays, samples or lights it counts itself).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apps/cli/render_command.h"
#include "core/error.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "report/report.h"
#include "scene/scene.h"

namespace {
using namespace obscura;

const Scene& cornell() {
    static const Scene s = load_scene("builtin:cornell");
    return s;
}

// The command line's settings for `args` (after the scene), resolved against the scene as
// `obscura render` resolves them.
FrameSettings settings_of(std::vector<std::string> args) {
    args.insert(args.begin(), "builtin:cornell");
    RenderCommand c = parse_render_command("render", args);
    resolve_scene_effects(cornell(), c.effects).apply_to(c.frame);
    return c.frame;
}
std::string usage_error(const std::vector<std::string>& args) {
    try {
        settings_of(args);
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}
std::string frame_error(const FrameSettings& fs) {
    try {
        Frame f(cornell(), fs);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

struct Option {
    IntRange range;
    std::vector<std::string> companions;  // flags the option needs to apply
    void (*set)(FrameSettings&, int);     // the same value put straight into FrameSettings
    std::string context;                  // the refusal's words after the range, for the method
};

std::vector<Option> options() {
    return {
        {kAoSamplesRange, {"--ao", "gtao"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Gtao; f.ao.samples = v; }, "for --ao gtao"},
        {kAoSamplesRange, {"--ao", "crytek"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Crytek; f.ao.samples = v; }, "for --ao crytek"},
        {kAoSamplesRange, {"--ao", "hybrid"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Hybrid; f.ao.samples = v; }, "for --ao hybrid"},
        {kAoRaysRange, {"--ao", "raytraced"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Raytraced; f.ao.samples = v; }, "for --ao raytraced"},
        {kAoHybridRaysRange, {"--ao", "hybrid"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Hybrid; f.ao.hybrid_rays = v; }, ""},
        {kAoMaxSamplesRange, {"--ao", "raytraced", "--ao-target-error", "0.01"},
         [](FrameSettings& f, int v) { f.ao.method = AoMethod::Raytraced; f.ao.target_error = 0.01f; f.ao.max_samples = v; }, ""},
        {kAoLayersRange, {"--ao", "gtao"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Gtao; f.ao.layers = v; }, ""},
        {kAoGuardBandRange, {"--ao", "gtao"}, [](FrameSettings& f, int v) { f.ao.method = AoMethod::Gtao; f.ao.guard_band = v; }, "(or auto)"},
        {kLightsRange, {}, [](FrameSettings& f, int v) { f.extra_lights = v; }, ""},
        {kSsaaRange, {"--size", "8x8"}, [](FrameSettings& f, int v) { f.width = f.height = 8; f.ssaa = v; }, ""},
    };
}

TEST(OptionRanges, BothEndsAreAcceptedByTheFlagAndTheFrameAndOnePastIsRefusedByBothAlike) {
    for (const Option& o : options()) {
        SCOPED_TRACE(std::string(o.range.flag) + " " + o.context);
        for (int v : {o.range.lo, o.range.hi}) {
            std::vector<std::string> args = o.companions;
            args.insert(args.end(), {o.range.flag, std::to_string(v)});
            EXPECT_EQ(usage_error(args), "") << v;
            FrameSettings fs;
            o.set(fs, v);
            EXPECT_EQ(frame_error(fs), "") << v;
        }
        for (long long v : {(long long)o.range.lo - 1, (long long)o.range.hi + 1}) {
            const std::string words = std::string(o.range.flag) + ": expected a whole number from " + std::to_string(o.range.lo) +
                                      " to " + std::to_string(o.range.hi);
            std::vector<std::string> args = o.companions;
            args.insert(args.end(), {o.range.flag, std::to_string(v)});
            const std::string flag_message = usage_error(args);
            EXPECT_NE(flag_message.find(words), std::string::npos) << v << ": " << flag_message;
            EXPECT_NE(flag_message.find("got '" + std::to_string(v) + "'"), std::string::npos) << flag_message;
            FrameSettings fs;
            // The guard band's lo - 1 is auto to the frame (kAoGuardBandAuto); one below that is not.
            const bool is_auto = std::string(o.range.flag) == kAoGuardBandRange.flag && v == kAoGuardBandAuto;
            o.set(fs, int(is_auto ? v - 1 : v));
            const std::string frame_message = frame_error(fs);
            EXPECT_NE(frame_message.find(words), std::string::npos) << v << ": " << frame_message;
            if (!o.context.empty()) EXPECT_NE(frame_message.find(o.context), std::string::npos) << frame_message;
        }
    }
}

// The length and error options: positive finite numbers for the flag; the frame refuses what the
// flag refuses, except 0, which in FrameSettings means not given (off, or the default) for all but
// the radius.
TEST(OptionRanges, LengthsAndTheTargetErrorArePositiveForTheFlagAndTheFrameAlike) {
    struct Length {
        const char* flag;
        std::vector<std::string> companions;
        void (*set)(FrameSettings&, float);
        bool zero_is_default;
    };
    const Length lengths[] = {
        {"--ao-radius", {"--ao", "gtao"}, [](FrameSettings& f, float v) { f.ao.method = AoMethod::Gtao; f.ao.radius = v; }, false},
        {"--ao-thickness", {"--ao", "gtao"}, [](FrameSettings& f, float v) { f.ao.method = AoMethod::Gtao; f.ao.thickness = v; }, true},
        {"--ao-layer-separation", {"--ao", "gtao", "--ao-layers", "2"},
         [](FrameSettings& f, float v) { f.ao.method = AoMethod::Gtao; f.ao.layers = 2; f.ao.layer_separation = v; }, true},
        {"--ao-target-error", {"--ao", "raytraced"},
         [](FrameSettings& f, float v) { f.ao.method = AoMethod::Raytraced; f.ao.target_error = v; }, true},
    };
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    for (const Length& l : lengths) {
        SCOPED_TRACE(l.flag);
        const std::string words = std::string(l.flag) + ": expected a positive number";
        std::vector<std::string> args = l.companions;
        args.insert(args.end(), {l.flag, "1e-6"});
        EXPECT_EQ(usage_error(args), "");
        FrameSettings fs;
        l.set(fs, 1e-6f);
        EXPECT_EQ(frame_error(fs), "");
        for (const char* bad : {"0", "-1", "inf", "nan", "1e39"}) {
            args = l.companions;
            args.insert(args.end(), {l.flag, bad});
            EXPECT_NE(usage_error(args).find(words + " ("), std::string::npos) << bad << ": " << usage_error(args);
        }
        for (float bad : {-1.0f, inf, -inf, nan}) {
            FrameSettings f;
            l.set(f, bad);
            EXPECT_NE(frame_error(f).find(words + " ("), std::string::npos) << bad << ": " << frame_error(f);
        }
        FrameSettings zero;
        l.set(zero, 0.0f);
        EXPECT_EQ(frame_error(zero).find(words) != std::string::npos, !l.zero_is_default) << frame_error(zero);
    }
}

TEST(OptionRanges, AScenesAoSamplesOutsideEveryRangeIsRefusedAndTheMethodsRangeHoldsInTheFrame) {
    Scene s = cornell();
    s.extras_json = R"({"obscura": {"ao": "gtao", "ao_samples": 4096}})";
    FrameSettings fs;
    resolve_scene_effects(s, {}).apply_to(fs);  // within the widest range (raytraced's)
    EXPECT_NE(frame_error(fs).find("--ao-samples: expected a whole number from 1 to 1024 for --ao gtao, got '4096'"), std::string::npos)
        << frame_error(fs);
    s.extras_json = R"({"obscura": {"ao": "raytraced", "ao_samples": 65537}})";
    EXPECT_THROW(resolve_scene_effects(s, {}), Error);
}

// Renders `args` at 4x4 and returns stats.json with the passes' counters.
struct Rendered {
    nlohmann::json stats;
    std::vector<PassStats> passes;
    int covered = 0;
    double counter(const std::string& pass, const std::string& name) const {
        for (const PassStats& p : passes)
            if (p.name == pass) {
                auto it = p.counters.find(name);
                return it == p.counters.end() ? -1.0 : it->second.value();
            }
        return -1.0;
    }
};
Rendered render(std::vector<std::string> args) {
    args.insert(args.end(), {"--size", "4x4", "--ambient", "0.5"});
    Frame f(cornell(), settings_of(args));
    f.render();
    int covered = 0;
    for (size_t i = 0; i < f.gb.depth.data.size(); ++i) covered += f.gb.covered(i) ? 1 : 0;
    return {frame_stats(f, 1, 0.0), f.graph.stats(), covered};
}

// The taps of each screen-space method for N samples, from the rules in ssao/ssao.cpp's
// make_ao_frame_constants: point methods N; hbao floor(sqrt N) directions x floor(N / directions)
// steps; gtao floor(sqrt(N / 2)) slices x 2 sides x round(N / (2 slices)) steps.
int expected_taps(const std::string& method, int n) {
    if (method == "hbao") {
        const int dirs = std::max(1, int(std::floor(std::sqrt(double(n)))));
        return dirs * std::max(1, n / dirs);
    }
    if (method == "gtao") {
        const int slices = std::max(1, int(std::floor(std::sqrt(double(n) / 2.0))));
        return slices * 2 * std::max(1, int(std::lround(double(n) / double(2 * slices))));
    }
    return n;
}

TEST(OptionRanges, AtTheTopOfItsRangeEachScreenSpaceMethodTapsWhatStatsReports) {
    const int n = kAoSamplesRange.hi;
    for (const std::string method : {"crytek", "hemisphere", "hbao", "gtao", "ssdo"}) {
        SCOPED_TRACE(method);
        const Rendered r = render({"--ao", method, "--ao-samples", std::to_string(n)});
        EXPECT_EQ(r.stats["ao"]["samples"], n);
        EXPECT_EQ(r.counter("ao." + method, "samples_per_pixel"), double(expected_taps(method, n)));
    }
}

TEST(OptionRanges, AtTheTopOfItsRangeRayTracedAoTracesWhatStatsReports) {
    const int n = kAoRaysRange.hi;
    const Rendered r = render({"--ao", "raytraced", "--ao-samples", std::to_string(n)});
    EXPECT_EQ(r.stats["ao"]["samples"], n);
    EXPECT_EQ(r.counter("ao.raytraced", "samples_per_pixel"), double(n));
    // One primary ray and n occlusion rays per covered pixel.
    EXPECT_GT(r.covered, 0);
    EXPECT_EQ(r.counter("ao.raytraced", "rays"), double(r.covered) * double(n + 1));
}

TEST(OptionRanges, AtTheTopOfTheirRangesSsaaAndLightsRunWhatStatsReports) {
    const Rendered plain = render({});
    const Rendered r = render({"--ssaa", std::to_string(kSsaaRange.hi), "--lights", std::to_string(kLightsRange.hi)});
    EXPECT_EQ(r.stats["ssaa"], kSsaaRange.hi);
    EXPECT_EQ(r.counter("ssaa_resolve", "samples_per_pixel"), double(kSsaaRange.hi * kSsaaRange.hi));
    EXPECT_EQ(r.stats["lights"].get<double>(), plain.stats["lights"].get<double>() + kLightsRange.hi);
}

TEST(OptionRanges, AtTheTopOfItsRangeTheGuardBandIsTheOneUsed) {
    const Rendered r = render({"--ao", "gtao", "--ao-guard-band", std::to_string(kAoGuardBandRange.hi)});
    EXPECT_EQ(r.stats["ao"]["guard_band"], kAoGuardBandRange.hi);
    EXPECT_EQ(r.counter("rasterize.band", "band_pixels"), double(kAoGuardBandRange.hi));
}
}  // namespace
