// The frame graph's bookkeeping: culling, ordering, validation, allocation, stats and reports.
#include "core/frame_graph.h"

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"

using namespace obscura;

namespace {
// A graph whose allocate callbacks and pass runs are logged, so tests can check both.
struct Harness {
    FrameGraph graph;
    std::vector<std::string> allocated, ran;

    ResourceId buffer(const std::string& name, size_t bytes_per_pixel = 4, const std::string& type = "float") {
        ResourceDesc d;
        d.name = name;
        d.type = type;
        d.bytes_per_pixel = bytes_per_pixel;
        d.description = name + " buffer";
        d.allocate = [this, name] { allocated.push_back(name); };
        return graph.create(std::move(d));
    }
    PassId pass(const std::string& name, std::vector<std::string> reads, std::vector<std::string> writes,
                bool side_effect = false) {
        return graph.add_pass(
            name,
            [&](PassBuilder& b) {
                for (auto& r : reads) b.read(r);
                for (auto& w : writes) b.write(w);
                if (side_effect) b.side_effect("writes stats.json");
            },
            [this, name](PassContext&) { ran.push_back(name); });
    }
    const PassReport& report(const std::vector<PassReport>& reports, const std::string& name) {
        return *std::find_if(reports.begin(), reports.end(), [&](const PassReport& r) { return r.name == name; });
    }
};

template <class Fn>
std::string error_of(Fn&& fn) {
    try {
        fn();
    } catch (const Error& e) {
        return e.what();
    }
    return "<no error>";
}
}  // namespace

TEST(FrameGraph, CullsUnreadPassesAndTheirResources) {
    Harness h;
    h.buffer("depth");
    h.buffer("ao", 1, "uint8");
    h.buffer("beauty", 12, "float3");
    h.pass("gbuffer", {}, {"depth"});
    h.pass("ssao", {"depth"}, {"ao"});
    h.pass("shade", {"depth"}, {"beauty"});
    h.graph.mark_target("beauty");
    h.graph.execute();
    EXPECT_EQ(h.ran, (std::vector<std::string>{"gbuffer", "shade"}));
    EXPECT_EQ(h.allocated, (std::vector<std::string>{"depth", "beauty"}));
    EXPECT_FALSE(h.graph.is_live(h.graph.find("ao")));
    auto reports = h.graph.pass_reports();
    EXPECT_FALSE(h.report(reports, "ssao").live);
    EXPECT_EQ(h.report(reports, "ssao").reason, "no target reads its outputs");
    EXPECT_EQ(h.report(reports, "shade").reason, "writes target 'beauty'");
    EXPECT_EQ(h.report(reports, "gbuffer").reason, "read by 'shade'");
}

TEST(FrameGraph, ChainCulling) {
    // A -> B -> C; only C is a target, B's extra output is unread; A's output only B reads.
    Harness h;
    h.buffer("a_out");
    h.buffer("b_out");
    h.buffer("unused");
    h.buffer("c_out");
    h.pass("A", {}, {"a_out"});
    h.pass("B", {"a_out"}, {"b_out"});
    h.pass("D", {"b_out"}, {"unused"});
    h.pass("C", {}, {"c_out"});
    h.graph.mark_target("c_out");
    h.graph.compile();
    // D is culled first, which leaves b_out unread, so B goes, and then A.
    EXPECT_EQ(h.graph.execution_order(), (std::vector<std::string>{"C"}));
    for (auto& r : h.graph.resource_reports()) EXPECT_EQ(r.live, r.name == "c_out") << r.name;

    // Marking D's output a target keeps the whole chain alive.
    h.graph.mark_target("unused");
    h.graph.compile();
    EXPECT_EQ(h.graph.execution_order(), (std::vector<std::string>{"A", "B", "D", "C"}));
}

TEST(FrameGraph, TargetsKeepProducersAliveAndSideEffectsAreNeverCulled) {
    Harness h;
    h.buffer("depth");
    h.buffer("normal", 12, "float3");
    h.pass("gbuffer", {}, {"depth", "normal"});
    h.pass("stats", {"depth"}, {}, /*side_effect=*/true);
    h.pass("orphan", {}, {});
    h.graph.compile();
    EXPECT_EQ(h.graph.execution_order(), (std::vector<std::string>{"gbuffer", "stats"}));
    auto reports = h.graph.pass_reports();
    EXPECT_EQ(h.report(reports, "stats").reason, "writes stats.json");
    EXPECT_FALSE(h.report(reports, "orphan").live);
    // gbuffer is live through the side effect, so normal (written by a live pass) is live too.
    EXPECT_TRUE(h.graph.is_live(h.graph.find("normal")));
}

TEST(FrameGraph, OrderFollowsReadsNotDeclarations) {
    Harness h;
    h.buffer("x");
    h.buffer("y");
    h.buffer("z");
    h.pass("last", {"y", "x"}, {"z"});
    h.pass("middle", {"x"}, {"y"});
    h.pass("first", {}, {"x"});
    h.pass("independent", {}, {}, true);
    h.graph.mark_target("z");
    h.graph.execute();
    // Stable: "independent" is ready at once but declared after "first".
    EXPECT_EQ(h.ran, (std::vector<std::string>{"first", "middle", "last", "independent"}));
}

TEST(FrameGraph, MultipleWritersRunInDeclarationOrder) {
    Harness h;
    h.buffer("beauty");
    h.pass("present", {"beauty"}, {}, true);  // declared first, still sees the final image
    h.pass("shade", {}, {"beauty"});
    h.pass("decals", {"beauty"}, {"beauty"});  // read-modify-write
    h.pass("overlay", {}, {"beauty"});
    h.graph.execute();
    EXPECT_EQ(h.ran, (std::vector<std::string>{"shade", "decals", "overlay", "present"}));
    EXPECT_EQ(h.allocated, (std::vector<std::string>{"beauty"}));

    // A read-modify-write with no earlier writer reads nothing.
    Harness g;
    g.buffer("accum");
    g.pass("blend", {"accum"}, {"accum"}, true);
    EXPECT_EQ(error_of([&] { g.graph.compile(); }), "pass 'blend' reads 'accum' but nothing writes it");
}

TEST(FrameGraph, TypedHandlesResolveThroughTheContext) {
    FrameGraph g;
    float depth_storage = 1.5f;
    int count_storage = 0;
    Handle<float> depth = g.create({"depth", "float", 4, "linear depth", {}, nullptr}, &depth_storage);
    Handle<int> count = g.create({"count", "uint32", 4, "a counter", {}, nullptr}, &count_storage);
    g.add_pass("gbuffer", [&](PassBuilder& b) { b.write(depth); },
               [&](PassContext& ctx) {
                   ctx.write(depth) = 2.5f;
                   EXPECT_EQ(ctx.read(depth), 2.5f);  // a pass may read back what it writes
                   EXPECT_EQ(error_of([&] { ctx.get<int>(depth.id); }),
                             "pass 'gbuffer': resource 'depth' holds another type than requested");
                   EXPECT_EQ(ctx.bytes_per_pixel(depth.id), 4u);
               });
    g.add_pass("count", [&](PassBuilder& b) { b.read(depth); b.write(count); },
               [&](PassContext& ctx) { ctx.write(count) = int(ctx.read(depth) * 2.0f); });
    g.mark_target(count.id);
    g.execute();
    EXPECT_EQ(depth_storage, 2.5f);
    EXPECT_EQ(count_storage, 5);
    EXPECT_EQ(g.handle<float>("depth"), depth);
    EXPECT_EQ(error_of([&] { g.handle<int>("depth"); }), "frame graph: resource 'depth' holds another type than requested");
}

// A pass that touches a resource its setup did not declare is a programmer error: the graph's
// culling would be wrong. The check is on in every build (it costs a search of a short list).
TEST(FrameGraphDeathTest, UndeclaredAccessAtExecuteFailsACheck) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    auto graph_with = [](std::function<void(PassContext&, Handle<float>, Handle<float>)> body) {
        auto g = std::make_unique<FrameGraph>();
        static float depth_storage = 0.0f, ao_storage = 0.0f;
        Handle<float> depth = g->create({"depth", "float", 4, "linear depth", {}, nullptr}, &depth_storage);
        Handle<float> ao = g->create({"ao", "float", 4, "occlusion", {}, nullptr}, &ao_storage);
        g->add_pass("gbuffer", [&](PassBuilder& b) { b.write(depth); }, [](PassContext&) {});
        g->add_pass("ssao", [&](PassBuilder& b) { b.read(depth); b.side_effect(); },
                    [=](PassContext& ctx) { body(ctx, depth, ao); });
        return g;
    };
    // Reads a plane it never declared.
    auto reads_undeclared = graph_with([](PassContext& ctx, Handle<float>, Handle<float> ao) { (void)ctx.read(ao); });
    EXPECT_DEATH(reads_undeclared->execute(), "pass 'ssao' reads 'ao' which it did not declare");
    // Writes a plane it declared only as a read.
    auto writes_a_read = graph_with([](PassContext& ctx, Handle<float> depth, Handle<float>) { ctx.write(depth) = 1.0f; });
    EXPECT_DEATH(writes_a_read->execute(), "pass 'ssao' writes 'depth' which it did not declare");
    // The untyped accessors check the same.
    auto gets_undeclared = graph_with([](PassContext& ctx, Handle<float>, Handle<float> ao) { (void)ctx.get<float>(ao.id); });
    EXPECT_DEATH(gets_undeclared->execute(), "pass 'ssao' uses 'ao' which it did not declare");
    // What is declared passes.
    auto declared = graph_with([](PassContext& ctx, Handle<float> depth, Handle<float>) { (void)ctx.read(depth); });
    declared->execute();
}

TEST(FrameGraph, ReadingWhatNothingWritesIsAnError) {
    Harness h;
    h.buffer("ao");
    h.pass("shade", {"ao"}, {}, true);
    EXPECT_EQ(error_of([&] { h.graph.compile(); }), "pass 'shade' reads 'ao' but nothing writes it");

    // Imported resources need no writer; a culled reader of an unwritten resource is harmless.
    Harness g;
    g.graph.import_resource({"scene", "Scene", 0, "the loaded scene", {}, nullptr});
    g.buffer("ao");
    g.buffer("beauty");
    g.pass("shade", {"scene"}, {"beauty"});
    g.pass("unused", {"ao"}, {});
    g.graph.mark_target("beauty");
    g.graph.execute();
    EXPECT_EQ(g.ran, (std::vector<std::string>{"shade"}));

    Harness t;
    t.buffer("beauty");
    t.graph.mark_target("beauty");
    EXPECT_EQ(error_of([&] { t.graph.compile(); }), "frame graph: target 'beauty' is never written");
}

TEST(FrameGraph, CycleIsAnErrorNamingItsPasses) {
    Harness h;
    h.buffer("x");
    h.buffer("y");
    h.buffer("out");
    h.pass("source", {}, {"out"});
    h.pass("A", {"y"}, {"x"});
    h.pass("B", {"x"}, {"y"});
    h.graph.mark_target("out");
    // Passes on a cycle keep each other's reference counts up, so they are never culled.
    EXPECT_EQ(error_of([&] { h.graph.compile(); }), "frame graph: cycle among passes 'A' -> 'B' -> 'A'");
    EXPECT_THROW(h.graph.execution_order(), Error);  // a failed compile leaves nothing to report
}

TEST(FrameGraph, ForceAllRunsAndAllocatesEverything) {
    Harness h;
    h.buffer("depth");
    h.buffer("ao");
    h.buffer("debug");
    h.pass("gbuffer", {}, {"depth"});
    h.pass("ssao", {"depth"}, {"ao"});
    h.pass("debug_view", {"ao"}, {"debug"});
    h.graph.set_force_all(true);
    h.graph.execute();
    EXPECT_EQ(h.ran, (std::vector<std::string>{"gbuffer", "ssao", "debug_view"}));
    EXPECT_EQ(h.allocated, (std::vector<std::string>{"depth", "ao", "debug"}));
    EXPECT_EQ(h.graph.pass_reports()[2].reason, "force_all");
}

TEST(FrameGraph, DisabledPassReasonAndDependents) {
    Harness h;
    h.buffer("depth");
    h.buffer("specular");
    h.buffer("beauty");
    h.pass("gbuffer", {}, {"depth"});
    h.pass("specular", {"depth"}, {"specular"});
    h.pass("shade", {"depth"}, {"beauty"});
    h.graph.mark_target("beauty");
    h.graph.disable_pass("specular", "scene has no specular material");
    h.graph.set_force_all(true);  // even force_all does not run a disabled pass
    h.graph.execute();
    EXPECT_EQ(h.ran, (std::vector<std::string>{"gbuffer", "shade"}));
    EXPECT_EQ(h.allocated, (std::vector<std::string>{"depth", "beauty"}));
    auto reports = h.graph.pass_reports();
    EXPECT_FALSE(h.report(reports, "specular").live);
    EXPECT_EQ(h.report(reports, "specular").reason, "scene has no specular material");
    EXPECT_NE(h.graph.to_text().find("scene has no specular material"), std::string::npos);

    // A live pass that reads the disabled pass's output is an Error, and so is a disabled target.
    h.pass("composite", {"specular", "beauty"}, {}, true);
    EXPECT_EQ(error_of([&] { h.graph.compile(); }),
              "frame graph: pass 'composite' reads 'specular' which disabled pass 'specular' writes "
              "(scene has no specular material)");
    Harness t;
    t.buffer("beauty");
    t.pass("shade", {}, {"beauty"});
    t.graph.mark_target("beauty");
    t.graph.disable_pass("shade", "because");
    EXPECT_EQ(error_of([&] { t.graph.compile(); }),
              "frame graph: target 'beauty' is written by disabled pass 'shade' (because)");
    EXPECT_THROW(t.graph.disable_pass("nope", "x"), Error);
}

TEST(FrameGraph, AllocateIsCalledExactlyForLiveResourcesBeforeTheirFirstWriter) {
    FrameGraph g;
    std::vector<std::string> log;
    auto make = [&](const std::string& name) {
        return g.create({name, "float", 4, "", [&log, name] { log.push_back("alloc " + name); }, nullptr});
    };
    make("a");
    make("b");
    make("dead");
    g.import_resource({"scene", "Scene", 0, "", [&log] { log.push_back("alloc scene"); }, nullptr});
    auto pass = [&](const std::string& name, std::vector<std::string> reads, std::vector<std::string> writes) {
        g.add_pass(name, [&](PassBuilder& b) { for (auto& r : reads) b.read(r); for (auto& w : writes) b.write(w); },
                   [&log, name](PassContext&) { log.push_back("run " + name); });
    };
    pass("P1", {"scene"}, {"a"});
    pass("P2", {"a", "scene"}, {"b"});
    pass("P3", {"a"}, {"dead"});
    g.mark_target("b");
    g.execute();
    EXPECT_EQ(log, (std::vector<std::string>{"alloc a", "run P1", "alloc b", "run P2"}));
    log.clear();
    g.execute();  // each execute allocates again: the factories belong to the frame
    EXPECT_EQ(log.size(), 4u);
}

TEST(FrameGraph, CountersAndTimingsAreRecorded) {
    FrameGraph g;
    ResourceId img = g.create({"img", "float", 4, "", {}, nullptr});
    g.add_pass("raster", [&](PassBuilder& b) { b.write(img); },
               [](PassContext& ctx) {
                   ctx.counter("triangles") += 3;
                   ctx.counter("triangles") += uint64_t(4);
                   ctx.counter("coverage") += 0.25;
                   ctx.counter("coverage") += 0.5f;
                   volatile double sink = 0;
                   for (int i = 0; i < 100000; ++i) sink = sink + i;
               });
    g.mark_target(img);
    EXPECT_TRUE(g.stats().empty());
    g.execute();
    auto stats = g.stats();
    ASSERT_EQ(stats.size(), 1u);
    EXPECT_EQ(stats[0].name, "raster");
    EXPECT_GT(stats[0].ms, 0.0);
    EXPECT_EQ(stats[0].counters.at("triangles").integer, 7u);
    EXPECT_FALSE(stats[0].counters.at("triangles").has_real);
    EXPECT_TRUE(stats[0].counters.at("coverage").has_real);
    EXPECT_DOUBLE_EQ(stats[0].counters.at("coverage").value(), 0.75);
    g.execute();  // counters start again each frame
    EXPECT_EQ(g.stats()[0].counters.at("triangles").integer, 7u);
}

TEST(FrameGraph, DotAndTextReports) {
    Harness h;
    h.graph.import_resource({"scene", "Scene", 0, "the \"scene\"", {}, nullptr});
    h.buffer("depth");
    h.buffer("ao", 1, "uint8");
    h.buffer("beauty", 16, "float4");
    h.pass("gbuffer", {"scene"}, {"depth"});
    h.pass("ssao", {"depth"}, {"ao"});
    h.pass("shade", {"depth"}, {"beauty"});
    h.graph.mark_target("beauty");
    h.graph.compile();
    std::string dot = h.graph.to_dot();
    EXPECT_EQ(dot.rfind("digraph", 0), 0u);
    for (const char* name : {"gbuffer", "ssao", "shade", "depth", "ao", "beauty", "scene"})
        EXPECT_NE(dot.find(name), std::string::npos) << name;
    // The culled pass and its resource are dashed; live ones are not.
    EXPECT_NE(dot.find("ssao\\n(culled: no target reads its outputs)\", shape=box, style=\"filled,dashed\""),
              std::string::npos);
    EXPECT_NE(dot.find("ao\\nuint8, 1 B/px\", shape=ellipse, style=\"filled,dashed\""), std::string::npos);
    EXPECT_EQ(dot.find("shade\", shape=box, style=\"filled,dashed\""), std::string::npos);
    EXPECT_NE(dot.find("peripheries=2"), std::string::npos);

    std::string text = h.graph.to_text(1920, 1080);
    EXPECT_NE(text.find("culled  ssao"), std::string::npos) << text;
    EXPECT_NE(text.find("imported"), std::string::npos);
    EXPECT_NE(text.find(std::to_string(uint64_t(20) * 1920 * 1080) + " bytes"), std::string::npos) << text;
}

TEST(FrameGraph, LiveBytesIsTheSumOverLiveResources) {
    Harness h;
    h.graph.import_resource({"scene", "Scene", 64, "", {}, nullptr});  // not ours: not counted
    h.buffer("depth", 4);
    h.buffer("normal", 12, "float3");
    h.buffer("id", 4, "uint32");
    h.buffer("ao", 1, "uint8");
    h.pass("gbuffer", {"scene"}, {"depth", "normal", "id"});
    h.pass("ssao", {"depth", "normal"}, {"ao"});
    h.graph.mark_target("depth");
    h.graph.compile();
    uint64_t expected = 0;
    for (auto& r : h.graph.resource_reports())
        if (r.live && !r.imported) expected += uint64_t(r.bytes_per_pixel) * 640 * 480;
    EXPECT_EQ(expected, uint64_t(4 + 12 + 4) * 640 * 480);
    EXPECT_EQ(h.graph.live_bytes(640, 480), expected);
}

TEST(FrameGraph, DeclarationErrorsAndExceptionSafety) {
    FrameGraph g;
    g.create({"a", "float", 4, "", {}, nullptr});
    EXPECT_THROW(g.create({"a", "float", 4, "", {}, nullptr}), Error);
    EXPECT_EQ(error_of([&] { g.add_pass("p", [](PassBuilder& b) { b.read("missing"); }, {}); }),
              "frame graph: no resource named 'missing'");
    // The failed setup left no pass behind: the name is free again and "a" has no stray writer.
    g.add_pass("p", [](PassBuilder& b) { b.write("a"); }, [](PassContext&) { throw Error("boom"); });
    EXPECT_THROW(g.add_pass("p", {}, {}), Error);
    g.mark_target("a");
    EXPECT_EQ(error_of([&] { g.execute(); }), "boom");
    EXPECT_EQ(g.execution_order(), (std::vector<std::string>{"p"}));
}

TEST(FrameGraph, TrafficCountersComeFromTheDeclarations) {
    FrameGraph g;
    float storage[3] = {};
    Handle<float> z = g.create({"Z", "float", 4, "depth", {}, nullptr}, &storage[0]);
    Handle<float> n = g.create({"N", "float3", 12, "normal", {}, nullptr}, &storage[1]);
    Handle<float> out = g.create({"out", "float3", 12, "colour", {}, nullptr}, &storage[2]);
    ResourceId lists = g.create({"lists", "uint32", 0, "not per pixel", {}, nullptr});
    g.add_pass("gbuffer", [&](PassBuilder& b) { b.write(z); b.write(n); b.write(lists); },
               [&](PassContext& ctx) { ctx.count_writes(10); });
    g.add_pass("shade", [&](PassBuilder& b) { b.read(z); b.read(n); b.read(lists); b.write(out); },
               [&](PassContext& ctx) {
                   ctx.count_reads(7);        // Z and N over 7 pixels; lists has no pixels
                   ctx.count_read(z, 3);      // and Z over 3 more
                   ctx.count_write(out, 10);
               });
    g.mark_target(out.id);
    g.execute();
    std::vector<PassStats> stats = g.stats();
    ASSERT_EQ(stats.size(), 2u);
    EXPECT_EQ(stats[0].counters.at("bytes_written").integer, 10u * (4 + 12));
    EXPECT_EQ(stats[1].counters.at("bytes_read").integer, 7u * (4 + 12) + 3u * 4);
    EXPECT_EQ(stats[1].counters.at("bytes_written").integer, 10u * 12);
}
