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
double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
}  // namespace

TEST(RealAssets, DuckAlbedoIsItsTextureAtEachPixelsUv) {
    OBSCURA_REQUIRE_SHARED();
    const std::string path = shared_scene("Duck/glTF/Duck.gltf");
    OBSCURA_REQUIRE_SHARED_PATH(path);
    Scene scene = load_scene(path);
    scene.cameras.clear();  // framed to fill the image, so the texture is close to 1:1
    FrameSettings fs = small_frame({"albedo", "uv"});
    fs.width = 320;
    fs.height = 180;
    Frame f(scene, fs);
    f.render();
    ASSERT_TRUE(f.is_live("uv"));
    // The material's factor, from the file; the texture, read here (OpenImageIO gives the PNG's
    // 8-bit values / 255) and decoded with the sRGB curve; sampled bilinearly, REPEAT, at level 0.
    nlohmann::json j;
    std::ifstream(path) >> j;
    const auto& pbr = j["materials"][0]["pbrMetallicRoughness"];
    double factor[3] = {1, 1, 1};
    if (pbr.contains("baseColorFactor"))
        for (int c = 0; c < 3; ++c) factor[c] = pbr["baseColorFactor"][size_t(c)].get<double>();
    const double metallic = pbr.value("metallicFactor", 1.0);
    ExrImage tex = read_exr(shared_scene("Duck/glTF/" + j["images"][0]["uri"].get<std::string>()));
    ASSERT_GT(tex.width, 0);
    const char* names[3] = {"R", "G", "B"};
    auto texel = [&](long long x, long long y, int c) {
        x = ((x % tex.width) + tex.width) % tex.width;
        y = ((y % tex.height) + tex.height) % tex.height;
        return srgb_decode(tex.channels.at(names[c])[size_t(y) * size_t(tex.width) + size_t(x)]);
    };
    double sum_error = 0.0;
    size_t samples = 0;
    for (size_t i = 0; i < f.gb.depth.data.size(); ++i) {
        if (!f.gb.covered(i)) continue;
        const double s = f.gb.uv[0].data[i] * tex.width - 0.5, t = f.gb.uv[1].data[i] * tex.height - 0.5;
        const double x0 = std::floor(s), y0 = std::floor(t), a = s - x0, b = t - y0;
        for (int c = 0; c < 3; ++c) {
            const double v = (1 - a) * (1 - b) * texel((long long)x0, (long long)y0, c) + a * (1 - b) * texel((long long)x0 + 1, (long long)y0, c) +
                             (1 - a) * b * texel((long long)x0, (long long)y0 + 1, c) + a * b * texel((long long)x0 + 1, (long long)y0 + 1, c);
            sum_error += std::abs(double(f.gb.albedo[c].data[i]) - factor[c] * v * (1.0 - metallic));
            ++samples;
        }
    }
    ASSERT_GT(samples, 3u * 5000u);
    EXPECT_LE(sum_error / double(samples), 0.02) << "mean absolute error of the albedo against the texture at the pixel's uv";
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
