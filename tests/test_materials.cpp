// Materials and mesh attributes of real and generated glTF files: the texture coordinates survive
// loading, and what the material's inputs say reaches the G-buffer per pixel. Every expected value
// is computed here from the glTF spec (the sRGB curve, the metallic-roughness mapping written
// out again, box filters of the test's own texels), not by calling the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <fstream>

#include "core/image_io.h"
#include "frame/frame.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;

namespace {
// Mean and variance of each albedo component over the covered pixels.
struct AlbedoStats { size_t covered = 0; vec3 mean{0.0f}, variance{0.0f}; };
AlbedoStats albedo_stats(const Frame& f) {
    AlbedoStats s;
    dvec3 sum(0.0), sum2(0.0);
    for (size_t i = 0; i < f.gb.depth.data.size(); ++i) {
        if (!f.gb.covered(i)) continue;
        ++s.covered;
        for (int k = 0; k < 3; ++k) {
            double a = f.gb.albedo[k].data[i];
            sum[k] += a;
            sum2[k] += a * a;
        }
    }
    if (s.covered == 0) return s;
    dvec3 mean = sum / double(s.covered);
    s.mean = vec3(mean);
    s.variance = vec3(sum2 / double(s.covered) - mean * mean);
    return s;
}
FrameSettings small_frame(std::vector<std::string> buffers) {
    FrameSettings fs;
    fs.width = 160;
    fs.height = 96;
    fs.buffers = std::move(buffers);
    fs.check_finite = true;
    return fs;
}
}  // namespace

TEST(MeshAttributes, AppendMeshKeepsTheUvsOfTheFirstMesh) {
    const std::vector<dvec3> pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const std::vector<vec2> uv = {{0.25f, 0.5f}, {0.75f, 0.5f}, {0.25f, 1.0f}};
    const std::vector<uint32_t> idx = {0, 1, 2};
    Scene s;
    s.materials.push_back(Material{});
    append_mesh(s, pos, {}, uv, idx, 0, 0);
    ASSERT_EQ(s.uvs.size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(s.uvs[size_t(i)], uv[size_t(i)]) << i;
    // A second mesh without uvs pads with zeros; a third with uvs keeps its own.
    append_mesh(s, pos, {}, {}, idx, 0, 1);
    append_mesh(s, pos, {}, uv, idx, 0, 2);
    ASSERT_EQ(s.uvs.size(), 9u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(s.uvs[size_t(i)], uv[size_t(i)]);
        EXPECT_EQ(s.uvs[size_t(3 + i)], vec2(0.0f));
        EXPECT_EQ(s.uvs[size_t(6 + i)], uv[size_t(i)]);
    }
    s.validate();
    // The first mesh without uvs, the second with: the first is padded.
    Scene t;
    t.materials.push_back(Material{});
    append_mesh(t, pos, {}, {}, idx, 0, 0);
    append_mesh(t, pos, {}, uv, idx, 0, 1);
    ASSERT_EQ(t.uvs.size(), 6u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(t.uvs[size_t(i)], vec2(0.0f));
        EXPECT_EQ(t.uvs[size_t(3 + i)], uv[size_t(i)]);
    }
}

TEST(RealAssets, DuckKeepsItsUvsAndItsAlbedoVaries) {
    OBSCURA_REQUIRE_SHARED();
    const std::string path = obscura::testing::shared_dir() + "/scenes/Duck/glTF/Duck.gltf";
    OBSCURA_REQUIRE_SHARED_PATH(path);
    Scene scene = load_scene(path);
    ASSERT_EQ(scene.uvs.size(), scene.positions.size());
    Frame f(scene, small_frame({"albedo"}));
    f.render();
    AlbedoStats s = albedo_stats(f);
    ASSERT_GT(s.covered, 300u);  // Duck's own camera sees it small at 160x96
    // DuckCM.png is a saturated yellow with darker detail: red above blue, and not constant.
    EXPECT_GT(s.mean.x, s.mean.z + 0.2f);
    EXPECT_GT(s.variance.x + s.variance.y + s.variance.z, 1e-3f);
}

namespace {
std::string shared_scene(const std::string& rel) { return obscura::testing::shared_dir() + "/scenes/" + rel; }
using obscura::testing::srgb_eotf;
}  // namespace

// Duck's sampler is LINEAR / NEAREST_MIPMAP_LINEAR: where the texture is minified it blends two
// levels' nearest texels, which a level-0 bilinear expectation misses (a mean error of 0.0013 there;
// test_textures proves every minFilter). So the base-colour sampler is set to minFilter LINEAR
// (level 0 only), keeping the file's LINEAR magnification and REPEAT wraps, and each pixel must be
// the texture at its uv as OpenGL 4.6 equation 8.11 gives it, up to the renderer's 8-bit sub-texel
// weights: each of the two weights is off by at most 1/512, so the error is at most 1/512 of the
// texel difference along each axis (plus float rounding).
TEST(RealAssets, DuckAlbedoIsItsTextureAtEachPixelsUv) {
    OBSCURA_REQUIRE_SHARED();
    const std::string path = shared_scene("Duck/glTF/Duck.gltf");
    OBSCURA_REQUIRE_SHARED_PATH(path);
    nlohmann::json j;
    std::ifstream(path) >> j;
    ASSERT_EQ(j["samplers"][0]["magFilter"].get<int>(), 9729) << "the test assumes Duck's LINEAR magnification";
    Scene scene = load_scene(path);
    scene.cameras.clear();  // framed to fill the image, so the texture is close to 1:1
    int textured = 0;
    for (Material& m : scene.materials) {
        if (!m.base_color_texture.present()) continue;
        ASSERT_TRUE(m.base_color_texture.sampler.mag_linear);
        m.base_color_texture.sampler.min = MinFilter::Linear;
        ++textured;
    }
    ASSERT_EQ(textured, 1);
    FrameSettings fs = small_frame({"albedo", "uv"});
    fs.width = 320;
    fs.height = 180;
    Frame f(scene, fs);
    f.render();
    ASSERT_TRUE(f.is_live("uv"));
    // The material's factor, from the file; the texture, read here (OpenImageIO gives the PNG's
    // 8-bit values / 255) and decoded with the sRGB curve; sampled bilinearly, REPEAT, at level 0.
    const auto& pbr = j["materials"][0]["pbrMetallicRoughness"];
    double factor[3] = {1, 1, 1};
    if (pbr.contains("baseColorFactor"))
        for (int c = 0; c < 3; ++c) factor[c] = pbr["baseColorFactor"][size_t(c)].get<double>();
    const double metallic = pbr.value("metallicFactor", 1.0);
    ASSERT_LT(metallic, 0.5) << "the albedo must carry the texture";
    ExrImage tex = read_exr(shared_scene("Duck/glTF/" + j["images"][0]["uri"].get<std::string>()));
    ASSERT_GT(tex.width, 0);
    const char* names[3] = {"R", "G", "B"};
    auto texel = [&](long long x, long long y, int c) {
        x = ((x % tex.width) + tex.width) % tex.width;
        y = ((y % tex.height) + tex.height) % tex.height;
        return srgb_eotf(tex.channels.at(names[c])[size_t(y) * size_t(tex.width) + size_t(x)]);
    };
    double sum_error = 0.0, worst_excess = 0.0;
    size_t samples = 0, beyond = 0;
    for (size_t i = 0; i < f.gb.depth.data.size(); ++i) {
        if (!f.gb.covered(i)) continue;
        const double s = f.gb.uv[0].data[i] * tex.width - 0.5, t = f.gb.uv[1].data[i] * tex.height - 0.5;
        const long long x0 = (long long)std::floor(s), y0 = (long long)std::floor(t);
        const double a = s - double(x0), b = t - double(y0);
        for (int c = 0; c < 3; ++c) {
            const double t00 = texel(x0, y0, c), t10 = texel(x0 + 1, y0, c), t01 = texel(x0, y0 + 1, c), t11 = texel(x0 + 1, y0 + 1, c);
            const double v = (1 - a) * (1 - b) * t00 + a * (1 - b) * t10 + (1 - a) * b * t01 + a * b * t11;
            const double scale = factor[c] * (1.0 - metallic);
            const double bound = scale * (std::max(std::abs(t10 - t00), std::abs(t11 - t01)) + std::max(std::abs(t01 - t00), std::abs(t11 - t10))) / 512.0 + 1e-5;
            const double error = std::abs(double(f.gb.albedo[c].data[i]) - scale * v);
            sum_error += error;
            worst_excess = std::max(worst_excess, error - bound);
            beyond += error > bound;
            ++samples;
        }
    }
    ASSERT_GT(samples, 3u * 5000u);
    std::printf("Duck at level 0: mean absolute albedo error %.2g over %zu samples, %zu beyond their bound\n", sum_error / double(samples), samples, beyond);
    EXPECT_EQ(beyond, 0u) << "worst excess over the 8-bit sub-texel bound: " << worst_excess;
}

namespace {
// A texture's levels as the test builds them: level 0 the decoded texels (one channel), each
// further level the 2x2 box filter of the one above (the sizes halve exactly: 512 down to 1).
struct TestMip {
    int size = 0;
    std::vector<double> texels;
    double at(long long x, long long y) const {  // REPEAT
        x = ((x % size) + size) % size;
        y = ((y % size) + size) % size;
        return texels[size_t(y) * size_t(size) + size_t(x)];
    }
};
std::vector<TestMip> test_mip_chain(TestMip level0) {
    std::vector<TestMip> chain{std::move(level0)};
    while (chain.back().size > 1 && chain.back().size % 2 == 0) {
        const TestMip& src = chain.back();
        TestMip dst{src.size / 2, {}};
        for (int y = 0; y < dst.size; ++y)
            for (int x = 0; x < dst.size; ++x)
                dst.texels.push_back(0.25 * (src.at(2 * x, 2 * y) + src.at(2 * x + 1, 2 * y) + src.at(2 * x, 2 * y + 1) + src.at(2 * x + 1, 2 * y + 1)));
        chain.push_back(std::move(dst));
    }
    return chain;
}
// The uv where the ray through continuous pixel (px, py) meets triangle t's plane, in double from
// the camera and the triangle's vertices (the view's rays: forward + right (2 px / W - 1) tan_x +
// up (1 - 2 py / H) tan_y).
glm::dvec2 uv_on_triangle(const Scene& scene, const View& view, uint32_t t, double px, double py) {
    const dvec3 d = dvec3(view.forward) + dvec3(view.right) * ((2.0 * px / view.width - 1.0) * view.tan_half_x) +
                    dvec3(view.up) * ((1.0 - 2.0 * py / view.height) * view.tan_half_y);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    const dvec3 p0 = scene.positions[v[0]] - view.eye, e1 = scene.positions[v[1]] - scene.positions[v[0]],
                e2 = scene.positions[v[2]] - scene.positions[v[0]];
    const dvec3 n = glm::cross(e1, e2);
    const dvec3 q = d * (glm::dot(n, p0) / glm::dot(n, d)) - p0;
    const double b1 = glm::dot(glm::cross(q, e2), n) / glm::dot(n, n), b2 = glm::dot(glm::cross(e1, q), n) / glm::dot(n, n);
    const glm::dvec2 uv0 = scene.uvs[v[0]], uv1 = scene.uvs[v[1]], uv2 = scene.uvs[v[2]];
    return uv0 + b1 * (uv1 - uv0) + b2 * (uv2 - uv0);
}
}  // namespace

// Duck as its file samples it: LINEAR magnification, NEAREST_MIPMAP_LINEAR minification. The test
// computes each pixel's level of detail itself (OpenGL 4.6 section 8.14.1: lambda = log2 of the
// longer axis of the uv footprint in texels, by central differences of its own ray-triangle uv)
// and the value from its own box-filtered mip chain: lambda <= 0, equation 8.11 on level 0 (within
// the 8-bit sub-texel bound above); lambda > 0, the nearest texels of levels floor(lambda) and
// floor(lambda) + 1 (at the pixel's uv, as the renderer reads them) blended by frac(lambda),
// within 1e-3 of their difference for the float level of detail (measured: 1.8e-4, from the float
// footprint on Duck's small triangles). Pixels within 1e-3 of lambda = 0,
// where magnification switches to minification, are left out.
TEST(RealAssets, DuckAlbedoFollowsItsOwnSamplerAtEachPixelsLevelOfDetail) {
    OBSCURA_REQUIRE_SHARED();
    const std::string path = shared_scene("Duck/glTF/Duck.gltf");
    OBSCURA_REQUIRE_SHARED_PATH(path);
    nlohmann::json j;
    std::ifstream(path) >> j;
    ASSERT_EQ(j["samplers"][0]["magFilter"].get<int>(), 9729);
    ASSERT_EQ(j["samplers"][0]["minFilter"].get<int>(), 9986) << "NEAREST_MIPMAP_LINEAR";
    Scene scene = load_scene(path);
    scene.cameras.clear();
    FrameSettings fs = small_frame({"albedo", "uv"});
    fs.width = 320;
    fs.height = 180;
    fs.keep_visibility = true;  // the test needs each pixel's triangle
    Frame f(scene, fs);
    f.render();
    const auto& pbr = j["materials"][0]["pbrMetallicRoughness"];
    ASSERT_FALSE(pbr.contains("baseColorFactor"));
    ASSERT_LT(pbr.value("metallicFactor", 1.0), 1e-12) << "k_d is the texture itself";
    ExrImage tex = read_exr(shared_scene("Duck/glTF/" + j["images"][0]["uri"].get<std::string>()));
    ASSERT_EQ(tex.width, tex.height);
    const char* names[3] = {"R", "G", "B"};
    std::vector<TestMip> chains[3];
    for (int c = 0; c < 3; ++c) {
        TestMip level0{tex.width, {}};
        for (float v : tex.channels.at(names[c])) level0.texels.push_back(srgb_eotf(v));
        chains[c] = test_mip_chain(std::move(level0));
    }
    const int last = int(chains[0].size()) - 1;
    const double h = 1e-3, size = tex.width;
    size_t minified = 0, magnified = 0, beyond = 0;
    double worst_excess = 0.0;
    for (int y = 0; y < fs.height; ++y)
        for (int x = 0; x < fs.width; ++x) {
            const size_t i = size_t(y) * size_t(fs.width) + size_t(x);
            if (!f.gb.covered(i)) continue;
            const uint32_t t = f.vis.triangle.data[i];
            const double px = x + 0.5, py = y + 0.5;
            const glm::dvec2 ddx = (uv_on_triangle(scene, f.view, t, px + h, py) - uv_on_triangle(scene, f.view, t, px - h, py)) / (2 * h);
            const glm::dvec2 ddy = (uv_on_triangle(scene, f.view, t, px, py + h) - uv_on_triangle(scene, f.view, t, px, py - h)) / (2 * h);
            const double lambda = std::log2(std::max(glm::length(ddx), glm::length(ddy)) * size);
            if (std::abs(lambda) < 1e-3 || !std::isfinite(lambda)) continue;
            const double u = f.gb.uv[0].data[i], v = f.gb.uv[1].data[i];
            for (int c = 0; c < 3; ++c) {
                const std::vector<TestMip>& chain = chains[c];
                double expected, bound;
                if (lambda < 0.0) {
                    const double s = u * size - 0.5, tt = v * size - 0.5;
                    const long long x0 = (long long)std::floor(s), y0 = (long long)std::floor(tt);
                    const double a = s - double(x0), b = tt - double(y0);
                    const double t00 = chain[0].at(x0, y0), t10 = chain[0].at(x0 + 1, y0), t01 = chain[0].at(x0, y0 + 1), t11 = chain[0].at(x0 + 1, y0 + 1);
                    expected = (1 - a) * (1 - b) * t00 + a * (1 - b) * t10 + (1 - a) * b * t01 + a * b * t11;
                    bound = (std::max(std::abs(t10 - t00), std::abs(t11 - t01)) + std::max(std::abs(t01 - t00), std::abs(t11 - t10))) / 512.0 + 1e-5;
                } else {
                    const double l = std::min(lambda, double(last));
                    const int d0 = std::min(int(std::floor(l)), last), d1 = std::min(d0 + 1, last);
                    const double frac = l - d0;
                    auto nearest = [&](int d) {
                        const TestMip& m = chain[size_t(d)];
                        return m.at((long long)std::floor(u * m.size), (long long)std::floor(v * m.size));
                    };
                    const double a = nearest(d0), b = d1 == d0 ? a : nearest(d1);
                    expected = (1 - frac) * a + frac * b;
                    bound = 1e-3 * std::abs(b - a) + 1e-5;
                }
                const double error = std::abs(double(f.gb.albedo[c].data[i]) - expected);
                worst_excess = std::max(worst_excess, error - bound);
                beyond += error > bound;
            }
            (lambda < 0.0 ? magnified : minified)++;
        }
    std::printf("Duck with its own sampler: %zu pixels minified, %zu magnified, %zu samples beyond their bound\n", minified, magnified, beyond);
    EXPECT_GT(minified, 500u) << "the frame must minify the texture somewhere";
    EXPECT_GT(magnified, 500u) << "and magnify it somewhere";
    EXPECT_EQ(beyond, 0u) << "worst excess over the bound: " << worst_excess;
}

TEST(RealAssets, HelmetAndTruckAreTexturedAndTheHelmetGlows) {
    OBSCURA_REQUIRE_SHARED();
    for (const char* rel : {"DamagedHelmet/glTF/DamagedHelmet.gltf", "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf"}) {
        const std::string path = shared_scene(rel);
        OBSCURA_REQUIRE_SHARED_PATH(path);
        Scene scene = load_scene(path);
        scene.cameras.clear();
        const bool helmet = std::string(rel).find("Helmet") != std::string::npos;
        Frame f(scene, small_frame(helmet ? std::vector<std::string>{"albedo", "emission", "N", "Ng"} : std::vector<std::string>{"albedo"}));
        f.render();
        AlbedoStats s = albedo_stats(f);
        ASSERT_GT(s.covered, 1000u) << rel;
        EXPECT_GT(s.variance.x + s.variance.y + s.variance.z, 1e-4f) << rel << ": the albedo varies";
        if (!helmet) continue;
        size_t glowing = 0, mapped = 0;
        for (size_t i = 0; i < f.gb.depth.data.size(); ++i) {
            if (!f.gb.covered(i)) continue;
            glowing += f.gb.emission[0].data[i] + f.gb.emission[1].data[i] + f.gb.emission[2].data[i] > 0.05f;
            mapped += f.gb.normal[0].data[i] != f.gb.geometric_normal[0].data[i];
        }
        EXPECT_GT(glowing, 50u) << "DamagedHelmet's emissive visor and lights";
        EXPECT_GT(mapped, s.covered / 2) << "DamagedHelmet's normal map turns N away from Ng";
    }
}
