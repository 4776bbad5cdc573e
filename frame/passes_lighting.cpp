#include "frame/frame.h"

#include <algorithm>

#include "reference/reference.h"
#include "shading/forward.h"
#include "frame/frame_internal.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

namespace {
// What a shading pass reads for the ambient term's occlusion.
void read_occlusion(const FrameNeeds& needs, PassBuilder& b) {
    if (needs.ssdo_shading) {
        b.read("SSDO.direct");
        b.read("SSDO.indirect");
    } else if (needs.ao_shading) {
        b.read("AO");
    }
}
}  // namespace

void Frame::declare_ao() {
    const AoMethod method = settings.ao.method;
    const std::string ao_pass = std::string("ao.") + ao_method_name(method);
    if (method != AoMethod::None) {
        if (method == AoMethod::Ssdo) {
            graph.add_pass(
                "direct_light",
                [&](PassBuilder& b) {
                    b.read("Z");
                    b.read("N");
                    b.read("albedo");
                    b.write("direct");
                },
                [this](PassContext& ctx) {
                    // Direct diffuse light only: SSDO's bounce is diffuse (Ritschel et al. 2009, sec. 3.2).
                    const std::vector<ShadingLight>& sl = shading_lights;
                    ShadingFlags flags;
                    flags.specular = false;
                    ShadeStats st;
                    // shade_deferred adds ambient; pass zero ambient so the planes hold direct light alone.
                    shade_deferred(gb, view, sl, vec3(0.0f), nullptr, vec3(0.0f), flags, direct, st);
                    ctx.counter("light_evaluations") += st.light_evaluations;
                    ctx.counter("pixels_shaded") += st.pixels_shaded;
                    const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                    ctx.counter("bytes_read") += px * 4 + st.pixels_shaded * 24;  // Z everywhere; N and albedo where covered
                    ctx.counter("bytes_written") += px * 12;
                });
        }
        graph.add_pass(
            ao_pass,
            [&, method](PassBuilder& b) {
                b.read("Z");
                b.read("N");
                if (method == AoMethod::Raytraced) {
                    b.read("scene");
                    b.write("AO");
                    b.write("AO.stderr");
                } else {
                    b.write("AO");
                    b.write("AO.raw");
                }
                if (method == AoMethod::Ssdo) {
                    b.read("albedo");
                    b.read("direct");
                    b.write("SSDO.direct");
                    b.write("SSDO.indirect");
                }
            },
            [this, method](PassContext& ctx) {
                AoStats st;
                if (method == AoMethod::Raytraced) {
                    if (!rays_) rays_ = std::make_unique<RayScene>(scene, view);
                    RayCounts counts;
                    compute_raytraced_ao(*rays_, settings.ao, view, gb, ao.ao, ao_stderr, st, &counts);
                    ctx.counter("rays") += counts.occlusion + counts.primary;
                } else {
                    SsdoInputs in;
                    in.ambient = ambient;
                    if (method == AoMethod::Ssdo)
                        for (int k = 0; k < 3; ++k) in.direct_radiance[k] = &direct[k];
                    compute_screen_space_ao(settings.ao, view, gb, in, ao, st);
                }
                ctx.counter("samples_per_pixel") += uint64_t(st.samples_per_pixel);
                ctx.counter("pixels") += st.pixels;
                ctx.counter("tiles_skipped") += st.tiles_skipped;
                // Modelled whole-plane traffic (taps are gathers that mostly hit the caches, not
                // counted): Z and N in; AO.raw out; the blur reads AO.raw, Z and N and writes AO.
                // SSDO adds albedo and direct light in, its two colour terms out (raw, then blurred).
                {
                    const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                    const bool blur = settings.ao.blur_radius > 0 && method != AoMethod::Raytraced;
                    const bool ssdo = method == AoMethod::Ssdo;
                    ctx.counter("bytes_read") += px * (16 + (blur ? 20 + (ssdo ? 24 : 0) : 0) + (ssdo ? 24 : 0));
                    ctx.counter("bytes_written") += px * (8 + (blur && ssdo ? 24 : 0) + (ssdo ? 24 : 0));
                }
                if (settings.check_finite) {
                    require_finite(ctx.pass_name(), "AO", ao.ao);
                    if (!ao.ao_raw.empty()) require_finite(ctx.pass_name(), "AO.raw", ao.ao_raw);
                }
            });
    }
}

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
                b.read(depth_bounded ? "Z" : "scene");
                b.write("light_lists");
            },
            [this, tiled, depth_bounded](PassContext& ctx) {
                CullStats cs;
                if (tiled)
                    light_lists = build_tiled_light_lists(view, shading_lights, depth_bounded ? &gb.depth : nullptr,
                                                          gb.background_depth, cs);
                else
                    light_lists = build_clustered_light_lists(view, shading_lights, cluster_near_, cluster_far_, cs);
                ctx.counter("cells") += cs.cells;
                ctx.counter("cells_empty") += cs.cells_empty;
                ctx.counter("sphere_tests") += cs.sphere_tests;
                ctx.counter("list_entries") += cs.list_entries;
                ctx.counter("bytes_read") += depth_bounded ? uint64_t(view.width) * uint64_t(view.height) * 4 : 0;
                ctx.counter("bytes_written") += (cs.list_entries + cs.cells + 1) * 4;
            });
    }
}

// SSDO replaces the ambient term by its directional occlusion and adds the bounce; baked
// occlusion scales its ambient part as it scales the ambient term.
void Frame::add_ssdo(Plane<float>* planes) const {
    const bool baked_occlusion_shading = needs.baked_occlusion_shading;
    for (int k = 0; k < 3; ++k)
        for (size_t i = 0; i < planes[k].data.size(); ++i) {
            if (!gb.covered(i)) continue;
            const float direct_light = baked_occlusion_shading ? ao.ssdo_direct[k].data[i] * gb.occlusion.data[i] : ao.ssdo_direct[k].data[i];
            planes[k].data[i] += direct_light + ao.ssdo_indirect[k].data[i];
        }
}

void Frame::declare_shading() {
    const Pipeline pipeline = settings.pipeline;
    const bool culling = needs.light_culling, supersampled = needs.supersampled;
    const bool ssdo_shading = needs.ssdo_shading, ao_shading = needs.ao_shading;
    const bool baked_occlusion_shading = needs.baked_occlusion_shading;
    const std::string colour = supersampled ? "beauty.ss" : "beauty";
    if (pipeline == Pipeline::Deferred) {
        graph.add_pass(
            "shade",
            [&](PassBuilder& b) {
                b.read("Z");
                b.read("albedo");
                if (needs.lights) b.read("N");
                if (needs.specular) {
                    b.read("specular");
                    b.read("shininess");
                }
                read_occlusion(needs, b);
                if (needs.emission) b.read("emission");
                if (baked_occlusion_shading) b.read("occlusion");
                if (culling) b.read("light_lists");
                b.write(colour);
            },
            [this, ssdo_shading, ao_shading, culling, baked_occlusion_shading](PassContext& ctx) {
                ShadingFlags flags;
                flags.specular = needs.specular;
                flags.spot = needs.spot;
                const Plane<float>* occlusion = ao_shading ? &ao.ao : nullptr;
                ShadeStats st;
                shade_deferred(gb, view, shading_lights, ssdo_shading ? vec3(0.0f) : ambient, occlusion, settings.background,
                               flags, colour_, st, culling ? &light_lists : nullptr, needs.emission ? gb.emission : nullptr,
                               baked_occlusion_shading ? &gb.occlusion : nullptr);
                if (ssdo_shading) add_ssdo(colour_);
                ctx.counter("pixels_shaded") += st.pixels_shaded;
                ctx.counter("fragments_shaded") += st.pixels_shaded;
                ctx.counter("light_evaluations") += st.light_evaluations;
                ctx.counter("tiles_skipped") += st.tiles_skipped;
                const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                const uint64_t per_pixel = 12 + (needs.lights ? 12 : 0) + (needs.specular ? 16 : 0) +
                                           (ao_shading ? 4 : 0) + (ssdo_shading ? 24 : 0);
                ctx.counter("bytes_read") += px * 4 + st.pixels_shaded * per_pixel;  // Z everywhere, the rest where covered
                ctx.counter("bytes_written") += px * 12;
                if (settings.check_finite)
                    for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour_[k]);
            });
    } else if (pipeline == Pipeline::ForwardZPrepass) {
        graph.add_pass(
            "forward.shade",
            [&](PassBuilder& b) {
                b.read("scene");
                b.read("visibility");
                read_occlusion(needs, b);
                if (ssdo_shading && baked_occlusion_shading) b.read("occlusion");  // for add_ssdo
                if (culling) b.read("light_lists");
                b.write(colour);
            },
            [this, ssdo_shading, ao_shading, culling](PassContext& ctx) {
                for (int k = 0; k < 3; ++k) colour_[k].resize(view.width, view.height);  // cleared per tile
                ForwardInputs in = forward_inputs(ssdo_shading ? vec3(0.0f) : ambient, ao_shading ? &ao.ao : nullptr,
                                                  culling ? &light_lists : nullptr);
                RasterOptions options;
                raster_options(options, false);
                ForwardCounts fc = forward_geometry_pass<raster::DepthTest::Visible, false>(scene, view, options, nullptr, vis, in,
                                                                                          *raster_scratch_, &settings.background);
                if (ssdo_shading) add_ssdo(colour_);
                count_raster(ctx, fc.raster);
                ctx.counter("fragments_shaded") += fc.shaded;
                ctx.counter("light_evaluations") += fc.evaluations;
                ctx.counter("bytes_read") += fc.raster.fragments * 4 + (ao_shading ? fc.shaded * 4 : 0);  // the visible triangle id
                ctx.counter("bytes_written") += uint64_t(view.width) * uint64_t(view.height) * 12;
                if (settings.check_finite)
                    for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", colour_[k]);
            });
    }
}
}  // namespace obscura
