// The runtime-dispatched lane widths: the AVX-512 path (16 lanes, core/simd_wide.h) gives every
// plane the bits of the AVX2 path (8 lanes, core/simd.h), on the frames where they could differ
// (many lights, spot cone edges, specular powers across [1, 10000], lights at the shaded point,
// zero normals, widths that are not multiples of 16, tiled and clustered culling); and the 16-lane
// vocabulary's operations against the scalar expressions they stand for. Where the CPU lacks
// AVX-512 the tests that need it skip, saying what is missing.
#include <sys/wait.h>
#include <unistd.h>
#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "core/simd_wide.h"
#include "frame/frame.h"
#include "golden/golden_frames.h"
#include "report/report.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;

namespace {
// x / y as IEEE defines it for y = 0 (inf or NaN): the scalar reference of the lanes' division.
// The sanitizer build traps float division by zero, which this test exercises on purpose.
#if defined(__clang__)
__attribute__((no_sanitize("float-divide-by-zero")))
#endif
float ieee_divide(float x, float y) {
    return x / y;
}

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// OBSCURA_SIMD=avx2 keeps the process off the AVX-512 path, as a CPU without it would (the way to
// see this skip on a machine that has AVX-512).
std::string avx512_excluded_reason() {
    if (!cpu_has_avx512()) return avx512_unavailable_reason();
    const char* env = std::getenv("OBSCURA_SIMD");
    return env && std::string(env) == "avx2" ? "OBSCURA_SIMD=avx2 keeps this process off the AVX-512 path" : "";
}
#define SKIP_WITHOUT_AVX512()                                                                      \
    do {                                                                                           \
        if (const std::string why = avx512_excluded_reason(); !why.empty())                       \
            OBSCURA_SKIP_FOR_LACK_OF("AVX-512", "the AVX-512 path cannot run here: " << why);      \
    } while (0)

uint32_t bits(float x) {
    uint32_t u;
    std::memcpy(&u, &x, 4);
    return u;
}
uint64_t bits(double x) {
    uint64_t u;
    std::memcpy(&u, &x, 8);
    return u;
}

// Restores the process's path when a test that forces one ends.
struct PathGuard {
    SimdPath saved = simd_path();
    ~PathGuard() { set_simd_path(saved); }
};

// ---- the 16-lane operations, one function per group, called only where the CPU has AVX-512 ----
struct WideOut {
    float add[16], sub[16], mul[16], div[16], sqrt[16], fma[16], min[16], max[16], clamp[16], clamp01[16];
    float select[16], keep[16], to_float[16], narrow[16], gather[16], load_n[16];
    int32_t to_int[16];
    double widen[16], widen_int[16], round[16], max_d[16], fma_d[16];
    uint32_t movemask = 0, lane_mask_back = 0, any_of_zero = 1;
    float store_n[16];
};
#if OBSCURA_HAVE_AVX512
OBSCURA_AVX512_BEGIN
void wide_ops(const float* a, const float* b, const float* c, const int32_t* ints, const double* da, const double* db,
              const float* table, WideOut& o) {
    using namespace simd::avx512;
    const f16 x = load(a), y = load(b), z = load(c);
    store(o.add, x + y);
    store(o.sub, x - y);
    store(o.mul, x * y);
    store(o.div, x / y);
    store(o.sqrt, sqrt(x));
    store(o.fma, fma(x, y, z));
    store(o.min, min(x, y));
    store(o.max, max(x, y));
    store(o.clamp, clamp(x, -1.5f, 2.0f));
    store(o.clamp01, clamp01(x));
    const m16 m = x < y;
    store(o.select, select(m, x, y));
    store(o.keep, keep(m, x));
    o.movemask = movemask(m);
    o.lane_mask_back = movemask(lane_mask(0xa5c3u));
    o.any_of_zero = any(lane_mask(0)) ? 1 : 0;
    const i16 iv = load(ints);
    store(o.to_float, to_float(iv));
    store(o.to_int, to_int(load(c)));  // c holds values int() is defined on
    d8 lo, hi;
    widen(x, lo, hi);
    store(o.widen, lo);
    store(o.widen + 8, hi);
    widen(iv, lo, hi);
    store(o.widen_int, lo);
    store(o.widen_int + 8, hi);
    const d8 dlo = load(da), dhi = load(da + 8);
    store(o.narrow, narrow(dlo, dhi));
    store(o.round, round_nearest(dlo));
    store(o.round + 8, round_nearest(dhi));
    store(o.max_d, max(dlo, load(db)));
    store(o.max_d + 8, max(dhi, load(db + 8)));
    store(o.fma_d, fma(dlo, load(db), dhi));
    store(o.fma_d + 8, fma(dhi, 0.75, -3.0));
    // Lanes with an even index gather table[ints & 15], odd ones take the fallback.
    store(o.gather, gather_masked(table, iv & 15, lane_mask(0x5555u), -7.0f));
    store(o.load_n, load_n(a, 11, 42.0f));
    for (float& v : o.store_n) v = -1.0f;
    store_n(o.store_n, 5, x);
}
OBSCURA_AVX512_END
#endif

// ---- frames --------------------------------------------------------------------------------------
void add_quad(Scene& scene, dvec3 o, dvec3 u, dvec3 v, std::vector<vec3> normals, uint32_t material) {
    append_mesh(scene, {o, o + u, o + u + v, o + v}, std::move(normals), {}, {0, 1, 2, 0, 2, 3}, material, 0);
}

// A floor of quads with specular powers from 1 to 10000 (one with zero vertex normals), a wall,
// and lights that reach the shaded point exactly, sit on the floor, cut it with hard and soft spot
// cones, or come from every side; the camera sees sky too.
Scene hard_scene() {
    Scene s;
    const float powers[] = {1.0f, 1.5f, 7.0f, 64.0f, 333.0f, 2048.0f, 9999.0f, 10000.0f};
    for (int i = 0; i < 8; ++i) {
        Material m;
        m.diffuse = vec3(0.2f + 0.1f * float(i), 0.7f, 0.9f - 0.1f * float(i));
        m.specular = vec3(0.9f, 0.5f, 0.25f);
        m.shininess = powers[i];
        s.materials.push_back(m);
    }
    for (int i = 0; i < 8; ++i)
        for (int k = 0; k < 4; ++k) {
            const dvec3 o(-2.0 + 0.5 * i, 0.0, -2.0 + 1.0 * k);
            std::vector<vec3> n;
            if (i == 3 && k == 1) n = {vec3(0.0f), vec3(0.0f), vec3(0.0f), vec3(0.0f)};  // zero normals
            add_quad(s, o, dvec3(0.5, 0.0, 0.0), dvec3(0.0, 0.01 * k, 1.0), n, uint32_t((i + k) % 8));
        }
    add_quad(s, dvec3(-2.0, 0.0, -2.0), dvec3(4.0, 0.0, 0.0), dvec3(0.0, 2.0, 0.0), {}, 5);
    Camera c;
    c.position = dvec3(0.3, 1.2, 3.5);
    c.forward = glm::normalize(vec3(dvec3(0.0, 0.3, 0.0) - c.position));
    c.right = glm::normalize(glm::cross(c.forward, vec3(0, 1, 0)));
    c.up = glm::cross(c.right, c.forward);
    c.yfov = 1.2f;
    c.znear = 0.01f;
    s.cameras.push_back(c);
    auto point = [](dvec3 p, float intensity, float range) {
        Light l;
        l.position = p;
        l.intensity = intensity;
        l.range = range;
        return l;
    };
    s.lights.push_back(point(dvec3(-2.0, 0.0, -2.0), 3.0f, 0.0f));    // at a floor vertex: the shaded point
    s.lights.push_back(point(dvec3(0.25, 0.0, 0.5), 2.0f, 1.5f));     // on the floor, ranged
    s.lights.push_back(point(dvec3(0.0, 1e-6, 0.0), 1e6f, 0.0f));     // a hair above it, very bright
    s.lights.push_back(point(dvec3(1.0, 3.0, 1.0), 1e30f, 0.0f));     // capped radiance
    for (int i = 0; i < 6; ++i) {
        Light spot = point(dvec3(-1.5 + 0.6 * i, 1.0 + 0.1 * i, -0.5 + 0.2 * i), 4.0f, i % 2 ? 4.0f : 0.0f);
        spot.type = LightType::Spot;
        spot.direction = glm::normalize(vec3(0.1f * float(i - 3), -1.0f, 0.05f * float(i)));
        spot.outer_cone = 0.2f + 0.1f * float(i);
        spot.inner_cone = i % 3 == 0 ? spot.outer_cone : 0.5f * spot.outer_cone;  // hard and soft edges
        s.lights.push_back(spot);
    }
    Light sun;
    sun.type = LightType::Directional;
    sun.direction = vec3(-0.3f, -1.0f, -0.2f);
    sun.intensity = 0.7f;
    s.lights.push_back(sun);
    Light below = sun;
    below.direction = vec3(0.0f, 1.0f, 0.0f);  // lights the floor from below only
    s.lights.push_back(below);
    return s;
}

struct Config {
    const char* scene;  // "hard" or a builtin spec
    int width, height, extra_lights;
    LightCulling culling;
    AoMethod ao;
    GBufferFormat format = GBufferFormat::Full;
};

std::string describe(const Config& c) {
    return std::string(c.scene) + " " + std::to_string(c.width) + "x" + std::to_string(c.height) + " +" +
           std::to_string(c.extra_lights) + " lights, culling " + light_culling_name(c.culling) + ", AO " +
           ao_method_name(c.ao) + (c.format == GBufferFormat::Compact ? ", compact G-buffer" : "");
}

std::unique_ptr<Frame> render(const Scene& scene, const Config& c, SimdPath path) {
    set_simd_path(path);
    FrameSettings s;
    s.width = c.width;
    s.height = c.height;
    s.buffers = {"all"};
    s.check_finite = true;
    s.ao.method = c.ao;
    s.ao.samples = 8;
    s.ao.radius = 0.5f;
    s.light_culling = c.culling;
    s.extra_lights = c.extra_lights;
    s.gbuffer_format = c.format;
    auto f = std::make_unique<Frame>(scene, s);
    f->render();
    return f;
}

// Every live plane of a and b, byte for byte; the number of planes compared.
size_t expect_same_planes(const Frame& a, const Frame& b, const std::string& what) {
    const std::vector<golden::PlaneBytes> pa = golden::live_planes(a), pb = golden::live_planes(b);
    EXPECT_EQ(pa.size(), pb.size()) << what;
    if (pa.size() != pb.size()) return 0;
    for (size_t i = 0; i < pa.size(); ++i) {
        EXPECT_EQ(pa[i].name, pb[i].name) << what;
        EXPECT_EQ(pa[i].bytes, pb[i].bytes) << what << ": " << pa[i].name;
        if (pa[i].bytes == pb[i].bytes) {
            EXPECT_EQ(std::memcmp(pa[i].data, pb[i].data, pa[i].bytes), 0) << what << ": plane " << pa[i].name << " differs";
        }
    }
    return pa.size();
}

// Pixels the deferred shading pass shaded (its counter), so a comparison of two background-only
// frames cannot pass for one of shading.
uint64_t shaded_pixels(const Frame& f) {
    uint64_t n = 0;
    for (const PassStats& p : f.graph.stats())
        if (auto it = p.counters.find("fragments_shaded"); it != p.counters.end()) n += it->second.integer;
    return n;
}
}  // namespace

TEST(SimdDispatch, PathIsReportedAndForcible) {
    PathGuard guard;
    EXPECT_EQ(std::string(simd_path_name(SimdPath::Avx2)), "avx2");
    EXPECT_EQ(std::string(simd_path_name(SimdPath::Avx512)), "avx512");
    set_simd_path(SimdPath::Avx2);
    EXPECT_EQ(simd_path(), SimdPath::Avx2);
    if (cpu_has_avx512()) {
        EXPECT_TRUE(avx512_unavailable_reason().empty());
        set_simd_path(SimdPath::Avx512);
        EXPECT_EQ(simd_path(), SimdPath::Avx512);
    } else {
        EXPECT_FALSE(avx512_unavailable_reason().empty());
        EXPECT_THROW(set_simd_path(SimdPath::Avx512), Error);
        EXPECT_EQ(simd_path(), SimdPath::Avx2);
    }
    // stats.json says which path shaded the frame.
    Scene scene = load_scene("builtin:cornell");
    FrameSettings s;
    s.width = 40;
    s.height = 30;
    Frame f(scene, s);
    f.render();
    EXPECT_EQ(frame_stats(f, 1, 0.0)["simd"], simd_path_name(simd_path()));
}

TEST(SimdDispatch, WideVocabularyMatchesScalarExpressions) {
    SKIP_WITHOUT_AVX512();
#if OBSCURA_HAVE_AVX512
    const float a[16] = {1.5f, -0.0f, 0.0f, 3e38f, 1e-40f, -2.25f, kNaN, kInf, 7.0f, -kInf, 0.1f, 2.0f, 1e-30f, 5.0f, -1.0f, 0.999f};
    const float b[16] = {0.0f, 0.0f, -0.0f, 3e38f, 1e-39f, -2.25f, 1.0f, kInf, kNaN, 2.0f, 0.3f, -0.5f, 1e30f, 1e-3f, -1.0f, 1.0f};
    const float c[16] = {0.5f, -3.7f, 100.9f, -1e9f, 0.0f, -0.0f, 12345.6f, -2.5f, 2.5f, 7.99f, -7.99f, 1.0f, 65535.5f, -65535.5f, 3.0f, 0.49f};
    const int32_t ints[16] = {0, 1, -1, 16777217, -16777217, 2147483647, -2147483647 - 1, 100, 15, 31, 7, 8, 9, 10, 11, 12};
    const double da[16] = {0.5, 1.5, 2.5, -0.5, -1.5, 1e300, 1e-320, -0.0, 3.4028235677973366e38, 1.0000000596046448,
                           0.1, -2.0000001, 1e-46, std::nan(""), 4503599627370495.5, -7.5};
    const double db[16] = {1.0, std::nan(""), -0.0, 0.0, -1.0, 2.0, 3.0, 4.0, 0.5, 0.25, 0.125, -8.0, 1e10, 1.0, 0.0, -7.5};
    float table[16];
    for (int i = 0; i < 16; ++i) table[i] = 0.25f * float(i) - 1.0f;
    WideOut o;
    wide_ops(a, b, c, ints, da, db, table, o);
    auto same = [](float x, float y) { return bits(x) == bits(y); };
    for (int l = 0; l < 16; ++l) {
        const float x = a[l], y = b[l], z = c[l];
        EXPECT_TRUE(same(o.add[l], x + y)) << "lane " << l;
        EXPECT_TRUE(same(o.sub[l], x - y)) << "lane " << l;
        EXPECT_TRUE(same(o.mul[l], x * y)) << "lane " << l;
        EXPECT_TRUE(same(o.div[l], ieee_divide(x, y))) << "lane " << l;
        EXPECT_TRUE(same(o.sqrt[l], std::sqrt(x))) << "lane " << l;
        EXPECT_TRUE(same(o.fma[l], std::fma(x, y, z))) << "lane " << l;
        EXPECT_TRUE(same(o.min[l], x < y ? x : y)) << "lane " << l;
        EXPECT_TRUE(same(o.max[l], x > y ? x : y)) << "lane " << l;
        EXPECT_TRUE(same(o.clamp[l], x < -1.5f ? -1.5f : (2.0f < x ? 2.0f : x))) << "lane " << l;
        const float m0 = x > 0.0f ? x : 0.0f;
        EXPECT_TRUE(same(o.clamp01[l], m0 < 1.0f ? m0 : 1.0f)) << "lane " << l;
        EXPECT_TRUE(same(o.select[l], x < y ? x : y)) << "lane " << l;
        EXPECT_TRUE(same(o.keep[l], x < y ? x : 0.0f)) << "lane " << l;
        EXPECT_EQ((o.movemask >> l) & 1u, x < y ? 1u : 0u) << "lane " << l;
        EXPECT_TRUE(same(o.to_float[l], float(ints[l]))) << "lane " << l;
        EXPECT_EQ(o.to_int[l], int32_t(z)) << "lane " << l;
        EXPECT_EQ(bits(o.widen[l]), bits(double(x))) << "lane " << l;
        EXPECT_EQ(bits(o.widen_int[l]), bits(double(ints[l]))) << "lane " << l;
        EXPECT_TRUE(same(o.narrow[l], float(da[l]))) << "lane " << l;
        EXPECT_EQ(bits(o.round[l]), bits(std::nearbyint(da[l]))) << "lane " << l;
        const double lo = l < 8 ? da[l] : da[l], other = db[l];
        EXPECT_EQ(bits(o.max_d[l]), bits(lo > other ? lo : other)) << "lane " << l;
        const double fd = l < 8 ? std::fma(da[l], db[l], da[l + 8]) : std::fma(da[l], 0.75, -3.0);
        EXPECT_EQ(bits(o.fma_d[l]), bits(fd)) << "lane " << l;
        EXPECT_TRUE(same(o.gather[l], l % 2 == 0 ? table[ints[l] & 15] : -7.0f)) << "lane " << l;
        EXPECT_TRUE(same(o.load_n[l], l < 11 ? a[l] : 42.0f)) << "lane " << l;
        EXPECT_TRUE(same(o.store_n[l], l < 5 ? a[l] : -1.0f)) << "lane " << l;
    }
    EXPECT_EQ(o.lane_mask_back, 0xa5c3u);
    EXPECT_EQ(o.any_of_zero, 0u);
#endif
}

// The AVX-512 deferred shading pass against the AVX2 one: every plane of every frame, bit for bit.
TEST(SimdDispatch, Avx512FramesEqualAvx2FramesBitForBit) {
    SKIP_WITHOUT_AVX512();
    PathGuard guard;
    const Scene hard = hard_scene();
    Scene spheres = load_scene("builtin:spheres?n=10&seg=16");
    for (size_t i = 0; i < spheres.materials.size(); ++i) {  // specular powers across [1, 10000]
        const float powers[] = {1.0f, 3.0f, 50.0f, 800.0f, 10000.0f};
        spheres.materials[i].specular = vec3(0.6f);
        spheres.materials[i].shininess = powers[i % 5];
    }
    const Config configs[] = {
        {"hard", 100, 70, 0, LightCulling::None, AoMethod::Hemisphere},
        {"hard", 333, 77, 40, LightCulling::Tiled, AoMethod::Gtao},       // 333 = 20 x 16 + 13
        {"hard", 203, 61, 40, LightCulling::Clustered, AoMethod::Ssdo},   // SSDO's emission-like planes
        {"hard", 17, 9, 5, LightCulling::None, AoMethod::None},           // one full batch and a 1-pixel tail
        {"spheres", 250, 141, 256, LightCulling::None, AoMethod::None},
        {"spheres", 250, 141, 256, LightCulling::Tiled, AoMethod::Hemisphere},
        {"spheres", 250, 141, 256, LightCulling::Clustered, AoMethod::None},
        // The compact G-buffer's words decoded into the lanes, 8 at a time, for either width.
        {"hard", 333, 77, 40, LightCulling::Tiled, AoMethod::Gtao, GBufferFormat::Compact},
        {"spheres", 250, 141, 256, LightCulling::None, AoMethod::Hemisphere, GBufferFormat::Compact},
    };
    size_t planes = 0, lit = 0;
    for (const Config& c : configs) {
        const Scene& scene = std::string(c.scene) == "hard" ? hard : spheres;
        const std::unique_ptr<Frame> narrow = render(scene, c, SimdPath::Avx2);
        const std::unique_ptr<Frame> wide = render(scene, c, SimdPath::Avx512);
        planes += expect_same_planes(*narrow, *wide, describe(c));
        lit += shaded_pixels(*wide);
        EXPECT_EQ(shaded_pixels(*narrow), shaded_pixels(*wide)) << describe(c);
    }
    EXPECT_GT(planes, 7u * 10u);  // the G-buffer channels, AO and beauty of every frame
    EXPECT_GT(lit, 20000u);       // shading ran on most pixels, not only the background
}

// The wide path is as deterministic as the narrow one: the same bits on 1 and 3 threads.
TEST(SimdDispatch, Avx512IsThreadCountInvariant) {
    SKIP_WITHOUT_AVX512();
    PathGuard guard;
    const Scene hard = hard_scene();
    const Config c{"hard", 333, 201, 64, LightCulling::Tiled, AoMethod::Hemisphere};
    std::unique_ptr<Frame> one, three;
    tbb::task_arena(1).execute([&] { one = render(hard, c, SimdPath::Avx512); });
    tbb::task_arena(3).execute([&] { three = render(hard, c, SimdPath::Avx512); });
    expect_same_planes(*one, *three, describe(c) + ", 1 against 3 threads");
}

// The command line reads OBSCURA_SIMD: a bad value is an error (exit 2) naming the variable, and a
// forced path is what stats.json reports.
TEST(SimdDispatch, CommandLineTakesTheEnvironmentOverride) {
    const std::string obscura = OBSCURA_BINARY_DIR "/bin/obscura";
    ASSERT_TRUE(std::filesystem::exists(obscura)) << obscura << " is not built";
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("obscura_test_simd_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    auto run = [&](const std::string& simd) {
        const std::string cmd = "OBSCURA_SIMD=" + simd + " '" + obscura + "' render builtin:cornell --size 40x30 --out '" +
                                dir.string() + "' > '" + (dir / "log").string() + "' 2>&1";
        const int status = std::system(cmd.c_str());
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    };
    auto read = [](const std::filesystem::path& p) {
        std::ifstream f(p);
        std::stringstream ss;
        ss << f.rdbuf();
        return ss.str();
    };
    EXPECT_EQ(run("sse2"), 2);
    EXPECT_NE(read(dir / "log").find("OBSCURA_SIMD must be avx2 or avx512, not 'sse2'"), std::string::npos) << read(dir / "log");
    ASSERT_EQ(run("avx2"), 0) << read(dir / "log");
    EXPECT_EQ(nlohmann::json::parse(read(dir / "stats.json"))["simd"], "avx2");
    if (cpu_has_avx512()) {
        ASSERT_EQ(run("avx512"), 0) << read(dir / "log");
        EXPECT_EQ(nlohmann::json::parse(read(dir / "stats.json"))["simd"], "avx512");
    } else {
        EXPECT_EQ(run("avx512"), 2);
        EXPECT_NE(read(dir / "log").find(avx512_unavailable_reason()), std::string::npos) << read(dir / "log");
    }
    std::filesystem::remove_all(dir);
}
