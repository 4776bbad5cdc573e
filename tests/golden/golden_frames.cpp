#include "golden_frames.h"

#include <xxhash.h>

#include <cstdio>
#include <fstream>
#include <ostream>
#include <sstream>

#include "core/error.h"
#include "frame/planes.h"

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
    return v;
}

std::string hex64(uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}
}  // namespace

std::string GoldenFrame::describe() const {
    const FrameSettings& s = settings;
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
    return o.str();
}

const std::vector<GoldenFrame>& golden_frames() {
    static const std::vector<GoldenFrame> frames = make_frames();
    return frames;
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
    GoldenRecord r{frame.name, frame.describe(), {}};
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
