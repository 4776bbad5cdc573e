#include "frame/frame.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "rasterizer/raster_tiles.h"
#include "shading/surface.h"
#include "gbuffer/fragment_lanes.h"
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
    {Channel::GeometricNormal, "gbuffer.Ng"},  {Channel::Uv, "gbuffer.uv"},
    {Channel::Emission, "gbuffer.emission"},   {Channel::Occlusion, "gbuffer.occlusion"},
};

size_t channel_bytes(Channel c) { return size_t(components(c)) * 4; }

bool any_positive(vec3 v) { return v.x > 0.0f || v.y > 0.0f || v.z > 0.0f; }
// k_s > 0 somewhere on the material: its constant, or a metallic-roughness texture, whose
// metallic below the factor's raises k_s = mix(0.04, base, metallic) above the constant's.
bool may_have_specular(const Material& m) {
    return any_positive(m.specular) || (m.metallic_roughness && m.metallic_roughness_texture.present());
}

// Scans float planes a pass wrote; Error naming the pass, plane and first bad pixel.
void require_finite(const std::string& pass, const std::string& what, const Plane<float>& p) {
    for (size_t i = 0; i < p.data.size(); ++i)
        if (!std::isfinite(p.data[i]))
            throw Error("pass '" + pass + "' wrote a non-finite value to " + what + " at pixel (" +
                        std::to_string(i % size_t(p.width)) + ", " + std::to_string(i / size_t(p.width)) + ")");
}

}  // namespace
// Everything a forward shading functor needs; one per pass execution.
struct ForwardInputs {
    const Scene* scene = nullptr;
    const View* view = nullptr;
    const std::vector<ShadingLight>* lights = nullptr;
    ShadingFlags flags;
    vec3 ambient{0.0f};
    const Plane<float>* occlusion = nullptr;  // AO at the pixel (forward-zprepass), or none
    const LightLists* lists = nullptr;        // culled lists, or every light
    float background_depth = 1e30f;
    bool has_normal = true, has_specular = true;
    Plane<float>* colour = nullptr;           // R, G, B planes the pass writes
};
namespace {

// Shades the fragments the rasterizer hands over, eight at a time: each is queued, then a full
// queue (and, at the end of the tile, the rest) gets the attributes the G-buffer would hold from
// fragment_attributes_lanes (the resolve's lane arithmetic) and goes through shade_lanes (the
// lane code deferred shading runs), and the colours are written in queue order, which is
// submission order: a later fragment of a pixel still overwrites an earlier one. Lanes are independent, so a fragment gets the bits deferred
// shading gives the pixel whatever it is queued with.
// Blend: composite over what the colour planes hold with the fragment's alpha (transparency);
// a fragment whose pixel is already queued flushes the queue first, so that it composites over
// the colour of the one before it.
template <bool Blend>
struct ForwardShader {
    const ForwardInputs* in;
    uint64_t shaded = 0, evaluations = 0;
    SurfaceLanes queue{};  // zero-initialised: lanes past `queued` hold defined values
    // The queued fragments (zero-initialised likewise).
    size_t index[kShadeLanes] = {};
    int x[kShadeLanes] = {}, y[kShadeLanes] = {};
    uint32_t triangle[kShadeLanes] = {};
    float b1[kShadeLanes] = {}, b2[kShadeLanes] = {}, inv_w[kShadeLanes] = {};
    uint8_t back_facing[kShadeLanes] = {};
    FragmentAttributes attributes[kShadeLanes] = {};
    int queued = 0;

    void operator()(const raster::Fragment& f) {
        if constexpr (Blend)
            for (int j = 0; j < queued; ++j)
                if (index[j] == f.index) {
                    flush();
                    break;
                }
        index[queued] = f.index;
        x[queued] = f.x;
        y[queued] = f.y;
        triangle[queued] = f.triangle;
        b1[queued] = f.b1;
        b2[queued] = f.b2;
        inv_w[queued] = f.inv_w;
        back_facing[queued] = f.back_facing;
        ++queued;
        ++shaded;
        if (queued == kShadeLanes) flush();
    }
    // Shades and writes the queued fragments; called when the queue is full and after each tile.
    void flush() {
        if (queued == 0) return;
        const ForwardInputs& p = *in;
        fragment_attributes_lanes(*p.scene, *p.view, queued, triangle, b1, b2, inv_w, back_facing, p.background_depth,
                                  attributes);
        for (int j = 0; j < queued; ++j) {
            const FragmentAttributes& a = attributes[j];
            LightSubset subset = p.lists ? p.lists->at(x[j], y[j], a.depth) : LightSubset{};
            queue.set(j, surface_point(*p.view, x[j], y[j], a, p.has_normal, p.has_specular),
                      p.occlusion ? p.occlusion->data[index[j]] : 0.0f, subset);
            evaluations += subset.size(p.lights->size());
        }
        ShadingFlags flags = p.flags;
        flags.specular = p.has_specular;
        float c[3][kShadeLanes] = {};
        shade_lanes(queue, (1u << queued) - 1u, p.ambient, *p.lights, flags, c);
        for (int j = 0; j < queued; ++j)
            for (int k = 0; k < 3; ++k) {
                float& dst = p.colour[k].data[index[j]];
                if constexpr (Blend)
                    dst = attributes[j].alpha * c[k][j] + (1.0f - attributes[j].alpha) * dst;
                else
                    dst = c[k][j];
            }
        queued = 0;
    }
};

struct ForwardCounts {
    RasterStats raster;
    uint64_t shaded = 0, evaluations = 0;
};

// One geometry pass with shading at the depth test: bins `order` (or every triangle), then each
// tile task replays its bins in submission order with its own shader; counts summed in tile order.
// `clear_colour` (the opaque passes): each tile task first sets its tile of the colour planes to
// it, and a pass that writes the visibility buffer (DepthTest::Write) clears its tile of that
// too, while the lines are about to be drawn over (no separate pass over the image).
template <raster::DepthTest Mode, bool Blend>
ForwardCounts forward_geometry_pass(const Scene& scene, const View& view, const RasterOptions& options,
                                    const std::vector<uint32_t>* order, VisibilityBuffer& vis, const ForwardInputs& in,
                                    RasterScratch& scratch, const vec3* clear_colour = nullptr) {
    ForwardCounts out;
    transform_vertices(scene, view, scratch.clip);
    raster::TriangleBins& bins = scratch.bins;
    raster::bin_triangles(scratch.clip, scene.indices, view.width, view.height, view.znear, options, order, bins);
    std::vector<raster::TileCounters> counters(size_t(bins.grid.count()));
    // The shader (and its queue) lives in the tile task; only its counts are kept per tile.
    std::vector<std::pair<uint64_t, uint64_t>> shaded(size_t(bins.grid.count()));
    parallel_for_tiles(bins.grid, [&](const TileRect& r, int tile) {
        raster::TileCounters& c = counters[size_t(tile)];
        if (clear_colour)
            for (int k = 0; k < 3; ++k)
                for (int y = r.y0; y < r.y1; ++y) std::fill_n(in.colour[k].row(y) + r.x0, r.x1 - r.x0, (*clear_colour)[k]);
        if constexpr (Mode == raster::DepthTest::Write) vis.clear_tile(r);
        ForwardShader<Blend> shader{&in};
        bins.for_each_in_tile(tile, [&](const raster::SetupTriangle& t) {
            raster::rasterize_triangle_in_tile<Mode>(t, r, options, vis, c, shader);
        });
        shader.flush();
        shaded[size_t(tile)] = {shader.shaded, shader.evaluations};
    });
    bins.add_setup_stats(out.raster);
    for (size_t t = 0; t < counters.size(); ++t) {
        out.raster.fragments += counters[t].fragments;
        out.raster.depth_passed += counters[t].depth_passed;
        out.shaded += shaded[t].first;
        out.evaluations += shaded[t].second;
    }
    return out;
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
    const float range = float(diag * 0.06);
    for (int i = 0; i < count; ++i) {
        const uint32_t id = uint32_t(i);
        Light l;
        l.type = LightType::Point;
        l.position = lo + extent * dvec3(random01(id, 0, 0, 0x4c505831u), random01(id, 0, 0, 0x4c505832u),
                                         random01(id, 0, 0, 0x4c505833u));
        l.color = vec3(0.35f) + 0.65f * vec3(random01(id, 1, 0, 0x4c434f31u), random01(id, 1, 0, 0x4c434f32u),
                                              random01(id, 1, 0, 0x4c434f33u));
        l.range = range;
        l.intensity = 0.6f * range * range;  // about 2.1 x colour of irradiance at half the range
        out.push_back(l);
    }
    return out;
}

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
        "No MASK material: no alpha test during rasterization.",
        "No spot light: no cone evaluation.",
        "overdraw is counted by the rasterizer only when the overdraw buffer is a target.",
        "Tiles with no covered pixel skip shading and AO.",
        "A scene asks for effects through glTF extras on the scene, {\"obscura\": {\"ao\": METHOD, \"ao_radius\": R, \"ao_samples\": N, \"ambient\": L}}; flags override it.",
        "No BLEND material: no transparent pass. Otherwise BLEND triangles leave the opaque passes and are drawn after them, back to front, blended over the shaded image.",
        "--light-culling none: no light-culling pass and no light lists; tiled reads Z (plain forward has none yet: screen tiles only); clustered reads no depth.",
        "--pipeline forward: no G-buffer pass unless a G-buffer buffer is a target (resolved afterwards from the forward pass's visibility); AO cannot feed its shading.",
        "--ssaa 1: no supersampled image and no resolve pass.",
        "No drawn emissive material (emissiveFactor x KHR_materials_emissive_strength > 0, or KHR_materials_unlit): no emission channel, nothing added to beauty.",
        "No drawn material with an occlusionTexture: no occlusion channel; otherwise the ambient term is k_a L_a x occlusion x (1 - AO), and AO methods still estimate (and study scores) only AO.",
        "No drawn material with a normalTexture: no tangent frame and no Ng channel (Ng would equal N).",
        "No texture coordinates: no uv channel.",
    };
}

uint64_t worst_case_bytes_per_pixel() {
    uint64_t b = 17 + 4;  // visibility (1/w, triangle, b1, b2, back-facing) and fragment counts
    for (const ChannelInfo& c : gbuffer_channels()) b += channel_bytes(c.channel);
    b += 4 * 3 + 4 * 6 + 12 + 12 + 12;  // AO, AO.raw, AO.stderr; SSDO terms; direct light; beauty, supersampled beauty
    return b;
}

Frame::Frame(const Scene& s, const FrameSettings& fs) : scene(s), settings(fs) {
    if (settings.width <= 0 || settings.height <= 0) throw Error("--size must be positive");
    if (settings.ssaa < 1 || settings.ssaa > 16) throw Error("--ssaa: K must be from 1 to 16, got " + std::to_string(settings.ssaa));
    if (int64_t(settings.width) * settings.ssaa > 16384 || int64_t(settings.height) * settings.ssaa > 16384)
        throw Error("--ssaa " + std::to_string(settings.ssaa) + ": the supersampled image " + std::to_string(int64_t(settings.width) * settings.ssaa) +
                    "x" + std::to_string(int64_t(settings.height) * settings.ssaa) + " exceeds 16384 pixels per side");
    if (settings.extra_lights < 0) throw Error("--lights must be non-negative");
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

    // Targets: names checked against what this frame can produce.
    auto producible = [&](const std::string& name) {
        AoMethod m = settings.ao.method;
        if (name == "AO" || name == "AO.raw") return m != AoMethod::None && (name == "AO" || m != AoMethod::Raytraced);
        if (name == "AO.stderr") return m == AoMethod::Raytraced;
        if (name == "SSDO.direct" || name == "SSDO.indirect") return m == AoMethod::Ssdo;
        if (name == "Ng") return needs.normal_map;
        if (name == "uv") return needs.uvs;
        if (name == "emission") return needs.emission;
        if (name == "occlusion") return needs.baked_occlusion;
        return true;
    };
    auto unproducible_reason = [&](const std::string& b) -> std::string {
        if (b == "AO.stderr") return "needs --ao raytraced";
        if (b.rfind("SSDO", 0) == 0) return "needs --ao ssdo";
        if (b == "Ng") return "needs a material with a normalTexture (without one Ng equals N)";
        if (b == "uv") return "needs texture coordinates (TEXCOORD_0), which the scene has not";
        if (b == "emission") return "needs an emissive or unlit material, which the scene has not";
        if (b == "occlusion") return "needs a material with an occlusionTexture, which the scene has not";
        return "needs an --ao method (and AO.raw a screen-space one)";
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
        if (!producible(b)) throw Error("--buffers: " + b + " " + unproducible_reason(b));
        if (std::find(targets_.begin(), targets_.end(), b) == targets_.end()) targets_.push_back(b);
    }
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    needs.ao = settings.ao.method != AoMethod::None && (needs.ambient || wanted("AO") || wanted("AO.raw") ||
                                                       wanted("AO.stderr") || wanted("SSDO.direct") || wanted("SSDO.indirect"));
    if (settings.pipeline == Pipeline::Forward && settings.ao.method != AoMethod::None && needs.ambient)
        throw Error(std::string("--pipeline forward cannot shade with --ao ") + ao_method_name(settings.ao.method) +
                    " (asked for by the flag or the scene's glTF extras): AO reads the depth and normal planes, which a "
                    "single forward pass has only after it has shaded; use --pipeline forward-zprepass (AO from the depth "
                    "pre-pass) or deferred, or --ao none");
    if (view.orthographic) refuse_unsupported_orthographic();
    raster_scratch_ = std::make_unique<RasterScratch>();
    declare();
    graph.set_force_all(settings.no_cull);
    graph.compile();
}

Frame::~Frame() = default;

// What does not handle a parallel projection yet refuses it, naming the camera, rather than giving
// a wrong answer: the screen-space AO methods (their sample footprints and unprojection are
// written for a perspective view) and the light-culling cells (perspective frusta per tile).
void Frame::refuse_unsupported_orthographic() const {
    const int index = settings.camera >= 0 ? settings.camera : 0;
    const Camera& c = scene.cameras[size_t(index)];
    const std::string camera = "camera " + std::to_string(index) + (c.name.empty() ? std::string() : " '" + c.name + "'") + " is orthographic";
    const AoMethod m = settings.ao.method;
    if (needs.ao && m != AoMethod::Raytraced)
        throw Error(std::string("--ao ") + ao_method_name(m) + ": " + camera + ", and the screen-space AO methods support only "
                    "perspective cameras; use --ao raytraced or --ao none (or a perspective --camera)");
    if (settings.light_culling != LightCulling::None)
        throw Error(std::string("--light-culling ") + light_culling_name(settings.light_culling) + ": " + camera +
                    ", and light culling supports only perspective cameras; use --light-culling none");
}

void Frame::declare() {
    const int w = render_width(), h = render_height();
    auto wanted = [&](const std::string& name) {
        return settings.no_cull || std::find(targets_.begin(), targets_.end(), name) != targets_.end();
    };
    graph.import_resource({"scene", "scene", 0, "the scene's triangles, materials, textures and lights", {}, nullptr});
    graph.create({"visibility", "float+uint32+float2+uint8", 17,
                  "nearest triangle, its barycentrics and 1/w per pixel (the rasterizer's output)",
                  // Cleared and (first time) allocated by its writer: VisibilityBuffer::allocate.
                  {}});
    // G-buffer channels, one resource each.
    for (const ChannelInfo& c : gbuffer_channels())
        graph.create({c.name, components(c.channel) == 3 ? std::string(c.type) + "3" : c.type, channel_bytes(c.channel),
                      c.description, [this, w, h, ch = c.channel] {
                          gb.width = w;
                          gb.height = h;
                          gb.allocate_channel(ch);
                      }});
    // Every resource below keeps its storage from one render() to the next (Plane::resize): a warm
    // frame allocates and page-faults nothing. Their writers write every pixel (AO and SSDO planes:
    // compute_screen_space_ao; AO.stderr: compute_raytraced_ao; direct and beauty: shade_deferred,
    // or the forward passes, which clear to the background first; beauty: ssaa_resolve).
    graph.create({"AO", "float", 4, "occluded fraction after the blur", [this, w, h] { ao.ao.resize(w, h); }});
    graph.create({"AO.raw", "float", 4, "occluded fraction before the blur", [this, w, h] { ao.ao_raw.resize(w, h); }});
    graph.create({"AO.stderr", "float", 4, "standard error of the ray-traced AO", [this, w, h] { ao_stderr.resize(w, h); }});
    graph.create({"SSDO.direct", "float3", 12, "SSDO ambient through unoccluded directions", [this, w, h] {
                      for (auto& p : ao.ssdo_direct) p.resize(w, h);
                  }});
    graph.create({"SSDO.indirect", "float3", 12, "SSDO one-bounce indirect light", [this, w, h] {
                      for (auto& p : ao.ssdo_indirect) p.resize(w, h);
                  }});
    graph.create({"direct", "float3", 12, "direct diffuse light per pixel (SSDO's bounce source)", [this, w, h] {
                      for (auto& p : direct) p.resize(w, h);
                  }});
    graph.create({"beauty", "float3", 12, "the shaded image, linear", [this] {
                      for (auto& p : beauty) p.resize(settings.width, settings.height);
                  }});

    const bool supersampled = settings.ssaa > 1;
    const std::string colour = supersampled ? "beauty.ss" : "beauty";
    colour_ = supersampled ? beauty_ss : beauty;
    if (supersampled)
        graph.create({"beauty.ss", "float3", 12, "the shaded image at K x K samples per pixel (--ssaa K)", [this, w, h] {
                          for (auto& p : beauty_ss) p.resize(w, h);
                      }});
    const bool culling = settings.light_culling != LightCulling::None;
    if (culling) graph.create({"light_lists", "uint32", 0, "per cell (tile, or tile and depth slice) the lights touching it", {}});

    const bool count_overdraw = wanted("overdraw");
    const Pipeline pipeline = settings.pipeline;
    if (pipeline != Pipeline::Forward) {
        // deferred: the G-buffer's rasterization; forward-zprepass: the depth pre-pass (the same
        // visibility buffer: 1/w and the visible triangle, nothing shaded).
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
    } else {
        declare_forward();
    }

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
                uint64_t covered = 0, channel_bytes_per_pixel = 0;
                for (uint32_t t : vis.triangle.data) covered += t != kNoTriangle ? 1 : 0;
                for (const ChannelResource& c : kResolvePasses)
                    if (live_channels_.has(c.channel)) channel_bytes_per_pixel += channel_bytes(c.channel);
                ctx.counter("pixels_resolved") += covered;
                ctx.counter("bytes_read") += covered * 17;  // the visibility buffer (plus scene gathers, not counted)
                // resolve_gbuffer writes every pixel of a live channel (background values included).
                ctx.counter("bytes_written") += uint64_t(view.width) * uint64_t(view.height) * channel_bytes_per_pixel;
                if (settings.check_finite) {
                    for (const ChannelResource& c : kResolvePasses) {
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
    const bool baked_occlusion_shading = needs.baked_occlusion && needs.ambient;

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

    if (culling) {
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

    const bool ssdo_shading = needs.ao && needs.ambient && method == AoMethod::Ssdo;
    const bool ao_shading = needs.ao && needs.ambient && !ssdo_shading;
    auto read_occlusion = [&](PassBuilder& b) {
        if (ssdo_shading) {
            b.read("SSDO.direct");
            b.read("SSDO.indirect");
        } else if (ao_shading) {
            b.read("AO");
        }
    };
    // SSDO replaces the ambient term by its directional occlusion and adds the bounce; baked
    // occlusion scales its ambient part as it scales the ambient term.
    auto add_ssdo = [this, baked_occlusion_shading](Plane<float>* planes) {
        for (int k = 0; k < 3; ++k)
            for (size_t i = 0; i < planes[k].data.size(); ++i) {
                if (!gb.covered(i)) continue;
                const float direct_light = baked_occlusion_shading ? ao.ssdo_direct[k].data[i] * gb.occlusion.data[i] : ao.ssdo_direct[k].data[i];
                planes[k].data[i] += direct_light + ao.ssdo_indirect[k].data[i];
            }
    };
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
                read_occlusion(b);
                if (needs.emission) b.read("emission");
                if (baked_occlusion_shading) b.read("occlusion");
                if (culling) b.read("light_lists");
                b.write(colour);
            },
            [this, ssdo_shading, ao_shading, add_ssdo, culling, baked_occlusion_shading](PassContext& ctx) {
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
                read_occlusion(b);
                if (ssdo_shading && baked_occlusion_shading) b.read("occlusion");  // for add_ssdo
                if (culling) b.read("light_lists");
                b.write(colour);
            },
            [this, ssdo_shading, ao_shading, add_ssdo, culling](PassContext& ctx) {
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
    if (needs.blend) declare_transparent();
    if (supersampled) {
        graph.add_pass(
            "ssaa_resolve",
            [&](PassBuilder& b) {
                b.read("beauty.ss");
                b.write("beauty");
            },
            [this](PassContext& ctx) {
                const int k = settings.ssaa, ow = settings.width, oh = settings.height;
                const float inv = 1.0f / float(k * k);
                TileGrid grid(ow, oh);
                parallel_for_tiles(grid, [&](const TileRect& r, int) {
                    for (int c = 0; c < 3; ++c)
                        for (int y = r.y0; y < r.y1; ++y)
                            for (int x = r.x0; x < r.x1; ++x) {
                                float sum = 0.0f;  // fixed order: rows of samples, then columns
                                for (int sy = 0; sy < k; ++sy)
                                    for (int sx = 0; sx < k; ++sx) sum += beauty_ss[c].at(x * k + sx, y * k + sy);
                                beauty[c].at(x, y) = sum * inv;
                            }
                });
                const uint64_t px = uint64_t(ow) * uint64_t(oh);
                ctx.counter("samples_per_pixel") += uint64_t(k * k);
                ctx.counter("bytes_read") += px * uint64_t(k * k) * 12;
                ctx.counter("bytes_written") += px * 12;
                if (settings.check_finite)
                    for (int c = 0; c < 3; ++c) require_finite(ctx.pass_name(), "beauty", beauty[c]);
            });
    }

    graph.mark_target("beauty");
    for (const std::string& t : targets_) graph.mark_target(t);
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
    const bool count_overdraw = settings.no_cull || std::find(targets_.begin(), targets_.end(), "overdraw") != targets_.end();
    const bool culling = settings.light_culling != LightCulling::None;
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
    uint64_t px = uint64_t(render_width()) * uint64_t(render_height()), b = 0;
    for (const BufferInfo& info : buffer_names())
        if (is_live(info.name)) b += uint64_t(info.exr_names.size()) * 4 * px;
    return b;
}

uint64_t Frame::total_bytes() const {
    // The graph counts every per-pixel resource at the render size; beauty is at the output size.
    uint64_t b = graph.live_bytes(render_width(), render_height());
    uint64_t extra = (uint64_t(render_width()) * uint64_t(render_height()) - uint64_t(settings.width) * uint64_t(settings.height)) * 12;
    return b - extra;
}
}  // namespace obscura
