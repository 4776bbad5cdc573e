#include "frame/frame.h"

#include <algorithm>

#include "shading/forward.h"
#include "frame/frame_internal.h"
#include "rasterizer/raster_tiles.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

// deferred: the G-buffer's rasterization; forward-zprepass: the depth pre-pass (the same
// visibility buffer: 1/w and the visible triangle, nothing shaded).
void Frame::declare_raster() {
    if (fused_) {
        // Only the setup half: the tile loop runs inside the merged gbuffer.* pass, which resolves
        // each tile while its visibility records are in cache (declare_gbuffer_resolve).
        graph.add_pass(
            "rasterize",
            [&](PassBuilder& b) {
                b.read(res_.scene);
                b.write(res_.bins);
            },
            [this](PassContext& ctx) {
                RasterOptions options;
                raster_options(options, false);
                RasterStats rs;
                bin_scene(ctx.read(res_.scene), view, options, ctx.write(res_.bins), rs);
                count_raster(ctx, rs);  // the setup's counts; fragments are the resolve pass's
            });
        return;
    }
    const Pipeline pipeline = settings.pipeline;
    const bool count_overdraw = needs.count_overdraw;
    const bool layer2 = ao_plan_.layers == 2;
    graph.add_pass(
        pipeline == Pipeline::Deferred ? "rasterize" : "zprepass",
        [&](PassBuilder& b) {
            b.read(res_.scene);
            b.write(res_.visibility);
            if (count_overdraw) b.write(res_.channel[int(Channel::Overdraw)]);
            if (layer2) {
                b.write(res_.z2);
                b.write(res_.n2);
            }
        },
        [this, count_overdraw, layer2](PassContext& ctx) {
            RasterOptions options;
            raster_options(options, count_overdraw);
            RasterStats rs;
            VisibilityBuffer& vis = ctx.write(res_.visibility);
            second_layer_.out = &vis2_;
            second_layer_.separation = ao_plan_.layer_separation;
            rasterize_scene(ctx.read(res_.scene), view, options, vis, rs, raster_scratch_.get(), layer2 ? &second_layer_ : nullptr);
            if (layer2) {
                // Layer 2's Z and N resolved as the first layer's are (same conventions and background).
                ChannelSet zn;
                zn.add(Channel::Depth);
                zn.add(Channel::Normal);
                gb2_.background_depth = gb.background_depth;
                gb2_.allocate(view.width, view.height, zn);
                resolve_gbuffer(ctx.read(res_.scene), view, vis2_, zn, gb2_);
                const PlaneGroup& z2p = ctx.write(res_.z2);
                const PlaneGroup& n2p = ctx.write(res_.n2);
                z2p[0].data = gb2_.depth.data;
                for (int k = 0; k < 3; ++k) n2p[k].data = gb2_.normal[k].data;
                ctx.count_write(res_.z2, uint64_t(view.width) * uint64_t(view.height));
                ctx.count_write(res_.n2, uint64_t(view.width) * uint64_t(view.height));
                if (settings.check_finite) require_finite(ctx.pass_name(), "Z2", z2p[0]);
            }
            if (count_overdraw) {
                GBufferLease gb(ctx, res_.channel, {}, ChannelSet::of({Channel::Overdraw}));
                gb.write_uint(Channel::Overdraw).data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
            }
            count_raster(ctx, rs);
            ctx.counter("bytes_read") += rs.fragments * kDepthTestBytes;
            ctx.count_write(res_.visibility, rs.depth_passed);
            if (count_overdraw) ctx.count_write(res_.channel[int(Channel::Overdraw)], rs.fragments);
        });
}

void Frame::raster_options(RasterOptions& options, bool count_overdraw) const {
    options.count_fragments = count_overdraw;
    options.orthographic = view.orthographic;
    apply_surface_raster_state(scene, surface_, options);
    if (needs.blend) options.exclude = &blend_;  // the transparent pass draws them
}

ForwardInputs Frame::forward_inputs(vec3 ambient_light, const Plane<float>* occlusion, const LightLists* lists, Plane<float>* colour) const {
    ForwardInputs in;
    in.scene = &scene;
    in.view = &view;
    in.lights = &shading_lights;
    in.flags.specular = needs.specular;
    in.flags.spot = needs.spot;
    in.ambient = ambient_light;
    in.occlusion = occlusion;
    in.lists = lists;
    in.background_depth = gb.background_depth;  // the view's far value, not a plane
    in.has_normal = needs.lights;
    in.has_specular = needs.specular;
    in.colour = colour;
    return in;
}

// Plain forward: one geometry pass; every fragment that passes the depth test is shaded there and
// then, in submission order within its tile, so a pixel covered n times may be shaded n times.
// It also leaves the visibility buffer, from which --buffers G-buffer channels are resolved.
void Frame::declare_forward() {
    const bool count_overdraw = needs.count_overdraw;
    const bool culling = needs.light_culling;
    graph.add_pass(
        "forward",
        [&](PassBuilder& b) {
            b.read(res_.scene);
            if (culling) b.read(res_.light_lists);
            b.write(res_.visibility);
            b.write(res_.colour);
            if (count_overdraw) b.write(res_.channel[int(Channel::Overdraw)]);
        },
        [this, count_overdraw, culling](PassContext& ctx) {
            VisibilityBuffer& vis = ctx.write(res_.visibility);
            const PlaneGroup& colour = ctx.write(res_.colour);
            vis.allocate(view.width, view.height, count_overdraw);
            for (int k = 0; k < 3; ++k) colour[k].resize(view.width, view.height);  // cleared per tile
            ForwardInputs in = forward_inputs(ambient, nullptr, culling ? &ctx.read(res_.light_lists) : nullptr, colour.first);
            RasterOptions options;
            raster_options(options, count_overdraw);
            ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Write, false>(ctx.read(res_.scene), view, options, nullptr, vis,
                                                                                        in, *raster_scratch_, &settings.background);
            if (count_overdraw) {
                GBufferLease gb(ctx, res_.channel, {}, ChannelSet::of({Channel::Overdraw}));
                gb.write_uint(Channel::Overdraw).data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
            }
            count_raster(ctx, fc.raster);
            ctx.counter("fragments_shaded") += fc.shaded;
            ctx.counter("light_evaluations") += fc.evaluations;
            ctx.counter("bytes_read") += fc.raster.fragments * kDepthTestBytes;
            ctx.count_write(res_.visibility, fc.raster.depth_passed);
            ctx.count_write(res_.colour, fc.raster.depth_passed);
            if (count_overdraw) ctx.count_write(res_.channel[int(Channel::Overdraw)], fc.raster.fragments);
            if (settings.check_finite)
                for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour[k]);
        });
}

// BLEND materials after the opaque image: back to front, depth-tested against the opaque depth
// (never writing it), each fragment shaded by shade_blinn_phong and composited with its alpha.
// Clustered light lists cover every depth, so it uses them; tiled lists are bounded by the opaque
// depth, which a transparent fragment in front of it lies outside, so with tiled it evaluates
// every light (the known limit of tiled shading that clustering removes).
void Frame::declare_transparent() {
    const bool clustered = settings.light_culling == LightCulling::Clustered;
    graph.add_pass(
        "transparent",
        [&](PassBuilder& b) {
            b.read(res_.scene);
            b.read(res_.visibility);
            if (clustered) b.read(res_.light_lists);
            b.read(res_.colour);
            b.write(res_.colour);
        },
        [this, clustered](PassContext& ctx) {
            const PlaneGroup& colour = ctx.write(res_.colour);
            const Scene& scene = ctx.read(res_.scene);
            ForwardInputs in = forward_inputs(ambient, nullptr, clustered ? &ctx.read(res_.light_lists) : nullptr, colour.first);
            RasterOptions options;
            options.count_fragments = false;
            options.orthographic = view.orthographic;
            apply_surface_raster_state(scene, surface_, options);
            // DepthTest::Test reads the opaque depth and never writes it (the pass takes it mutable).
            VisibilityBuffer& vis = const_cast<VisibilityBuffer&>(ctx.read(res_.visibility));
            ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Test, true>(scene, view, options, &blend_order_, vis, in,
                                                                                      *raster_scratch_);
            count_raster(ctx, fc.raster);
            ctx.counter("fragments_shaded") += fc.shaded;
            ctx.counter("light_evaluations") += fc.evaluations;
            ctx.counter("bytes_read") += fc.raster.fragments * kDepthTestBytes;
            ctx.count_read(res_.colour, fc.shaded);  // blended over
            ctx.count_write(res_.colour, fc.shaded);
            if (settings.check_finite)
                for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour[k]);
        });
}

}  // namespace obscura
