// Loading real scenes (../shared/scenes) and refusing broken ones.
//
// Every expected count here is computed independently of the loader: the glTF JSON is parsed
// with nlohmann::json and walked over the default scene's node tree (triangles per primitive
// from the index or POSITION accessor count and the primitive mode, KHR_lights_punctual node
// references, perspective cameras referenced by nodes); OBJ triangles are counted from the 'f'
// lines. Bad inputs are written by the tests themselves to a temporary folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/encoding.h"
#include "core/error.h"
#include "scene/glb.h"
#include "scene/scene.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;
using obscura::Scene;

namespace {

std::string scenes_dir() { return obscura::testing::shared_dir() + "/scenes"; }

std::string read_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
void write_bytes(const std::string& path, const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    ASSERT_TRUE(f.good()) << "could not write " << path;
}

// A glTF document plus its binary buffers, read without the loader.
struct Doc {
    json j;
    std::vector<std::string> buffers;  // decoded bytes per buffer ("" when not available)
};

Doc read_doc(const std::string& path) {
    Doc d;
    std::string bytes = read_bytes(path);
    std::string bin;
    if (bytes.size() >= 20 && bytes.compare(0, 4, "glTF") == 0) {
        const obscura::GlbChunks chunks = obscura::glb_chunks(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
        if (!chunks.json) throw std::runtime_error(path + ": no JSON chunk");
        d.j = json::parse(bytes.substr(chunks.json->offset, chunks.json->length));
        if (chunks.bin) bin = bytes.substr(chunks.bin->offset, chunks.bin->length);
    } else {
        d.j = json::parse(bytes);
    }
    std::string dir = fs::path(path).parent_path().string();
    for (const json& b : d.j.value("buffers", json::array())) {
        if (!b.contains("uri")) {
            d.buffers.push_back(bin);
            continue;
        }
        std::string uri = b["uri"];
        std::vector<uint8_t> decoded;
        if (uri.rfind("data:", 0) == 0 && obscura::base64_decode(uri.substr(uri.find(',') + 1), decoded))
            d.buffers.push_back(std::string(decoded.begin(), decoded.end()));
        else if (uri.rfind("data:", 0) == 0) d.buffers.push_back("");
        else d.buffers.push_back(read_bytes(dir + "/" + uri));
    }
    return d;
}

struct Expected {
    size_t triangles = 0;
    size_t lights = 0;
    size_t cameras = 0;                // perspective cameras referenced by nodes
    size_t gltf_materials = 0;         // entries of "materials"
    std::set<int> used_materials;      // materials of drawn primitives (-1: none)
    std::vector<std::string> light_types;
    size_t skipped_primitives = 0;     // points and lines
};

size_t triangles_of(int mode, size_t count) {
    if (mode == 4) return count / 3;
    if (mode == 5 || mode == 6) return count >= 2 ? count - 2 : 0;
    return 0;
}

void visit_node(const json& j, int node, std::vector<int>& path, Expected& e) {
    ASSERT_TRUE(std::find(path.begin(), path.end(), node) == path.end()) << "cycle in the test file";
    const json& n = j["nodes"][size_t(node)];
    if (n.contains("mesh")) {
        for (const json& p : j["meshes"][n["mesh"].get<size_t>()]["primitives"]) {
            int mode = p.value("mode", 4);
            if (mode != 4 && mode != 5 && mode != 6) {
                ++e.skipped_primitives;
                continue;
            }
            if (!p["attributes"].contains("POSITION")) continue;
            size_t accessor = p.contains("indices") ? p["indices"].get<size_t>() : p["attributes"]["POSITION"].get<size_t>();
            size_t tris = triangles_of(mode, j["accessors"][accessor]["count"].get<size_t>());
            e.triangles += tris;
            if (tris) e.used_materials.insert(p.value("material", -1));
        }
    }
    if (n.contains("camera") && j["cameras"][n["camera"].get<size_t>()]["type"] == "perspective") ++e.cameras;
    if (n.contains("extensions") && n["extensions"].contains("KHR_lights_punctual")) {
        ++e.lights;
        size_t l = n["extensions"]["KHR_lights_punctual"]["light"];
        e.light_types.push_back(j["extensions"]["KHR_lights_punctual"]["lights"][l]["type"]);
    }
    path.push_back(node);
    for (const json& c : n.value("children", json::array())) visit_node(j, c.get<int>(), path, e);
    path.pop_back();
}

Expected expected_gltf(const json& j) {
    Expected e;
    e.gltf_materials = j.value("materials", json::array()).size();
    int s = j.value("scene", 0);
    std::vector<int> path;
    if (j.contains("scenes"))
        for (const json& root : j["scenes"][size_t(s)].value("nodes", json::array())) visit_node(j, root.get<int>(), path, e);
    return e;
}

// Triangles an OBJ file's 'f' lines make (a face of k corners is k - 2 triangles).
size_t expected_obj_triangles(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    size_t tris = 0;
    while (std::getline(f, line)) {
        std::istringstream ls(line);
        std::string tag;
        if (!(ls >> tag) || tag != "f") continue;
        size_t corners = 0;
        std::string c;
        while (ls >> c) ++corners;
        if (corners >= 3) tris += corners - 2;
    }
    return tris;
}

// The properties every loaded scene must have, whatever it is.
void check_well_formed(const Scene& s) {
    EXPECT_NO_THROW(s.validate());
    ASSERT_EQ(s.normals.size(), s.positions.size());
    ASSERT_EQ(s.indices.size(), 3 * s.triangle_count());
    ASSERT_EQ(s.triangle_material.size(), s.triangle_count());
    ASSERT_FALSE(s.materials.empty());
    size_t bad_normals = 0, bad_positions = 0;
    for (size_t i = 0; i < s.positions.size(); ++i) {
        const auto& p = s.positions[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) ++bad_positions;
        const auto& n = s.normals[i];
        float len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
        if (!std::isfinite(len) || std::fabs(len - 1.0f) > 1e-3f) ++bad_normals;
    }
    EXPECT_EQ(bad_positions, 0u) << s.name;
    EXPECT_EQ(bad_normals, 0u) << s.name << ": normals not unit length";
    for (uint32_t i : s.indices) ASSERT_LT(i, s.positions.size()) << s.name;
    for (uint32_t m : s.triangle_material) ASSERT_LT(m, s.materials.size()) << s.name;
    for (const auto& m : s.materials) {
        EXPECT_GE(m.base_color_texture.texture, -1);
        EXPECT_LT(m.base_color_texture.texture, int(s.textures.size()));
        EXPECT_TRUE(std::isfinite(m.shininess) && m.shininess >= 1.0f) << m.name;
    }
    if (!s.uvs.empty()) {
        EXPECT_EQ(s.uvs.size(), s.positions.size());
    }
    for (const auto& l : s.lights) {
        EXPECT_TRUE(std::isfinite(l.intensity) && l.intensity >= 0.0f);
        float len = std::sqrt(l.direction.x * l.direction.x + l.direction.y * l.direction.y + l.direction.z * l.direction.z);
        EXPECT_NEAR(len, 1.0f, 1e-4f);
    }
    for (const auto& c : s.cameras) {
        EXPECT_GT(c.yfov, 0.0f);
        EXPECT_GT(c.znear, 0.0f);
        EXPECT_NEAR(glm::length(c.forward), 1.0f, 1e-4f);
        EXPECT_NEAR(glm::length(c.up), 1.0f, 1e-4f);
        EXPECT_NEAR(glm::dot(c.forward, c.up), 0.0f, 1e-3f);
    }
}

void check_gltf(const std::string& rel) {
    SCOPED_TRACE(rel);
    std::string path = scenes_dir() + "/" + rel;
    ASSERT_TRUE(fs::exists(path)) << path;
    Expected e = expected_gltf(read_doc(path).j);
    Scene s;
    ASSERT_NO_THROW(s = obscura::load_scene(path));
    EXPECT_EQ(s.name, path);
    EXPECT_EQ(s.triangle_count(), e.triangles);
    EXPECT_EQ(s.lights.size(), e.lights);
    EXPECT_EQ(s.cameras.size(), e.cameras);
    // Every glTF material, plus the loader's one fallback for primitives without a material.
    EXPECT_EQ(s.materials.size(), e.gltf_materials + 1);
    std::set<uint32_t> used(s.triangle_material.begin(), s.triangle_material.end());
    EXPECT_EQ(used.size(), e.used_materials.size()) << "distinct materials on triangles";
    for (int m : e.used_materials) {
        uint32_t want = m < 0 ? uint32_t(e.gltf_materials) : uint32_t(m);
        EXPECT_TRUE(used.count(want)) << "material " << m << " is not on any triangle";
    }
    check_well_formed(s);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Real scenes

TEST(SceneLoad, DuckGltf) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("Duck/glTF/Duck.gltf");
}
TEST(SceneLoad, DuckGlb) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("Duck/glTF-Binary/Duck.glb");
}
TEST(SceneLoad, DuckQuantized) {
    OBSCURA_REQUIRE_SHARED();
    OBSCURA_REQUIRE_SHARED_PATH(scenes_dir() + "/Duck/glTF-Quantized/Duck.gltf");
    check_gltf("Duck/glTF-Quantized/Duck.gltf");
    // Dequantized, it is the same duck as the float one (same place, same size).
    Scene q = obscura::load_scene(scenes_dir() + "/Duck/glTF-Quantized/Duck.gltf");
    Scene f = obscura::load_scene(scenes_dir() + "/Duck/glTF/Duck.gltf");
    obscura::dvec3 qlo, qhi, flo, fhi;
    q.bounds(qlo, qhi);
    f.bounds(flo, fhi);
    double size = glm::length(fhi - flo);
    ASSERT_GT(size, 0.0);
    EXPECT_LT(glm::length(qlo - flo), 0.01 * size);
    EXPECT_LT(glm::length(qhi - fhi), 0.01 * size);
}
TEST(SceneLoad, DuckGltfAndGlbAgree) {
    OBSCURA_REQUIRE_SHARED();
    Scene a = obscura::load_scene(scenes_dir() + "/Duck/glTF/Duck.gltf");
    Scene b = obscura::load_scene(scenes_dir() + "/Duck/glTF-Binary/Duck.glb");
    ASSERT_EQ(a.positions.size(), b.positions.size());
    ASSERT_EQ(a.indices, b.indices);
    for (size_t i = 0; i < a.positions.size(); ++i) ASSERT_EQ(a.positions[i], b.positions[i]) << i;
    EXPECT_EQ(a.textures.size(), b.textures.size());
}
TEST(SceneLoad, DamagedHelmet) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("DamagedHelmet/glTF/DamagedHelmet.gltf");
}
TEST(SceneLoad, CesiumMilkTruck) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("CesiumMilkTruck/glTF/CesiumMilkTruck.gltf");
    // The wheels mesh is instanced twice, so the scene has more triangles than its meshes.
    json j = read_doc(scenes_dir() + "/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf").j;
    size_t unique = 0;
    for (const json& m : j["meshes"])
        for (const json& p : m["primitives"]) unique += j["accessors"][p["indices"].get<size_t>()]["count"].get<size_t>() / 3;
    EXPECT_GT(expected_gltf(j).triangles, unique);
}
TEST(SceneLoad, SimpleSparseAccessor) {
    OBSCURA_REQUIRE_SHARED();
    std::string path = scenes_dir() + "/SimpleSparseAccessor/SimpleSparseAccessor.gltf";
    check_gltf("SimpleSparseAccessor/SimpleSparseAccessor.gltf");
    // The sparse values replace base positions: the loaded bounds must match the accessor's
    // declared min/max (which include the substituted values).
    Doc d = read_doc(path);
    const json& prim = d.j["meshes"][0]["primitives"][0];
    const json& acc = d.j["accessors"][prim["attributes"]["POSITION"].get<size_t>()];
    ASSERT_TRUE(acc.contains("sparse"));
    Scene s = obscura::load_scene(path);
    obscura::dvec3 lo, hi;
    s.bounds(lo, hi);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(lo[k], acc["min"][size_t(k)].get<double>(), 1e-6) << k;
        EXPECT_NEAR(hi[k], acc["max"][size_t(k)].get<double>(), 1e-6) << k;
    }
}
TEST(SceneLoad, TriangleWithoutIndices) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("TriangleWithoutIndices/TriangleWithoutIndices.gltf");
    Scene s = obscura::load_scene(scenes_dir() + "/TriangleWithoutIndices/TriangleWithoutIndices.gltf");
    ASSERT_EQ(s.triangle_count(), 1u);
    // No normals in the file: generated from the face, so all three agree with its geometric normal.
    obscura::dvec3 a = s.positions[s.indices[0]], b = s.positions[s.indices[1]], c = s.positions[s.indices[2]];
    obscura::dvec3 g = glm::normalize(glm::cross(b - a, c - a));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(glm::dot(obscura::dvec3(s.normals[s.indices[size_t(k)]]), g), 1.0, 1e-5);
}
TEST(SceneLoad, ShadowsDirectionalHasItsLight) {
    OBSCURA_REQUIRE_SHARED();
    std::string rel = "ShadowsDirectional/glTF/shadows-directional.gltf";
    check_gltf(rel);
    Expected e = expected_gltf(read_doc(scenes_dir() + "/" + rel).j);
    Scene s = obscura::load_scene(scenes_dir() + "/" + rel);
    ASSERT_GE(e.lights, 1u);
    ASSERT_EQ(s.lights.size(), e.light_types.size());
    for (size_t i = 0; i < s.lights.size(); ++i) {
        obscura::LightType want = e.light_types[i] == "directional" ? obscura::LightType::Directional
                                  : e.light_types[i] == "spot"      ? obscura::LightType::Spot
                                                                    : obscura::LightType::Point;
        EXPECT_EQ(int(s.lights[i].type), int(want)) << "light " << i << " is " << e.light_types[i];
    }
}
TEST(SceneLoad, FZKHaus) {
    OBSCURA_REQUIRE_SHARED();
    check_gltf("FZKHaus/FZKHaus.glb");
}

// Every file of the Asset Generator's primitive-mode set: points and lines are skipped, strips and
// fans become the triangles the spec defines (checked vertex by vertex against the raw buffer,
// winding included).
namespace {
struct RawAccessor {
    size_t count = 0;
    std::vector<double> values;  // count * components
};
RawAccessor read_accessor(const Doc& d, size_t index, int components) {
    const json& a = d.j["accessors"][index];
    RawAccessor r;
    r.count = a["count"];
    const json& bv = d.j["bufferViews"][a["bufferView"].get<size_t>()];
    const std::string& buf = d.buffers[bv["buffer"].get<size_t>()];
    int type = a["componentType"];
    size_t csize = type == 5126 || type == 5125 ? 4 : type == 5123 || type == 5122 ? 2 : 1;
    size_t stride = bv.value("byteStride", size_t(0));
    if (!stride) stride = csize * size_t(components);
    size_t base = bv.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
    for (size_t i = 0; i < r.count; ++i)
        for (int c = 0; c < components; ++c) {
            const char* p = buf.data() + base + i * stride + size_t(c) * csize;
            double v = 0;
            if (type == 5126) { float f; std::memcpy(&f, p, 4); v = f; }
            else if (type == 5125) { uint32_t u; std::memcpy(&u, p, 4); v = u; }
            else if (type == 5123) { uint16_t u; std::memcpy(&u, p, 2); v = u; }
            else if (type == 5121) { v = uint8_t(*p); }
            else ADD_FAILURE() << "unexpected componentType " << type;
            r.values.push_back(v);
        }
    return r;
}
}  // namespace

TEST(SceneLoad, AssetGeneratorPrimitiveModes) {
    OBSCURA_REQUIRE_SHARED();
    std::string dir = scenes_dir() + "/AssetGenerator-PrimitiveMode";
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.path().extension() == ".gltf") files.push_back(entry.path().string());
    std::sort(files.begin(), files.end());
    ASSERT_EQ(files.size(), 16u);
    std::set<int> modes_seen;
    size_t with_triangles = 0, without = 0;
    for (const std::string& path : files) {
        SCOPED_TRACE(path);
        Doc d = read_doc(path);
        Expected e = expected_gltf(d.j);
        Scene s;
        ASSERT_NO_THROW(s = obscura::load_scene(path));
        EXPECT_EQ(s.triangle_count(), e.triangles);
        check_well_formed(s);
        (e.triangles ? with_triangles : without) += 1;

        // Rebuild the expected triangles (world = local: these files have no node transforms).
        std::vector<std::array<obscura::dvec3, 3>> want;
        for (const json& node : d.j["nodes"]) {
            ASSERT_FALSE(node.contains("matrix") || node.contains("translation") || node.contains("rotation") || node.contains("scale"));
            if (!node.contains("mesh")) continue;
            for (const json& p : d.j["meshes"][node["mesh"].get<size_t>()]["primitives"]) {
                int mode = p.value("mode", 4);
                modes_seen.insert(mode);
                if (mode != 4 && mode != 5 && mode != 6) continue;
                RawAccessor pos = read_accessor(d, p["attributes"]["POSITION"].get<size_t>(), 3);
                std::vector<size_t> order;
                if (p.contains("indices")) {
                    RawAccessor idx = read_accessor(d, p["indices"].get<size_t>(), 1);
                    for (double v : idx.values) order.push_back(size_t(v));
                } else {
                    for (size_t i = 0; i < pos.count; ++i) order.push_back(i);
                }
                auto P = [&](size_t i) { return obscura::dvec3(pos.values[3 * i], pos.values[3 * i + 1], pos.values[3 * i + 2]); };
                for (size_t t = 0; t < triangles_of(mode, order.size()); ++t) {
                    size_t a, b, c;
                    if (mode == 4) { a = order[3 * t]; b = order[3 * t + 1]; c = order[3 * t + 2]; }
                    else if (mode == 5) {  // glTF: even t -> (t, t+1, t+2), odd t -> (t+1, t, t+2)
                        a = order[t + (t % 2)]; b = order[t + 1 - (t % 2)]; c = order[t + 2];
                    } else { a = order[0]; b = order[t + 1]; c = order[t + 2]; }
                    want.push_back({P(a), P(b), P(c)});
                }
            }
        }
        ASSERT_EQ(want.size(), s.triangle_count());
        // Compare as cyclic rotations (the loader may start a triangle at another corner, but
        // must keep its winding).
        for (size_t t = 0; t < want.size(); ++t) {
            std::array<obscura::dvec3, 3> got = {s.positions[s.indices[3 * t]], s.positions[s.indices[3 * t + 1]],
                                                 s.positions[s.indices[3 * t + 2]]};
            bool match = false;
            for (size_t w = 0; w < want.size() && !match; ++w)
                for (int r = 0; r < 3 && !match; ++r)
                    match = got[0] == want[w][size_t(r)] && got[1] == want[w][size_t((r + 1) % 3)] && got[2] == want[w][size_t((r + 2) % 3)];
            EXPECT_TRUE(match) << "loaded triangle " << t << " is not one of the file's (or its winding is flipped)";
        }
    }
    EXPECT_EQ(modes_seen, (std::set<int>{0, 1, 2, 3, 4, 5, 6}));
    EXPECT_GT(with_triangles, 0u);
    EXPECT_GT(without, 0u);
}

TEST(SceneLoad, ObjMeshes) {
    OBSCURA_REQUIRE_SHARED();
    for (std::string rel : {"StanfordBunny/stanford-bunny.obj", "Spot/spot.obj", "Teapot/teapot.obj"}) {
        SCOPED_TRACE(rel);
        std::string path = scenes_dir() + "/" + rel;
        size_t want = expected_obj_triangles(path);
        ASSERT_GT(want, 0u);
        Scene s;
        ASSERT_NO_THROW(s = obscura::load_scene(path));
        EXPECT_EQ(s.name, path);
        EXPECT_EQ(s.triangle_count(), want);
        EXPECT_TRUE(s.lights.empty());
        EXPECT_TRUE(s.cameras.empty());
        check_well_formed(s);
    }
}

TEST(SceneLoad, ObjWithMaterialsAndPolygons) {
    // A small OBJ written here: a quad and a pentagon (2 + 3 triangles), two materials from an
    // .mtl beside it, and one face without a material.
    fs::path dir = fs::temp_directory_path() / ("obscura_test_scene_obj_" + std::to_string(getpid()));
    fs::create_directories(dir);
    write_bytes((dir / "m.mtl").string(), "newmtl red\nKd 1 0 0\nKs 0.5 0.5 0.5\nNs 50\nnewmtl blue\nKd 0 0 1\n");
    write_bytes((dir / "m.obj").string(),
                "mtllib m.mtl\n"
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3.5 1 0\nv 2.5 2 0\nv 1.5 1 0\n"
                "f 1 2 3\n"
                "usemtl red\nf 1 2 3 4\n"
                "usemtl blue\nf 5 6 7 8 9\n");
    Scene s = obscura::load_scene((dir / "m.obj").string());
    EXPECT_EQ(s.triangle_count(), expected_obj_triangles((dir / "m.obj").string()));
    EXPECT_EQ(s.triangle_count(), 6u);
    check_well_formed(s);
    std::map<std::string, size_t> per_material;
    for (uint32_t m : s.triangle_material) ++per_material[s.materials[m].name];
    EXPECT_EQ(per_material["red"], 2u);
    EXPECT_EQ(per_material["blue"], 3u);
    EXPECT_EQ(per_material.size(), 3u);  // red, blue and the fallback for the first face
    for (const auto& m : s.materials)
        if (m.name == "red") {
            EXPECT_FLOAT_EQ(m.diffuse.x, 1.0f);
            EXPECT_FLOAT_EQ(m.shininess, 50.0f);
        }
    fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Bad input: every case throws obscura::Error naming the file and the problem, never crashes.

namespace {
class BadInput : public ::testing::Test {
protected:
    fs::path dir;
    void SetUp() override {
        dir = fs::temp_directory_path() / ("obscura_test_scene_" + std::to_string(getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    std::string file(const std::string& name) const { return (dir / name).string(); }

    // The message of the obscura::Error load_scene throws; fails the test if it throws anything
    // else or nothing. The message must contain the path and one of the keywords (any case).
    static void expect_error(const std::string& path, const std::vector<std::string>& keywords) {
        std::string message;
        try {
            Scene s = obscura::load_scene(path);
            ADD_FAILURE() << path << " loaded (" << s.triangle_count() << " triangles) but should have been refused";
            return;
        } catch (const obscura::Error& e) {
            message = e.what();
        } catch (const std::exception& e) {
            ADD_FAILURE() << path << ": threw a non-obscura exception: " << e.what();
            return;
        }
        size_t at = message.find(path);
        EXPECT_NE(at, std::string::npos) << "message does not name the file: " << message;
        // The keywords must be in what the message says about the file, not in its name.
        std::string lower = at == std::string::npos ? message : message.substr(0, at) + message.substr(at + path.size());
        std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        bool any = false;
        for (const std::string& k : keywords) {
            std::string lk = k;
            std::transform(lk.begin(), lk.end(), lk.begin(), [](unsigned char c) { return char(std::tolower(c)); });
            any = any || lower.find(lk) != std::string::npos;
        }
        std::string list;
        for (const std::string& k : keywords) list += " '" + k + "'";
        EXPECT_TRUE(any) << "message names none of" << list << ": " << message;
    }
};

// A one-triangle glTF with an external tri.bin: 3 float positions (36 bytes), 3 uint16 indices
// (6 bytes, padded to 8), 3 float texcoords (24 bytes). Tests edit the JSON or the bytes to
// break one thing.
struct Triangle {
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint16_t idx[3] = {0, 1, 2};
    float uv[6] = {0, 0, 1, 0, 0, 1};
    std::string bin() const {
        std::string b(68, '\0');
        std::memcpy(b.data(), pos, 36);
        std::memcpy(b.data() + 36, idx, 6);
        std::memcpy(b.data() + 44, uv, 24);
        return b;
    }
    static json gltf(const std::string& uri) {
        return json{
            {"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", json::array({{{"nodes", {0}}}})},
            {"nodes", json::array({{{"mesh", 0}}})},
            {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 2}}}, {"indices", 1}}})}}})},
            {"accessors", json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"},
                                        {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                                       {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
                                       {{"bufferView", 2}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}}})},
            {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}, {"target", 34962}},
                                         {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}, {"target", 34963}},
                                         {{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 24}, {"target", 34962}}})},
            {"buffers", json::array({{{"uri", uri}, {"byteLength", 68}}})},
        };
    }
    // The same triangle with a base-colour texture read from `image_uri`.
    static json textured(const std::string& uri, const std::string& image_uri) {
        json j = gltf(uri);
        j["images"] = json::array({{{"uri", image_uri}}});
        j["textures"] = json::array({{{"source", 0}}});
        j["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
        j["meshes"][0]["primitives"][0]["material"] = 0;
        return j;
    }
};

std::string make_glb(const json& j, const std::string& bin) {
    std::string js = j.dump();
    while (js.size() % 4) js.push_back(' ');
    std::string b = bin;
    while (b.size() % 4) b.push_back('\0');
    auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    std::string out = "glTF" + u32(2) + u32(uint32_t(12 + 8 + js.size() + 8 + b.size()));
    out += u32(uint32_t(js.size())) + "JSON" + js;
    out += u32(uint32_t(b.size())) + std::string("BIN\0", 4) + b;
    return out;
}
}  // namespace

TEST_F(BadInput, TheValidBaseLoads) {
    // The base the other cases break must itself load, or they would prove nothing.
    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    write_bytes(file("ok.gltf"), Triangle::gltf("tri.bin").dump());
    Scene s = obscura::load_scene(file("ok.gltf"));
    EXPECT_EQ(s.triangle_count(), 1u);
    check_well_formed(s);
    json glb = Triangle::gltf("");
    glb["buffers"][0].erase("uri");
    write_bytes(file("ok.glb"), make_glb(glb, t.bin()));
    Scene g = obscura::load_scene(file("ok.glb"));
    EXPECT_EQ(g.triangle_count(), 1u);
}

TEST_F(BadInput, MissingFile) {
    expect_error(file("nope.gltf"), {"no such file", "not exist", "missing", "not found"});
    expect_error(file("nope.glb"), {"no such file", "not exist", "missing", "not found"});
    expect_error(file("nope.obj"), {"no such file", "not exist", "missing", "not found"});
    expect_error(file("nope"), {"no such file", "not exist", "missing", "not found"});
}

TEST_F(BadInput, Directory) {
    for (std::string name : {"folder.gltf", "folder.glb", "folder.obj", "folder"}) {
        fs::create_directories(file(name));
        expect_error(file(name), {"folder", "directory"});
    }
}

TEST_F(BadInput, NotGltf) {
    std::mt19937 rng(1234);
    std::string noise(4096, '\0');
    for (char& c : noise) c = char(rng() & 0xff);
    noise[0] = char(0x93);  // make sure it does not start like JSON or a GLB
    write_bytes(file("noise.gltf"), noise);
    expect_error(file("noise.gltf"), {"json", "parse", "not a valid", "syntax"});
    write_bytes(file("noise.glb"), noise);
    expect_error(file("noise.glb"), {"glb", "magic", "header", "json", "not a valid"});
    write_bytes(file("noise.dat"), noise);
    expect_error(file("noise.dat"), {"not a glTF", "unknown extension"});
    write_bytes(file("text.gltf"), "this is not json\n");
    expect_error(file("text.gltf"), {"json", "parse", "not a valid", "syntax"});
    write_bytes(file("empty.gltf"), "");
    expect_error(file("empty.gltf"), {"json", "empty", "parse", "not a valid", "syntax"});
    write_bytes(file("array.gltf"), "[1, 2, 3]");
    expect_error(file("array.gltf"), {"object", "type", "json"});
}

TEST_F(BadInput, WrongJsonType) {
    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    json j = Triangle::gltf("tri.bin");
    j["accessors"][0]["count"] = "three";
    write_bytes(file("count.gltf"), j.dump());
    expect_error(file("count.gltf"), {"type", "count", "integer", "number"});
    json k = Triangle::gltf("tri.bin");
    k["nodes"][0]["mesh"] = json::object();
    write_bytes(file("mesh.gltf"), k.dump());
    expect_error(file("mesh.gltf"), {"type", "integer", "mesh"});
}

TEST_F(BadInput, AccessorPastItsBufferView) {
    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    json j = Triangle::gltf("tri.bin");
    j["accessors"][0]["count"] = 4;  // 48 bytes from a 36-byte view
    write_bytes(file("long.gltf"), j.dump());
    expect_error(file("long.gltf"), {"too long", "past the end", "out of range", "exceeds", "length", "bounds"});
    json k = Triangle::gltf("tri.bin");
    k["accessors"][0]["byteOffset"] = 12;  // starts inside, ends 12 bytes past
    write_bytes(file("offset.gltf"), k.dump());
    expect_error(file("offset.gltf"), {"too long", "past the end", "out of range", "exceeds", "length", "bounds"});
    json v = Triangle::gltf("tri.bin");
    v["bufferViews"][1]["byteLength"] = 100;  // the view runs past its 68-byte buffer
    write_bytes(file("view.gltf"), v.dump());
    expect_error(file("view.gltf"), {"too long", "past the end", "out of range", "exceeds", "length", "bounds"});
}

TEST_F(BadInput, IndexPastVertexCount) {
    Triangle t;
    t.idx[2] = 7;
    write_bytes(file("tri.bin"), t.bin());
    write_bytes(file("a.gltf"), Triangle::gltf("tri.bin").dump());
    expect_error(file("a.gltf"), {"vertex index", "vertex count", "out of range"});
}

TEST_F(BadInput, NodeCycle) {
    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    // A loop outside the scene's tree: 1 -> 2 -> 1 (the scene draws node 0 only).
    json j = Triangle::gltf("tri.bin");
    j["nodes"] = json::array({{{"mesh", 0}}, {{"children", {2}}}, {{"mesh", 0}, {"children", {1}}}});
    write_bytes(file("a.gltf"), j.dump());
    expect_error(file("a.gltf"), {"cycle", "loop"});
    // A loop entered from the scene's root: 0 -> 1 -> 2 -> 1 (node 1 then has two parents).
    json k = Triangle::gltf("tri.bin");
    k["nodes"] = json::array({{{"children", {1}}}, {{"mesh", 0}, {"children", {2}}}, {{"children", {1}}}});
    write_bytes(file("b.gltf"), k.dump());
    expect_error(file("b.gltf"), {"cycle", "loop", "parent"});
    // A root that is its own child. The file breaks two rules (a loop, and a scene root that is
    // somebody's child); the message may name either.
    json self = Triangle::gltf("tri.bin");
    self["nodes"] = json::array({{{"mesh", 0}, {"children", {0}}}});
    write_bytes(file("c.gltf"), self.dump());
    expect_error(file("c.gltf"), {"cycle", "loop", "parent", "not a root"});
}

TEST_F(BadInput, MissingBin) {
    write_bytes(file("a.gltf"), Triangle::gltf("gone.bin").dump());
    expect_error(file("a.gltf"), {"gone.bin"});
    // A .bin that exists but is shorter than its declared byteLength.
    write_bytes(file("short.bin"), Triangle().bin().substr(0, 20));
    write_bytes(file("b.gltf"), Triangle::gltf("short.bin").dump());
    expect_error(file("b.gltf"), {"less than", "short", "length", "past the end", "truncated"});
}

// What a still frame does not draw is named: CesiumMilkTruck's animation is ignored with a
// warning, and a file without motion gets none.
TEST_F(BadInput, IgnoredAnimationsAreNamedInAWarning) {
    const std::string truck = obscura::testing::shared_dir() + "/scenes/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf";
    OBSCURA_REQUIRE_SHARED_PATH(truck);
    ::testing::internal::CaptureStderr();
    Scene scene = obscura::load_scene(truck);
    std::string warning = ::testing::internal::GetCapturedStderr();
    EXPECT_GT(scene.triangle_count(), 0u);
    EXPECT_NE(warning.find("1 animation ignored"), std::string::npos) << warning;
    EXPECT_NE(warning.find(truck), std::string::npos) << warning;

    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    write_bytes(file("still.gltf"), Triangle::gltf("tri.bin").dump());
    ::testing::internal::CaptureStderr();
    obscura::load_scene(file("still.gltf"));
    warning = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(warning.find("ignored"), std::string::npos) << warning;
}

TEST_F(BadInput, MissingImage) {
    Triangle t;
    write_bytes(file("tri.bin"), t.bin());
    write_bytes(file("a.gltf"), Triangle::textured("tri.bin", "gone.png").dump());
    expect_error(file("a.gltf"), {"gone.png"});
    // An image file no decoder can read loads without that texture (glTF allows image formats an
    // implementation does not support); the loader warns, naming it.
    write_bytes(file("fake.png"), "definitely not a PNG");
    write_bytes(file("b.gltf"), Triangle::textured("tri.bin", "fake.png").dump());
    ::testing::internal::CaptureStderr();
    Scene s = obscura::load_scene(file("b.gltf"));
    const std::string warning = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(s.materials[0].base_color_texture.texture, -1);
    EXPECT_NE(warning.find("fake.png"), std::string::npos) << warning;
    EXPECT_NE(warning.find("warning"), std::string::npos) << warning;
    // A file that starts as a PNG but does not decode stays an error naming the image.
    write_bytes(file("broken.png"), std::string("\x89PNG\r\n\x1a\n", 8) + "then garbage");
    write_bytes(file("c.gltf"), Triangle::textured("tri.bin", "broken.png").dump());
    expect_error(file("c.gltf"), {"broken.png", "/images/0"});
}

TEST_F(BadInput, NonFinitePositions) {
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        Triangle t;
        t.pos[4] = bad;
        write_bytes(file("tri.bin"), t.bin());
        write_bytes(file("a.gltf"), Triangle::gltf("tri.bin").dump());
        expect_error(file("a.gltf"), {"finite", "nan", "infinity"});
    }
    for (std::string bad : {"nan", "inf", "-inf", "1e999"}) {
        write_bytes(file("a.obj"), "v 0 0 0\nv 1 0 0\nv " + bad + " 1 0\nf 1 2 3\n");
        expect_error(file("a.obj"), {"finite"});
    }
    // A coordinate that is no number at all (tinyobjloader alone would read it as 0).
    write_bytes(file("b.obj"), "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n");
    expect_error(file("b.obj"), {"not a number"});
}

TEST_F(BadInput, ObjFacePastVertexCount) {
    write_bytes(file("a.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    expect_error(file("a.obj"), {"does not exist", "out of range"});
}

TEST_F(BadInput, TruncatedGlb) {
    Triangle t;
    json j = Triangle::gltf("");
    j["buffers"][0].erase("uri");
    std::string glb = make_glb(j, t.bin());
    for (size_t keep : {size_t(6), size_t(12), size_t(20), glb.size() / 2, glb.size() - 30, glb.size() - 4}) {
        SCOPED_TRACE(keep);
        write_bytes(file("cut.glb"), glb.substr(0, keep));
        expect_error(file("cut.glb"), {"glb", "truncat", "length", "short", "header", "chunk", "end of file", "bytes"});
    }
    if (!obscura::testing::shared_dir().empty()) {
        std::string duck = read_bytes(scenes_dir() + "/Duck/glTF-Binary/Duck.glb");
        ASSERT_GT(duck.size(), 1000u);
        write_bytes(file("duck.glb"), duck.substr(0, duck.size() / 2));
        expect_error(file("duck.glb"), {"glb", "truncat", "length", "short", "header", "chunk", "end of file", "bytes"});
    }
}

// Not a named case but the "never crashes" promise: cut a real GLB at many lengths and flip
// bytes of a small glTF; each attempt either loads a well-formed scene or throws obscura::Error.
TEST_F(BadInput, CorruptionNeverCrashes) {
    Triangle t;
    json j = Triangle::gltf("");
    j["buffers"][0].erase("uri");
    std::string glb = make_glb(j, t.bin());
    std::string text = Triangle::gltf("tri.bin").dump();
    write_bytes(file("tri.bin"), t.bin());
    std::mt19937 rng(99);
    int loaded = 0, refused = 0;
    auto attempt = [&](const std::string& path) {
        try {
            Scene s = obscura::load_scene(path);
            EXPECT_NO_THROW(s.validate());
            ++loaded;
        } catch (const obscura::Error&) {
            ++refused;
        } catch (const std::exception& e) {
            ADD_FAILURE() << path << ": non-obscura exception " << e.what();
        }
    };
    for (size_t keep = 0; keep < glb.size(); keep += 7) {
        write_bytes(file("cut.glb"), glb.substr(0, keep));
        attempt(file("cut.glb"));
    }
    for (int k = 0; k < 150; ++k) {
        std::string g = glb;
        g[rng() % g.size()] = char(rng() & 0xff);
        write_bytes(file("flip.glb"), g);
        attempt(file("flip.glb"));
        std::string s = text;
        s[rng() % s.size()] = "{}[]\",:0-9e"[rng() % 11];
        write_bytes(file("flip.gltf"), s);
        attempt(file("flip.gltf"));
    }
    EXPECT_GT(refused, 0);
    EXPECT_GT(loaded + refused, 300);
}

// Two primitives drawing different ranges of one shared vertex accessor: each keeps only the
// vertices it uses, so the scene holds 6 vertices, not the 6 of the accessor twice.
TEST(SceneLoad, PrimitivesSharingAnAccessorKeepOnlyTheVerticesTheyUse) {
    fs::path dir = fs::temp_directory_path() / ("obscura_shared_accessor_" + std::to_string(getpid()));
    fs::create_directories(dir);
    std::string file = (dir / "shared.gltf").string();
    std::ofstream(file) << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}, {"attributes": {"POSITION": 0}, "indices": 2}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 6, "type": "VEC3", "min": [0, 0, 0], "max": [3, 1, 0]},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
                    {"bufferView": 1, "byteOffset": 6, "componentType": 5123, "count": 3, "type": "SCALAR"}],
      "bufferViews": [{"buffer": 0, "byteLength": 72}, {"buffer": 0, "byteOffset": 72, "byteLength": 12}],
      "buffers": [{"byteLength": 84, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAQAAAAAAAAAAAAABAQAAAAAAAAAAAAAAAQAAAgD8AAAAAAAABAAIAAwAEAAUA"}]})";
    obscura::Scene s = obscura::load_scene(file);
    fs::remove_all(dir);
    ASSERT_EQ(s.triangle_count(), 2u);
    EXPECT_EQ(s.positions.size(), 6u);
    // The second triangle still has its own corners: (2,0,0), (3,0,0), (2,1,0).
    const uint32_t* t = &s.indices[3];
    EXPECT_EQ(s.positions[t[0]], obscura::dvec3(2, 0, 0));
    EXPECT_EQ(s.positions[t[1]], obscura::dvec3(3, 0, 0));
    EXPECT_EQ(s.positions[t[2]], obscura::dvec3(2, 1, 0));
}

TEST_F(BadInput, HugeOrSpecialFilesAreRefusedWithoutReadingThem) {
    // tinygltf reads every external file whole: a URI naming a huge file (here sparse, so it costs
    // no disk) would read 3 GiB of zeros before anything could fail, and /dev/zero would never end.
    Triangle t;
    auto sparse = [&](const std::string& name, uint64_t bytes, const std::string& head) {
        write_bytes(file(name), head);
        fs::resize_file(file(name), bytes);
    };
    sparse("huge.bin", uint64_t(3) << 30, t.bin());
    write_bytes(file("huge_buffer.gltf"), Triangle::gltf("huge.bin").dump());
    expect_error(file("huge_buffer.gltf"), {"2 GiB"});

    write_bytes(file("tri.bin"), t.bin());
    sparse("huge.png", uint64_t(3) << 30, std::string("\x89PNG\r\n\x1a\n", 8));
    write_bytes(file("huge_image.gltf"), Triangle::textured("tri.bin", "huge.png").dump());
    expect_error(file("huge_image.gltf"), {"256 MiB"});  // images have their own cap (scene/uri_policy.h)

    sparse("huge.glb", uint64_t(3) << 30, "glTF");
    expect_error(file("huge.glb"), {"2 GiB"});

    write_bytes(file("zero.gltf"), Triangle::gltf("/dev/zero").dump());
    expect_error(file("zero.gltf"), {"outside the scene's folder"});
}
