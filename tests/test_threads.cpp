// Bit-identical output at real thread counts. tbb::global_control only caps parallelism (on a
// 2-core machine "5 threads" runs like 2), so every frame here runs inside a tbb::task_arena of N
// threads (arena.execute), which creates N threads even on 2 cores; the market's worker limit is
// raised first with global_control, and a check proves that N distinct threads really join the
// arena. Every live plane (visibility buffer, every G-buffer channel, AO planes, direct, SSDO's
// planes, light lists, beauty) must match the one-thread frame bit for bit, for every AO method
// and every pipeline, at a size that is not a multiple of the 64-pixel tile and with more
// triangles than one 4096-triangle binning chunk.
#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "frame/frame.h"
#include "golden/golden_frames.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;

namespace {
constexpr int kThreadCounts[] = {1, 2, 3, 5, 16};

// Allows up to 16 threads in an arena (without it the market keeps hardware_concurrency - 1 workers).
tbb::global_control& allow_sixteen_threads() {
    static tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 16);
    return allow;
}

struct Snapshot {
    std::vector<std::string> names;
    std::vector<std::vector<uint8_t>> bytes;
    std::vector<int> widths, heights;
};

Snapshot render_in_arena(const Scene& scene, const FrameSettings& s, int threads, const golden::GoldenFrame* golden = nullptr) {
    allow_sixteen_threads();
    tbb::task_arena arena(threads);
    Snapshot out;
    arena.execute([&] {
        Frame frame(scene, s);
        if (golden) golden::render_golden(*golden, frame);
        else frame.render();
        for (const golden::PlaneBytes& p : golden::live_planes(frame)) {
            out.names.push_back(p.name);
            const uint8_t* b = static_cast<const uint8_t*>(p.data);
            out.bytes.emplace_back(b, b + p.bytes);
            out.widths.push_back(p.width);
            out.heights.push_back(p.height);
        }
    });
    return out;
}

// How many distinct threads run tasks of an arena of `threads`: each task waits (up to 20 s) for
// all to arrive, so a thread can hold one task at a time and `threads` tasks need `threads` threads.
size_t threads_that_join(int threads) {
    allow_sixteen_threads();
    tbb::task_arena arena(threads);
    std::atomic<int> arrived{0};
    std::mutex m;
    std::set<std::thread::id> ids;
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, threads, 1), [&](const tbb::blocked_range<int>&) {
            {
                std::lock_guard<std::mutex> lock(m);
                ids.insert(std::this_thread::get_id());
            }
            arrived.fetch_add(1);
            const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
            while (arrived.load() < threads && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
        }, tbb::simple_partitioner());
    });
    return ids.size();
}

void expect_same_planes(const Snapshot& one, const Snapshot& n, const std::string& what) {
    ASSERT_EQ(one.names, n.names) << what << ": a different set of live planes";
    for (size_t i = 0; i < one.names.size(); ++i) {
        const std::vector<uint8_t>& a = one.bytes[i];
        const std::vector<uint8_t>& b = n.bytes[i];
        ASSERT_EQ(a.size(), b.size()) << what << ": " << one.names[i];
        if (a == b) continue;
        size_t first = 0;
        while (a[first] == b[first]) ++first;
        const size_t width = size_t(one.widths[i]), elements = width * size_t(one.heights[i]);
        const size_t element = first / (a.size() / elements);
        ADD_FAILURE() << what << ": plane " << one.names[i] << " differs from one thread, first at (" << element % width
                      << ", " << element / width << ")";
    }
}

struct Case {
    Pipeline pipeline;
    AoMethod ao;
    LightCulling culling;
};

std::vector<Case> every_pipeline_and_ao_method() {
    std::vector<Case> cases;
    for (AoMethod m : {AoMethod::None, AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao,
                       AoMethod::Ssdo, AoMethod::Raytraced}) {
        cases.push_back({Pipeline::Deferred, m, LightCulling::None});
        cases.push_back({Pipeline::ForwardZPrepass, m, LightCulling::Tiled});
    }
    cases.push_back({Pipeline::Forward, AoMethod::None, LightCulling::Clustered});
    cases.push_back({Pipeline::Deferred, AoMethod::Gtao, LightCulling::Clustered});
    return cases;
}

FrameSettings settings_for(const Case& c) {
    FrameSettings s;
    s.width = 270;  // 5 x 3 tiles, the last column and row partial
    s.height = 150;
    s.pipeline = c.pipeline;
    s.ao.method = c.ao;
    s.ao.samples = c.ao == AoMethod::Raytraced ? 2 : 6;
    s.light_culling = c.culling;
    s.extra_lights = 8;
    s.buffers = {"all"};
    s.check_finite = true;
    return s;
}
}  // namespace

TEST(Threads, AnArenaOfNRunsOnNThreads) {
    for (int n : kThreadCounts) EXPECT_EQ(threads_that_join(n), size_t(n)) << "an arena of " << n;
}

TEST(Threads, EveryPlaneBitIdenticalForEveryPipelineAndAoMethod) {
    Scene scene = load_scene("builtin:spheres?n=4&seg=24");
    ASSERT_GT(scene.triangle_count(), 2u * 4096u);  // three binning chunks
    for (const Case& c : every_pipeline_and_ao_method()) {
        const FrameSettings s = settings_for(c);
        const std::string what = std::string(pipeline_name(c.pipeline)) + ", ao " + ao_method_name(c.ao) + ", culling " +
                                 light_culling_name(c.culling);
        const Snapshot one = render_in_arena(scene, s, 1);
        ASSERT_GE(one.names.size(), 10u) << what;
        for (int n : kThreadCounts) {
            if (n == 1) continue;
            expect_same_planes(one, render_in_arena(scene, s, n), what + ", " + std::to_string(n) + " threads");
        }
    }
}

// Supersampling and BLEND triangles (the transparent pass sorts and composites them) too.
TEST(Threads, SupersampledAndTransparentFramesBitIdentical) {
    Scene scene = load_scene("builtin:spheres?n=3&seg=16");
    scene.materials[1].alpha_mode = AlphaMode::Blend;
    scene.materials[1].opacity = 0.5f;
    for (Pipeline p : {Pipeline::Deferred, Pipeline::Forward}) {
        FrameSettings s = settings_for({p, p == Pipeline::Forward ? AoMethod::None : AoMethod::Hbao, LightCulling::Clustered});
        s.width = 135;
        s.height = 75;
        s.ssaa = 2;
        const std::string what = std::string(pipeline_name(p)) + ", ssaa 2, BLEND";
        const Snapshot one = render_in_arena(scene, s, 1);
        for (int n : kThreadCounts)
            if (n != 1) expect_same_planes(one, render_in_arena(scene, s, n), what + ", " + std::to_string(n) + " threads");
    }
}

// The golden frames of the command line's default path (the fused resolve, beauty and the
// channels shading reads), built-in and shared, at 1, 2, 3 and 16 threads.
TEST(Threads, DefaultPathGoldenFramesBitIdentical) {
    int frames = 0;
    for (const golden::GoldenFrame& f : golden::golden_frames()) {
        if (f.command.empty() || !f.settings.buffers.empty()) continue;
        if (f.shared() && obscura::testing::shared_dir().empty()) continue;  // test_golden says so
        const Scene scene = golden::load_golden_scene(f, obscura::testing::shared_dir());
        const FrameSettings s = golden::golden_settings(f, scene);
        const Snapshot one = render_in_arena(scene, s, 1, &f);
        ASSERT_GE(one.names.size(), 4u) << f.name;
        for (int n : {2, 3, 16}) expect_same_planes(one, render_in_arena(scene, s, n, &f), f.name + ", " + std::to_string(n) + " threads");
        ++frames;
    }
    EXPECT_GE(frames, 3);
}
