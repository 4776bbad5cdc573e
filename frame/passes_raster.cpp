#include "frame/frame.h"

#include <algorithm>

#include "shading/forward.h"
#include "frame/frame_internal.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

// deferred: the G-buffer's rasterization; forward-zprepass: the depth pre-pass (the same
// visibility buffer: 1/w and the visible triangle, nothing shaded).
void Frame::declare_raster() {
    const Pipeline pipeline = settings.pipeline;
    const bool count_overdraw = needs.count_overdraw;
    graph.add_pass(
        pipeline == Pipeline::Deferred ? "rasterize" : "zprepass",
        [&](PassBuilder& b) {
            b.read("scene");
            b.write("visibility");
            if (count_overdraw) b.write("overdraw");
        },
        [this, count_overdraw](PassContext& ctx) {
            RasterOptions options;
            raster_options(options, count_overdraw);
            RasterStats rs;
            rasterize_scene(scene, view, options, vis, rs, raster_scratch_.get());
            if (count_overdraw) gb.overdraw.data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
            count_raster(ctx, rs);
            ctx.counter("bytes_read") += rs.fragments * 4;  // 1/w for the depth test
            ctx.counter("bytes_written") += rs.depth_passed * 17 + (count_overdraw ? rs.fragments * 4 : 0);
        });
}

void Frame::raster_options(RasterOptions& options, bool count_overdraw) const {
    options.count_fragments = count_overdraw;
    options.orthographic = view.orthographic;
    apply_surface_raster_state(scene, surface_, options);
    if (needs.blend) options.exclude = &blend_;  // the transparent pass draws them
}

ForwardInputs Frame::forward_inputs(vec3 ambient_light, const Plane<float>* occlusion, const LightLists* lists) const {
    ForwardInputs in;
    in.scene = &scene;
    in.view = &view;
    in.lights = &shading_lights;
    in.flags.specular = needs.specular;
    in.flags.spot = needs.spot;
    in.ambient = ambient_light;
    in.occlusion = occlusion;
    in.lists = lists;
    in.background_depth = gb.background_depth;
    in.has_normal = needs.lights;
    in.has_specular = needs.specular;
    in.colour = colour_;
    return in;
}

// Plain forward: one geometry pass; every fragment that passes the depth test is shaded there and
// then, in submission order within its tile, so a pixel covered n times may be shaded n times.
// It also leaves the visibility buffer, from which --buffers G-buffer channels are resolved.
void Frame::declare_forward() {
    const bool count_overdraw = needs.count_overdraw;
    const bool culling = needs.light_culling;
    const std::string colour = settings.ssaa > 1 ? "beauty.ss" : "beauty";
    graph.add_pass(
        "forward",
        [&](PassBuilder& b) {
            b.read("scene");
            if (culling) b.read("light_lists");
            b.write("visibility");
            b.write(colour);
            if (count_overdraw) b.write("overdraw");
        },
        [this, count_overdraw, culling](PassContext& ctx) {
            vis.allocate(view.width, view.height, count_overdraw);
            for (int k = 0; k < 3; ++k) colour_[k].resize(view.width, view.height);  // cleared per tile
            ForwardInputs in = forward_inputs(ambient, nullptr, culling ? &light_lists : nullptr);
            RasterOptions options;
            raster_options(options, count_overdraw);
            ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Write, false>(scene, view, options, nullptr, vis, in,
                                                                                        *raster_scratch_, &settings.background);
            if (count_overdraw) gb.overdraw.data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
            count_raster(ctx, fc.raster);
            ctx.counter("fragments_shaded") += fc.shaded;
            ctx.counter("light_evaluations") += fc.evaluations;
            ctx.counter("bytes_read") += fc.raster.fragments * 4;
            ctx.counter("bytes_written") += fc.raster.depth_passed * (17 + 12) + (count_overdraw ? fc.raster.fragments * 4 : 0);
            if (settings.check_finite)
                for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour_[k]);
        });
}

// BLEND materials after the opaque image: back to front, depth-tested against the opaque depth
// (never writing it), each fragment shaded by shade_blinn_phong and composited with its alpha.
// Clustered light lists cover every depth, so it uses them; tiled lists are bounded by the opaque
// depth, which a transparent fragment in front of it lies outside, so with tiled it evaluates
// every light (the known limit of tiled shading that clustering removes).
void Frame::declare_transparent() {
    const bool clustered = settings.light_culling == LightCulling::Clustered;
    const std::string colour = settings.ssaa > 1 ? "beauty.ss" : "beauty";
    graph.add_pass(
        "transparent",
        [&](PassBuilder& b) {
            b.read("scene");
            b.read("visibility");
            if (clustered) b.read("light_lists");
            b.read(colour);
            b.write(colour);
        },
        [this, clustered](PassContext& ctx) {
            ForwardInputs in = forward_inputs(ambient, nullptr, clustered ? &light_lists : nullptr);
            RasterOptions options;
            options.count_fragments = false;
            options.orthographic = view.orthographic;
            apply_surface_raster_state(scene, surface_, options);
            ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Test, true>(scene, view, options, &blend_order_, vis, in,
                                                                                      *raster_scratch_);
            count_raster(ctx, fc.raster);
            ctx.counter("fragments_shaded") += fc.shaded;
            ctx.counter("light_evaluations") += fc.evaluations;
            ctx.counter("bytes_read") += fc.raster.fragments * 4 + fc.shaded * 12;
            ctx.counter("bytes_written") += fc.shaded * 12;
            if (settings.check_finite)
                for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour_[k]);
        });
}

}  // namespace obscura
