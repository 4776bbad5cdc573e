#pragma once
// What the files of frame/ share and nobody else needs.
#include <string>
#include <vector>

#include "core/frame_graph.h"
#include "gbuffer/gbuffer.h"
#include "frame/frame.h"
#include "rasterizer/rasterizer.h"

namespace obscura::frame_detail {
// G-buffer channel -> the resolve pass that writes it (the plane table's rows whose producer is a
// gbuffer.* pass), in channel order.
struct ChannelResource { Channel channel; std::string pass; };
const std::vector<ChannelResource>& resolve_passes();

// The G-buffer as one pass's body uses it: the channels the body names, each checked against the
// pass's declaration through its PassContext (OBSCURA_CHECK in every build, naming the pass and
// channel: reading a channel the pass did not declare, or writing one it declared only as read),
// moved (not copied) out of the frame's G-buffer for the pass and moved back when the lease ends.
// A channel the body did not name is absent here (no plane), never a stale or culled one.
class GBufferLease {
public:
    // reads: the channels the body reads; writes: those it writes (it may read them too).
    // decode: in a compact G-buffer, the compact channels read (and not written) are also decoded
    // into the lease's float planes (whose storage the frame's G-buffer keeps across frames), for
    // the consumers written for float planes (AO, SSDO, the guard band's Z test); false for the
    // passes that read the compact words themselves (shade_deferred).
    GBufferLease(const PassContext& ctx, const Handle<GBufferChannel> (&channels)[int(Channel::Count)], ChannelSet reads,
                 ChannelSet writes = {}, bool decode = true);
    ~GBufferLease();
    GBufferLease(const GBufferLease&) = delete;
    GBufferLease& operator=(const GBufferLease&) = delete;
    // The leased channels, to read.
    const GBuffer& operator*() const { return local_; }
    const GBuffer* operator->() const { return &local_; }
    // A uint32 channel's plane to write: OBSCURA_CHECK that c is among the lease's writes.
    Plane<uint32_t>& write_uint(Channel c);

private:
    void swap_planes();
    GBuffer* frame_ = nullptr;
    GBuffer local_;
    ChannelSet leased_, writes_;
};

// The modelled traffic counters come from the declarations (PassContext::count_read/write: bytes
// per pixel x pixels touched). One partial read has no resource of its own: the depth test reads
// only the 1/w of a fragment's visibility record (and forward.shade's test also only the triangle).
constexpr uint64_t kDepthTestBytes = 4;

// Scans float planes a pass wrote; Error naming the pass, plane and first bad pixel.
void require_finite(const std::string& pass, const std::string& what, const Plane<float>& p);
void count_raster(PassContext& ctx, const RasterStats& rs);
// --ao-resolution half or quarter, composed from ssao's stages (passes_lighting.cpp): downsample_for_ao,
// estimate_ao and blur_ao on the low planes, upsample_ao_planes to the frame's size. stats: the low
// estimator's, with pixels counted at the full size.
void low_resolution_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const AoInputs& in, AoLowResolution& low,
                       AoOutput& out, AoStats& stats);
}  // namespace obscura::frame_detail
