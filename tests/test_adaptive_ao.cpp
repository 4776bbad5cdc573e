// Adaptive ray-traced AO (--ao raytraced --ao-target-error E): the stopping rule holds where the cap
// was not reached, flat open floor costs fewer rays than the crease, the estimate agrees with the
// floor-and-wall closed form within its own standard errors (which are calibrated), "off" is the uniform pass bit for bit,
// the result is the same for any thread count, and the command line refuses the flag without
// --ao raytraced.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "apps/cli/render_command.h"
#include "core/error.h"
#include "frame/frame.h"
#include "gbuffer/gbuffer.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "ao_test_support.h"

namespace obscura {
namespace {

// ---- The floor-and-wall scene (as in test_reference.cpp) --------------------------------------
void add_quad(Scene& s, dvec3 a, dvec3 b, dvec3 c, dvec3 d) {
    if (s.materials.empty()) s.materials.push_back(Material{});
    const uint32_t base = uint32_t(s.positions.size());
    for (const dvec3& v : {a, b, c, d}) {
        s.positions.push_back(v);
        s.normals.push_back(vec3(0, 0, 1));
    }
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) s.indices.push_back(base + i);
    for (int t = 0; t < 2; ++t) {
        s.triangle_material.push_back(0);
        s.triangle_object.push_back(0);
    }
}

// look_at_traced, trace_gbuffer and wall_occlusion: ao_test_support.h.
using namespace obscura::testing;

constexpr float kRadius = 0.5f;

struct WallScene {
    Scene scene;
    View view;
    std::unique_ptr<RayScene> rays;
    GBuffer gb;
    WallScene(int w, int h) {
        const double e = 1e3;
        add_quad(scene, dvec3(-e, 0, -e), dvec3(-e, 0, e), dvec3(e, 0, e), dvec3(e, 0, -e));      // floor y = 0
        add_quad(scene, dvec3(0, -1, -e), dvec3(0, e, -e), dvec3(0, e, e), dvec3(0, -1, e));      // wall x = 0
        // Closer than test_reference's view, so that much of the image lies within d of the crease.
        view = look_at_traced(dvec3(-1.2, 0.8, 0.5), dvec3(-0.2, 0.1, -0.2), w, h, 70.0f);
        rays = std::make_unique<RayScene>(scene, view);
        gb = trace_gbuffer(*rays, view);
    }
    // The pixel's distance to the other plane (floor pixel: to the wall; wall pixel: to the
    // floor), or -1 where neither normal holds.
    double distance_to_crease(int x, int y) const {
        const vec3 v = view.unproject(x + 0.5f, y + 0.5f, gb.depth.at(x, y));
        const dvec3 p = view.eye + dvec3(view.right * v.x + view.up * v.y + view.forward * v.z);
        if (gb.normal[1].at(x, y) > 0.99f) return -p.x;
        if (gb.normal[0].at(x, y) < -0.99f) return p.y;
        return -1.0;
    }
    bool covered(int x, int y) const { return gb.covered(size_t(y) * size_t(view.width) + size_t(x)); }
};

constexpr int kStepRays = kAdaptiveReplicates * kAdaptiveStep;

// The rays an open pixel traces: every ray of every replicate misses, so the claimed error is the
// binomial one at the Jeffreys mean p = 1/2 / (n + 1), and the pixel stops at the first whole step
// where sqrt(p (1 - p) / n) <= E.
int open_pixel_rays(float target) {
    for (int n = kStepRays;; n += kStepRays) {
        const double p = 0.5 / (n + 1.0);
        if (float(std::sqrt(p * (1.0 - p) / n)) <= target) return n;
    }
}

struct Result {
    Plane<float> ao, se, rays;
    AoStats stats;
    RayCounts counts;
};
AoSettings adaptive_settings(float target_error, int max_samples = 1024) {
    AoSettings s;
    s.method = AoMethod::Raytraced;
    s.radius = kRadius;
    s.target_error = target_error;
    s.max_samples = max_samples;
    return s;
}
Result run(const WallScene& w, const AoSettings& s, bool with_rays = true) {
    Result r;
    compute_raytraced_ao(*w.rays, s, w.view, w.gb, r.ao, r.se, r.stats, &r.counts, with_rays ? &r.rays : nullptr);
    return r;
}

const WallScene& wall() {
    static const WallScene w(96, 64);
    return w;
}

TEST(AdaptiveAo, StandardErrorMeetsTheTargetWhereverTheCapWasNotReached) {
    const WallScene& w = wall();
    for (float target : {0.02f, 0.01f}) {
        const int cap = 512;
        const Result r = run(w, adaptive_settings(target, cap));
        int covered = 0, capped = 0, beyond_minimum = 0;
        uint64_t total = 0;
        for (int y = 0; y < w.view.height; ++y)
            for (int x = 0; x < w.view.width; ++x) {
                const float n = r.rays.at(x, y);
                if (!w.covered(x, y)) {
                    EXPECT_EQ(n, 0.0f);
                    EXPECT_EQ(r.ao.at(x, y), 0.0f);
                    continue;
                }
                ++covered;
                total += uint64_t(n);
                // Whole steps, from the minimum to the cap.
                ASSERT_EQ(std::fmod(n, float(kStepRays)), 0.0f) << x << "," << y;
                ASSERT_GE(n, float(kStepRays)) << x << "," << y;
                ASSERT_LE(n, float(cap)) << x << "," << y;
                if (n > float(open_pixel_rays(target))) ++beyond_minimum;
                if (n == float(cap)) {
                    ++capped;
                    continue;
                }
                EXPECT_LE(r.se.at(x, y), target) << x << "," << y << " after " << n << " rays";
            }
        ASSERT_GT(covered, 1000);
        EXPECT_GT(beyond_minimum, covered / 10) << "the target must make many pixels trace more than an open one";
        EXPECT_LT(capped, covered / 10);
        std::printf("E = %.3f: %d covered pixels, %d beyond the minimum, %d at the cap\n", double(target), covered, beyond_minimum, capped);
        EXPECT_EQ(r.counts.occlusion, total);
        EXPECT_EQ(r.counts.primary, uint64_t(covered));
        EXPECT_EQ(r.stats.samples_per_pixel, cap);
    }
}

TEST(AdaptiveAo, FlatOpenFloorCostsLessThanTheCrease) {
    const WallScene& w = wall();
    const float target = 0.02f;
    const Result r = run(w, adaptive_settings(target));
    double open_rays = 0, crease_rays = 0;
    int open = 0, crease = 0;
    for (int y = 0; y < w.view.height; ++y)
        for (int x = 0; x < w.view.width; ++x) {
            if (!w.covered(x, y)) continue;
            const double h = w.distance_to_crease(x, y);
            // Beyond d (with a margin for the position's rounding) no direction reaches the other
            // plane: every ray of every replicate is open.
            if (h > 1.05 * kRadius) {
                EXPECT_EQ(r.ao.at(x, y), 0.0f) << x << "," << y;
                EXPECT_LE(r.se.at(x, y), target) << x << "," << y;
                open_rays += r.rays.at(x, y);
                ++open;
            } else if (h >= 0.0 && h < 0.5 * kRadius) {
                crease_rays += r.rays.at(x, y);
                ++crease;
            }
        }
    ASSERT_GT(open, 200);
    ASSERT_GT(crease, 200);
    EXPECT_EQ(open_rays / open, double(open_pixel_rays(target)));
    EXPECT_GT(crease_rays / crease, open_rays / open);
}

// The claimed standard error is calibrated: over the pixels within 0.95 d of the crease (O > 0,
// where the estimate can be wrong; beyond d it is exactly 0), the error against the closed form
// divided by the claimed stderr has an RMS in [0.7, 1.4], and so has RMS error / RMS stderr. With
// some 2300 pixels the sampling noise of either is a few percent (the relative spread of a mean of
// n squares is about sqrt(2 / n)); the range leaves room for the stopping rule's selection (a
// pixel stops when its estimated stderr happens to be small: above 1) and the conservative
// binomial bound of pixels without spread (below 1), and fails a stderr claimed 1.4x too small or
// too large.
TEST(AdaptiveAo, AgreesWithTheClosedFormWithinItsStandardErrors) {
    const WallScene& w = wall();
    for (float target : {0.04f, 0.02f, 0.01f}) {
        const Result r = run(w, adaptive_settings(target, 4096));
        double sum = 0, se2 = 0, z2 = 0, crease_err2 = 0, crease_se2 = 0;
        int pixels = 0, crease = 0;
        for (int y = 0; y < w.view.height; ++y)
            for (int x = 0; x < w.view.width; ++x) {
                if (!w.covered(x, y)) continue;
                const double h = w.distance_to_crease(x, y);
                if (h < 0.0) continue;
                const double exact = wall_occlusion(h, kRadius);
                const double err = double(r.ao.at(x, y)) - exact;
                // As test_reference: the error is held to the larger of the claimed stderr and the
                // i.i.d. one of that many rays at the exact O.
                const double n = r.rays.at(x, y);
                const double se = std::max(double(r.se.at(x, y)), std::sqrt(exact * (1.0 - exact) / n));
                EXPECT_LE(std::fabs(err), 4.0 * se + 1e-6) << x << "," << y << " exact " << exact << " rays " << n;
                sum += err;
                se2 += se * se;
                ++pixels;
                const double claimed = r.se.at(x, y);
                if (exact > 0.0 && h < 0.95 * kRadius) {
                    ASSERT_GT(claimed, 0.0) << x << "," << y;
                    z2 += err * err / (claimed * claimed);
                    crease_err2 += err * err;
                    crease_se2 += claimed * claimed;
                    ++crease;
                }
            }
        ASSERT_GT(pixels, 1000);
        ASSERT_GT(crease, 1000);
        const double bias = sum / pixels, bias_bound = 3.0 * std::sqrt(se2) / pixels;
        EXPECT_LE(std::fabs(bias), bias_bound) << "E = " << target;
        const double rms_z = std::sqrt(z2 / crease), rms_ratio = std::sqrt(crease_err2 / crease_se2);
        EXPECT_GE(rms_z, 0.7) << "E = " << target << ": the claimed stderr is too large";
        EXPECT_LE(rms_z, 1.4) << "E = " << target << ": the claimed stderr is too small";
        EXPECT_GE(rms_ratio, 0.7) << "E = " << target;
        EXPECT_LE(rms_ratio, 1.4) << "E = " << target;
        std::printf("E = %.3f: %d pixels, mean error %.2e (bound %.2e); near the crease (%d pixels) rms of error / stderr %.3f, "
                    "rms error / rms stderr %.3f; %.1f rays a pixel\n",
                    double(target), pixels, bias, bias_bound, crease, rms_z, rms_ratio, double(r.counts.occlusion) / double(r.counts.primary));
    }
}

TEST(AdaptiveAo, OffIsTheUniformPassBitForBit) {
    const WallScene& w = wall();
    AoSettings uniform;
    uniform.method = AoMethod::Raytraced;
    uniform.radius = kRadius;
    uniform.samples = 24;
    Result plain;
    compute_raytraced_ao(*w.rays, uniform, w.view, w.gb, plain.ao, plain.se, plain.stats, &plain.counts);
    // The adaptive fields, set but with the target 0, change nothing; AO.rays then reads `samples`.
    AoSettings off = uniform;
    off.max_samples = 40;
    const Result r = run(w, off);
    EXPECT_EQ(r.ao.data, plain.ao.data);
    EXPECT_EQ(r.se.data, plain.se.data);
    EXPECT_EQ(r.counts.occlusion, plain.counts.occlusion);
    EXPECT_EQ(r.stats.samples_per_pixel, 24);
    for (int y = 0; y < w.view.height; ++y)
        for (int x = 0; x < w.view.width; ++x) ASSERT_EQ(r.rays.at(x, y), w.covered(x, y) ? 24.0f : 0.0f);
    // And the uniform pass's stderr is still the binomial bound sqrt(p (1 - p) / (N - 1)).
    for (size_t i = 0; i < plain.ao.data.size(); i += 97) {
        const double p = plain.ao.data[i];
        if (w.gb.covered(i)) EXPECT_NEAR(plain.se.data[i], std::sqrt(p * (1.0 - p) / 23.0), 1e-6);
    }
}

TEST(AdaptiveAo, SameBitsForAnyThreadCount) {
    const WallScene& w = wall();
    const AoSettings s = adaptive_settings(0.02f);
    auto in_arena = [&](int threads) {
        tbb::task_arena arena(threads);
        Result r;
        arena.execute([&] { r = run(w, s); });
        return r;
    };
    const Result one = in_arena(1), three = in_arena(3), five = in_arena(5);
    for (const Result* other : {&three, &five}) {
        EXPECT_EQ(one.ao.data, other->ao.data);
        EXPECT_EQ(one.se.data, other->se.data);
        EXPECT_EQ(one.rays.data, other->rays.data);
        EXPECT_EQ(one.counts.occlusion, other->counts.occlusion);
    }
}

TEST(AdaptiveAo, RefusesBadSettings) {
    const WallScene& w = wall();
    for (float bad : {-0.01f, std::nanf(""), INFINITY}) EXPECT_THROW(run(w, adaptive_settings(bad)), Error) << bad;
    EXPECT_THROW(run(w, adaptive_settings(0.02f, kStepRays - 1)), Error);
    // At the smallest cap every pixel traces exactly one step; a cap between steps rounds down.
    for (int cap : {kStepRays, 2 * kStepRays - 1}) {
        const Result r = run(w, adaptive_settings(1e-6f, cap));
        for (size_t i = 0; i < r.rays.data.size(); ++i) ASSERT_EQ(r.rays.data[i], w.gb.covered(i) ? float(kStepRays) : 0.0f);
    }
}

TEST(AdaptiveAo, AoSamplesIsTheMinimum) {
    const WallScene& w = wall();
    AoSettings s = adaptive_settings(0.5f);  // met at once: every pixel stops at its minimum
    s.samples = 100;                         // rounded up to whole steps
    const float expected = float((100 + kStepRays - 1) / kStepRays * kStepRays);
    const Result r = run(w, s);
    for (size_t i = 0; i < r.rays.data.size(); ++i) ASSERT_EQ(r.rays.data[i], w.gb.covered(i) ? expected : 0.0f);
}

// ---- The frame: AO.rays is a buffer of the adaptive mode only ---------------------------------
TEST(AdaptiveAoFrame, RaysPlaneIsLiveOnlyWhenAdaptive) {
    const Scene scene = load_scene("builtin:cornell");
    FrameSettings fs;
    fs.width = 64;
    fs.height = 36;
    fs.ao.method = AoMethod::Raytraced;
    fs.buffers = {"all"};
    auto names = [](const Frame& f) {
        std::vector<std::string> v;
        for (const ExtraPlane& e : f.extra_planes()) v.push_back(e.exr_name);
        return v;
    };
    {
        Frame uniform(scene, fs);
        uniform.render();
        const std::vector<std::string> planes = names(uniform);
        EXPECT_EQ(std::count(planes.begin(), planes.end(), "AO.rays"), 0);
        EXPECT_EQ(std::count(planes.begin(), planes.end(), "AO.stderr"), 1);
    }
    fs.ao.target_error = 0.03f;
    Frame adaptive(scene, fs);
    adaptive.render();
    const std::vector<std::string> planes = names(adaptive);
    EXPECT_EQ(std::count(planes.begin(), planes.end(), "AO.rays"), 1);
    // The pass's counters: every occlusion ray is in AO.rays, and the mean is their sum over the covered pixels.
    double sum = 0;
    uint64_t covered = 0;
    for (size_t i = 0; i < adaptive.ao_rays.data.size(); ++i) {
        sum += adaptive.ao_rays.data[i];
        covered += adaptive.gb.covered(i) ? 1 : 0;
    }
    ASSERT_GT(covered, 0u);
    bool found = false;
    for (const PassStats& p : adaptive.graph.stats()) {
        if (p.name != "ao.raytraced") continue;
        found = true;
        EXPECT_EQ(p.counters.at("rays").integer, uint64_t(sum) + covered);  // plus one primary ray per pixel
        EXPECT_DOUBLE_EQ(p.counters.at("mean_samples_per_pixel").value(), sum / double(covered));
    }
    EXPECT_TRUE(found);
}

// ---- Command line ---------------------------------------------------------------------------
int run_obscura(const std::string& args) {
    const std::string cmd = std::string(OBSCURA_BINARY_DIR "/bin/obscura ") + args + " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(AdaptiveAoCli, TheFlagsNeedRaytracedAo) {
    EXPECT_THROW(parse_render_command("render", {"builtin:cornell", "--ao-target-error", "0.02"}), UsageError);
    EXPECT_THROW(parse_render_command("render", {"builtin:cornell", "--ao", "gtao", "--ao-target-error", "0.02"}), UsageError);
    EXPECT_THROW(parse_render_command("plan", {"builtin:cornell", "--ao", "raytraced", "--ao-max-samples", "64"}), UsageError);
    for (const char* bad : {"0", "-1", "nan", "inf", "x", ""})
        EXPECT_THROW(parse_render_command("render", {"builtin:cornell", "--ao", "raytraced", "--ao-target-error", bad}), UsageError) << bad;
    EXPECT_THROW(parse_render_command("render", {"s", "--ao", "raytraced", "--ao-target-error", "0.1", "--ao-max-samples", "31"}), UsageError);
    const RenderCommand ok = parse_render_command("render", {"s", "--ao-target-error=0.03", "--ao", "raytraced", "--ao-max-samples", "64"});
    EXPECT_EQ(ok.frame.ao.target_error, 0.03f);
    EXPECT_EQ(ok.frame.ao.max_samples, 64);
    EXPECT_EQ(parse_render_command("render", {"s"}).frame.ao.target_error, 0.0f);

    const std::string out = ::testing::TempDir() + "adaptive_ao_cli";
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x18 -q --out " + out + " --ao gtao --ao-target-error 0.02"), 1);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x18 -q --out " + out + " --ao-target-error 0.02"), 1);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x18 -q --out " + out + " --ao raytraced --ao-target-error 0"), 1);
    // Without the adaptive mode there is no AO.rays to write: a bad input, exit 2.
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x18 -q --out " + out + " --ao raytraced --buffers AO.rays"), 2);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x18 -q --out " + out + " --ao raytraced --ao-target-error 0.05 --buffers AO.rays"), 0);
}
}  // namespace
}  // namespace obscura
