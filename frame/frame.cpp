#include "frame/frame.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"
#include "core/error.h"
#include "core/random.h"
#include "frame/ao_plan.h"
#include "frame/frame_internal.h"
#include "frame/planes.h"
#include "gbuffer/fragment.h"
#include "rasterizer/raster_tiles.h"
#include "reference/reference.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;
namespace frame_detail {
const std::vector<ChannelResource>& resolve_passes() {
    static const std::vector<ChannelResource> passes = [] {
        std::vector<ChannelResource> v;
        for (const PlaneInfo& p : frame_planes())
            if (p.channel && p.producer.rfind("gbuffer.", 0) == 0) v.push_back({*p.channel, p.producer});
        return v;
    }();
    return passes;
}

void require_finite(const std::string& pass, const std::string& what, const Plane<float>& p) {
    for (size_t i = 0; i < p.data.size(); ++i)
        if (!std::isfinite(p.data[i]))
            throw Error("pass '" + pass + "' wrote a non-finite value to " + what + " at pixel (" +
                        std::to_string(i % size_t(p.width)) + ", " + std::to_string(i / size_t(p.width)) + ")");
}

GBufferLease::GBufferLease(const PassContext& ctx, const Handle<GBufferChannel> (&channels)[int(Channel::Count)], ChannelSet reads,
                           ChannelSet writes, bool decode)
    : writes_(writes) {
    for (int c = 0; c < int(Channel::Count); ++c) {
        const Channel ch = Channel(c);
        if (!reads.has(ch) && !writes.has(ch)) continue;
        // PassContext's checks: a write needs a declared write, a read any declaration.
        const GBufferChannel& gc = writes.has(ch) ? ctx.write(channels[c]) : ctx.read(channels[c]);
        OBSCURA_CHECK(gc.channel == ch && gc.gb != nullptr, "the channel handles are in channel order");
        OBSCURA_CHECK(frame_ == nullptr || frame_ == gc.gb, "one G-buffer per frame");
        frame_ = gc.gb;
        leased_.add(ch);
    }
    if (!frame_) return;
    local_.width = frame_->width;
    local_.height = frame_->height;
    local_.background_depth = frame_->background_depth;
    local_.allocated.bits = frame_->allocated.bits & leased_.bits;
    local_.format = frame_->format;
    swap_planes();
    if (!decode || !local_.compact()) return;
    for (Channel c : {Channel::Normal, Channel::Albedo, Channel::Specular, Channel::Shininess})
        if (!writes.has(c) && local_.allocated.has(c)) decode_channel(local_, c, local_);
}
Plane<uint32_t>& GBufferLease::write_uint(Channel c) {
    OBSCURA_CHECK(writes_.has(c), "a G-buffer lease writes only the channels it was given to write");
    const Plane<uint32_t>* p = local_.uint_plane(c);
    OBSCURA_CHECK(p != nullptr, "write_uint takes a uint32 channel");
    return *const_cast<Plane<uint32_t>*>(p);
}
GBufferLease::~GBufferLease() {
    if (frame_) swap_planes();
}
void GBufferLease::swap_planes() {
    for (int c = 0; c < int(Channel::Count); ++c) {
        const Channel ch = Channel(c);
        if (!leased_.has(ch)) continue;
        if (Plane<uint32_t>* p = frame_->compact_plane(ch)) {
            // Specular and shininess share one word: swapped once, with the first of them leased.
            if (!(ch == Channel::Shininess && leased_.has(Channel::Specular))) std::swap(*p, *local_.compact_plane(ch));
        }
        if (const Plane<uint32_t>* p = frame_->uint_plane(ch)) {
            std::swap(*const_cast<Plane<uint32_t>*>(p), *const_cast<Plane<uint32_t>*>(local_.uint_plane(ch)));
            continue;
        }
        for (int k = 0; k < components(ch); ++k)
            std::swap(*const_cast<Plane<float>*>(frame_->float_plane(ch, k)), *const_cast<Plane<float>*>(local_.float_plane(ch, k)));
    }
}

void count_raster(PassContext& ctx, const RasterStats& rs) {
    ctx.counter("triangles_in") += rs.triangles_in;
    ctx.counter("triangles_clipped") += rs.triangles_clipped;
    ctx.counter("triangles_culled") += rs.triangles_culled;
    ctx.counter("triangles_dropped") += rs.triangles_dropped;
    ctx.counter("tile_references") += rs.tile_references;
    ctx.counter("fragments") += rs.fragments;
    ctx.counter("depth_passed") += rs.depth_passed;
}
}  // namespace frame_detail

namespace {
bool any_positive(vec3 v) { return v.x > 0.0f || v.y > 0.0f || v.z > 0.0f; }
// k_s > 0 somewhere on the material: its constant, or a metallic-roughness texture, whose
// metallic below the factor's raises k_s = mix(0.04, base, metallic) above the constant's.
bool may_have_specular(const Material& m) {
    return any_positive(m.specular) || (m.metallic_roughness && m.metallic_roughness_texture.present());
}
}  // namespace

Pipeline parse_pipeline(const std::string& name) {
    if (name == "forward") return Pipeline::Forward;
    if (name == "forward-zprepass") return Pipeline::ForwardZPrepass;
    if (name == "deferred") return Pipeline::Deferred;
    throw Error("--pipeline: unknown pipeline '" + name + "' (valid: forward, forward-zprepass, deferred)");
}
const char* pipeline_name(Pipeline p) {
    switch (p) {
        case Pipeline::Forward: return "forward";
        case Pipeline::ForwardZPrepass: return "forward-zprepass";
        default: return "deferred";
    }
}

std::vector<Light> scattered_lights(const Scene& scene, const View& view, int count) {
    std::vector<Light> out;
    if (count <= 0) return out;
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    dvec3 vlo(std::numeric_limits<double>::infinity()), vhi(-std::numeric_limits<double>::infinity());
    for (const dvec3& p : scene.positions) {
        vec3 v = view.to_view(view.relative(p));
        if (view.sees(v)) {
            vlo = glm::min(vlo, p);
            vhi = glm::max(vhi, p);
        }
    }
    if (vlo.x <= vhi.x) {
        lo = vlo;
        hi = vhi;
    }
    dvec3 extent = hi - lo;
    double diag = glm::length(extent);
    if (!(diag > 0.0) || !std::isfinite(diag)) diag = 1.0;
    // Held to float's range: a scene 1e20 across squares its range past it (shading then caps the
    // radiance, shading.h kMaxLightRadiance). Ordinary scenes keep the plain float arithmetic's bits.
    constexpr float kFloatMax = std::numeric_limits<float>::max();
    float range = float(diag * 0.06);
    if (!std::isfinite(range)) range = kFloatMax;
    float intensity = 0.6f * range * range;
    if (!std::isfinite(intensity)) intensity = kFloatMax;
    for (int i = 0; i < count; ++i) {
        const uint32_t id = uint32_t(i);
        Light l;
        l.type = LightType::Point;
        l.position = lo + extent * dvec3(random01(id, 0, 0, 0x4c505831u), random01(id, 0, 0, 0x4c505832u),
                                         random01(id, 0, 0, 0x4c505833u));
        l.color = vec3(0.35f) + 0.65f * vec3(random01(id, 1, 0, 0x4c434f31u), random01(id, 1, 0, 0x4c434f32u),
                                              random01(id, 1, 0, 0x4c434f33u));
        l.range = range;
        l.intensity = intensity;  // 0.6 range^2: about 2.1 x colour of irradiance at half the range
        out.push_back(l);
    }
    return out;
}

const std::vector<BufferInfo>& buffer_names() {
    static const std::vector<BufferInfo> names = [] {
        std::vector<BufferInfo> v;
        for (const PlaneInfo& p : frame_planes())
            if (p.buffer) v.push_back({p.name, p.exr_names, p.description});
        return v;
    }();
    return names;
}

std::vector<std::string> frame_rules() {
    std::vector<std::string> rules = {
        "The beauty image is always a target; --buffers adds the named buffers (all: every buffer this frame can produce).",
        "A pass runs only if a target depends on it; a channel is allocated only if a running pass writes it.",
        "No light in the scene (and --no-default-light): no light loop, so shading reads no normal, specular or shininess.",
        "No drawn material with a specular term k_s > 0, or no lights: no specular or shininess channel, no specular evaluation.",
        "Zero ambient light L_a: no ambient term, so no AO pass unless an AO plane is asked for with --buffers.",
        "--ao none: no AO pass and no AO planes.",
        "No MASK material: no alpha test during rasterization.",
        "No spot light: no cone evaluation.",
        "overdraw is counted by the rasterizer only when the overdraw buffer is a target.",
        "Tiles with no covered pixel skip shading and AO; the screen-space AO methods other than crytek also skip (and write "
        "exactly 0 for) tiles whose pixels, blur border and sample footprint all lie on one plane, where no occluder can be "
        "(ssao/planar_tiles.cpp; counted as tiles_planar).",
        "A scene asks for effects through glTF extras on the scene, {\"obscura\": {\"ao\": METHOD, \"ao_radius\": R, \"ao_samples\": N, \"ambient\": L}}; flags override it.",
        "No BLEND material: no transparent pass. Otherwise BLEND triangles leave the opaque passes and are drawn after them, back to front, blended over the shaded image.",
        "--light-culling none: no light-culling pass and no light lists; tiled reads Z (plain forward has none yet: screen tiles only); clustered reads no depth.",
        "--pipeline forward: no G-buffer pass unless a G-buffer buffer is a target (resolved afterwards from the forward pass's visibility); AO cannot feed its shading.",
        "--ssaa 1: no supersampled image and no resolve pass.",
        "No drawn emissive material (emissiveFactor x KHR_materials_emissive_strength > 0, or KHR_materials_unlit): no emission channel, nothing added to beauty.",
        "No drawn material with an occlusionTexture: no occlusion channel; otherwise the ambient term is k_a L_a x occlusion x (1 - AO), and AO methods still estimate (and study scores) only AO.",
        "No drawn material with a normalTexture: no tangent frame and no Ng channel (Ng would equal N).",
        "No texture coordinates: no uv channel.",
        "--gbuffer-format full: N, albedo, specular and shininess are float planes; compact (--pipeline deferred only): the same channels are stored as N.oct, albedo.srgb8 and specular.srgb8 (shininess in its 4th byte), shade decodes them in its lanes and the other readers get decoded float planes.",
        "Deferred with no BLEND material, no overdraw target and one depth layer: nothing but the G-buffer resolve reads the visibility buffer, so the resolve runs inside the rasterizer's tile task (rasterize only bins; the last live gbuffer.* pass rasterizes each tile into a tile-local buffer in cache and resolves it there) and the 17 B/px visibility buffer is never allocated or written.",
    };
    // 20 to 22, the AO plan's (frame/ao_plan.cpp), after rule 19.
    const std::vector<std::string> ao = ao_plan_rules();
    rules.insert(rules.begin() + 19, ao.begin(), ao.end());
    return rules;
}

uint64_t worst_case_bytes_per_pixel() {
    uint64_t b = 17 + 4;  // visibility (1/w, triangle, b1, b2, back-facing) and fragment counts
    for (const PlaneInfo& p : frame_planes()) b += p.bytes_per_pixel;
    b += 12 + 12;  // beauty, supersampled beauty
    return b;
}

Frame::Frame(const Scene& s, const FrameSettings& fs) : scene(s), settings(fs) {
    if (settings.width <= 0 || settings.height <= 0) throw Error("--size must be positive");
    if (!kSsaaRange.contains(settings.ssaa)) throw Error(out_of_range_message(kSsaaRange, std::to_string(settings.ssaa)));
    if (int64_t(settings.width) * settings.ssaa > kMaxImageSide || int64_t(settings.height) * settings.ssaa > kMaxImageSide)
        throw Error("--ssaa " + std::to_string(settings.ssaa) + ": the supersampled image " + std::to_string(int64_t(settings.width) * settings.ssaa) +
                    "x" + std::to_string(int64_t(settings.height) * settings.ssaa) + " exceeds " + std::to_string(kMaxImageSide) + " pixels per side");
    if (!kLightsRange.contains(settings.extra_lights)) throw Error(out_of_range_message(kLightsRange, std::to_string(settings.extra_lights)));
    check_ao_settings(settings.ao);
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
    view = make_view(camera, scene, render_width(), render_height());
    gb.background_depth = view.zfar;
    gb.format = settings.gbuffer_format;
    // Only the deferred shade pass reads a G-buffer to shade; the forward pipelines shade from the
    // triangles, so a compact G-buffer would change nothing they compute.
    if (gb.compact() && settings.pipeline != Pipeline::Deferred)
        throw Error(std::string("--gbuffer-format compact needs --pipeline deferred (--pipeline ") + pipeline_name(settings.pipeline) +
                    " shades without a G-buffer)");

    lights = scene.lights;
    if (lights.empty() && settings.default_light) {
        // A key light from above and behind the camera's right shoulder, so unlit files still read.
        Light key;
        key.type = LightType::Directional;
        key.direction = safe_normalize(-0.6f * view.up + 0.3f * view.forward - 0.3f * view.right, vec3(0, -1, 0));
        key.intensity = 2.0f;
        lights.push_back(key);
    }
    for (const Light& l : scattered_lights(scene, view, settings.extra_lights)) lights.push_back(l);
    shading_lights = prepare_lights(lights, view);
    scene_depth_range(scene, view, cluster_near_, cluster_far_);
    ambient = settings.ambient ? *settings.ambient : scene.ambient;
    if (!all_finite(ambient) || ambient.x < 0 || ambient.y < 0 || ambient.z < 0) throw Error("ambient light must be finite and non-negative");

    // The rules of frame_rules(), in code.
    needs.lights = !lights.empty();
    for (size_t t = 0; t < scene.triangle_count() && needs.lights && !needs.specular; ++t)
        needs.specular = may_have_specular(scene.materials[scene.triangle_material[t]]);
    for (const Material& m : scene.materials) needs.masked = needs.masked || m.alpha_mode == AlphaMode::Mask;
    {
        // What the drawn materials hold beyond k_d, k_s and alpha (each material once).
        std::vector<uint8_t> drawn(scene.materials.size(), 0);
        for (uint32_t m : scene.triangle_material) drawn[m] = 1;
        const bool has_uvs = !scene.uvs.empty() || !scene.uvs1.empty();
        for (size_t m = 0; m < drawn.size(); ++m) {
            if (!drawn[m]) continue;
            const Material& mat = scene.materials[m];
            needs.emission = needs.emission || mat.emits() || mat.unlit;
            needs.baked_occlusion = needs.baked_occlusion || (mat.occlusion_texture.present() && has_uvs);
            needs.normal_map = needs.normal_map || maps_normals(scene, mat);
        }
        needs.uvs = !scene.uvs.empty();
    }
    for (const Light& l : lights) needs.spot = needs.spot || l.type == LightType::Spot;
    // Transparency: BLEND triangles, sorted back to front by the view depth of their centroid
    // (ties: submission order), leave the opaque passes.
    blend_.assign(scene.triangle_count(), 0);
    std::vector<std::pair<float, uint32_t>> keyed;
    for (size_t t = 0; t < scene.triangle_count(); ++t) {
        if (scene.materials[scene.triangle_material[t]].alpha_mode != AlphaMode::Blend) continue;
        blend_[t] = 1;
        const uint32_t* v = &scene.indices[3 * t];
        vec3 c = (view.relative(scene.positions[v[0]]) + view.relative(scene.positions[v[1]]) + view.relative(scene.positions[v[2]])) / 3.0f;
        float depth = glm::dot(c, view.forward);
        keyed.push_back({std::isfinite(depth) ? depth : 0.0f, uint32_t(t)});
    }
    std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& k : keyed) blend_order_.push_back(k.second);
    needs.blend = !blend_order_.empty();
    surface_ = surface_raster_state(scene);
    needs.ambient = any_positive(ambient);

    // Targets: names checked against what this frame can produce (the AO plan's planes do not
    // depend on whether an AO pass runs, which the targets decide; the plan is made again below).
    ao_plan_ = plan_ao(settings.ao, ao_facts());
    auto producible = [&](const std::string& name) {
        const PlaneInfo* p = find_plane(name);
        return p && can_produce(*p);
    };
    auto unproducible_reason = [&](const std::string& name) { return find_plane(name)->unavailable; };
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
        if (!producible(b)) throw Error("--buffers: " + b + " " + unproducible_reason(b));
        if (std::find(targets_.begin(), targets_.end(), b) == targets_.end()) targets_.push_back(b);
    }
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    // An AO pass feeds shading, or writes a plane somebody wants.
    needs.ao = settings.ao.method != AoMethod::None && needs.ambient;
    for (const PlaneInfo& p : frame_planes())
        if (p.buffer && !p.channel && wanted(p.name)) needs.ao = needs.ao || settings.ao.method != AoMethod::None;
    ao_plan_ = plan_ao(settings.ao, ao_facts());
    if (!ao_plan_.refusal.empty()) throw Error(ao_plan_.refusal);
    needs.light_culling = settings.light_culling != LightCulling::None;
    needs.supersampled = settings.ssaa > 1;
    needs.count_overdraw = wanted("overdraw");
    needs.ssdo_shading = needs.ao && needs.ambient && settings.ao.method == AoMethod::Ssdo;
    needs.ao_shading = needs.ao && needs.ambient && !needs.ssdo_shading;
    needs.baked_occlusion_shading = needs.baked_occlusion && needs.ambient;
    if (view.orthographic) refuse_unsupported_orthographic();
    raster_scratch_ = std::make_unique<RasterScratch>();
    // Every reader of the screen's visibility buffer besides the resolve: the transparent pass's
    // depth test, the overdraw copy, the second layer's bound, forward.shade (not deferred), and
    // whoever reads Frame::vis afterwards (keep_visibility).
    fused_ = settings.pipeline == Pipeline::Deferred && !needs.blend && !needs.count_overdraw && ao_plan_.layers == 1 &&
             !settings.keep_visibility;
    if (fused_) fused_scratch_ = std::make_unique<RasterScratch>();
    declare();
    graph.set_force_all(settings.no_cull);
    graph.compile();
}

Frame::~Frame() = default;

AoFrameFacts Frame::ao_facts() const {
    AoFrameFacts f;
    f.pipeline = settings.pipeline;
    f.ambient = needs.ambient;
    f.runs = needs.ao;
    f.orthographic = view.orthographic;
    if (view.orthographic) f.camera = orthographic_camera_text();
    return f;
}

bool Frame::can_produce(const PlaneInfo& p) const {
    const AoProducible& ao = ao_plan_.producible;
    switch (p.when) {
        case PlaneWhen::Always: return true;
        case PlaneWhen::AoMethod: return ao.ao;
        case PlaneWhen::ScreenSpaceAo: return ao.raw;
        case PlaneWhen::RaytracedAo: return ao.stderr_plane;
        case PlaneWhen::AoRays: return ao.rays;
        case PlaneWhen::Ssdo: return ao.ssdo;
        case PlaneWhen::HybridAo: return ao.confidence;
        case PlaneWhen::NormalMap: return needs.normal_map;
        case PlaneWhen::Uvs: return needs.uvs;
        case PlaneWhen::Emission: return needs.emission;
        case PlaneWhen::BakedOcclusion: return needs.baked_occlusion;
        case PlaneWhen::AoLayers: return ao.second_layer;
    }
    return false;
}

std::string Frame::orthographic_camera_text() const {
    const int index = settings.camera >= 0 ? settings.camera : 0;
    const Camera& c = scene.cameras[size_t(index)];
    return "camera " + std::to_string(index) + (c.name.empty() ? std::string() : " '" + c.name + "'") + " is orthographic";
}

// What does not handle a parallel projection yet refuses it, naming the camera, rather than giving
// a wrong answer: the light-culling cells (perspective frusta per tile). The screen-space AO
// methods' refusal is the AO plan's (plan_ao).
void Frame::refuse_unsupported_orthographic() const {
    const std::string camera = orthographic_camera_text();
    if (settings.light_culling != LightCulling::None)
        throw Error(std::string("--light-culling ") + light_culling_name(settings.light_culling) + ": " + camera +
                    ", and light culling supports only perspective cameras; use --light-culling none");
}

void Frame::declare() {
    declare_resources();
    if (settings.pipeline != Pipeline::Forward)
        declare_raster();
    else
        declare_forward();
    declare_gbuffer_resolve();
    if (ao_plan_.guard_band) declare_ao_band();
    declare_ao();
    declare_light_culling();
    declare_shading();
    if (needs.blend) declare_transparent();
    if (needs.supersampled) declare_ssaa_resolve();

    graph.mark_target("beauty");
    for (const std::string& t : targets_) graph.mark_target(t);
}

void Frame::declare_resources() {
    const int w = render_width(), h = render_height();
    res_.scene = graph.import_resource({"scene", "scene", 0, "the scene's triangles, materials, textures and lights", {}, nullptr}, &scene);
    res_.visibility = graph.create({"visibility", "float+uint32+float2+uint8", 17,
                                    "nearest triangle, its barycentrics and 1/w per pixel (the rasterizer's output)",
                                    // Cleared and (first time) allocated by its writer: VisibilityBuffer::allocate.
                                    {}},
                                   &vis);
    if (fused_)
        res_.bins = graph.create({"bins", "triangles", 0,
                                  "the triangles clipped, set up and binned to 64x64 tiles, in submission order (the fused "
                                  "tile loop rasterizes them into a tile-local visibility buffer, never the screen's)",
                                  {}},
                                 fused_scratch_.get());
    auto group = [&](Plane<float>* first, int count) {
        groups_.push_back({first, count});
        return &groups_.back();
    };
    // The table's planes, one resource each. Every resource outside the G-buffer keeps its storage
    // from one render() to the next (Plane::resize): a warm frame allocates and page-faults
    // nothing. Their writers write every pixel (AO and SSDO planes: compute_screen_space_ao;
    // AO.stderr: compute_raytraced_ao; direct and beauty: shade_deferred, or the forward passes,
    // which clear to the background first; beauty: ssaa_resolve).
    for (const PlaneInfo& p : frame_planes()) {
        ResourceDesc desc{p.name, p.resource_type(), p.bytes_per_pixel, p.description, {}, nullptr};
        if (p.channel) {
            const Channel ch = *p.channel;
            desc.bytes_per_pixel = channel_bytes_per_pixel(ch, gb.format);
            desc.allocate = [this, w, h, ch] {
                gb.width = w;
                gb.height = h;
                // Sized only: the merged resolve writes every pixel of every live channel (and
                // rasterize copies overdraw whole), so the first touch is the writer's.
                gb.allocate_channel(ch, false);
            };
            channels_[int(ch)] = {&gb, ch};
            res_.channel[int(ch)] = graph.create(std::move(desc), &channels_[int(ch)]);
            continue;
        }
        desc.allocate = [this, w, h, &p] {
            for (int k = 0; k < p.components(); ++k) p.storage(*this, k)->resize(w, h);
        };
        const Handle<PlaneGroup> handle = graph.create(std::move(desc), group(p.storage(*this, 0), p.components()));
        if (p.name == "AO") res_.ao = handle;
        if (p.name == "AO.raw") res_.ao_raw = handle;
        if (p.name == "AO.stderr") res_.ao_stderr = handle;
        if (p.name == "AO.confidence") res_.ao_confidence = handle;
        if (p.name == "AO.rays") res_.ao_rays = handle;
        if (p.name == "SSDO.direct") res_.ssdo_direct = handle;
        if (p.name == "SSDO.indirect") res_.ssdo_indirect = handle;
        if (p.name == "direct") res_.direct = handle;
        if (p.name == "Z2") res_.z2 = handle;
        if (p.name == "N2") res_.n2 = handle;
    }
    res_.beauty = graph.create({"beauty", "float3", 12, "the shaded image, linear", [this] {
                                    for (auto& p : beauty) p.resize(settings.width, settings.height);
                                }},
                               group(beauty, 3));
    res_.colour = res_.beauty;
    if (needs.supersampled) {
        res_.beauty_ss = graph.create({"beauty.ss", "float3", 12, "the shaded image at K x K samples per pixel (--ssaa K)", [this, w, h] {
                                           for (auto& p : beauty_ss) p.resize(w, h);
                                       }},
                                      group(beauty_ss, 3));
        res_.colour = res_.beauty_ss;
    }
    if (ao_plan_.guard_band)
        res_.ao_band = graph.create({"band", "float+uint32+float2+uint8+float+float3", 33,
                                     "visibility, Z and N over the view extended by the AO guard band (--ao-guard-band), at "
                                     "the extended size (allocated by its writer)",
                                     {}},
                                    &ao_band);
    if (ao_plan_.resolution != 1) {
        // Sized by their writer (ssao/resolution.cpp) at ceil(w / k) x ceil(h / k), so not per frame pixel.
        res_.ao_low_gb = graph.create({"ao_low.gbuffer", "float4", 0, "Z and N (and albedo for ssdo) at the AO resolution", {}, nullptr},
                                      &ao_low_gb);
        res_.ao_low = graph.create({"ao_low.planes", "float", 0, "the AO pass's planes at the AO resolution, before the upsampling", {}, nullptr},
                                   &ao_low_out);
    }
    if (ao_plan_.family == AoFamily::Hybrid)
        res_.ao_traced = graph.create({"ao.traced", "float", 8,
                                       "hybrid: ray-traced O and its standard error at the traced pixels, before ao.merge "
                                       "(allocated by its writer)",
                                       {}},
                                      &ao_traced_);
    if (needs.light_culling)
        res_.light_lists = graph.create({"light_lists", "uint32", 0, "per cell (tile, or tile and depth slice) the lights touching it", {}, nullptr},
                                        &light_lists);
}

void Frame::render() {
    resolve_passes_run_ = 0;
    graph.execute();
    // Compact: G-buffer buffers asked for are shown as what the shading saw, so the float planes of
    // every allocated compact channel get the decoded values (after the passes: no pass reads them;
    // a frame asked for no G-buffer channel keeps only the compact planes). All of them, as
    // buffers.exr holds every allocated channel.
    const bool gbuffer_target = std::any_of(targets_.begin(), targets_.end(), [](const std::string& t) {
        const PlaneInfo* p = find_plane(t);
        return p && p->channel;
    });
    if (gb.compact() && gbuffer_target)
        for (Channel c : {Channel::Normal, Channel::Albedo, Channel::Specular, Channel::Shininess})
            if (gb.allocated.has(c)) decode_channel(gb, c, gb);
}

bool Frame::is_live(const std::string& resource) const { return graph.is_live(graph.find(resource)); }

std::vector<ExtraPlane> Frame::extra_planes() const {
    std::vector<ExtraPlane> out;
    for (const PlaneInfo& p : frame_planes())
        if (p.buffer && !p.channel && is_live(p.name))
            for (int k = 0; k < p.components(); ++k)
                out.push_back({p.exr_names[size_t(k)], p.storage(const_cast<Frame&>(*this), k)});
    return out;
}

uint64_t Frame::gbuffer_bytes() const {
    uint64_t px = uint64_t(render_width()) * uint64_t(render_height()), b = 0;
    for (const PlaneInfo& p : frame_planes())
        if (p.buffer && is_live(p.name)) b += uint64_t(p.channel ? channel_bytes_per_pixel(*p.channel, gb.format) : p.components() * 4) * px;
    return b;
}

uint64_t Frame::total_bytes() const {
    // The graph counts every per-pixel resource at the render size; beauty is at the output size.
    uint64_t b = graph.live_bytes(render_width(), render_height());
    uint64_t extra = (uint64_t(render_width()) * uint64_t(render_height()) - uint64_t(settings.width) * uint64_t(settings.height)) * 12;
    return b - extra;
}
}  // namespace obscura