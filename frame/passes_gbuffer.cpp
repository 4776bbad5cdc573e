#include "frame/frame.h"

#include <algorithm>

#include "core/check.h"
#include "frame/frame_internal.h"
#include "rasterizer/raster_tiles.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

// The tile loop of `rasterize` and the resolve in one task per tile: the tile's visibility
// records (17 B/px) are written to and read back from a tile-local buffer in cache and never
// reach memory; the G-buffer planes are written once, each tile's rows as they are resolved.
namespace {
constexpr size_t kStreamBytes = size_t(16) << 20;
}

void Frame::resolve_fused(PassContext& ctx, GBuffer& gb, uint64_t& covered) {
    const Scene& sc = ctx.read(res_.scene);
    const RasterScratch& scratch = ctx.read(res_.bins);
    RasterOptions options;
    raster_options(options, false);
    RasterStats rs;
    // Non-temporal stores once the planes are far beyond the caches (the bits are the same).
    const bool stream = gb.bytes() >= kStreamBytes;
    TileResolver resolver(sc, view, merged_writes_, gb, tile_rows_, stream);
    std::vector<uint32_t> tile_covered(size_t(scratch.bins.grid.count()), 0);
    rasterize_tiles_fused(
        scratch.bins, options, tile_vis_,
        [&](const TileRect& r, int tile, const VisibilityBuffer& tv) {
            resolver.resolve(tv, r);
            uint32_t n = 0;
            for (int y = r.y0; y < r.y1; ++y) {
                // Indices, not a pointer at row_index(y): that base lies before the tile buffer
                // (its origin's offset cancels only once x is added), which pointers may not do.
                const size_t row = tv.row_index(y);
                for (int x = r.x0; x < r.x1; ++x) n += tv.triangle.data[row + size_t(x)] != kNoTriangle ? 1u : 0u;
            }
            tile_covered[size_t(tile)] = n;
        },
        rs);
    for (uint32_t n : tile_covered) covered += n;
    ctx.counter("fragments") += rs.fragments;
    ctx.counter("depth_passed") += rs.depth_passed;
    ctx.counter("bytes_read") += rs.fragments * kDepthTestBytes;  // the depth tests, from the tile buffer in cache
    // What the unfused frame writes to the screen's visibility buffer and reads back, kept in cache here.
    ctx.counter("visibility_bytes_in_cache") += rs.depth_passed * 17 + covered * 17;
    ctx.counter("streamed_stores") += stream ? 1 : 0;
}

// One resolve pass per channel, so the graph can cull any channel nobody reads. At execute
// time they are merged (as Frostbite merges passes): the last live one resolves every live
// channel in a single walk over the visibility buffer, and the others only count themselves.
// All of them become ready together after `rasterize` and are declared before any consumer,
// so they run back to back and every channel is allocated by the time the walk happens.
void Frame::declare_gbuffer_resolve() {
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    for (const ChannelResource& r : resolve_passes()) {
        const Handle<GBufferChannel> channel = res_.channel[int(r.channel)];
        graph.add_pass(
            r.pass,
            [&](PassBuilder& b) {
                b.read(res_.scene);
                b.read(fused_ ? res_.bins.id : res_.visibility.id);
                b.write(channel);
            },
            [this, channel](PassContext& ctx) {
                // The merged walk (below) writes the channels of every live resolve pass: each pass
                // hands it the channel its own context lets it write (checked here), and the walk
                // writes exactly those.
                const GBufferChannel& own = ctx.write(channel);
                GBuffer& gb = *own.gb;
                if (resolve_passes_run_ == 0) {
                    live_channels_ = {};
                    merged_writes_ = {};
                    for (const ChannelResource& c : resolve_passes())
                        if (is_live(channel_info(c.channel).name)) live_channels_.add(c.channel);
                }
                merged_writes_.add(own.channel);
                ++resolve_passes_run_;
                int live = 0;
                for (const ChannelResource& c : resolve_passes()) live += live_channels_.has(c.channel) ? 1 : 0;
                if (resolve_passes_run_ < live) {
                    ctx.counter("merged_into_last_resolve") += 1;
                    return;
                }
                OBSCURA_CHECK(merged_writes_.bits == live_channels_.bits,
                              "the merged resolve writes exactly the channels its merged passes declared");
                uint64_t covered = 0, channel_bytes_per_pixel = 0;
                if (fused_) {
                    resolve_fused(ctx, gb, covered);
                } else {
                    const VisibilityBuffer& vis = ctx.read(res_.visibility);
                    resolve_gbuffer(ctx.read(res_.scene), view, vis, merged_writes_, gb);
                    for (uint32_t t : vis.triangle.data) covered += t != kNoTriangle ? 1 : 0;
                    ctx.count_read(res_.visibility, covered);  // plus scene gathers, not counted
                }
                ctx.counter("channels_resolved") += uint64_t(live);
                for (const ChannelResource& c : resolve_passes())
                    if (live_channels_.has(c.channel)) channel_bytes_per_pixel += obscura::channel_bytes_per_pixel(c.channel, gb.format);
                ctx.counter("pixels_resolved") += covered;
                // resolve_gbuffer writes every pixel of a live channel (background values included);
                // the other live resolve passes' channels are written here, at their table's size.
                ctx.counter("bytes_written") += uint64_t(view.width) * uint64_t(view.height) * channel_bytes_per_pixel;
                if (settings.check_finite) {
                    for (const ChannelResource& c : resolve_passes()) {
                        if (!live_channels_.has(c.channel)) continue;
                        const ChannelInfo& info = channel_info(c.channel);
                        for (size_t k = 0; k < info.exr_names.size(); ++k)
                            if (const Plane<float>* p = gb.float_plane(c.channel, int(k)))
                                require_finite(c.pass, info.exr_names[k], *p);
                    }
                }
            });
    }
    if (!needs.specular && !wanted("specular")) graph.disable_pass("gbuffer.specular", needs.lights ? "no drawn material has a specular term" : "the scene has no lights");
    if (!needs.specular && !wanted("shininess")) graph.disable_pass("gbuffer.shininess", needs.lights ? "no drawn material has a specular term" : "the scene has no lights");
    // The inputs only some scenes have (--no-cull forces these passes anyway).
    if (!needs.normal_map) graph.disable_pass("gbuffer.Ng", "no drawn material has a normal map (Ng would equal N)");
    if (!needs.uvs) graph.disable_pass("gbuffer.uv", "the scene has no texture coordinates");
    if (!needs.emission) graph.disable_pass("gbuffer.emission", "no drawn material is emissive or unlit");
    if (!needs.baked_occlusion) graph.disable_pass("gbuffer.occlusion", "no drawn material has an occlusion texture");
}
}  // namespace obscura
