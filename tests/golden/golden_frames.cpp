#include "golden_frames.h"

#include <xxhash.h>

#include <cstdio>
#include <fstream>
#include <ostream>
#include <sstream>
#include <tuple>

#include "apps/cli/render_command.h"
#include "core/error.h"
#include "frame/planes.h"
#include "gbuffer/compact.h"

namespace obscura::golden {
namespace {
// Sizes are not multiples of the 64-pixel tile (nor, mostly, of the 8-pixel batch), so partial
// tiles and partial batches are in every frame.
FrameSettings frame_settings(int w, int h, Pipeline p, AoMethod ao, LightCulling culling = LightCulling::None,
                             int extra_lights = 0) {
    FrameSettings s;
    s.width = w;
    s.height = h;
    s.pipeline = p;
    s.ao.method = ao;
    s.ao.samples = ao == AoMethod::Raytraced ? 4 : 8;
    s.light_culling = culling;
    s.extra_lights = extra_lights;
    s.buffers = {"all"};
    s.check_finite = true;
    return s;
}

GoldenFrame frame(std::string name, std::string scene, FrameSettings s) {
    GoldenFrame f;
    f.name = std::move(name);
    f.scene = std::move(scene);
    f.settings = std::move(s);
    return f;
}

// The frame of `obscura render SCENE FLAGS...`: the command's own parser reads the flags.
GoldenFrame command_frame(std::string name, std::string scene, std::vector<std::string> flags) {
    std::vector<std::string> args{scene};
    args.insert(args.end(), flags.begin(), flags.end());
    const RenderCommand c = parse_render_command("render", args);
    GoldenFrame f = frame(std::move(name), std::move(scene), c.frame);
    f.effects = c.effects;
    f.command = std::move(flags);
    return f;
}

// A frame that changes one setting of `base` (already in the table).
template <class Change>
GoldenFrame variant(const std::vector<GoldenFrame>& table, const std::string& base, std::string name, Change&& change) {
    for (const GoldenFrame& b : table)
        if (b.name == base) {
            GoldenFrame f = b;
            f.name = std::move(name);
            f.over = base;
            change(f.settings);
            return f;
        }
    throw Error("golden frames: no frame " + base);
}

// Frames as a user runs them: the command line's defaults (deferred, fused resolve, beauty only,
// the scene-fitted AO radius) with only a size, or an AO method too.
void add_default_path_frames(std::vector<GoldenFrame>& v) {
    v.push_back(command_frame("cli-cornell", "builtin:cornell", {"--size", "150x100"}));
    v.push_back(command_frame("cli-cornell-gtao", "builtin:cornell", {"--ao", "gtao", "--size", "150x100"}));
    v.push_back(command_frame("cli-colonnade-hbao-tiled", "builtin:colonnade?columns=4&lights=16",
                              {"--ao", "hbao", "--light-culling", "tiled", "--size", "160x90"}));
    v.push_back(command_frame("cli-helmet-gtao", "scenes/DamagedHelmet/glTF/DamagedHelmet.gltf",
                              {"--ao", "gtao", "--size", "120x90"}));
    v.push_back(command_frame("cli-duck-quantized", "scenes/Duck/glTF-Quantized/Duck.gltf", {"--size", "120x90"}));
}

// Every option that changes bits, each over a frame of the table without it; the SIMD paths,
// which must change none, over a deferred frame with many lights.
void add_option_frames(std::vector<GoldenFrame>& v) {
    using A = AoMethod;
    const std::string gtao = "cornell-deferred-gtao";
    v.push_back(variant(v, gtao, gtao + "-compact", [](FrameSettings& s) { s.gbuffer_format = GBufferFormat::Compact; }));
    v.push_back(variant(v, gtao, gtao + "-guard-band16", [](FrameSettings& s) { s.ao.guard_band = 16; }));
    v.push_back(variant(v, gtao, gtao + "-layers2", [](FrameSettings& s) { s.ao.layers = 2; }));
    v.push_back(variant(v, gtao, gtao + "-layers2-thickness", [](FrameSettings& s) {
        s.ao.layers = 2;
        s.ao.thickness = 0.1f;
    }));
    v.push_back(variant(v, gtao, gtao + "-half", [](FrameSettings& s) { s.ao.resolution = 2; }));
    v.push_back(variant(v, gtao, gtao + "-quarter", [](FrameSettings& s) { s.ao.resolution = 4; }));
    v.push_back(variant(v, gtao, gtao + "-hybrid", [](FrameSettings& s) {
        s.ao.method = A::Hybrid;
        s.ao.hybrid_rays = 16;
    }));
    v.push_back(variant(v, "cornell-deferred-raytraced", "cornell-deferred-raytraced-adaptive", [](FrameSettings& s) {
        s.ao.target_error = 0.05f;
        s.ao.max_samples = 128;
    }));
    // Forward-zprepass shades the visible fragments with deferred's inputs: the same bits.
    for (A m : {A::Crytek, A::Hemisphere, A::Hbao, A::Gtao, A::Ssdo}) {
        GoldenFrame f = variant(v, std::string("cornell-deferred-") + ao_method_name(m),
                                std::string("cornell-zprepass-") + ao_method_name(m),
                                [](FrameSettings& s) { s.pipeline = Pipeline::ForwardZPrepass; });
        f.same_bits = true;
        v.push_back(f);
    }
    v.push_back(variant(v, "spheres-blend-deferred", "spheres-blend-deferred-ssaa2", [](FrameSettings& s) { s.ssaa = 2; }));
    for (SimdPath p : {SimdPath::Avx2, SimdPath::Avx512}) {
        const std::string base = "colonnade-deferred-clustered-gtao";
        GoldenFrame f = variant(v, base, base + "-" + simd_path_name(p), [](FrameSettings&) {});
        f.simd = p;
        f.same_bits = true;
        v.push_back(f);
    }
}

// Every shared scene not in the table above, once each, as `obscura render` renders it with an
// AO method and every buffer: one file per model (../shared/scenes/README.md), the thirteen
// Khronos test models among them. The screen-space methods in turn; SimpleDolly's camera is
// orthographic, which only the ray-traced method supports.
void add_shared_scene_frames(std::vector<GoldenFrame>& v) {
    using A = AoMethod;
    const std::string k = "scenes/khronos-tests/";
    const std::tuple<const char*, std::string, A> scenes[] = {
        {"primitive-fan", "scenes/AssetGenerator-PrimitiveMode/Mesh_PrimitiveMode_12.gltf", A::Gtao},
        {"lowpoly", "scenes/LowPoly/glTF/low-poly.gltf", A::Hbao},
        {"retroufo", "scenes/RetroUFO/retroufo.glb", A::Hemisphere},
        {"shadows-directional", "scenes/ShadowsDirectional/glTF/shadows-directional.gltf", A::Crytek},
        {"simple-dolly", "scenes/SimpleDolly/glTF/simple-dolly.gltf", A::Raytraced},
        {"sparse-accessor", "scenes/SimpleSparseAccessor/SimpleSparseAccessor.gltf", A::Ssdo},
        {"spot", "scenes/Spot/spot.obj", A::Gtao},
        {"bunny", "scenes/StanfordBunny/stanford-bunny.obj", A::Hbao},
        {"teapot", "scenes/Teapot/teapot.obj", A::Hemisphere},
        {"triangle-without-indices", "scenes/TriangleWithoutIndices/TriangleWithoutIndices.gltf", A::Crytek},
        {"alpha-blend-mode", k + "AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf", A::Ssdo},
        {"box-vertex-colors", k + "BoxVertexColors/glTF/BoxVertexColors.gltf", A::Gtao},
        {"emissive-strength", k + "EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf", A::Hbao},
        {"metal-rough-spheres", k + "MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf", A::Hemisphere},
        {"multi-uv", k + "MultiUVTest/glTF/MultiUVTest.gltf", A::Crytek},
        {"negative-scale", k + "NegativeScaleTest/glTF/NegativeScaleTest.gltf", A::Ssdo},
        {"normal-tangent-mirror", k + "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf", A::Gtao},
        {"normal-tangent", k + "NormalTangentTest/glTF/NormalTangentTest.gltf", A::Hbao},
        {"orientation", k + "OrientationTest/glTF/OrientationTest.gltf", A::Hemisphere},
        {"texture-coordinate", k + "TextureCoordinateTest/glTF/TextureCoordinateTest.gltf", A::Crytek},
        {"texture-linear-interpolation", k + "TextureLinearInterpolationTest/glTF/TextureLinearInterpolationTest.gltf", A::Ssdo},
        {"texture-settings", k + "TextureSettingsTest/glTF/TextureSettingsTest.gltf", A::Gtao},
        {"vertex-color", k + "VertexColorTest/glTF/VertexColorTest.gltf", A::Hbao},
    };
    for (const auto& [name, path, ao] : scenes) {
        const std::string method = ao_method_name(ao);
        v.push_back(command_frame(name + ("-" + method), path,
                                  {"--ao", method, "--size", "120x90", "--buffers", "all", "--check-finite"}));
    }
}

std::vector<GoldenFrame> make_frames() {
    using P = Pipeline;
    using A = AoMethod;
    using C = LightCulling;
    std::vector<GoldenFrame> v;
    // Every AO method (SSDO and the ray-traced reference included) on the Cornell box, deferred.
    for (A m : {A::None, A::Crytek, A::Hemisphere, A::Hbao, A::Gtao, A::Ssdo, A::Raytraced})
        v.push_back(frame(std::string("cornell-deferred-") + ao_method_name(m), "builtin:cornell",
                          frame_settings(150, 100, P::Deferred, m)));
    // The forward pipelines; one plain forward frame with only the beauty image as its target,
    // so the forward pass's own output is hashed without a G-buffer resolve after it.
    v.push_back(frame("spheres-forward", "builtin:spheres?n=4&seg=16", frame_settings(160, 120, P::Forward, A::None)));
    {
        FrameSettings s = frame_settings(160, 120, P::Forward, A::None, C::Clustered, 12);
        s.buffers = {};
        v.push_back(frame("spheres-forward-clustered-beauty", "builtin:spheres?n=4&seg=16", s));
    }
    v.push_back(frame("spheres-zprepass-gtao", "builtin:spheres?n=4&seg=16", frame_settings(160, 120, P::ForwardZPrepass, A::Gtao)));
    v.push_back(frame("cornell-zprepass-raytraced", "builtin:cornell", frame_settings(96, 72, P::ForwardZPrepass, A::Raytraced)));
    {
        FrameSettings s = frame_settings(120, 90, P::Deferred, A::Hemisphere);
        s.ssaa = 2;
        v.push_back(frame("spheres-deferred-ssaa2-hemisphere", "builtin:spheres?n=3&seg=12", s));
    }
    // Light culling, with the colonnade's own ranged lights plus scattered ones.
    const char* colonnade = "builtin:colonnade?columns=4&lights=16";
    v.push_back(frame("colonnade-deferred-tiled-hbao", colonnade, frame_settings(160, 90, P::Deferred, A::Hbao, C::Tiled, 8)));
    v.push_back(frame("colonnade-deferred-clustered-gtao", colonnade, frame_settings(160, 90, P::Deferred, A::Gtao, C::Clustered, 8)));
    v.push_back(frame("colonnade-forward-clustered", colonnade, frame_settings(160, 90, P::Forward, A::None, C::Clustered, 8)));
    v.push_back(frame("colonnade-zprepass-tiled-ssdo", colonnade, frame_settings(160, 90, P::ForwardZPrepass, A::Ssdo, C::Tiled, 8)));
    {
        GoldenFrame f = frame("colonnade-far-deferred-gtao", colonnade, frame_settings(160, 90, P::Deferred, A::Gtao));
        f.offset = dvec3(1e6, 2e5, -1e6);
        v.push_back(f);
    }
    // The analytic built-in scenes.
    v.push_back(frame("plane-deferred-gtao", "builtin:plane", frame_settings(100, 70, P::Deferred, A::Gtao)));
    v.push_back(frame("wall-deferred-hbao", "builtin:wall", frame_settings(100, 70, P::Deferred, A::Hbao)));
    v.push_back(frame("ceiling-deferred-raytraced", "builtin:ceiling", frame_settings(100, 70, P::Deferred, A::Raytraced)));
    // BLEND without ../shared: two of the spheres' materials made half transparent.
    for (P p : {P::Deferred, P::Forward}) {
        GoldenFrame f = frame(std::string("spheres-blend-") + pipeline_name(p), "builtin:spheres?n=3&seg=16",
                              frame_settings(130, 100, p, p == P::Forward ? A::None : A::Crytek, C::Clustered, 6));
        f.blend = {1, 2};
        v.push_back(f);
    }
    // The shared real scenes: textured (Duck, the helmet, the truck), BLEND glass (FZKHaus).
    // They carry no ambient light of their own; 0.3 makes the AO feed shading.
    auto real = [&](std::string name, std::string path, FrameSettings s) {
        s.ambient = vec3(0.3f);
        v.push_back(frame(std::move(name), std::move(path), std::move(s)));
    };
    real("duck-deferred-gtao", "scenes/Duck/glTF-Binary/Duck.glb", frame_settings(120, 90, P::Deferred, A::Gtao));
    real("helmet-deferred-hbao", "scenes/DamagedHelmet/glTF/DamagedHelmet.gltf", frame_settings(120, 90, P::Deferred, A::Hbao));
    real("truck-zprepass-crytek", "scenes/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", frame_settings(140, 90, P::ForwardZPrepass, A::Crytek));
    real("fzkhaus-deferred-ssdo", "scenes/FZKHaus/FZKHaus.glb", frame_settings(140, 90, P::Deferred, A::Ssdo));
    {
        FrameSettings s = frame_settings(140, 90, P::Forward, A::None, C::Clustered, 8);
        s.ambient = vec3(0.0f);  // forward shading takes no AO
        v.push_back(frame("fzkhaus-forward-clustered", "scenes/FZKHaus/FZKHaus.glb", s));
    }
    add_default_path_frames(v);
    add_option_frames(v);
    add_shared_scene_frames(v);
    return v;
}

std::string hex64(uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

// What the frame's settings hold besides the fields every line has: each setting that differs
// from its default, so frames that predate a setting keep their line.
void describe_other_settings(std::ostream& o, const FrameSettings& s) {
    const FrameSettings d;
    const AoSettings& a = s.ao;
    const AoSettings& da = d.ao;
    if (s.gbuffer_format != d.gbuffer_format) o << " gbuffer=" << gbuffer_format_name(s.gbuffer_format);
    if (a.guard_band != da.guard_band)
        o << " guard_band=" << (a.guard_band == kAoGuardBandAuto ? std::string("auto") : std::to_string(a.guard_band));
    if (a.layers != da.layers) o << " layers=" << a.layers;
    if (a.layer_separation != da.layer_separation) o << " layer_separation=" << a.layer_separation;
    if (a.thickness != da.thickness) o << " thickness=" << a.thickness;
    if (a.resolution != da.resolution) o << " ao_resolution=" << ao_resolution_name(a.resolution);
    if (a.method == AoMethod::Hybrid || a.hybrid_rays != da.hybrid_rays) o << " hybrid_rays=" << a.hybrid_rays;
    if (a.target_error != da.target_error) o << " target_error=" << a.target_error << " max_samples=" << a.max_samples;
    else if (a.max_samples != da.max_samples) o << " max_samples=" << a.max_samples;
    if (a.blur_radius != da.blur_radius) o << " blur=" << a.blur_radius;
    if (a.step_power != da.step_power) o << " step_power=" << a.step_power;
    if (a.crytek_depth_bias != da.crytek_depth_bias || a.hemisphere_height_bias != da.hemisphere_height_bias ||
        a.ssdo_height_bias != da.ssdo_height_bias || a.hbao_angle_bias != da.hbao_angle_bias)
        o << " biases=" << a.crytek_depth_bias << "," << a.hemisphere_height_bias << "," << a.ssdo_height_bias << ","
          << a.hbao_angle_bias;
    if (!a.skip_planar_tiles) o << " skip_planar_tiles=off";
    if (s.camera != d.camera) o << " camera=" << s.camera;
    if (s.background != d.background) o << " background=" << s.background.x << "," << s.background.y << "," << s.background.z;
    if (!s.default_light) o << " default_light=off";
    if (s.no_cull) o << " no_cull";
    if (s.keep_visibility) o << " keep_visibility";
    if (!s.check_finite) o << " check_finite=off";
}
}  // namespace

std::string GoldenFrame::describe(const FrameSettings& s) const {
    std::ostringstream o;
    o.precision(9);
    o << "scene=" << scene << " size=" << s.width << "x" << s.height << " pipeline=" << pipeline_name(s.pipeline)
      << " ao=" << ao_method_name(s.ao.method) << " samples=" << s.ao.samples << " radius=" << s.ao.radius
      << " culling=" << light_culling_name(s.light_culling) << " lights+=" << s.extra_lights << " ssaa=" << s.ssaa
      << " buffers=" << (s.buffers.empty() ? std::string("beauty") : s.buffers.front());
    for (size_t i = 1; i < s.buffers.size(); ++i) o << "," << s.buffers[i];
    if (s.ambient) o << " ambient=" << s.ambient->x << "," << s.ambient->y << "," << s.ambient->z;
    if (offset != dvec3(0.0)) o << " offset=" << offset.x << "," << offset.y << "," << offset.z;
    if (!blend.empty()) {
        o << " blend=";
        for (size_t i = 0; i < blend.size(); ++i) o << (i ? "," : "") << blend[i];
    }
    describe_other_settings(o, s);
    if (simd) o << " simd=" << simd_path_name(*simd);
    if (!command.empty()) {
        o << " command=\"obscura render " << scene;
        for (const std::string& flag : command) o << " " << flag;
        o << "\"";
    }
    return o.str();
}

const std::vector<GoldenFrame>& golden_frames() {
    static const std::vector<GoldenFrame> frames = make_frames();
    return frames;
}

FrameSettings golden_settings(const GoldenFrame& f, const Scene& scene) {
    FrameSettings s = f.settings;
    if (!f.command.empty()) resolve_scene_effects(scene, f.effects).apply_to(s);
    return s;
}

std::string golden_unavailable_reason(const GoldenFrame& f) {
    if (f.simd != SimdPath::Avx512 || cpu_has_avx512()) return "";
    return "the AVX-512 path cannot run here: " + avx512_unavailable_reason();
}

void render_golden(const GoldenFrame& golden, Frame& frame) {
    if (!golden.simd) return frame.render();
    struct Restore {
        SimdPath before = simd_path();
        ~Restore() { set_simd_path(before); }
    } restore;
    set_simd_path(*golden.simd);
    frame.render();
}

Scene load_golden_scene(const GoldenFrame& f, const std::string& shared_dir) {
    Scene scene = load_scene(f.shared() ? shared_dir + "/" + f.scene : f.scene);
    if (f.offset != dvec3(0.0)) {
        for (dvec3& p : scene.positions) p += f.offset;
        for (Light& l : scene.lights) l.position += f.offset;
        for (Camera& c : scene.cameras) c.position += f.offset;
    }
    for (uint32_t m : f.blend) {
        if (m >= scene.materials.size()) fail(f.scene, "golden frame " + f.name + ": no material " + std::to_string(m));
        scene.materials[m].alpha_mode = AlphaMode::Blend;
        scene.materials[m].opacity = 0.5f;
    }
    return scene;
}

namespace {
template <class T>
void add(std::vector<PlaneBytes>& out, std::string name, const Plane<T>& p) {
    if (p.empty()) return;
    out.push_back({std::move(name), p.data.data(), p.bytes(), p.width, p.height});
}
template <class T>
void add(std::vector<PlaneBytes>& out, std::string name, const std::vector<T>& v) {
    if (v.empty()) return;
    out.push_back({std::move(name), v.data(), v.size() * sizeof(T), int(v.size()), 1});
}
}  // namespace

std::vector<PlaneBytes> live_planes(const Frame& f) {
    std::vector<PlaneBytes> out;
    const char* rgb[3] = {"R", "G", "B"};
    add(out, "vis.inv_w", f.vis.inv_w);
    add(out, "vis.triangle", f.vis.triangle);
    add(out, "vis.b1", f.vis.b1);
    add(out, "vis.b2", f.vis.b2);
    add(out, "vis.back_facing", f.vis.back_facing);
    add(out, "vis.fragments", f.vis.fragments);
    // Every plane of the frame's one table (frame/planes.h: the G-buffer channels, AO, SSDO and
    // the direct light), under its buffers.exr names, so a new plane is hashed as soon as it
    // exists. The table's storage accessors take a mutable Frame; they only locate the planes.
    Frame& frame = const_cast<Frame&>(f);
    for (const PlaneInfo& info : frame_planes()) {
        if (info.channel) {
            if (const Plane<uint32_t>* u = f.gb.uint_plane(*info.channel)) {
                add(out, info.exr_names[0], *u);
                continue;
            }
            for (int k = 0; k < info.components(); ++k)
                if (const Plane<float>* p = f.gb.float_plane(*info.channel, k)) add(out, info.exr_names[size_t(k)], *p);
        } else if (info.storage) {
            for (int k = 0; k < info.components(); ++k) add(out, info.exr_names[size_t(k)], *info.storage(frame, k));
        }
    }
    add(out, "light_lists.begin", f.light_lists.begin);
    add(out, "light_lists.lights", f.light_lists.lights);
    for (int k = 0; k < 3; ++k) add(out, std::string("beauty.ss.") + rgb[k], f.beauty_ss[k]);
    for (int k = 0; k < 3; ++k) add(out, std::string("beauty.") + rgb[k], f.beauty[k]);
    return out;
}

uint64_t xxh3_64(const void* data, size_t bytes) { return XXH3_64bits(data, bytes); }

GoldenRecord hash_frame(const GoldenFrame& frame, const Frame& rendered) {
    GoldenRecord r{frame.name, frame.describe(rendered.settings), {}};
    for (const PlaneBytes& p : live_planes(rendered))
        r.planes.push_back({p.name, std::to_string(p.width) + "x" + std::to_string(p.height), xxh3_64(p.data, p.bytes)});
    return r;
}

void write_golden(std::ostream& out, const std::vector<GoldenRecord>& records, const std::string& header) {
    std::istringstream lines(header);
    for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
    for (const GoldenRecord& r : records) {
        out << "\nframe " << r.name << "\n  settings " << r.description << "\n";
        for (const PlaneHash& p : r.planes) out << "  " << p.plane << " " << p.size << " " << hex64(p.hash) << "\n";
    }
}

std::vector<GoldenRecord> read_golden(const std::string& path) {
    std::ifstream in(path);
    if (!in) fail(path, "cannot be read (regenerate it with `make golden`)");
    std::vector<GoldenRecord> records;
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        auto bad = [&](const std::string& what) { fail(path, "line " + std::to_string(number) + ": " + what); };
        if (line.empty() || line[0] == '#') continue;
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "frame") {
            GoldenRecord r;
            if (!(words >> r.name)) bad("a frame without a name");
            records.push_back(std::move(r));
            continue;
        }
        if (records.empty()) bad("'" + key + "' before the first frame");
        if (key == "settings") {
            std::getline(words >> std::ws, records.back().description);
            continue;
        }
        PlaneHash p;
        p.plane = key;
        std::string hex;
        if (!(words >> p.size >> hex) || hex.size() != 16 || hex.find_first_not_of("0123456789abcdef") != std::string::npos)
            bad("expected 'PLANE WxH HASH' with 16 hex digits");
        p.hash = std::stoull(hex, nullptr, 16);
        records.back().planes.push_back(p);
    }
    return records;
}

std::vector<std::string> compare_records(const GoldenRecord& expected, const GoldenRecord& actual) {
    std::vector<std::string> out;
    const std::string frame = "frame " + actual.name + ": ";
    if (expected.description != actual.description)
        out.push_back(frame + "its definition changed (run `make golden` and say why in the commit):\n  committed: " +
                      expected.description + "\n  now:       " + actual.description);
    for (const PlaneHash& e : expected.planes) {
        const PlaneHash* a = nullptr;
        for (const PlaneHash& p : actual.planes)
            if (p.plane == e.plane) a = &p;
        if (!a)
            out.push_back(frame + "plane " + e.plane + " is no longer live");
        else if (a->size != e.size)
            out.push_back(frame + "plane " + e.plane + " is " + a->size + ", was " + e.size);
        else if (a->hash != e.hash)
            out.push_back(frame + "plane " + e.plane + " moved: hash " + hex64(a->hash) + ", committed " + hex64(e.hash));
    }
    for (const PlaneHash& a : actual.planes) {
        bool known = false;
        for (const PlaneHash& e : expected.planes) known = known || e.plane == a.plane;
        if (!known) out.push_back(frame + "plane " + a.plane + " is live now and has no committed hash");
    }
    return out;
}
}  // namespace obscura::golden
