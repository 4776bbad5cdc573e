// Materials and mesh attributes of real and generated glTF files: the texture coordinates survive
// loading, and what the material's inputs say reaches the G-buffer per pixel. Every expected value
// is computed here from the glTF spec (the sRGB curve, the metallic-roughness mapping written
// out again, box filters of the test's own texels), not by calling the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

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
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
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
