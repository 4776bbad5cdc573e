#include "frame/frame.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/parallel.h"
#include "reference/reference.h"
#include "scene/scene.h"

namespace obscura {
namespace {
struct ChannelResource { Channel channel; const char* pass; };
// G-buffer channel -> the resolve pass that writes it.
const ChannelResource kResolvePasses[] = {
    {Channel::Depth, "gbuffer.Z"},         {Channel::Position, "gbuffer.P"}, {Channel::Normal, "gbuffer.N"},
    {Channel::Albedo, "gbuffer.albedo"},   {Channel::Specular, "gbuffer.specular"},
    {Channel::Shininess, "gbuffer.shininess"}, {Channel::Id, "gbuffer.id"},
};

size_t channel_bytes(Channel c) { return size_t(components(c)) * 4; }

bool any_positive(vec3 v) { return v.x > 0.0f || v.y > 0.0f || v.z > 0.0f; }

// Scans float planes a pass wrote; Error naming the pass, plane and first bad pixel.
void require_finite(const std::string& pass, const std::string& what, const Plane<float>& p) {
    for (size_t i = 0; i < p.data.size(); ++i)
        if (!std::isfinite(p.data[i]))
            throw Error("pass '" + pass + "' wrote a non-finite value to " + what + " at pixel (" +
                        std::to_string(i % size_t(p.width)) + ", " + std::to_string(i / size_t(p.width)) + ")");
}
}  // namespace

const std::vector<BufferInfo>& buffer_names() {
    static const std::vector<BufferInfo> names = [] {
        std::vector<BufferInfo> v;
        for (const ChannelInfo& c : gbuffer_channels())
            v.push_back({c.name, std::vector<std::string>(c.exr_names.begin(), c.exr_names.end()), c.description});
        v.push_back({"AO", {"AO"}, "occluded fraction O in [0, 1] after the blur (0 = open)"});
        v.push_back({"AO.raw", {"AO.raw"}, "O before the blur (screen-space methods)"});
        v.push_back({"AO.stderr", {"AO.stderr"}, "standard error of the ray-traced estimate (--ao raytraced)"});
        v.push_back({"SSDO.direct", {"SSDO.direct.R", "SSDO.direct.G", "SSDO.direct.B"}, "SSDO: ambient light through unoccluded directions"});
        v.push_back({"SSDO.indirect", {"SSDO.indirect.R", "SSDO.indirect.G", "SSDO.indirect.B"}, "SSDO: one indirect bounce"});
        return v;
    }();
    return names;
}

std::vector<std::string> frame_rules() {
    return {
        "The beauty image is always a target; --buffers adds the named buffers (all: every buffer this frame can produce).",
        "A pass runs only if a target depends on it; a channel is allocated only if a running pass writes it.",
        "No light in the scene (and --default-light off): no light loop, so shading reads no normal, specular or shininess.",
        "No drawn material with a specular term k_s > 0, or no lights: no specular or shininess channel, no specular evaluation.",
        "Zero ambient light L_a: no ambient term, so no AO pass unless an AO plane is asked for with --buffers.",
        "--ao none: no AO pass and no AO planes.",
        "No MASK material: no alpha test during rasterization. (BLEND materials are drawn opaque until the transparency pass exists.)",
        "No spot light: no cone evaluation.",
        "overdraw is counted by the rasterizer only when the overdraw buffer is a target.",
        "Tiles with no covered pixel skip shading and AO.",
        "A scene asks for effects through glTF extras on the scene, {\"obscura\": {\"ao\": METHOD, \"ao_radius\": R, \"ao_samples\": N, \"ambient\": L}}; flags override it.",
    };
}

uint64_t worst_case_bytes_per_pixel() {
    uint64_t b = 17 + 4;  // visibility (1/w, triangle, b1, b2, back-facing) and fragment counts
    for (const ChannelInfo& c : gbuffer_channels()) b += channel_bytes(c.channel);
    b += 4 * 3 + 4 * 6 + 12 + 12;  // AO, AO.raw, AO.stderr; SSDO terms; direct light; beauty
    return b;
}

Frame::Frame(const Scene& s, const FrameSettings& fs) : scene(s), settings(fs) {
    if (settings.width <= 0 || settings.height <= 0) throw Error("--size must be positive");
    Camera camera;
    if (settings.camera >= 0) {
        if (size_t(settings.camera) >= scene.cameras.size())
            throw Error("--camera " + std::to_string(settings.camera) + ": the scene has " + std::to_string(scene.cameras.size()) + " camera(s)");
        camera = scene.cameras[size_t(settings.camera)];
    } else if (!scene.cameras.empty()) {
        camera = scene.cameras[0];
    } else {
        camera = frame_bounds(scene, float(settings.width) / float(settings.height));
    }
    view = make_view(camera, scene, settings.width, settings.height);
    gb.background_depth = view.zfar;

    lights = scene.lights;
    if (lights.empty() && settings.default_light) {
        // A key light from above and behind the camera's right shoulder, so unlit files still read.
        Light key;
        key.type = LightType::Directional;
        key.direction = safe_normalize(-0.6f * view.up + 0.3f * view.forward - 0.3f * view.right, vec3(0, -1, 0));
        key.intensity = 2.0f;
        lights.push_back(key);
    }
    ambient = settings.ambient ? *settings.ambient : scene.ambient;
    if (!all_finite(ambient) || ambient.x < 0 || ambient.y < 0 || ambient.z < 0) throw Error("ambient light must be finite and non-negative");

    // The rules of frame_rules(), in code.
    needs.lights = !lights.empty();
    for (size_t t = 0; t < scene.triangle_count() && needs.lights && !needs.specular; ++t)
        needs.specular = any_positive(scene.materials[scene.triangle_material[t]].specular);
    for (const Material& m : scene.materials) needs.masked = needs.masked || m.alpha_mode == AlphaMode::Mask;
    for (const Light& l : lights) needs.spot = needs.spot || l.type == LightType::Spot;
    needs.ambient = any_positive(ambient);

    // Targets: names checked against what this frame can produce.
    auto producible = [&](const std::string& name) {
        AoMethod m = settings.ao.method;
        if (name == "AO" || name == "AO.raw") return m != AoMethod::None && (name == "AO" || m != AoMethod::Raytraced);
        if (name == "AO.stderr") return m == AoMethod::Raytraced;
        if (name == "SSDO.direct" || name == "SSDO.indirect") return m == AoMethod::Ssdo;
        return true;
    };
    for (const std::string& b : settings.buffers) {
        if (b == "all") {
            for (const BufferInfo& info : buffer_names())
                if (producible(info.name)) targets_.push_back(info.name);
            continue;
        }
        auto it = std::find_if(buffer_names().begin(), buffer_names().end(), [&](const BufferInfo& i) { return i.name == b; });
        if (it == buffer_names().end()) {
            std::string valid;
            for (const BufferInfo& i : buffer_names()) valid += (valid.empty() ? "" : ", ") + i.name;
            throw Error("--buffers: unknown buffer '" + b + "' (valid: all, " + valid + ")");
        }
        if (!producible(b)) throw Error("--buffers: " + b + " needs " + (b == "AO.stderr" ? "--ao raytraced" : b.rfind("SSDO", 0) == 0 ? "--ao ssdo" : "an --ao method (and AO.raw a screen-space one)"));
        if (std::find(targets_.begin(), targets_.end(), b) == targets_.end()) targets_.push_back(b);
    }
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    needs.ao = settings.ao.method != AoMethod::None && (needs.ambient || wanted("AO") || wanted("AO.raw") ||
                                                       wanted("AO.stderr") || wanted("SSDO.direct") || wanted("SSDO.indirect"));
    declare();
    graph.set_force_all(settings.no_cull);
    graph.compile();
}

Frame::~Frame() = default;

void Frame::declare() {
    const int w = settings.width, h = settings.height;
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    graph.import_resource({"scene", "scene", 0, "the scene's triangles, materials, textures and lights", {}, nullptr});
    graph.create({"visibility", "float+uint32+float2+uint8", 17,
                  "nearest triangle, its barycentrics and 1/w per pixel (the rasterizer's output)",
                  [this, w, h] { vis.allocate(w, h, false); }});
    // G-buffer channels, one resource each.
    for (const ChannelInfo& c : gbuffer_channels())
        graph.create({c.name, components(c.channel) == 3 ? std::string(c.type) + "3" : c.type, channel_bytes(c.channel),
                      c.description, [this, w, h, ch = c.channel] {
                          gb.width = w;
                          gb.height = h;
                          gb.allocate_channel(ch);
                      }});
    graph.create({"AO", "float", 4, "occluded fraction after the blur", [this, w, h] { ao.ao = Plane<float>(w, h, 0.0f); }});
    graph.create({"AO.raw", "float", 4, "occluded fraction before the blur", [this, w, h] { ao.ao_raw = Plane<float>(w, h, 0.0f); }});
    graph.create({"AO.stderr", "float", 4, "standard error of the ray-traced AO", [this, w, h] { ao_stderr = Plane<float>(w, h, 0.0f); }});
    graph.create({"SSDO.direct", "float3", 12, "SSDO ambient through unoccluded directions", [this, w, h] {
                      for (auto& p : ao.ssdo_direct) p = Plane<float>(w, h, 0.0f);
                  }});
    graph.create({"SSDO.indirect", "float3", 12, "SSDO one-bounce indirect light", [this, w, h] {
                      for (auto& p : ao.ssdo_indirect) p = Plane<float>(w, h, 0.0f);
                  }});
    graph.create({"direct", "float3", 12, "direct diffuse light per pixel (SSDO's bounce source)", [this, w, h] {
                      for (auto& p : direct) p = Plane<float>(w, h, 0.0f);
                  }});
    graph.create({"beauty", "float3", 12, "the shaded image, linear", [this, w, h] {
                      for (auto& p : beauty) p = Plane<float>(w, h, 0.0f);
                  }});

    const bool count_overdraw = wanted("overdraw");
    graph.add_pass(
        "rasterize",
        [&](PassBuilder& b) {
            b.read("scene");
            b.write("visibility");
            if (count_overdraw) b.write("overdraw");
        },
        [this, count_overdraw](PassContext& ctx) {
            surface_ = surface_raster_state(scene);
            RasterOptions options;
            options.count_fragments = count_overdraw;
            apply_surface_raster_state(scene, surface_, options);
            RasterStats rs;
            rasterize_scene(scene, view, options, vis, rs);
            if (count_overdraw) gb.overdraw.data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
            ctx.counter("triangles_in") += rs.triangles_in;
            ctx.counter("triangles_clipped") += rs.triangles_clipped;
            ctx.counter("triangles_culled") += rs.triangles_culled;
            ctx.counter("triangles_dropped") += rs.triangles_dropped;
            ctx.counter("tile_references") += rs.tile_references;
            ctx.counter("fragments") += rs.fragments;
            ctx.counter("depth_passed") += rs.depth_passed;
        });

    // One resolve pass per channel, so the graph can cull any channel nobody reads. At execute
    // time they are merged (as Frostbite merges passes): the last live one resolves every live
    // channel in a single walk over the visibility buffer, and the others only count themselves.
    // All of them become ready together after `rasterize` and are declared before any consumer,
    // so they run back to back and every channel is allocated by the time the walk happens.
    for (const ChannelResource& r : kResolvePasses) {
        const char* name = channel_info(r.channel).name;
        graph.add_pass(
            r.pass,
            [&](PassBuilder& b) {
                b.read("scene");
                b.read("visibility");
                b.write(name);
            },
            [this](PassContext& ctx) {
                if (resolve_passes_run_ == 0) {
                    live_channels_ = {};
                    for (const ChannelResource& c : kResolvePasses)
                        if (is_live(channel_info(c.channel).name)) live_channels_.add(c.channel);
                }
                ++resolve_passes_run_;
                int live = 0;
                for (const ChannelResource& c : kResolvePasses) live += live_channels_.has(c.channel) ? 1 : 0;
                if (resolve_passes_run_ < live) {
                    ctx.counter("merged_into_last_resolve") += 1;
                    return;
                }
                resolve_gbuffer(scene, view, vis, live_channels_, gb);
                ctx.counter("channels_resolved") += uint64_t(live);
                if (settings.check_finite) {
                    for (const ChannelResource& c : kResolvePasses) {
                        if (!live_channels_.has(c.channel)) continue;
                        Channel ch = c.channel;
                        const ChannelInfo& info = channel_info(ch);
                        if (ch == Channel::Depth) require_finite(c.pass, "Z", gb.depth);
                        const Plane<float>* p = ch == Channel::Position ? gb.position : ch == Channel::Normal ? gb.normal
                                              : ch == Channel::Albedo ? gb.albedo : ch == Channel::Specular ? gb.specular : nullptr;
                        for (int k = 0; p && k < 3; ++k) require_finite(c.pass, info.exr_names[size_t(k)], p[k]);
                        if (ch == Channel::Shininess) require_finite(c.pass, "shininess", gb.shininess);
                    }
                }
            });
    }
    if (!needs.specular && !wanted("specular")) graph.disable_pass("gbuffer.specular", needs.lights ? "no drawn material has a specular term" : "the scene has no lights");
    if (!needs.specular && !wanted("shininess")) graph.disable_pass("gbuffer.shininess", needs.lights ? "no drawn material has a specular term" : "the scene has no lights");

    // Ambient occlusion.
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
                    std::vector<ShadingLight> sl = prepare_lights(lights, view);
                    ShadingFlags flags;
                    flags.specular = false;
                    Plane<float> tmp[3];
                    ShadeStats st;
                    GBuffer& g = gb;
                    // shade_deferred adds ambient; pass zero ambient so the planes hold direct light alone.
                    shade_deferred(g, view, sl, vec3(0.0f), nullptr, vec3(0.0f), flags, tmp, st);
                    for (int k = 0; k < 3; ++k) direct[k] = std::move(tmp[k]);
                    ctx.counter("light_evaluations") += st.light_evaluations;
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
                if (settings.check_finite) {
                    require_finite(ctx.pass_name(), "AO", ao.ao);
                    if (!ao.ao_raw.empty()) require_finite(ctx.pass_name(), "AO.raw", ao.ao_raw);
                }
            });
    }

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
            if (needs.ao && needs.ambient) {
                if (method == AoMethod::Ssdo) {
                    b.read("SSDO.direct");
                    b.read("SSDO.indirect");
                } else {
                    b.read("AO");
                }
            }
            b.write("beauty");
        },
        [this](PassContext& ctx) {
            std::vector<ShadingLight> sl = prepare_lights(lights, view);
            ShadingFlags flags;
            flags.specular = needs.specular;
            flags.spot = needs.spot;
            const bool ssdo = needs.ao && needs.ambient && settings.ao.method == AoMethod::Ssdo;
            const Plane<float>* occlusion = (needs.ao && needs.ambient && !ssdo) ? &ao.ao : nullptr;
            // Without lights shading reads no normal; give it a placeholder-free path: no lights, no N.
            ShadeStats st;
            shade_deferred(gb, view, sl, ssdo ? vec3(0.0f) : ambient, occlusion, settings.background, flags, beauty, st);
            if (ssdo) {
                // SSDO replaces the ambient term by its directional occlusion and adds the bounce.
                for (int k = 0; k < 3; ++k)
                    for (size_t i = 0; i < beauty[k].data.size(); ++i)
                        if (gb.covered(i)) beauty[k].data[i] += ao.ssdo_direct[k].data[i] + ao.ssdo_indirect[k].data[i];
            }
            ctx.counter("pixels_shaded") += st.pixels_shaded;
            ctx.counter("light_evaluations") += st.light_evaluations;
            ctx.counter("tiles_skipped") += st.tiles_skipped;
            if (settings.check_finite)
                for (int k = 0; k < 3; ++k) require_finite(ctx.pass_name(), "beauty", beauty[k]);
        });

    graph.mark_target("beauty");
    for (const std::string& t : targets_) graph.mark_target(t);
}

void Frame::render() {
    resolve_passes_run_ = 0;
    graph.execute();
}

bool Frame::is_live(const std::string& resource) const { return graph.is_live(graph.find(resource)); }

std::vector<ExtraPlane> Frame::extra_planes() const {
    std::vector<ExtraPlane> out;
    if (is_live("AO")) out.push_back({"AO", &ao.ao});
    if (is_live("AO.raw")) out.push_back({"AO.raw", &ao.ao_raw});
    if (is_live("AO.stderr")) out.push_back({"AO.stderr", &ao_stderr});
    const char* rgb[3] = {"R", "G", "B"};
    if (is_live("SSDO.direct"))
        for (int k = 0; k < 3; ++k) out.push_back({std::string("SSDO.direct.") + rgb[k], &ao.ssdo_direct[k]});
    if (is_live("SSDO.indirect"))
        for (int k = 0; k < 3; ++k) out.push_back({std::string("SSDO.indirect.") + rgb[k], &ao.ssdo_indirect[k]});
    return out;
}

uint64_t Frame::gbuffer_bytes() const {
    uint64_t px = uint64_t(settings.width) * uint64_t(settings.height), b = 0;
    for (const BufferInfo& info : buffer_names())
        if (is_live(info.name)) b += uint64_t(info.exr_names.size()) * 4 * px;
    return b;
}

uint64_t Frame::total_bytes() const { return graph.live_bytes(settings.width, settings.height); }
}  // namespace obscura
