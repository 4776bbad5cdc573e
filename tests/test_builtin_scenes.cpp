// The builtin scenes and the Scene helpers they are built with: every builtin loads and
// validates, winds consistently with its normals, closes its solids, has a usable camera, and
// refuses bad specs; frame_bounds sees every vertex.
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "scene/scene.h"
#include "test_support.h"

namespace obscura {
namespace {

// The builtins with their defaults plus a few parameter variants worth covering.
std::vector<std::string> specs_to_check() {
    std::vector<std::string> specs = builtin_names();
    for (const char* s : {"spheres?n=3&seg=7&layers=2", "spheres?n=1&seg=4", "colonnade?rows=1&columns=1&seg=3&lights=0",
                          "colonnade?lights=100", "wall?H=2&size=10", "ceiling?h=0.25", "plane?size=5"})
        specs.push_back(s);
    return specs;
}

std::string message_of(const std::string& spec) {
    try {
        make_builtin(spec);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

void expect_orthonormal(const Camera& c, const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_TRUE(all_finite(c.position));
    EXPECT_TRUE(all_finite(c.right) && all_finite(c.up) && all_finite(c.forward));
    EXPECT_NEAR(glm::length(c.right), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::length(c.up), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::length(c.forward), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(c.right, c.up), 0.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(c.right, c.forward), 0.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(c.up, c.forward), 0.0f, 1e-5f);
    EXPECT_LT(glm::length(glm::cross(c.forward, c.up) - c.right), 1e-5f) << "not right-handed";
    EXPECT_GT(c.yfov, 0.0f);
    EXPECT_LT(c.yfov, 3.1f);
    EXPECT_GT(c.znear, 0.0f);
    EXPECT_TRUE(c.zfar == 0.0f || c.zfar > c.znear);
}

// Whether p is inside the camera's view frustum (aspect 0 taken as square).
bool in_frustum(const Camera& c, dvec3 p, float aspect) {
    dvec3 d = p - c.position;
    double z = glm::dot(d, dvec3(c.forward)), x = glm::dot(d, dvec3(c.right)), y = glm::dot(d, dvec3(c.up));
    double t = std::tan(0.5 * double(c.yfov));
    double a = aspect > 0.f ? aspect : 1.0;
    bool depth_ok = z >= c.znear && (c.zfar == 0.0f || z <= c.zfar);
    return depth_ok && std::abs(y) <= z * t * (1 + 1e-9) && std::abs(x) <= z * t * a * (1 + 1e-9);
}

// Positions welded to a 1e-9 m grid, so seam and corner duplicates become one key.
using Key = std::tuple<int64_t, int64_t, int64_t>;
Key weld(dvec3 p) { return {std::llround(p.x * 1e9), std::llround(p.y * 1e9), std::llround(p.z * 1e9)}; }

// Triangles of each object id.
std::map<uint32_t, std::vector<size_t>> triangles_by_object(const Scene& s) {
    std::map<uint32_t, std::vector<size_t>> objects;
    for (size_t t = 0; t < s.triangle_count(); ++t) objects[s.triangle_object[t]].push_back(t);
    return objects;
}

// A closed, consistently oriented surface uses every directed edge once and its reverse once.
bool is_closed_and_oriented(const Scene& s, const std::vector<size_t>& triangles) {
    std::map<std::pair<Key, Key>, int> edges;
    for (size_t t : triangles)
        for (int e = 0; e < 3; ++e) {
            Key a = weld(s.positions[s.indices[3 * t + e]]), b = weld(s.positions[s.indices[3 * t + (e + 1) % 3]]);
            if (a == b) return false;  // degenerate edge
            edges[{a, b}]++;
        }
    for (const auto& [edge, count] : edges) {
        auto reverse = edges.find({edge.second, edge.first});
        if (count != 1 || reverse == edges.end() || reverse->second != 1) return false;
    }
    return true;
}

// Divergence theorem: positive for an outward-wound closed surface.
double signed_volume(const Scene& s, const std::vector<size_t>& triangles) {
    double v = 0.0;
    for (size_t t : triangles) {
        dvec3 a = s.positions[s.indices[3 * t]], b = s.positions[s.indices[3 * t + 1]], c = s.positions[s.indices[3 * t + 2]];
        v += glm::dot(a, glm::cross(b, c)) / 6.0;
    }
    return v;
}

TEST(BuiltinScenes, NamesListed) {
    std::set<std::string> names;
    for (const std::string& n : builtin_names()) names.insert(n);
    for (const char* n : {"cornell", "spheres", "colonnade", "plane", "wall", "ceiling"}) EXPECT_TRUE(names.count(n)) << n;
}

TEST(BuiltinScenes, EveryBuiltinLoadsAndValidates) {
    for (const std::string& spec : specs_to_check()) {
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        EXPECT_NO_THROW(s.validate());
        EXPECT_EQ(s.name, "builtin:" + spec);
        EXPECT_GT(s.triangle_count(), 0u);
        EXPECT_FALSE(s.materials.empty());
        ASSERT_FALSE(s.cameras.empty());
        EXPECT_FALSE(s.lights.empty());
        EXPECT_GT(s.ambient.x, 0.0f);
        for (const Light& l : s.lights) {
            EXPECT_TRUE(all_finite(l.position) && all_finite(l.direction) && all_finite(l.color));
            EXPECT_GT(l.intensity, 0.0f);
        }
        for (const Material& m : s.materials) {
            EXPECT_GE(m.shininess, 1.0f);
            EXPECT_LE(m.shininess, 10000.0f);
        }
    }
}

TEST(BuiltinScenes, WindingAgreesWithNormals) {
    for (const std::string& spec : specs_to_check()) {
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        size_t bad = 0, degenerate = 0;
        for (size_t t = 0; t < s.triangle_count(); ++t) {
            uint32_t i[3] = {s.indices[3 * t], s.indices[3 * t + 1], s.indices[3 * t + 2]};
            dvec3 n = glm::cross(s.positions[i[1]] - s.positions[i[0]], s.positions[i[2]] - s.positions[i[0]]);
            if (glm::length(n) == 0.0) ++degenerate;
            for (uint32_t v : i) {
                EXPECT_NEAR(glm::length(s.normals[v]), 1.0f, 1e-5f);
                if (!(glm::dot(n, dvec3(s.normals[v])) > 0.0)) ++bad;
            }
        }
        EXPECT_EQ(bad, 0u);
        EXPECT_EQ(degenerate, 0u);
    }
}

TEST(BuiltinScenes, SolidsAreClosedAndWoundOutward) {
    // Object 0 of spheres and colonnade is the floor; cornell's boxes are objects 5 and 6.
    for (std::string spec : {"cornell", "spheres?n=2&seg=12&layers=2", "colonnade", "colonnade?rows=1&seg=3"}) {
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        auto objects = triangles_by_object(s);
        uint32_t first_solid = spec == "cornell" ? 5 : 1;
        size_t solids = 0;
        for (const auto& [id, tris] : objects) {
            if (id < first_solid) continue;
            ++solids;
            EXPECT_TRUE(is_closed_and_oriented(s, tris)) << "object " << id;
            EXPECT_GT(signed_volume(s, tris), 0.0) << "object " << id;
        }
        EXPECT_GT(solids, 0u);
    }
}

TEST(BuiltinScenes, CornellRoom) {
    Scene s = make_builtin("cornell");
    EXPECT_EQ(s.triangle_count(), 5u * 2 + 2 * 12);
    dvec3 lo, hi;
    s.bounds(lo, hi);
    EXPECT_NEAR(lo.x, -1.0, 1e-12);
    EXPECT_NEAR(hi.x, 1.0, 1e-12);
    EXPECT_NEAR(lo.y, 0.0, 1e-12);
    EXPECT_NEAR(hi.y, 2.0, 1e-12);
    EXPECT_NEAR(lo.z, -1.0, 1e-12);
    EXPECT_NEAR(hi.z, 1.0, 1e-12);
    auto objects = triangles_by_object(s);
    ASSERT_EQ(objects.size(), 7u);
    // Box volumes: 165^3 and 165^2 x 330 in the classic units, scaled by 2/555.
    const double unit = 2.0 / 555.0;
    EXPECT_NEAR(signed_volume(s, objects[5]), 165.0 * 165.0 * 330.0 * std::pow(unit, 3), 1e-9);
    EXPECT_NEAR(signed_volume(s, objects[6]), std::pow(165.0 * unit, 3), 1e-9);
    // The light is inside the room, the camera in front of the opening looking in.
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_GT(s.lights[0].position.y, 1.5);
    EXPECT_LT(s.lights[0].position.y, 2.0);
    EXPECT_GT(s.cameras[0].position.z, 1.0);
    EXPECT_LT(s.cameras[0].forward.z, -0.9f);
    // Left red, right green: the material of the wall facing +x is reddish.
    for (size_t t = 0; t < s.triangle_count(); ++t) {
        vec3 n = s.normals[s.indices[3 * t]];
        const Material& m = s.materials[s.triangle_material[t]];
        if (s.triangle_object[t] >= 5) continue;
        if (n.x > 0.5f) {
            EXPECT_GT(m.diffuse.x, 2 * m.diffuse.y);
        }
        if (n.x < -0.5f) {
            EXPECT_GT(m.diffuse.y, 2 * m.diffuse.x);
        }
    }
}

TEST(BuiltinScenes, SphereTriangleCountsMatchFormula) {
    for (auto [n, seg, layers] : {std::tuple{10, 32, 1}, {1, 4, 1}, {3, 7, 2}, {2, 64, 3}, {4, 5, 1}}) {
        std::string spec = "spheres?n=" + std::to_string(n) + "&seg=" + std::to_string(seg) + "&layers=" + std::to_string(layers);
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        size_t per_sphere = 2 * size_t(seg) * size_t(seg / 2 - 1);
        EXPECT_EQ(s.triangle_count(), 2 + size_t(n) * n * layers * per_sphere);
        EXPECT_EQ(triangles_by_object(s).size(), 1 + size_t(n) * n * layers);
    }
    EXPECT_EQ(make_builtin("spheres").triangle_count(), make_builtin("spheres?n=10&seg=32&layers=1").triangle_count());
}

TEST(BuiltinScenes, SpheresRestOnTheFloor) {
    Scene s = make_builtin("spheres?n=3&seg=16&layers=2");
    auto objects = triangles_by_object(s);
    for (const auto& [id, tris] : objects) {
        double lo = 1e30, hi = -1e30;
        for (size_t t : tris)
            for (int e = 0; e < 3; ++e) {
                lo = std::min(lo, s.positions[s.indices[3 * t + e]].y);
                hi = std::max(hi, s.positions[s.indices[3 * t + e]].y);
            }
        EXPECT_NEAR(lo, 0.0, 1e-12) << "object " << id;  // floor, and each sphere's south pole
        if (id > 0) {
            EXPECT_NEAR(hi, 1.0, 1e-12) << "object " << id;
        }
    }
    // Some glossy materials and some matte ones.
    bool glossy = false, matte = false;
    for (const Material& m : s.materials) (m.specular.x > 0.f ? glossy : matte) = true;
    EXPECT_TRUE(glossy && matte);
}

TEST(BuiltinScenes, ColonnadeLights) {
    Scene s = make_builtin("colonnade");
    size_t points = 0;
    std::set<std::tuple<float, float, float>> colours;
    for (const Light& l : s.lights)
        if (l.type == LightType::Point) {
            ++points;
            EXPECT_GT(l.range, 0.0f);
            colours.insert({l.color.x, l.color.y, l.color.z});
        }
    EXPECT_EQ(points, 32u);
    EXPECT_GT(colours.size(), 16u);
    size_t few = 0;
    for (const Light& l : make_builtin("colonnade?lights=5").lights) few += l.type == LightType::Point;
    EXPECT_EQ(few, 5u);
}

TEST(BuiltinScenes, BoundsAreSane) {
    for (const std::string& spec : specs_to_check()) {
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        dvec3 lo, hi;
        s.bounds(lo, hi);
        EXPECT_TRUE(all_finite(lo) && all_finite(hi));
        EXPECT_LT(lo.x, hi.x);
        EXPECT_LE(lo.y, hi.y);  // plane is flat
        EXPECT_LT(lo.z, hi.z);
        EXPECT_NEAR(lo.y, 0.0, 1e-12);  // everything stands on the floor at y = 0
        EXPECT_LT(glm::length(hi - lo), 1e4);
    }
    dvec3 lo, hi;
    make_builtin("ceiling?h=0.25&size=3").bounds(lo, hi);
    EXPECT_EQ(lo, dvec3(-3, 0, -3));
    EXPECT_EQ(hi, dvec3(3, 0.25, 3));
    make_builtin("wall?H=2&size=10").bounds(lo, hi);
    EXPECT_EQ(lo, dvec3(-10, 0, 0));
    EXPECT_EQ(hi, dvec3(10, 2, 10));
    Scene empty;
    empty.bounds(lo, hi);
    EXPECT_EQ(lo, dvec3(0.0));
    EXPECT_EQ(hi, dvec3(0.0));
}

TEST(BuiltinScenes, CamerasAreOrthonormalAndSeeTheScene) {
    for (const std::string& spec : specs_to_check()) {
        SCOPED_TRACE(spec);
        Scene s = make_builtin(spec);
        for (const Camera& c : s.cameras) {
            expect_orthonormal(c, spec);
            size_t seen = 0;
            for (const dvec3& p : s.positions) seen += in_frustum(c, p, 1.0f);
            // The big planes' corners are out of view; check the centre of attention instead.
            dvec3 lo, hi;
            s.bounds(lo, hi);
            dvec3 focus = s.positions.size() > 8 ? 0.5 * (lo + hi) : dvec3(0.0);
            EXPECT_TRUE(seen > 0 || in_frustum(c, dvec3(focus.x, 0.0, focus.z), 1.0f));
        }
    }
}

TEST(BuiltinScenes, BadSpecsThrowNamingTheSpec) {
    struct Case {
        const char* spec;
        const char* must_mention;
    };
    for (Case c : {Case{"nosuch", "valid names: cornell"}, Case{"", "valid names"}, Case{"spheres?n=0", "valid parameters"},
                   Case{"spheres?n=abc", "n ("}, Case{"spheres?q=1", "unknown parameter 'q'"},
                   Case{"spheres?n", "key=value"}, Case{"spheres?=3", "key=value"}, Case{"spheres?n=1.5", "integer"},
                   Case{"spheres?n=3&n=4", "twice"}, Case{"cornell?x=1", "takes no parameters"},
                   Case{"spheres?n=1000&seg=4096&layers=10", "limit"}, Case{"spheres?n=300&seg=256", "limit"},
                   Case{"plane?size=inf", "size"}, Case{"plane?size=nan", "size"}, Case{"ceiling?h=-1", "h ("},
                   Case{"wall?h=1", "unknown parameter 'h'"}, Case{"spheres?n=10x", "bad value"},
                   Case{"Cornell", "unknown builtin scene"}}) {
        SCOPED_TRACE(c.spec);
        std::string message = message_of(c.spec);
        EXPECT_NE(message.find(std::string("builtin:") + c.spec + ": "), std::string::npos) << message;
        EXPECT_NE(message.find(c.must_mention), std::string::npos) << message;
    }
}

TEST(FrameBounds, SeesEveryVertex) {
    for (const std::string& spec : specs_to_check()) {
        Scene s = make_builtin(spec);
        for (float aspect : {1.0f, 16.0f / 9.0f, 0.5f, 0.0f, 3.0f}) {
            SCOPED_TRACE(spec + " aspect " + std::to_string(aspect));
            Camera c = frame_bounds(s, aspect);
            expect_orthonormal(c, spec);
            EXPECT_FLOAT_EQ(c.yfov, glm::radians(45.0f));
            EXPECT_EQ(c.aspect, aspect);
            EXPECT_GT(c.zfar, c.znear);
            // From the front (+z) and above (+y), looking toward the centre.
            dvec3 lo, hi;
            s.bounds(lo, hi);
            dvec3 centre = 0.5 * (lo + hi);
            EXPECT_GT(c.position.z, hi.z);
            EXPECT_GT(c.position.y, centre.y);
            EXPECT_GT(glm::dot(glm::normalize(centre - c.position), dvec3(c.forward)), 0.99999);
            size_t outside = 0;
            for (const dvec3& p : s.positions) outside += !in_frustum(c, p, aspect);
            EXPECT_EQ(outside, 0u);
        }
    }
}

TEST(FrameBounds, EmptyAndPointScenesStayFinite) {
    Scene empty;
    expect_orthonormal(frame_bounds(empty, 1.0f), "empty");
    Scene point;
    point.positions = {dvec3(1e6, -3, 2)};
    point.normals = {vec3(0, 0, 1)};
    Camera c = frame_bounds(point, 1.5f);
    expect_orthonormal(c, "point");
    EXPECT_TRUE(in_frustum(c, point.positions[0], 1.5f));
}

TEST(SceneHelpers, GenerateNormalsIsAreaWeightedAndNeverNaN) {
    // Vertex 0 is shared by a big triangle facing +y and a small one facing +x; vertex 6 by nothing;
    // vertices 7-9 form a degenerate (collinear) face, 10 has a NaN position.
    std::vector<dvec3> p = {{0, 0, 0}, {0, 0, 2}, {2, 0, 0}, {0, 0, 0.5}, {0, 0.5, 0}, {0, 0, 0},
                            {5, 5, 5}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {NAN, 0, 0}};
    std::vector<uint32_t> idx = {0, 1, 2, 0, 4, 3, 7, 8, 9, 10, 7, 8, 0, 1, 99};
    std::vector<vec3> n = generate_normals(p, idx);
    ASSERT_EQ(n.size(), p.size());
    // Areas 2 and 1/8 (cross lengths 4 and 1/4): normalize((1/4, 4, 0)).
    vec3 expected = glm::normalize(vec3(0.25f, 4.0f, 0.0f));
    EXPECT_LT(glm::length(n[0] - expected), 1e-6f);
    EXPECT_LT(glm::length(n[1] - vec3(0, 1, 0)), 1e-6f);
    EXPECT_LT(glm::length(n[3] - vec3(1, 0, 0)), 1e-6f);
    EXPECT_EQ(n[5], vec3(0, 0, 1));
    EXPECT_EQ(n[6], vec3(0, 0, 1));
    for (int i : {7, 8, 9, 10}) EXPECT_EQ(n[i], vec3(0, 0, 1)) << i;
    for (vec3 v : n) EXPECT_TRUE(all_finite(v));
}

TEST(SceneHelpers, AppendMeshOffsetsIndicesAndPadsUvs) {
    Scene s;
    s.name = "test-scene";
    s.materials.resize(2);
    append_mesh(s, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {}, {}, {0, 1, 2}, 0, 7);
    EXPECT_TRUE(s.uvs.empty());
    EXPECT_LT(glm::length(s.normals[0] - vec3(0, 0, 1)), 1e-6f);  // generated: CCW seen from +z
    append_mesh(s, {{0, 0, 1}, {0, 1, 1}, {1, 0, 1}}, {}, {{0, 0}, {0, 1}, {1, 0}}, {0, 1, 2}, 1, 8);
    ASSERT_EQ(s.uvs.size(), 6u);
    EXPECT_EQ(s.uvs[0], vec2(0.0f));
    EXPECT_EQ(s.uvs[4], vec2(0, 1));
    EXPECT_EQ(s.indices, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(s.triangle_material, (std::vector<uint32_t>{0, 1}));
    EXPECT_EQ(s.triangle_object, (std::vector<uint32_t>{7, 8}));
    EXPECT_LT(glm::length(s.normals[3] - vec3(0, 0, -1)), 1e-6f);
    append_mesh(s, {{0, 0, 2}}, {vec3(0, 1, 0)}, {}, {}, 0, 9);
    EXPECT_EQ(s.uvs.size(), 7u);
    EXPECT_NO_THROW(s.validate());
    try {
        append_mesh(s, {{0, 0, 0}}, {}, {}, {0, 0, 1}, 0, 0);
        FAIL() << "no throw";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("test-scene"), std::string::npos) << e.what();
    }
    EXPECT_THROW(append_mesh(s, {{0, 0, 0}}, {vec3(0, 0, 1), vec3(0, 0, 1)}, {}, {}, 0, 0), Error);
    EXPECT_THROW(append_mesh(s, {{0, 0, 0}}, {}, {}, {0, 0}, 0, 0), Error);
}

TEST(SceneHelpers, ValidateNamesTheSceneAndTheProblem) {
    auto make = [] {
        Scene s;
        s.name = "broken.gltf";
        s.materials.resize(1);
        append_mesh(s, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {}, {}, {0, 1, 2}, 0, 0);
        return s;
    };
    EXPECT_NO_THROW(make().validate());
    auto expect_fails = [](const Scene& s, const char* what) {
        try {
            s.validate();
            ADD_FAILURE() << "no throw for " << what;
        } catch (const Error& e) {
            std::string m = e.what();
            EXPECT_EQ(m.rfind("broken.gltf: ", 0), 0u) << m;
            EXPECT_NE(m.find(what), std::string::npos) << m;
        }
    };
    Scene s = make();
    s.normals.pop_back();
    expect_fails(s, "normals");
    s = make();
    s.uvs.resize(2);
    expect_fails(s, "uvs");
    s = make();
    s.indices[2] = 3;
    expect_fails(s, "vertices");
    s = make();
    s.indices.push_back(0);
    expect_fails(s, "multiple of 3");
    s = make();
    s.triangle_material[0] = 1;
    expect_fails(s, "material");
    s = make();
    s.triangle_object.clear();
    expect_fails(s, "objects");
    s = make();
    s.positions[1].y = INFINITY;
    expect_fails(s, "position 1");
    s = make();
    s.normals[2].x = NAN;
    expect_fails(s, "normal 2");
    s = make();
    s.materials[0].base_color_texture.texture = 0;
    expect_fails(s, "texture");
}

TEST(SceneHelpers, MetallicRoughnessMapping) {
    Material m;
    set_from_metallic_roughness(m, vec3(0.5f, 0.25f, 1.0f), 0.0f, 1.0f);
    EXPECT_EQ(m.diffuse, vec3(0.5f, 0.25f, 1.0f));
    EXPECT_LT(glm::length(m.specular - vec3(0.04f)), 1e-7f);
    EXPECT_EQ(m.shininess, 1.0f);
    set_from_metallic_roughness(m, vec3(0.5f, 0.25f, 1.0f), 1.0f, 0.5f);
    EXPECT_EQ(m.diffuse, vec3(0.0f));
    EXPECT_LT(glm::length(m.specular - vec3(0.5f, 0.25f, 1.0f)), 1e-7f);
    EXPECT_FLOAT_EQ(m.shininess, 2.0f / 0.0625f - 2.0f);
    set_from_metallic_roughness(m, vec3(1.0f), 0.5f, 0.0f);  // r clamps to 0.03: alpha to 10000
    EXPECT_EQ(m.shininess, 10000.0f);
    EXPECT_LT(glm::length(m.diffuse - vec3(0.5f)), 1e-7f);
    EXPECT_LT(glm::length(m.specular - vec3(0.52f)), 1e-6f);
    set_from_metallic_roughness(m, vec3(1.0f), 0.0f, 0.1f);
    EXPECT_FLOAT_EQ(m.shininess, std::min(2.0f / 1e-4f - 2.0f, 10000.0f));
    set_from_metallic_roughness(m, vec3(1.0f), 0.0f, 0.2f);
    EXPECT_NEAR(m.shininess, 2.0f / 0.0016f - 2.0f, 0.01f);
}

}  // namespace
}  // namespace obscura
