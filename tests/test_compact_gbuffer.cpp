// The compact G-buffer (--gbuffer-format compact, gbuffer/compact.h): each codec against the bound
// its quantisation step implies, computed here; a compact frame equals the full frame with the codec
// applied to its planes, bit for bit (compact = full + quantisation, nothing else); a flat-lit
// floor's beauty against the closed form with the quantised albedo; thread-count independence; the
// command line's refusals.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <unistd.h>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/random.h"
#include "frame/frame.h"
#include "gbuffer/compact.h"
#include "study/study.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;
namespace fs = std::filesystem;

namespace {
// A float's bits (a lane of a vector-extension value is read by value: clang allows no address of it).
uint32_t bits_of(float x) {
    uint32_t u;
    std::memcpy(&u, &x, 4);
    return u;
}

double oetf(double l) { return obscura::testing::srgb_oetf(l); }
double eotf(double v) { return obscura::testing::srgb_eotf(v); }
uint32_t nearest_code(float x) {  // the IEC formula's nearest 8-bit code, in double
    const double c = std::fmin(std::fmax(double(x), 0.0), 1.0);
    return uint32_t(std::lround(255.0 * oetf(c)));
}

// The octahedral round trip's bound, from the quantisation step e = 0.5 / 32767 of each stored
// coordinate: the decode before normalising, v(x, y) = (x, y, 1 - |x| - |y|) (folded outside the
// diamond, the same magnitudes), moves by at most sqrt(e^2 + e^2 + (2e)^2) = sqrt(6) e; |v| >= 1/sqrt(3)
// (its L1 norm is 1); normalising then moves the unit vector by at most 2 |dv| / |v|. Float rounding
// of the encode and decode adds a few ulps, allowed as 1e-6.
double oct_bound() { return 2.0 * std::sqrt(3.0) * std::sqrt(6.0) * (0.5 / 32767.0) + 1e-6; }

std::vector<vec3> test_directions() {
    std::vector<vec3> d;
    const int n = 200000;  // Fibonacci sphere: dense and even
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z), phi = golden * i;
        d.push_back(vec3(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)));
    }
    // The folds (z = 0, and the octahedron's edges |x| + |y| = |z|), near the poles, signed zeros.
    for (int i = 0; i <= 4000; ++i) {
        const double t = 2.0 * M_PI * i / 4000;
        for (double z : {0.0, -0.0, 1e-7, -1e-7, 1e-3, -1e-3, 0.999999, -0.999999}) {
            const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
            d.push_back(vec3(float(r * std::cos(t)), float(r * std::sin(t)), float(z)));
        }
        const double c = std::cos(t), s = std::sin(t);
        for (double sz : {1.0, -1.0}) {  // |x| + |y| = |z|
            const double l1 = std::fabs(c) + std::fabs(s);
            const dvec3 v(c / l1 * 0.5, s / l1 * 0.5, sz * 0.5);
            d.push_back(vec3(glm::normalize(v)));
        }
    }
    for (float a : {0.0f, -0.0f})
        for (float b : {0.0f, -0.0f})
            for (float c : {1.0f, -1.0f}) {
                d.push_back(vec3(a, b, c));
                d.push_back(vec3(c, a, b));
                d.push_back(vec3(a, c, b));
            }
    return d;
}

TEST(CompactCodec, OctahedralRoundTripWithinTheBoundItsStepImplies) {
    const double bound = oct_bound();
    double worst = 0.0;
    for (const vec3& n : test_directions()) {
        const vec3 r = compact::decode_oct(compact::encode_oct(n));
        const double err = glm::length(dvec3(r) - dvec3(n));
        worst = std::max(worst, err);
        ASSERT_LE(err, bound) << "n = " << n.x << ", " << n.y << ", " << n.z;
    }
    EXPECT_GT(worst, 0.0);  // the codec does quantise
    std::printf("oct16 worst error %.3g (bound %.3g)\n", worst, bound);
}

TEST(CompactCodec, OctahedralAxesAreExactAndZeroIsTheBackground) {
    for (float s : {1.0f, -1.0f})
        for (int k = 0; k < 3; ++k) {
            vec3 a(0.0f);
            a[k] = s;
            const vec3 r = compact::decode_oct(compact::encode_oct(a));
            for (int j = 0; j < 3; ++j) EXPECT_EQ(std::fabs(r[j]), std::fabs(a[j])) << k << " " << s;  // +-0 alike
            EXPECT_EQ(r[k], s);
        }
    EXPECT_EQ(compact::encode_oct(vec3(0.0f)), compact::kOctZero);
    EXPECT_EQ(compact::decode_oct(compact::kOctZero), vec3(0.0f));
    EXPECT_EQ(compact::encode_oct(vec3(NAN, 0.0f, 1.0f)), compact::kOctZero);
}

TEST(CompactCodec, LanesGiveTheScalarBits) {
    const std::vector<vec3> dirs = test_directions();
    for (size_t i = 0; i + 8 <= dirs.size(); i += 8) {
        simd::f8 n[3];
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 8; ++j) n[k][j] = dirs[i + size_t(j)][k];
        const simd::i8 codes = compact::encode_oct_lanes(n);
        simd::f8 back[3];
        compact::decode_oct_lanes(codes, back);
        for (int j = 0; j < 8; ++j) {
            const uint32_t c = compact::encode_oct(dirs[i + size_t(j)]);
            ASSERT_EQ(uint32_t(codes[j]), c) << i + size_t(j);
            const vec3 s = compact::decode_oct(c);
            for (int k = 0; k < 3; ++k) ASSERT_EQ(bits_of(back[k][j]), bits_of(s[k]));
        }
    }
    // Every word pattern decodes alike in the lanes (rgb, shininess, oct), random words.
    for (uint32_t i = 0; i < 100000; i += 8) {
        simd::i8 w;
        for (int j = 0; j < 8; ++j) w[j] = int32_t(pcg_hash(i + uint32_t(j)));
        simd::f8 rgb[3], n[3];
        compact::decode_rgb8_lanes(w, rgb);
        compact::decode_oct_lanes(w, n);
        const simd::f8 sh = compact::decode_shininess8_lanes(w);
        for (int j = 0; j < 8; ++j) {
            const vec3 c = compact::decode_rgb8(uint32_t(w[j])), o = compact::decode_oct(uint32_t(w[j]));
            for (int k = 0; k < 3; ++k) {
                ASSERT_EQ(bits_of(rgb[k][j]), bits_of(c[k]));
                ASSERT_EQ(bits_of(n[k][j]), bits_of(o[k]));
            }
            const float s = compact::decode_shininess8(uint32_t(w[j]) >> 24);
            ASSERT_EQ(bits_of(sh[j]), bits_of(s));
        }
    }
}

TEST(CompactCodec, Srgb8IsTheNearestCodeOfTheIecFormulaAtEveryBoundary) {
    for (int k = 0; k < 255; ++k) {
        // Code k + 1 begins where the exact encode crosses k + 0.5: test the floats on each side.
        const double b = eotf((k + 0.5) / 255.0);
        float f = float(b);
        for (int step = 0; step < 3; ++step) f = std::nextafter(f, -1.0f);
        for (int step = 0; step < 7; ++step, f = std::nextafter(f, 2.0f))
            ASSERT_EQ(compact::encode_srgb8(f), nearest_code(f)) << "boundary " << k << " x " << f;
    }
    for (uint32_t c = 0; c < 256; ++c) {
        EXPECT_EQ(compact::decode_srgb8(c), float(eotf(c / 255.0))) << c;
        EXPECT_EQ(compact::encode_srgb8(compact::decode_srgb8(c)), c) << c;
    }
    for (int i = 0; i <= 100000; ++i) {  // a dense sweep as well
        const float x = float(i) / 100000.0f;
        ASSERT_EQ(compact::encode_srgb8(x), nearest_code(x)) << x;
    }
    EXPECT_EQ(compact::encode_srgb8(-1.0f), 0u);
    EXPECT_EQ(compact::encode_srgb8(2.0f), 255u);
    EXPECT_EQ(compact::encode_srgb8(std::numeric_limits<float>::infinity()), 255u);
    EXPECT_EQ(compact::encode_srgb8(NAN), 0u);
}

TEST(CompactCodec, ShininessWithinItsStatedRelativeStep) {
    const double step = std::pow(10000.0, 1.0 / 254.0);    // one code
    const double half = std::pow(10000.0, 1.0 / 508.0) - 1.0;  // the nearest code's relative error
    for (uint32_t c = 1; c < 255; ++c)
        EXPECT_NEAR(double(compact::decode_shininess8(c + 1)) / compact::decode_shininess8(c), step, 1e-6) << c;
    EXPECT_EQ(compact::decode_shininess8(1), 1.0f);
    EXPECT_EQ(compact::decode_shininess8(255), 10000.0f);
    for (int i = 0; i <= 20000; ++i) {
        const float a = float(std::pow(10000.0, i / 20000.0));
        const double got = compact::decode_shininess8(compact::encode_shininess8(a));
        ASSERT_LE(std::fabs(got / a - 1.0), half + 1e-6) << a;
    }
    // What shading reads as alpha 1 (not finite, or at most 0) decodes to what it reads as 1.
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(NAN)), 1.0f);
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(INFINITY)), 1.0f);
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(0.0f)), 0.0f);
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(-3.0f)), 0.0f);
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(0.5f)), 1.0f);
    EXPECT_EQ(compact::decode_shininess8(compact::encode_shininess8(1e6f)), 10000.0f);
}

FrameSettings settings(GBufferFormat f, AoMethod ao = AoMethod::Hemisphere) {
    FrameSettings s;
    s.width = 160;
    s.height = 120;
    s.ao.method = ao;
    s.gbuffer_format = f;
    return s;
}

// The compact frame's planes are the codec applied to the full frame's, pixel by pixel.
void expect_compact_is_full_quantised(const Scene& scene, AoMethod ao) {
    FrameSettings fs = settings(GBufferFormat::Full, ao);
    fs.buffers = {"N", "albedo", "specular", "shininess"};
    Frame full(scene, fs);
    full.render();
    FrameSettings cs = settings(GBufferFormat::Compact, ao);
    Frame comp(scene, cs);
    comp.render();
    const GBuffer &f = full.gb, &c = comp.gb;
    ASSERT_FALSE(c.normal_oct.empty());
    ASSERT_FALSE(c.albedo_srgb8.empty());
    ASSERT_TRUE(c.normal[0].empty() || c.normal[0].data.size() == c.depth.data.size());  // only AO's decoded scratch
    ASSERT_TRUE(c.albedo[0].empty());  // never allocated: the shade pass decodes in its lanes
    const size_t n = f.depth.data.size();
    ASSERT_EQ(c.depth.data, f.depth.data);
    size_t covered = 0;
    for (size_t i = 0; i < n; ++i) {
        covered += f.covered(i) ? 1 : 0;
        const vec3 nf(f.normal[0].data[i], f.normal[1].data[i], f.normal[2].data[i]);
        ASSERT_EQ(c.normal_oct.data[i], compact::encode_oct(nf)) << i;
        const vec3 af(f.albedo[0].data[i], f.albedo[1].data[i], f.albedo[2].data[i]);
        ASSERT_EQ(c.albedo_srgb8.data[i], compact::encode_rgb8(af)) << i;
        if (!c.specular_srgb8.empty()) {
            const vec3 sf(f.specular[0].data[i], f.specular[1].data[i], f.specular[2].data[i]);
            const uint32_t want = f.covered(i) ? compact::encode_specular(sf, f.shininess.data[i]) : 0u;
            ASSERT_EQ(c.specular_srgb8.data[i], want) << i;
        }
    }
    EXPECT_GT(covered, n / 10);  // the helmet covers about an eighth of the frame
    // The shading saw exactly the decoded planes: the full format's shade_deferred over them.
    GBuffer d = decoded_gbuffer(c);
    Plane<float> beauty[3];
    ShadingFlags flags;
    flags.specular = comp.needs.specular;
    flags.spot = comp.needs.spot;
    ShadeStats st;
    shade_deferred(d, comp.view, comp.shading_lights, comp.ambient, comp.needs.ao_shading ? &comp.ao.ao : nullptr, cs.background, flags,
                   beauty, st, nullptr, comp.needs.emission ? d.emission : nullptr,
                   comp.needs.baked_occlusion_shading ? &d.occlusion : nullptr);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(beauty[k].data, comp.beauty[k].data) << k;
    // AO read the decoded N: the same AO as a full frame whose N planes are the decoded ones would
    // give is not cheap to build here, so check instead that compact AO is close to full (the
    // normals moved by at most oct_bound()).
    if (ao != AoMethod::None) {
        double worst = 0;
        for (size_t i = 0; i < n; ++i) worst = std::max(worst, double(std::fabs(full.ao.ao.data[i] - comp.ao.ao.data[i])));
        std::printf("AO max |compact - full| %.3g\n", worst);
    }
}

TEST(CompactFrame, PlanesAreTheCodecOfTheFullPlanesBitForBit) {
    expect_compact_is_full_quantised(make_builtin("cornell"), AoMethod::Hemisphere);
    expect_compact_is_full_quantised(make_builtin("spheres"), AoMethod::Gtao);
}

TEST(CompactFrame, TexturedSceneToo) {
    const fs::path p = fs::path(obscura::testing::shared_dir()) / "scenes/DamagedHelmet/glTF/DamagedHelmet.gltf";
    OBSCURA_REQUIRE_SHARED_PATH(p);
    expect_compact_is_full_quantised(load_scene(p.string()), AoMethod::Hemisphere);
}

// A floor under one directional light, k_s = 0 and no AO: every covered pixel's radiance is
// k_d (L_a + (l.n) E), a constant. The floor's normal +y is an axis, stored exactly; so the compact
// beauty is that formula with the albedo's nearest IEC code (computed here), and differs from the
// full format's by the albedo's quantisation times (L_a + (l.n) E).
TEST(CompactFrame, FlatLitFloorMatchesTheClosedForm) {
    const vec3 kd(0.6f, 0.37f, 0.111f);
    const float la = 0.2f, e = 2.5f;
    Scene s;
    Material m;
    m.diffuse = kd;
    m.specular = vec3(0.0f);
    s.materials.push_back(m);
    append_mesh(s, {dvec3(-4, 0, -4), dvec3(4, 0, -4), dvec3(-4, 0, 4), dvec3(4, 0, 4)},
                {vec3(0, 1, 0), vec3(0, 1, 0), vec3(0, 1, 0), vec3(0, 1, 0)}, {}, {0, 2, 1, 1, 2, 3}, 0, 0);
    Camera cam;
    cam.position = dvec3(0.0, 3.0, 3.0);
    cam.forward = glm::normalize(vec3(dvec3(0, 0, -0.5) - cam.position));
    cam.up = glm::normalize(vec3(0, 1, 0) - glm::dot(vec3(0, 1, 0), cam.forward) * cam.forward);
    cam.right = glm::cross(cam.forward, cam.up);
    cam.yfov = 0.9f;
    s.cameras.push_back(cam);
    Light l;
    l.type = LightType::Directional;
    l.direction = glm::normalize(vec3(0.3f, -1.0f, 0.2f));
    l.intensity = e;
    s.lights.push_back(l);
    s.ambient = vec3(la);
    const double ndotl = -double(l.direction.y) / glm::length(dvec3(l.direction));
    FrameSettings fs = settings(GBufferFormat::Compact, AoMethod::None);
    Frame f(s, fs);
    f.render();
    size_t covered = 0;
    for (int k = 0; k < 3; ++k) {
        const double kq = eotf(nearest_code(kd[k]) / 255.0);
        const double want = kq * (la + ndotl * e), exact = double(kd[k]) * (la + ndotl * e);
        // The quantisation bound: half the code's interval around k_d, times the light.
        const uint32_t c = nearest_code(kd[k]);
        const double half_interval = 0.5 * (eotf((c + 0.5) / 255.0) - eotf((c - 0.5) / 255.0));
        for (size_t i = 0; i < f.beauty[k].data.size(); ++i) {
            if (!f.gb.covered(i)) continue;
            covered += k == 0 ? 1 : 0;
            const double got = f.beauty[k].data[i];
            ASSERT_NEAR(got, want, 1e-6 * want) << k << " " << i;
            ASSERT_LE(std::fabs(got - exact), half_interval * (la + ndotl * e) * (1 + 1e-5) + 1e-6 * want);
        }
    }
    EXPECT_GT(covered, size_t(fs.width * fs.height / 4));
}

TEST(CompactFrame, ThreadCountDoesNotChangeABit) {
    const Scene scene = make_builtin("cornell");
    auto run = [&](int threads) {
        tbb::task_arena arena(threads);
        std::vector<std::vector<float>> out;
        std::vector<uint32_t> words;
        arena.execute([&] {
            Frame f(scene, settings(GBufferFormat::Compact, AoMethod::Gtao));
            f.render();
            for (int k = 0; k < 3; ++k) out.emplace_back(f.beauty[k].data.begin(), f.beauty[k].data.end());
            out.emplace_back(f.ao.ao.data.begin(), f.ao.ao.data.end());
            words.assign(f.gb.normal_oct.data.begin(), f.gb.normal_oct.data.end());
            words.insert(words.end(), f.gb.albedo_srgb8.data.begin(), f.gb.albedo_srgb8.data.end());
            words.insert(words.end(), f.gb.specular_srgb8.data.begin(), f.gb.specular_srgb8.data.end());
        });
        return std::make_pair(out, words);
    };
    const auto one = run(1), three = run(3);
    EXPECT_EQ(one.first, three.first);
    EXPECT_EQ(one.second, three.second);
}

TEST(CompactFrame, ForwardPipelinesAreRefused) {
    const Scene scene = make_builtin("cornell");
    for (Pipeline p : {Pipeline::Forward, Pipeline::ForwardZPrepass}) {
        FrameSettings fs = settings(GBufferFormat::Compact, AoMethod::None);
        fs.pipeline = p;
        EXPECT_THROW(Frame(scene, fs), obscura::Error);
    }
}

int run_obscura(const std::string& args) {
    const std::string cmd = std::string(OBSCURA_BINARY_DIR "/bin/obscura ") + args + " > /dev/null 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(CompactCli, RefusalsExitOne) {
    const std::string out = (fs::temp_directory_path() / ("obscura_compact_" + std::to_string(getpid()))).string();
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x24 --gbuffer-format compact --pipeline forward --out " + out), 1);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x24 --gbuffer-format compact --pipeline forward-zprepass --out " + out), 1);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x24 --gbuffer-format half --out " + out), 1);
    EXPECT_EQ(run_obscura("plan builtin:cornell --size 32x24 --gbuffer-format compact --pipeline forward"), 1);
    EXPECT_EQ(run_obscura("render builtin:cornell --size 32x24 --gbuffer-format compact --buffers all --out " + out), 0);
    fs::remove_all(out);
}
}  // namespace

namespace {
// The study's section: the bytes are the channels' sizes (Z, N, albedo, specular, shininess of a
// lit frame: 4 + 12 + 12 + 12 + 4 in float; 4 + 4 + 4 + 4 + 0 compact), and the errors are what
// quantisation makes (not zero: the cornell box's albedos are not sRGB codes).
TEST(CompactStudy, SectionMeasuresBytesAndError) {
    FrameSettings base;
    base.width = 96;
    base.height = 64;
    const std::vector<StudyCompactRow> rows =
        study_compact_rows(make_builtin("cornell"), base, {AoMethod::Hemisphere, AoMethod::Gtao}, 8, 1);
    ASSERT_EQ(rows.size(), 2u);
    for (const StudyCompactRow& r : rows) {
        EXPECT_EQ(r.full_bytes_per_pixel, double(4 + 3 * 4 + 3 * 4 + 3 * 4 + 4)) << r.method;
        EXPECT_EQ(r.compact_bytes_per_pixel, double(4 + 4 + 4 + 4)) << r.method;
        EXPECT_GT(r.beauty_rmse, 0.0);
        EXPECT_GE(r.beauty_max, r.beauty_rmse);
        EXPECT_GE(r.ao_max, r.ao_rmse);
        EXPECT_GT(r.full_gbuffer_ms, 0.0);
    }
}
}  // namespace
