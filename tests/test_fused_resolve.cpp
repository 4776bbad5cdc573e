// The resolve fused into the rasterizer's tile loop (Frame::fused_resolve): each tile rasterized
// into a tile-local visibility buffer and resolved on the spot must give every G-buffer plane, AO
// plane and beauty the same bits as rasterizing the whole screen first and resolving afterwards,
// for any thread count; the frame graph must say what runs (rasterize only bins, the visibility
// buffer is neither live nor written) and keep culling what nobody reads.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>

#include "frame/frame.h"
#include "golden/golden_frames.h"
#include "scene/scene.h"
#include "test_support.h"

namespace obscura {
namespace {
using golden::GoldenFrame;
using golden::GoldenRecord;

std::map<std::string, golden::PlaneHash> by_name(const GoldenRecord& r) {
    std::map<std::string, golden::PlaneHash> m;
    for (const golden::PlaneHash& p : r.planes) m[p.plane] = p;
    return m;
}

GoldenRecord render_record(const GoldenFrame& f, const Scene& scene, const FrameSettings& s, int threads, bool* fused) {
    GoldenRecord r;
    tbb::task_arena arena(threads);
    arena.execute([&] {
        Frame frame(scene, s);
        frame.render();
        *fused = frame.fused_resolve();
        r = golden::hash_frame(f, frame);
    });
    return r;
}

bool is_visibility(const std::string& plane) { return plane.rfind("vis.", 0) == 0; }

// Every golden frame the fused path can take (deferred, no BLEND, one depth layer), with every
// buffer but overdraw asked for (overdraw needs the rasterizer's per-pixel counts, so it keeps
// the screen-sized path). Each plane must have the committed hash of the golden file's unfused
// frame: the committed frame asks for overdraw too, which no other plane reads.
TEST(FusedResolve, GoldenFramesKeepTheirHashesAt1And3Threads) {
    const std::vector<GoldenRecord> committed = golden::read_golden(OBSCURA_GOLDEN_FILE);
    int fused_frames = 0;
    for (const GoldenFrame& f : golden::golden_frames()) {
        if (f.settings.pipeline != Pipeline::Deferred || f.settings.buffers != std::vector<std::string>{"all"}) continue;
        if (f.shared() && !std::filesystem::exists(obscura::testing::shared_dir() + "/" + f.scene)) continue;  // test_golden says so
        const Scene scene = golden::load_golden_scene(f, obscura::testing::shared_dir());
        FrameSettings s = golden::golden_settings(f, scene);
        {
            Frame probe(scene, s);
            s.buffers = probe.requested_buffers();
        }
        s.buffers.erase(std::remove(s.buffers.begin(), s.buffers.end(), std::string("overdraw")), s.buffers.end());
        auto it = std::find_if(committed.begin(), committed.end(), [&](const GoldenRecord& r) { return r.name == f.name; });
        ASSERT_NE(it, committed.end()) << f.name;
        const auto expected = by_name(*it);
        for (int threads : {1, 3}) {
            bool fused = false;
            const GoldenRecord actual = render_record(f, scene, s, threads, &fused);
            if (!fused) break;  // BLEND or two layers: the screen-sized path, which test_golden covers
            const auto got = by_name(actual);
            for (const auto& [name, e] : expected) {
                if (is_visibility(name) || name == "overdraw") {
                    EXPECT_EQ(got.count(name), 0u) << f.name << ": " << name << " is not made when fused";
                    continue;
                }
                auto g = got.find(name);
                ASSERT_NE(g, got.end()) << f.name << ": " << name << " missing (threads " << threads << ")";
                EXPECT_EQ(g->second.hash, e.hash) << f.name << " plane " << name << " threads " << threads;
                EXPECT_EQ(g->second.size, e.size) << f.name << " plane " << name;
            }
            EXPECT_EQ(got.size() + 7, expected.size()) << f.name << ": only the 6 vis planes and overdraw go";
            if (threads == 1) ++fused_frames;
        }
    }
    EXPECT_GE(fused_frames, 10) << "the fused path must be what most deferred golden frames take";
}

// The golden frames of the command line's default path (no --buffers) take the fused resolve, as
// the graph and the passes' counters say: the visibility buffer is culled, `rasterize` writes only
// the bins, the gbuffer.* passes read the bins and resolve every pixel from tile-local visibility
// kept in cache, and no visibility or overdraw plane exists to be hashed. Otherwise their hashes
// would pin the screen-sized path a second time.
TEST(FusedResolve, DefaultPathGoldenFramesTakeTheFusedPath) {
    int frames = 0;
    for (const GoldenFrame& f : golden::golden_frames()) {
        if (f.command.empty() || !f.settings.buffers.empty()) continue;
        if (f.shared() && obscura::testing::shared_dir().empty()) continue;  // test_golden says so
        const Scene scene = golden::load_golden_scene(f, obscura::testing::shared_dir());
        Frame frame(scene, golden::golden_settings(f, scene));
        ++frames;
        if (!frame.fused_resolve()) {
            ADD_FAILURE() << f.name << " takes the screen-sized path, not the fused resolve";
            continue;  // and declares no bins to ask about
        }
        EXPECT_FALSE(frame.is_live("visibility")) << f.name;
        EXPECT_TRUE(frame.is_live("bins")) << f.name;
        EXPECT_FALSE(frame.is_live("overdraw")) << f.name;
        int resolve_passes = 0;
        for (const PassReport& p : frame.graph.pass_reports()) {
            if (p.name == "rasterize") {
                EXPECT_EQ(p.writes, std::vector<std::string>{"bins"}) << f.name;
            }
            if (p.name.rfind("gbuffer.", 0) == 0 && p.live) {
                ++resolve_passes;
                EXPECT_NE(std::find(p.reads.begin(), p.reads.end(), "bins"), p.reads.end()) << f.name << " " << p.name;
                EXPECT_EQ(std::find(p.reads.begin(), p.reads.end(), "visibility"), p.reads.end()) << f.name << " " << p.name;
            }
        }
        EXPECT_GE(resolve_passes, 1) << f.name;
        golden::render_golden(f, frame);
        uint64_t in_cache = 0, resolved = 0, raster_bytes = ~uint64_t(0);
        for (const PassStats& p : frame.graph.stats()) {
            auto counter = [&](const char* name) {
                auto it = p.counters.find(name);
                return it == p.counters.end() ? uint64_t(0) : it->second.integer;
            };
            if (p.name == "rasterize") raster_bytes = counter("bytes_written");
            if (p.name.rfind("gbuffer.", 0) == 0) {
                in_cache += counter("visibility_bytes_in_cache");
                resolved += counter("pixels_resolved");
            }
        }
        EXPECT_EQ(raster_bytes, 0u) << f.name << ": rasterize wrote a screen-sized visibility buffer";
        EXPECT_GT(in_cache, 0u) << f.name;
        EXPECT_GT(resolved, 0u) << f.name;
        for (const golden::PlaneBytes& p : golden::live_planes(frame))
            EXPECT_TRUE(!is_visibility(p.name) && p.name != "overdraw") << f.name << ": " << p.name << " is live";
    }
    EXPECT_GE(frames, 3);
}

// Bitwise plane equality of the fused frame against keep_visibility's screen-sized path.
void expect_same_planes(const std::string& spec, int w, int h, AoMethod ao) {
    const Scene scene = load_scene(spec);
    FrameSettings s;
    s.width = w;
    s.height = h;
    s.ao.method = ao;
    s.ao.samples = 8;
    s.buffers = {"Z", "P", "N", "albedo", "specular", "shininess", "id"};
    GoldenFrame gf;
    gf.name = spec;
    gf.scene = spec;
    for (int threads : {1, 3}) {
        bool fused = false, kept_fused = true;
        FrameSettings unfused = s;
        unfused.keep_visibility = true;
        const GoldenRecord a = render_record(gf, scene, s, threads, &fused);
        const GoldenRecord b = render_record(gf, scene, unfused, threads, &kept_fused);
        EXPECT_TRUE(fused) << spec;
        EXPECT_FALSE(kept_fused) << spec;
        const auto ga = by_name(a), gb = by_name(b);
        int compared = 0;
        for (const auto& [name, p] : gb) {
            if (is_visibility(name)) continue;
            auto it = ga.find(name);
            ASSERT_NE(it, ga.end()) << spec << " " << name;
            EXPECT_EQ(it->second.hash, p.hash) << spec << " plane " << name << " threads " << threads;
            ++compared;
        }
        EXPECT_GE(compared, 17) << spec;  // Z, P, N, albedo, specular, shininess, id, beauty at least
        for (const auto& [name, p] : ga) EXPECT_FALSE(is_visibility(name)) << spec << ": " << name << " written when fused";
    }
}

// Sizes off the 64-pixel tile and the 8-pixel block, so partial tiles, partial blocks and the
// per-pixel tail all occur; textured scenes (normal maps, emission, baked occlusion) from ../shared.
TEST(FusedResolve, SamePlanesAsTheScreenSizedPathBuiltin) {
    expect_same_planes("builtin:cornell", 203, 131, AoMethod::Hemisphere);
    expect_same_planes("builtin:spheres?n=4&seg=24", 333, 197, AoMethod::None);
}

// Above 16 MiB of planes the fused pass writes them with non-temporal stores (width a multiple of
// 16: every row of a tile is whole aligned vectors); the bits must not change.
TEST(FusedResolve, StreamedStoresGiveTheSamePlanes) {
    expect_same_planes("builtin:cornell", 1024, 528, AoMethod::None);
    const Scene cornell = load_scene("builtin:cornell");
    FrameSettings s;
    s.width = 1024;
    s.height = 528;
    s.ao.method = AoMethod::None;
    Frame f(cornell, s);
    f.render();
    uint64_t streamed = 0;
    for (const PassStats& p : f.graph.stats()) {
        auto it = p.counters.find("streamed_stores");
        if (it != p.counters.end()) streamed += it->second.integer;
    }
    EXPECT_EQ(streamed, 1u) << "1024 x 528 x 44 B of planes is above the streaming threshold";
}

TEST(FusedResolve, SamePlanesAsTheScreenSizedPathTextured) {
    OBSCURA_REQUIRE_SHARED();
    for (const char* path : {"scenes/DamagedHelmet/glTF/DamagedHelmet.gltf", "scenes/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf"}) {
        const std::string full = obscura::testing::shared_dir() + "/" + path;
        if (!std::filesystem::exists(full)) {
            ADD_FAILURE() << full << " is absent";
            continue;
        }
        expect_same_planes(full, 259, 173, AoMethod::Gtao);
    }
}

// Which frames fuse: only deferred ones where nothing else reads the screen's visibility buffer.
TEST(FusedResolve, OnlyWhenNothingElseReadsTheVisibilityBuffer) {
    const Scene cornell = load_scene("builtin:cornell");
    FrameSettings s;
    s.width = 96;
    s.height = 64;
    EXPECT_TRUE(Frame(cornell, s).fused_resolve());
    FrameSettings keep = s;
    keep.keep_visibility = true;
    EXPECT_FALSE(Frame(cornell, keep).fused_resolve());
    FrameSettings overdraw = s;
    overdraw.buffers = {"overdraw"};
    EXPECT_FALSE(Frame(cornell, overdraw).fused_resolve());
    FrameSettings layers = s;
    layers.ao.method = AoMethod::Hemisphere;
    layers.ao.layers = 2;
    EXPECT_FALSE(Frame(cornell, layers).fused_resolve());
    FrameSettings zprepass = s;
    zprepass.pipeline = Pipeline::ForwardZPrepass;
    EXPECT_FALSE(Frame(cornell, zprepass).fused_resolve());
    Scene blended = cornell;
    blended.materials[0].alpha_mode = AlphaMode::Blend;
    blended.materials[0].opacity = 0.5f;
    EXPECT_FALSE(Frame(blended, s).fused_resolve());
}

// The graph tells the truth: rasterize reads the scene and writes only the bins; the resolve
// passes read the bins; the visibility buffer is culled (never allocated or written); the same
// channels are culled as on the screen-sized path; the merged pass counts what it did.
TEST(FusedResolve, GraphDeclaresWhatRuns) {
    const Scene cornell = load_scene("builtin:cornell");
    FrameSettings s;
    s.width = 130;
    s.height = 70;
    s.ao.method = AoMethod::Hemisphere;
    Frame fused(cornell, s);
    FrameSettings keep = s;
    keep.keep_visibility = true;
    Frame unfused(cornell, keep);
    ASSERT_TRUE(fused.fused_resolve());
    EXPECT_FALSE(fused.is_live("visibility"));
    EXPECT_TRUE(fused.is_live("bins"));
    EXPECT_TRUE(unfused.is_live("visibility"));
    for (const PassReport& p : fused.graph.pass_reports()) {
        if (p.name == "rasterize") {
            EXPECT_EQ(p.reads, std::vector<std::string>{"scene"});
            EXPECT_EQ(p.writes, std::vector<std::string>{"bins"});
        }
        if (p.name.rfind("gbuffer.", 0) == 0) {
            EXPECT_NE(std::find(p.reads.begin(), p.reads.end(), "bins"), p.reads.end()) << p.name;
            EXPECT_EQ(std::find(p.reads.begin(), p.reads.end(), "visibility"), p.reads.end()) << p.name;
        }
    }
    const auto fr = fused.graph.pass_reports(), ur = unfused.graph.pass_reports();
    ASSERT_EQ(fr.size(), ur.size());
    for (size_t i = 0; i < fr.size(); ++i) {
        EXPECT_EQ(fr[i].name, ur[i].name);
        EXPECT_EQ(fr[i].live, ur[i].live) << fr[i].name;  // P and id culled in both
    }
    EXPECT_FALSE(fused.is_live("P"));
    fused.render();
    unfused.render();
    auto counters = [](const Frame& f) {
        std::map<std::string, std::map<std::string, uint64_t>> m;
        for (const PassStats& p : f.graph.stats())
            for (const auto& [k, c] : p.counters) m[p.name][k] = c.integer;
        return m;
    };
    auto fc = counters(fused), uc = counters(unfused);
    EXPECT_EQ(fc["rasterize"]["bytes_written"], 0u);  // the bins are not a per-pixel resource
    EXPECT_GT(uc["rasterize"]["bytes_written"], 0u);  // the visibility records
    uint64_t fused_fragments = 0, fused_written = 0, unfused_written = 0, fused_resolved = 0, unfused_resolved = 0;
    for (auto& [pass, c] : fc)
        if (pass.rfind("gbuffer.", 0) == 0) {
            fused_fragments += c["fragments"];
            fused_written += c["bytes_written"];
            fused_resolved += c["pixels_resolved"];
            EXPECT_EQ(c["visibility_bytes_in_cache"] > 0, c["pixels_resolved"] > 0) << pass;
        }
    for (auto& [pass, c] : uc)
        if (pass.rfind("gbuffer.", 0) == 0) {
            unfused_written += c["bytes_written"];
            unfused_resolved += c["pixels_resolved"];
        }
    EXPECT_EQ(fused_fragments, uc["rasterize"]["fragments"]);
    EXPECT_EQ(fc["rasterize"]["triangles_in"], uc["rasterize"]["triangles_in"]);
    EXPECT_EQ(fused_written, unfused_written);
    EXPECT_EQ(fused_resolved, unfused_resolved);
    // Z, N, albedo, specular, shininess: 44 bytes for every pixel of the frame.
    EXPECT_EQ(fused_written, uint64_t(130) * 70 * 44);
    EXPECT_TRUE(fused.vis.triangle.empty());
}
}  // namespace
}  // namespace obscura
