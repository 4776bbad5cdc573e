#include "frame/frame.h"

#include <algorithm>

#include "shading/forward.h"
#include "core/check.h"
#include "frame/frame_internal.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

void Frame::declare_light_culling() {
    const Pipeline pipeline = settings.pipeline;
    if (needs.light_culling) {
        const bool tiled = settings.light_culling == LightCulling::Tiled;
        // Tiled needs depth bounds: deferred and forward-zprepass have Z; plain forward has drawn
        // nothing when it shades, so its tiles span all depths (screen-space tiles only).
        const bool depth_bounded = tiled && pipeline != Pipeline::Forward;
        graph.add_pass(
            std::string("light_culling.") + light_culling_name(settings.light_culling),
            [&](PassBuilder& b) {
                if (depth_bounded)
                    b.read(res_.channel[int(Channel::Depth)]);
                else
                    b.read(res_.scene);
                b.write(res_.light_lists);
            },
            [this, tiled, depth_bounded](PassContext& ctx) {
                CullStats cs;
                LightLists& lists = ctx.write(res_.light_lists);
                GBufferLease gb(ctx, res_.channel, depth_bounded ? ChannelSet::of({Channel::Depth}) : ChannelSet{});
                // gb.background_depth is the view's far value, not a plane.
                if (tiled)
                    lists = build_tiled_light_lists(view, shading_lights, depth_bounded ? &gb->depth : nullptr,
                                                    this->gb.background_depth, cs);
                else
                    lists = build_clustered_light_lists(view, shading_lights, cluster_near_, cluster_far_, cs);
                ctx.counter("cells") += cs.cells;
                ctx.counter("cells_empty") += cs.cells_empty;
                ctx.counter("sphere_tests") += cs.sphere_tests;
                ctx.counter("list_entries") += cs.list_entries;
                ctx.count_reads(uint64_t(view.width) * uint64_t(view.height));  // Z, or the scene (no pixels)
                ctx.counter("bytes_written") += (cs.list_entries + cs.cells + 1) * 4;  // the lists are not per pixel
            });
    }
}

// SSDO replaces the ambient term by its directional occlusion and adds the bounce; baked
// occlusion scales its ambient part as it scales the ambient term.
void Frame::add_ssdo(PassContext& ctx, const GBuffer& gb, const PlaneGroup& colour) const {
    const bool baked_occlusion_shading = needs.baked_occlusion_shading;
    const PlaneGroup& ssdo_direct = ctx.read(res_.ssdo_direct);
    const PlaneGroup& ssdo_indirect = ctx.read(res_.ssdo_indirect);
    for (int k = 0; k < 3; ++k)
        for (size_t i = 0; i < colour[k].data.size(); ++i) {
            if (!gb.covered(i)) continue;
            const float direct_light = baked_occlusion_shading ? ssdo_direct[k].data[i] * gb.occlusion.data[i] : ssdo_direct[k].data[i];
            colour[k].data[i] += direct_light + ssdo_indirect[k].data[i];
        }
}

void Frame::declare_shading() {
    const Pipeline pipeline = settings.pipeline;
    const bool culling = needs.light_culling;
    const bool ssdo_shading = needs.ssdo_shading, ao_shading = needs.ao_shading;
    const bool baked_occlusion_shading = needs.baked_occlusion_shading;
    auto channel = [this](Channel c) { return res_.channel[int(c)]; };
    if (pipeline == Pipeline::Deferred) {
        graph.add_pass(
            "shade",
            [&](PassBuilder& b) {
                b.read(channel(Channel::Depth));
                b.read(channel(Channel::Albedo));
                if (needs.lights) b.read(channel(Channel::Normal));
                if (needs.specular) {
                    b.read(channel(Channel::Specular));
                    b.read(channel(Channel::Shininess));
                }
                read_occlusion(b);
                if (needs.emission) b.read(channel(Channel::Emission));
                if (baked_occlusion_shading) b.read(channel(Channel::Occlusion));
                if (culling) b.read(res_.light_lists);
                b.write(res_.colour);
            },
            [this, ssdo_shading, ao_shading, culling, baked_occlusion_shading](PassContext& ctx) {
                ChannelSet reads = ChannelSet::of({Channel::Depth, Channel::Albedo});
                if (needs.lights) reads.add(Channel::Normal);
                if (needs.specular) {
                    reads.add(Channel::Specular);
                    reads.add(Channel::Shininess);
                }
                if (needs.emission) reads.add(Channel::Emission);
                if (baked_occlusion_shading) reads.add(Channel::Occlusion);
                GBufferLease gb(ctx, res_.channel, reads, {}, false);  // shade_deferred reads compact words itself
                const PlaneGroup& colour = ctx.write(res_.colour);
                ShadingFlags flags;
                flags.specular = needs.specular;
                flags.spot = needs.spot;
                const Plane<float>* occlusion = ao_shading ? &ctx.read(res_.ao)[0] : nullptr;
                ShadeStats st;
                shade_deferred(*gb, view, shading_lights, ssdo_shading ? vec3(0.0f) : ambient, occlusion, settings.background,
                               flags, colour.first, st, culling ? &ctx.read(res_.light_lists) : nullptr,
                               needs.emission ? gb->emission : nullptr, baked_occlusion_shading ? &gb->occlusion : nullptr);
                if (ssdo_shading) add_ssdo(ctx, *gb, colour);
                ctx.counter("pixels_shaded") += st.pixels_shaded;
                ctx.counter("fragments_shaded") += st.pixels_shaded;
                ctx.counter("light_evaluations") += st.light_evaluations;
                ctx.counter("tiles_skipped") += st.tiles_skipped;
                // Z everywhere, every other plane it declared where covered.
                const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                const Handle<GBufferChannel> depth = res_.channel[int(Channel::Depth)];
                ctx.count_reads(st.pixels_shaded);
                ctx.count_read(depth, px - st.pixels_shaded);
                ctx.count_writes(px);
                if (settings.check_finite)
                    for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour[k]);
            });
    } else if (pipeline == Pipeline::ForwardZPrepass) {
        graph.add_pass(
            "forward.shade",
            [&](PassBuilder& b) {
                b.read(res_.scene);
                b.read(res_.visibility);
                read_occlusion(b);
                if (ssdo_shading) {
                    b.read(channel(Channel::Depth));  // add_ssdo: which pixels are covered
                    if (baked_occlusion_shading) b.read(channel(Channel::Occlusion));
                }
                if (culling) b.read(res_.light_lists);
                b.write(res_.colour);
            },
            [this, ssdo_shading, ao_shading, culling](PassContext& ctx) {
                const PlaneGroup& colour = ctx.write(res_.colour);
                for (int k = 0; k < 3; ++k) colour[k].resize(view.width, view.height);  // cleared per tile
                ForwardInputs in = forward_inputs(ssdo_shading ? vec3(0.0f) : ambient, ao_shading ? &ctx.read(res_.ao)[0] : nullptr,
                                                  culling ? &ctx.read(res_.light_lists) : nullptr, colour.first);
                RasterOptions options;
                raster_options(options, false);
                // DepthTest::Visible reads the pre-pass's depth and never writes it (the pass takes it mutable).
                VisibilityBuffer& vis = const_cast<VisibilityBuffer&>(ctx.read(res_.visibility));
                ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Visible, false>(ctx.read(res_.scene), view, options, nullptr,
                                                                                          vis, in, *raster_scratch_, &settings.background);
                if (ssdo_shading) {
                    ChannelSet reads = ChannelSet::of({Channel::Depth});  // add_ssdo: which pixels are covered
                    if (needs.baked_occlusion_shading) reads.add(Channel::Occlusion);
                    GBufferLease gb(ctx, res_.channel, reads);
                    add_ssdo(ctx, *gb, colour);
                }
                count_raster(ctx, fc.raster);
                ctx.counter("fragments_shaded") += fc.shaded;
                ctx.counter("light_evaluations") += fc.evaluations;
                const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                ctx.counter("bytes_read") += fc.raster.fragments * kDepthTestBytes;  // the visible triangle test
                if (ao_shading) ctx.count_read(res_.ao, fc.shaded);
                if (ssdo_shading) {  // add_ssdo: every pixel's Z, SSDO's terms (and occlusion) where covered
                    ctx.count_read(res_.channel[int(Channel::Depth)], px);
                    ctx.count_read(res_.ssdo_direct, fc.shaded);
                    ctx.count_read(res_.ssdo_indirect, fc.shaded);
                    if (needs.baked_occlusion_shading) ctx.count_read(res_.channel[int(Channel::Occlusion)], fc.shaded);
                }
                ctx.count_writes(px);
                if (settings.check_finite)
                    for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour[k]);
            });
    }
}

// What a shading pass reads for the ambient term's occlusion.
void Frame::read_occlusion(PassBuilder& b) const {
    if (needs.ssdo_shading) {
        b.read(res_.ssdo_direct);
        b.read(res_.ssdo_indirect);
    } else if (needs.ao_shading) {
        b.read(res_.ao);
    }
}
}  // namespace obscura
