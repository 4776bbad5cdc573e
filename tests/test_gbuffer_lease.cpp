// GBufferLease (frame/frame_internal.h): a pass's body gets exactly the G-buffer channels it names,
// and naming one outside the pass's declaration (reading an undeclared channel, writing one declared
// only as read) fails OBSCURA_CHECK in every build, release included.
#include <functional>
#include <memory>

#include <gtest/gtest.h>

#include "core/frame_graph.h"
#include "frame/frame.h"
#include "frame/frame_internal.h"
#include "gbuffer/gbuffer.h"

namespace {
using namespace obscura;
using obscura::frame_detail::GBufferLease;

// A frame graph over a 4x2 G-buffer with Z, albedo and id allocated, one resource per channel (as
// Frame::declare_resources makes them), a writer of every channel, and one pass "shade" that
// declares a read of Z and of id, and nothing else; its body is `body`.
struct LeaseGraph {
    GBuffer gb;
    GBufferChannel payloads[int(Channel::Count)];
    Handle<GBufferChannel> handles[int(Channel::Count)];
    FrameGraph graph;

    explicit LeaseGraph(std::function<void(PassContext&, const Handle<GBufferChannel> (&)[int(Channel::Count)])> body) {
        ChannelSet channels = ChannelSet::of({Channel::Depth, Channel::Albedo, Channel::Id});
        gb.allocate(4, 2, channels);
        for (size_t i = 0; i < gb.depth.data.size(); ++i) gb.depth.data[i] = float(i) + 0.5f;
        for (int c = 0; c < int(Channel::Count); ++c) {
            payloads[c] = {&gb, Channel(c)};
            handles[c] = graph.create({channel_info(Channel(c)).name, "float", 4, "a channel", {}, nullptr}, &payloads[c]);
        }
        graph.add_pass("gbuffer", [&](PassBuilder& b) { for (auto h : handles) b.write(h); }, [](PassContext&) {});
        graph.add_pass(
            "shade",
            [&](PassBuilder& b) {
                b.read(handles[int(Channel::Depth)]);
                b.read(handles[int(Channel::Id)]);
                b.side_effect();
            },
            [this, body](PassContext& ctx) { body(ctx, handles); });
    }
};

TEST(GBufferLease, GivesTheNamedDeclaredChannelsAndNothingElse) {
    bool ran = false;
    LeaseGraph g([&](PassContext& ctx, const Handle<GBufferChannel> (&h)[int(Channel::Count)]) {
        GBufferLease lease(ctx, h, ChannelSet::of({Channel::Depth}));
        ran = true;
        ASSERT_EQ(lease->depth.data.size(), 8u);
        for (size_t i = 0; i < 8; ++i) EXPECT_EQ(lease->depth.data[i], float(i) + 0.5f);
        // Albedo is allocated in the frame but not named (nor declared): absent here.
        EXPECT_FALSE(lease->allocated.has(Channel::Albedo));
        EXPECT_TRUE(lease->albedo[0].data.empty());
        // Id is declared but not named: absent too.
        EXPECT_FALSE(lease->allocated.has(Channel::Id));
    });
    g.graph.execute();
    EXPECT_TRUE(ran);
    ASSERT_EQ(g.gb.depth.data.size(), 8u) << "the lease gives the plane back";
    EXPECT_EQ(g.gb.depth.data[7], 7.5f);
}

TEST(GBufferLeaseDeathTest, ReadingAnUndeclaredChannelFailsACheck) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    LeaseGraph g([](PassContext& ctx, const Handle<GBufferChannel> (&h)[int(Channel::Count)]) {
        GBufferLease lease(ctx, h, ChannelSet::of({Channel::Depth, Channel::Albedo}));
    });
    EXPECT_DEATH(g.graph.execute(), "check failed.*pass 'shade' reads 'albedo' which it did not declare");
}

TEST(GBufferLeaseDeathTest, WritingAChannelDeclaredOnlyAsReadFailsACheck) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    LeaseGraph g([](PassContext& ctx, const Handle<GBufferChannel> (&h)[int(Channel::Count)]) {
        GBufferLease lease(ctx, h, {}, ChannelSet::of({Channel::Id}));
    });
    EXPECT_DEATH(g.graph.execute(), "check failed.*pass 'shade' writes 'id' which it did not declare");
}

TEST(GBufferLeaseDeathTest, WritingAPlaneLeasedForReadingFailsACheck) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    LeaseGraph g([](PassContext& ctx, const Handle<GBufferChannel> (&h)[int(Channel::Count)]) {
        GBufferLease lease(ctx, h, ChannelSet::of({Channel::Id}));
        lease.write_uint(Channel::Id).data[0] = 1;
    });
    EXPECT_DEATH(g.graph.execute(), "check failed.*writes only the channels it was given to write");
}
}  // namespace
