// libFuzzer target for a whole frame over random geometry: the input's bytes choose the settings
// (pipeline, AO method, light culling, size, SSAA, buffers, the G-buffer format, the SIMD path,
// the fused or screen-sized resolve, and every AO option: samples, radius, blur, biases, step
// power, planar-tile skip, guard band, second layer and its separation, thickness, resolution,
// adaptive target error and cap, hybrid rays), the materials
// of each triangle (opaque, glossy, MASK, BLEND, double-sided), up to three lights and the camera,
// and its remaining bytes are raw float32 vertex coordinates: any bits at all, so huge values whose
// camera-relative differences overflow to infinity, -0, denormals, NaN and Inf. A scene with a
// non-finite position is refused by Scene::validate (as every loader refuses it); the rest runs
// through clipping, binning, resolve, every AO method and shading. The frame must render or be
// refused with obscura::Error, every float plane must be finite, AO in [0, 1], beauty >= 0, and
// the overdraw plane must sum to the fragments its pass rasterized (no pass passes more fragments
// through the depth test than it rasterized).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "frame/frame.h"
#include "fuzz_support.h"
#include "scene/scene.h"

using namespace obscura;

namespace {
class Bytes {
public:
    Bytes(const uint8_t* d, size_t n) : d_(d), n_(n) {}
    uint8_t byte() { return i_ < n_ ? d_[i_++] : 0; }
    float f32() {
        uint32_t bits = 0;
        for (int k = 0; k < 4; ++k) bits |= uint32_t(byte()) << (8 * k);
        float v;
        std::memcpy(&v, &bits, 4);
        return v;
    }
    size_t left() const { return n_ - i_; }

private:
    const uint8_t* d_;
    size_t n_, i_ = 0;
};

bool finite3(vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::vector<Material> palette(Bytes& in) {
    std::vector<Material> m(5);
    m[1].specular = vec3(0.5f);
    m[1].shininess = 64.0f;
    m[2].alpha_mode = AlphaMode::Mask;
    m[2].opacity = float(in.byte()) / 255.0f;
    m[3].alpha_mode = AlphaMode::Blend;
    m[3].opacity = float(in.byte()) / 255.0f;
    m[4].double_sided = true;
    m[4].specular = vec3(1.0f);
    m[4].shininess = 10000.0f;
    return m;
}

Light light(Bytes& in) {
    Light l;
    l.type = LightType(in.byte() % 3);
    l.position = dvec3(in.f32(), in.f32(), in.f32());
    l.direction = vec3(in.f32(), in.f32(), in.f32());
    const float intensity = std::abs(in.f32()), range = std::abs(in.f32());
    l.intensity = std::isfinite(intensity) ? intensity : 1.0f;
    l.range = std::isfinite(range) ? range : 0.0f;
    l.inner_cone = float(in.byte()) / 255.0f * 1.5f;
    l.outer_cone = l.inner_cone + float(in.byte()) / 255.0f * 0.07f;
    if (!finite3(vec3(l.position)) || !finite3(l.direction)) l.type = LightType::Point, l.position = dvec3(0.0), l.direction = vec3(0, 0, -1);
    return l;
}

void check_plane(const Plane<float>& p, const char* name, float lo, float hi) {
    for (size_t i = 0; i < p.data.size(); ++i) {
        const float v = p.data[i];
        if (!std::isfinite(v) || v < lo || v > hi)
            fuzz::finding(std::string(name) + " is " + std::to_string(v) + " at pixel " + std::to_string(i % size_t(p.width)) + "," +
                          std::to_string(i / size_t(p.width)));
    }
}

void check_frame(const Frame& f) {
    constexpr float kBig = std::numeric_limits<float>::max();
    check_plane(f.gb.depth, "Z", -kBig, kBig);
    for (int k = 0; k < 3; ++k) {
        check_plane(f.gb.position[k], "P", -kBig, kBig);
        check_plane(f.gb.normal[k], "N", -1.0f, 1.0f);
        check_plane(f.gb.albedo[k], "albedo", 0.0f, kBig);
        check_plane(f.gb.specular[k], "specular", 0.0f, kBig);
        check_plane(f.direct[k], "direct", 0.0f, kBig);
        check_plane(f.ao.ssdo_direct[k], "SSDO.direct", 0.0f, kBig);
        check_plane(f.ao.ssdo_indirect[k], "SSDO.indirect", 0.0f, kBig);
        check_plane(f.beauty[k], "beauty", 0.0f, kBig);
        check_plane(f.beauty_ss[k], "beauty.ss", 0.0f, kBig);
    }
    check_plane(f.gb.shininess, "shininess", 0.0f, 10000.0f);
    check_plane(f.ao.ao, "AO", 0.0f, 1.0f);
    check_plane(f.ao.ao_raw, "AO.raw", 0.0f, 1.0f);
    check_plane(f.ao_stderr, "AO.stderr", 0.0f, 0.5f);
    check_plane(f.ao_rays, "AO.rays", 0.0f, 65536.0f);
    check_plane(f.ao_confidence, "AO.confidence", 0.0f, 1.0f);
    for (const PassStats& p : f.graph.stats()) {
        auto count = [&](const char* name) -> uint64_t {
            auto it = p.counters.find(name);
            return it == p.counters.end() ? 0 : it->second.integer;
        };
        if (count("depth_passed") > count("fragments"))
            fuzz::finding(p.name + ": " + std::to_string(count("depth_passed")) + " fragments passed the depth test of " +
                          std::to_string(count("fragments")) + " rasterized");
        const bool writes_overdraw = p.name == "rasterize" || p.name == "zprepass" || p.name == "forward";
        if (writes_overdraw && !f.gb.overdraw.empty()) {
            uint64_t sum = 0;
            for (uint32_t v : f.gb.overdraw.data) sum += v;
            if (sum != count("fragments"))
                fuzz::finding("overdraw sums to " + std::to_string(sum) + ", but " + p.name + " rasterized " +
                              std::to_string(count("fragments")) + " fragments");
        }
    }
}

// The settings an input chooses after the first nine bytes when flags' top bit is set.
void extended_settings(Bytes& in, FrameSettings& s) {
    const uint8_t formats = in.byte();
    s.gbuffer_format = (formats & 1) ? GBufferFormat::Compact : GBufferFormat::Full;
    set_simd_path((formats & 2) && cpu_has_avx512() ? SimdPath::Avx512 : SimdPath::Avx2);
    s.keep_visibility = (formats & 4) != 0;
    const bool traced = s.ao.method == AoMethod::Raytraced || s.ao.method == AoMethod::Hybrid;
    // At most 64 taps: the frame must stay fast enough to fuzz (a guard band multiplies its pixels).
    const int sample_counts[] = {1, 2, 3, 8, 16, 31, 64, 4};
    const uint8_t counts = in.byte();
    s.ao.samples = traced ? 1 + counts % 4 : sample_counts[counts & 7];
    s.ao.blur_radius = (counts >> 3) % 5;
    s.ao.skip_planar_tiles = (counts & 128) == 0;
    const uint8_t biases = in.byte();
    const float bias_values[] = {0.02f, 0.0f, 0.25f, 1.0f};
    s.ao.crytek_depth_bias = s.ao.hemisphere_height_bias = s.ao.ssdo_height_bias = s.ao.hbao_angle_bias = bias_values[biases & 3];
    const float powers[] = {1.0f, 2.0f, 3.0f, 0.5f};
    s.ao.step_power = powers[(biases >> 2) & 3];
    const int bands[] = {0, kAoGuardBandAuto, 8, 1, 32, 0, 3, 0};
    s.ao.guard_band = bands[(biases >> 4) & 7];
    const float lengths[] = {0.0f, 0.5f, 1e-6f, 1e6f, -1.0f, std::numeric_limits<float>::quiet_NaN(), 1e30f, 0.05f};
    const uint8_t depths = in.byte();
    s.ao.layer_separation = lengths[depths & 7];
    s.ao.thickness = (depths & 8) ? 0.5f * s.ao.radius : lengths[(depths >> 4) & 7];
    const uint8_t rays = in.byte();
    const float target_errors[] = {0.0f, 0.05f, 0.5f, 1e-6f};
    s.ao.target_error = target_errors[rays & 3];
    const int max_samples[] = {64, 8, 32, 128};
    s.ao.max_samples = max_samples[(rays >> 2) & 3];
    const int hybrid_rays[] = {1, 4, 64, 2};
    s.ao.hybrid_rays = hybrid_rays[(rays >> 4) & 3];
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    Bytes in(data, size);
    FrameSettings s;
    s.pipeline = Pipeline(in.byte() % 3);
    s.ao.method = AoMethod(in.byte() % 8);
    s.light_culling = LightCulling(in.byte() % 3);
    s.width = 1 + in.byte() % 96;
    s.height = 1 + in.byte() % 72;
    const uint8_t flags = in.byte();
    s.ssaa = 1 + (flags & 1);
    if (flags & 2) s.buffers = {"all"};
    s.default_light = (flags & 4) == 0;
    const float radii[] = {0.5f, 1e-6f, 1e6f, 1e30f, 0.0f, 0.05f, 5.0f, 1.0f};
    s.ao.radius = radii[(flags >> 3) & 7];
    s.ao.samples = 1 + in.byte() % (s.ao.method == AoMethod::Raytraced ? 4 : 8);
    s.extra_lights = in.byte() % 5;
    // The AO options beyond method and samples: the guard band, the second layer, thickness, the AO
    // resolution, adaptive ray tracing and hybrid's rays (a zero byte leaves all of them off).
    const uint8_t options = in.byte();
    const int bands[] = {0, kAoGuardBandAuto, 8, 0};
    s.ao.guard_band = bands[options & 3];
    s.ao.layers = 1 + ((options >> 2) & 1);
    s.ao.thickness = (options & 8) ? 0.5f * s.ao.radius : 0.0f;
    const int resolutions[] = {1, 2, 4, 1};
    s.ao.resolution = resolutions[(options >> 4) & 3];
    if (options & 64) {
        s.ao.target_error = 0.05f;
        s.ao.max_samples = 64;
    }
    s.ao.hybrid_rays = (options & 128) ? 4 : 1;
    // With flags' top bit, five more bytes choose the rest (so inputs written before them keep
    // their meaning): the G-buffer format (compact is deferred only, elsewhere a clear refusal),
    // the lane width of the dispatched kernels (AVX-512 where the CPU and the build have it), the
    // screen-sized or fused resolve, and every AO option again over values that include its
    // range's edges and values outside it (0, negative, NaN, huge), which must be clamped or refused.
    // Every input sets the lane width, so that none inherits the previous input's.
    set_simd_path(cpu_has_avx512() ? SimdPath::Avx512 : SimdPath::Avx2);
    if (flags & 128) extended_settings(in, s);
    s.ambient = vec3(s.pipeline == Pipeline::Forward ? 0.0f : 0.3f);
    s.check_finite = false;  // checked below, so a non-finite value is a finding, not an Error

    Scene scene;
    scene.name = "fuzz";
    scene.materials = palette(in);
    const int lights = in.byte() % 4;
    for (int i = 0; i < lights; ++i) scene.lights.push_back(light(in));
    const uint8_t camera = in.byte();
    if (camera & 1) {
        Camera c;
        const dvec3 eye(in.f32(), in.f32(), in.f32()), target(in.f32(), in.f32(), in.f32());
        const dvec3 forward = target - eye;
        const double length = std::sqrt(forward.x * forward.x + forward.y * forward.y + forward.z * forward.z);
        c.yfov = 0.01f + float(camera >> 1) / 127.0f * 3.1f;
        c.znear = std::pow(10.0f, -float(in.byte() % 8));
        if (std::isfinite(length) && length > 0.0 && finite3(vec3(eye))) {
            c.position = eye;
            c.forward = vec3(forward / length);
            const vec3 side = glm::cross(c.forward, std::abs(c.forward.y) < 0.99f ? vec3(0, 1, 0) : vec3(1, 0, 0));
            c.right = side / std::sqrt(glm::dot(side, side));
            c.up = glm::cross(c.right, c.forward);
            scene.cameras.push_back(c);
        }
    }
    // Triangles: a material byte, then nine raw float32 coordinates each; at most 64.
    for (int t = 0; t < 64 && in.left() >= 37; ++t) {
        const uint32_t material = in.byte() % uint32_t(scene.materials.size());
        std::vector<dvec3> p(3);
        for (dvec3& v : p) v = dvec3(in.f32(), in.f32(), in.f32());
        append_mesh(scene, p, {}, {}, {0, 1, 2}, material, uint32_t(t));
    }
    try {
        scene.validate();
        Frame frame(scene, s);
        frame.render();
        check_frame(frame);
    } catch (const Error&) {
        // A clear refusal: a non-finite position, a zero ray-traced radius, AO in plain forward.
    }
    return 0;
}
