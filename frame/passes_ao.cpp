// The AO passes (ARCHITECTURE.md, "Ambient occlusion"): the guard band's rasterisation, ssdo's
// direct light, the screen-space and ray-traced AO pass, and hybrid's four passes.
#include "frame/frame.h"

#include <algorithm>

#include "core/check.h"
#include "core/timer.h"
#include "frame/frame_internal.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "shading/forward.h"

namespace obscura {
using namespace frame_detail;
namespace frame_detail {
// --ao-resolution half or quarter (ssao/resolution.cpp): Z and N (ssdo: albedo, direct light)
// downsampled, the estimator and its blur on the low planes, then the joint bilateral upsampling
// of AO.raw, AO (and SSDO's terms) to the frame. stats: the low estimator's, with pixels counted
// at the full size.
void low_resolution_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const AoInputs& in, AoLowResolution& low,
                       AoOutput& out, AoStats& stats) {
    Stopwatch clock;
    const bool is_ssdo = settings.method == AoMethod::Ssdo;
    downsample_for_ao(view, gb, in, is_ssdo, settings.resolution, low);
    AoInputs lin;
    lin.gb = low.gb;
    lin.ambient = in.ambient;
    if (is_ssdo && !low.direct[0].empty())
        for (int c = 0; c < 3; ++c) lin.direct_radiance[c] = &low.direct[c];
    AoSettings ls = settings;
    ls.resolution = 1;
    const AoFrameConstants k = make_ao_frame_constants(ls, low.view);
    const AoWindow window = AoWindow::whole(*low.gb);
    estimate_and_blur_ao(k, low.view, lin, window, *low.out);
    stats = low.out->estimate.stats;

    const Plane<float>* src[8];
    Plane<float>* dst[8];
    int count = 0;
    src[count] = &low.out->ao_raw; dst[count++] = &out.ao_raw;
    src[count] = &low.out->ao; dst[count++] = &out.ao;
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) {
            src[count] = &low.out->ssdo_direct[c]; dst[count++] = &out.ssdo_direct[c];
            src[count] = &low.out->ssdo_indirect[c]; dst[count++] = &out.ssdo_indirect[c];
        } else {
            out.ssdo_direct[c] = Plane<float>();
            out.ssdo_indirect[c] = Plane<float>();
        }
    }
    upsample_ao_planes(view, gb, low.view, *low.gb, settings.radius, src, dst, count);
    uint64_t pixels = 0;
    for (const float z : gb.depth.data) pixels += z < gb.background_depth && z > 0.f ? 1 : 0;
    stats.pixels = pixels;
    stats.ms = clock.ms();
}
}  // namespace frame_detail

// The guard band's own rasterisation and resolve (Z, N; albedo and direct light for ssdo) over the
// extended view, into ao_band; auto first takes the band from the frame's Z.
void Frame::declare_ao_band() {
    const bool auto_band = ao_plan_.guard_band_auto;
    const bool ssdo = settings.ao.method == AoMethod::Ssdo;
    graph.add_pass(
        "rasterize.band",
        [&](PassBuilder& b) {
            b.read(res_.scene);
            if (auto_band) b.read(res_.channel[int(Channel::Depth)]);
            b.write(res_.ao_band);
        },
        [this, auto_band, ssdo](PassContext& ctx) {
            AoGuardBand& band = ctx.write(res_.ao_band);
            int requested = settings.ao.guard_band;
            if (auto_band) {
                GBufferLease lease(ctx, res_.channel, ChannelSet::of({Channel::Depth}));
                requested = ao_guard_band_auto(settings.ao, view, lease->depth, lease->background_depth);
            }
            band.pixels = ao_guard_band_pixels(requested, settings.ao);
            ctx.counter("band_pixels") += uint64_t(band.pixels);
            if (band.pixels == 0) return;  // auto: no tap reaches off screen, so the AO pass runs without a band
            band.view = extend_view(view, band.pixels);
            const Scene& sc = ctx.read(res_.scene);
            RasterOptions options;
            raster_options(options, false);
            RasterStats rs;
            const bool layer2 = ao_plan_.layers == 2;
            band.second.out = &band.vis2;
            band.second.separation = ao_plan_.layer_separation;
            rasterize_scene(sc, band.view, options, band.vis, rs, raster_scratch_.get(), layer2 ? &band.second : nullptr);
            if (layer2) {  // as the rasterize pass resolves layer 2, over the extended view
                ChannelSet zn;
                zn.add(Channel::Depth);
                zn.add(Channel::Normal);
                band.gb2.background_depth = gb.background_depth;
                band.gb2.allocate(band.view.width, band.view.height, zn);
                resolve_gbuffer(sc, band.view, band.vis2, zn, band.gb2);
            }
            GBuffer& bg = band.gb;
            bg.width = band.view.width;
            bg.height = band.view.height;
            bg.background_depth = gb.background_depth;
            ChannelSet fill;
            fill.add(Channel::Depth);
            fill.add(Channel::Normal);
            if (ssdo) fill.add(Channel::Albedo);
            for (Channel c : {Channel::Depth, Channel::Normal, Channel::Albedo})
                if (fill.has(c)) bg.allocate_channel(c);
            resolve_gbuffer(sc, band.view, band.vis, fill, bg);
            if (ssdo) {  // as direct_light, over the extended view: the bounce's senders in the band
                for (auto& p : band.direct) p.resize(bg.width, bg.height);
                ShadingFlags flags;
                flags.specular = false;
                ShadeStats st;
                shade_deferred(bg, band.view, shading_lights, vec3(0.0f), nullptr, vec3(0.0f), flags, band.direct, st);
                ctx.counter("light_evaluations") += st.light_evaluations;
            }
            count_raster(ctx, rs);
            const uint64_t px = uint64_t(bg.width) * uint64_t(bg.height);
            ctx.counter("bytes_read") += rs.fragments * kDepthTestBytes;
            ctx.counter("bytes_written") += px * (ssdo ? 17 + 40 : 17 + 16);  // visibility, Z, N (albedo, direct)
        });
}


void Frame::declare_ao() {
    const AoMethod method = settings.ao.method;
    const std::string ao_pass = std::string("ao.") + ao_method_name(method);
    if (method == AoMethod::Hybrid) {
        declare_hybrid_ao();
        return;
    }
    if (method != AoMethod::None) {
        if (method == AoMethod::Ssdo) {
            graph.add_pass(
                "direct_light",
                [&](PassBuilder& b) {
                    b.read(res_.channel[int(Channel::Depth)]);
                    b.read(res_.channel[int(Channel::Normal)]);
                    b.read(res_.channel[int(Channel::Albedo)]);
                    b.write(res_.direct);
                },
                [this](PassContext& ctx) {
                    // shade_deferred reads compact words itself: no decode.
                    GBufferLease gb(ctx, res_.channel, ChannelSet::of({Channel::Depth, Channel::Normal, Channel::Albedo}), {}, false);
                    const PlaneGroup& direct = ctx.write(res_.direct);
                    // Direct diffuse light only: SSDO's bounce is diffuse (Ritschel et al. 2009, sec. 3.2).
                    const std::vector<ShadingLight>& sl = shading_lights;
                    ShadingFlags flags;
                    flags.specular = false;
                    ShadeStats st;
                    // shade_deferred adds ambient; pass zero ambient so the planes hold direct light alone.
                    shade_deferred(*gb, view, sl, vec3(0.0f), nullptr, vec3(0.0f), flags, direct.first, st);
                    ctx.counter("light_evaluations") += st.light_evaluations;
                    ctx.counter("pixels_shaded") += st.pixels_shaded;
                    const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
                    // Z everywhere; N and albedo where covered.
                    ctx.count_read(res_.channel[int(Channel::Depth)], px);
                    ctx.count_read(res_.channel[int(Channel::Normal)], st.pixels_shaded);
                    ctx.count_read(res_.channel[int(Channel::Albedo)], st.pixels_shaded);
                    ctx.count_writes(px);
                });
        }
        graph.add_pass(
            ao_pass,
            [&, method](PassBuilder& b) {
                b.read(res_.channel[int(Channel::Depth)]);
                b.read(res_.channel[int(Channel::Normal)]);
                if (ao_plan_.layers == 2) b.read(res_.z2);
                if (ao_plan_.guard_band) b.read(res_.ao_band);
                if (ao_plan_.traces) b.read(res_.scene);
                if (method == AoMethod::Raytraced) {
                    b.write(res_.ao);
                    b.write(res_.ao_stderr);
                    if (settings.ao.target_error > 0.0f) b.write(res_.ao_rays);
                } else {
                    b.write(res_.ao);
                    b.write(res_.ao_raw);
                    if (res_.ao_low.valid()) {  // --ao-resolution half or quarter
                        b.write(res_.ao_low_gb);
                        b.write(res_.ao_low);
                    }
                }
                if (method == AoMethod::Ssdo) {
                    b.read(res_.channel[int(Channel::Albedo)]);
                    b.read(res_.direct);
                    b.write(res_.ssdo_direct);
                    b.write(res_.ssdo_indirect);
                }
            },
            [this, method](PassContext& ctx) {
                ChannelSet reads = ChannelSet::of({Channel::Depth, Channel::Normal});
                if (method == AoMethod::Ssdo) reads.add(Channel::Albedo);
                GBufferLease gb(ctx, res_.channel, reads);
                AoStats st;
                Plane<float>& ao_plane = ctx.write(res_.ao)[0];
                if (method == AoMethod::Raytraced) {
                    if (!rays_) rays_ = std::make_unique<RayScene>(ctx.read(res_.scene), view);
                    RayCounts counts;
                    const bool adaptive = settings.ao.target_error > 0.0f;
                    compute_raytraced_ao(*rays_, settings.ao, view, *gb, ao_plane, ctx.write(res_.ao_stderr)[0], st, &counts,
                                         adaptive ? &ctx.write(res_.ao_rays)[0] : nullptr);
                    ctx.counter("rays") += counts.occlusion + counts.primary;
                    if (adaptive && counts.primary > 0) ctx.counter("mean_samples_per_pixel") += double(counts.occlusion) / double(counts.primary);
                } else {
                    AoInputs in;
                    in.ambient = ambient;
                    if (ao_plan_.layers == 2) in.depth2 = &ctx.read(res_.z2)[0];
                    if (method == AoMethod::Ssdo)
                        for (int k = 0; k < 3; ++k) in.direct_radiance[k] = &ctx.read(res_.direct)[k];
                    // compute_screen_space_ao writes an AoOutput: the frame's, whose planes are the
                    // ones declared above (SSDO's only with --ao ssdo) beside its kept scratch.
                    OBSCURA_CHECK(&ao_plane == &ao.ao && &ctx.write(res_.ao_raw)[0] == &ao.ao_raw);
                    if (method == AoMethod::Ssdo)
                        OBSCURA_CHECK(ctx.write(res_.ssdo_direct).first == ao.ssdo_direct &&
                                      ctx.write(res_.ssdo_indirect).first == ao.ssdo_indirect);
                    const AoGuardBand* band = ao_plan_.guard_band ? &ctx.read(res_.ao_band) : nullptr;
                    if (band && band->pixels > 0) {
                        AoInputs band_in = in;
                        if (method == AoMethod::Ssdo)
                            for (int k = 0; k < 3; ++k) band_in.direct_radiance[k] = &band->direct[k];
                        if (ao_plan_.layers == 2) band_in.depth2 = &band->gb2.depth;
                        compute_screen_space_ao(settings.ao, band->view, band->gb, band_in, ao, st, band->pixels);
                    } else if (res_.ao_low.valid()) {
                        ao_low.gb = &ctx.write(res_.ao_low_gb);
                        ao_low.out = &ctx.write(res_.ao_low);
                        low_resolution_ao(settings.ao, view, *gb, in, ao_low, ao, st);
                    } else {
                        compute_screen_space_ao(settings.ao, view, *gb, in, ao, st);
                    }
                }
                count_screen_space_ao(ctx, st, method == AoMethod::Ssdo);
                if (settings.check_finite) {
                    require_finite(ctx.pass_name(), "AO", ao_plane);
                    if (ao_plan_.estimate && !ctx.read(res_.ao_raw)[0].empty())
                        require_finite(ctx.pass_name(), "AO.raw", ctx.read(res_.ao_raw)[0]);
                }
            });
    }
}

// The AO counters and the modelled whole-plane traffic of a pass that estimates (and blurs) AO
// (taps are gathers that mostly hit the caches, not counted): Z and N in; AO.raw out; the blur
// reads AO.raw, Z and N and writes AO. SSDO adds albedo and direct light in, its two colour terms
// out (raw, then blurred). Raytraced's pass counts the same reads and writes, without the blur.
void Frame::count_screen_space_ao(PassContext& ctx, const AoStats& st, bool ssdo) const {
    ctx.counter("samples_per_pixel") += uint64_t(st.samples_per_pixel);
    ctx.counter("pixels") += st.pixels;
    ctx.counter("tiles_skipped") += st.tiles_skipped;
    const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
    const bool blur = ao_plan_.blur;
    ctx.count_reads(px);
    ctx.count_writes(px);
    if (blur) {
        ctx.count_read(res_.ao_raw, px);
        ctx.count_read(res_.channel[int(Channel::Depth)], px);
        ctx.count_read(res_.channel[int(Channel::Normal)], px);
    }
    // SSDO's raw colour terms go through scratch (no resource) when blurred: out, then in.
    const uint64_t scratch = blur && ssdo ? ctx.bytes_per_pixel(res_.ssdo_direct.id) + ctx.bytes_per_pixel(res_.ssdo_indirect.id) : 0;
    ctx.counter("bytes_read") += px * scratch;
    ctx.counter("bytes_written") += px * scratch;
}

// --ao hybrid as four passes, so the graph times each (the pass's own stopwatches went with them):
// ao.hybrid runs gtao with the frame's samples (AO, AO.raw exactly as --ao gtao makes them);
// ao.confidence its confidence plane (ssao/confidence.cpp); ao.trace --ao raytraced's estimate with
// hybrid_rays samples at the covered low-confidence pixels (the same bits as a raytraced frame
// there) into ao.traced; ao.merge puts the traced values into AO there.
void Frame::declare_hybrid_ao() {
    const bool layer2 = ao_plan_.layers == 2;
    const Handle<GBufferChannel> depth = res_.channel[int(Channel::Depth)], normal = res_.channel[int(Channel::Normal)];
    graph.add_pass(
        "ao.hybrid",
        [&](PassBuilder& b) {
            b.read(depth);
            b.read(normal);
            if (layer2) b.read(res_.z2);
            b.write(res_.ao);
            b.write(res_.ao_raw);
        },
        [this, layer2](PassContext& ctx) {
            GBufferLease gb(ctx, res_.channel, ChannelSet::of({Channel::Depth, Channel::Normal}));
            AoSettings gtao = settings.ao;
            gtao.method = AoMethod::Gtao;
            // With --ao-layers 2, gtao reads the second layer as --ao gtao does.
            AoInputs in;
            in.depth2 = layer2 ? &ctx.read(res_.z2)[0] : nullptr;
            OBSCURA_CHECK(&ctx.write(res_.ao)[0] == &ao.ao && &ctx.write(res_.ao_raw)[0] == &ao.ao_raw);
            AoStats st;
            compute_screen_space_ao(gtao, view, *gb, in, ao, st);
            count_screen_space_ao(ctx, st, false);
            if (settings.check_finite) require_finite(ctx.pass_name(), "AO.raw", ao.ao_raw);
        });
    graph.add_pass(
        "ao.confidence",
        [&](PassBuilder& b) {
            b.read(depth);
            b.read(normal);
            if (layer2) b.read(res_.z2);
            b.write(res_.ao_confidence);
        },
        [this, layer2](PassContext& ctx) {
            GBufferLease gb(ctx, res_.channel, ChannelSet::of({Channel::Depth, Channel::Normal}));
            AoSettings gtao = settings.ao;
            gtao.method = AoMethod::Gtao;
            // Two layers: the test asks Z2 what the first layer hides (rule (c) of ssao/confidence.cpp).
            compute_ao_confidence(gtao, view, *gb, ctx.write(res_.ao_confidence)[0], layer2 ? &ctx.read(res_.z2)[0] : nullptr,
                                  ao_plan_.layer_separation);
            const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
            ctx.count_reads(px);
            ctx.count_writes(px);
        });
    graph.add_pass(
        "ao.trace",
        [&](PassBuilder& b) {
            b.read(res_.scene);
            b.read(depth);
            b.read(normal);
            b.read(res_.ao_confidence);
            b.write(res_.ao_rays);
            b.write(res_.ao_traced);
        },
        [this, depth, normal](PassContext& ctx) {
            GBufferLease gb(ctx, res_.channel, ChannelSet::of({Channel::Depth, Channel::Normal}));
            const GBuffer& g = *gb;
            const Plane<float>& confidence = ctx.read(res_.ao_confidence)[0];
            AoSettings rt = settings.ao;
            rt.method = AoMethod::Raytraced;
            rt.samples = settings.ao.hybrid_rays;  // kAoHybridRaysRange, checked by the frame
            rt.target_error = 0.0f;  // uniform: the same bits as --ao raytraced --ao-samples hybrid_rays
            Plane<float>& rays_plane = ctx.write(res_.ao_rays)[0];
            rays_plane.resize(g.width, g.height, 0.0f);
            uint64_t covered = 0, traced = 0;
            for (size_t i = 0; i < rays_plane.data.size(); ++i) {
                const bool trace = g.covered(i) && confidence.data[i] == 0.0f;
                rays_plane.data[i] = trace ? float(rt.samples) : 0.0f;
                covered += g.covered(i) ? 1 : 0;
                traced += trace ? 1 : 0;
            }
            AoTraced& out = ctx.write(res_.ao_traced);
            out.pixels = traced;
            RayCounts counts;
            if (traced > 0) {
                if (!rays_) rays_ = std::make_unique<RayScene>(ctx.read(res_.scene), view);  // the BVH, once per frame object
                AoStats rst;
                compute_raytraced_ao(*rays_, rt, view, g, out.ao, out.stderr_plane, rst, &counts, nullptr, &rays_plane);
            }
            ctx.counter("rays") += counts.occlusion + counts.primary;
            ctx.counter("pixels_traced") += traced;
            ctx.counter("traced_fraction") += covered > 0 ? double(traced) / double(covered) : 0.0;
            const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
            ctx.count_read(res_.ao_confidence, px);
            ctx.count_read(depth, px);
            ctx.count_read(normal, traced);
            ctx.count_write(res_.ao_rays, px);
            ctx.count_write(res_.ao_traced, traced);
        });
    graph.add_pass(
        "ao.merge",
        [&](PassBuilder& b) {
            b.read(res_.ao_traced);
            b.read(res_.ao_rays);
            b.read(res_.ao);
            b.write(res_.ao);
        },
        [this](PassContext& ctx) {
            const AoTraced& traced = ctx.read(res_.ao_traced);
            const Plane<float>& rays = ctx.read(res_.ao_rays)[0];
            Plane<float>& out = ctx.write(res_.ao)[0];
            if (traced.pixels > 0)
                for (size_t i = 0; i < rays.data.size(); ++i)
                    if (rays.data[i] != 0.0f) out.data[i] = traced.ao.data[i];
            const uint64_t px = uint64_t(view.width) * uint64_t(view.height);
            ctx.count_read(res_.ao_rays, px);
            ctx.count_read(res_.ao_traced, traced.pixels);
            ctx.count_write(res_.ao, traced.pixels);
            if (settings.check_finite) require_finite(ctx.pass_name(), "AO", out);
        });
}
}  // namespace obscura
