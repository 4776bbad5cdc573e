#pragma once
// Scenes test_voxel.cpp and bench/bench_voxel.cpp share: triangles straight into a Scene, and
// builtin:spheres without its floor, whose margin of tens to thousands of metres (wide enough for
// the builtin camera) would make a fine voxel grid large.
#include <string>
#include <vector>

#include "scene/scene.h"

namespace obscura::testing {
// A scene of one material from triangles given as vertex triples (scene.h's append_mesh).
inline Scene triangles_scene(const std::vector<dvec3>& vertices) {
    Scene s;
    s.materials.push_back(Material{});
    std::vector<uint32_t> idx(vertices.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
    append_mesh(s, vertices, {}, {}, idx, 0, 0);
    return s;
}

// builtin:spheres' spheres alone: every triangle but the floor's (the first object built), unindexed.
inline Scene spheres_without_floor(const std::string& spec) {
    const Scene full = make_builtin(spec);
    std::vector<dvec3> vertices;
    vertices.reserve(full.indices.size());
    for (size_t t = 0; t < full.triangle_count(); ++t)
        if (full.triangle_object[t] != full.triangle_object[0])
            for (int k = 0; k < 3; ++k) vertices.push_back(full.positions[full.indices[3 * t + size_t(k)]]);
    return triangles_scene(vertices);
}
}  // namespace obscura::testing
