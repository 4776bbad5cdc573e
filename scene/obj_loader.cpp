// Wavefront OBJ through Debian's tinyobjloader: triangulated faces, Kd/Ks/Ns materials.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "scene/scene.h"
#include "scene/uri_policy.h"

namespace obscura {
namespace {
// tinyobjloader reads a coordinate it cannot parse ("nan", "abc") as 0 without a word, so the
// vertex lines are checked here first: each of x, y, z must be a finite number.
void check_vertex_lines(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    for (size_t number = 1; std::getline(f, line); ++number) {
        size_t at = line.find_first_not_of(" \t");
        if (at == std::string::npos || line[at] != 'v' || at + 1 >= line.size() || (line[at + 1] != ' ' && line[at + 1] != '\t')) continue;
        std::istringstream ls(line.substr(at + 1));
        std::string token;
        for (int k = 0; k < 3 && ls >> token; ++k) {
            char* end = nullptr;
            double v = std::strtod(token.c_str(), &end);
            std::string where = "line " + std::to_string(number) + ": vertex coordinate '" + token + "'";
            if (end == token.c_str() || *end != '\0') fail(path, where + " is not a number");
            if (!std::isfinite(v)) fail(path, where + " is not finite");
        }
    }
}

// An mtllib is read as any file a scene names (scene/uri_policy.h): inside the OBJ's folder unless
// external URIs are allowed, a regular file, at most kMaxSceneFileBytes. A missing .mtl stays what
// tinyobjloader makes it (the default material); a refused one is an error after loading.
class PolicyMaterialReader : public tinyobj::MaterialReader {
  public:
    explicit PolicyMaterialReader(const std::string& obj_path) : obj_path_(obj_path) {}
    bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials, std::map<std::string, int>* names,
                    std::string* warn, std::string* err) override {
        std::vector<uint8_t> bytes;
        const FileRead read = read_scene_resource(obj_path_, name, kMaxSceneFileBytes, kMaxSceneFileBytes, bytes);
        if (!read.ok) {
            if (read.why != "does not exist" && refused_.empty()) refused_ = "mtllib '" + name + "' " + read.why;
            return false;
        }
        std::istringstream in(std::string(bytes.begin(), bytes.end()));
        tinyobj::LoadMtl(names, materials, &in, warn, err);
        return true;
    }
    const std::string& refused() const { return refused_; }

  private:
    std::string obj_path_, refused_;
};
}  // namespace

Scene load_obj(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) fail(path, "no such file");
    if (std::filesystem::is_directory(path, ec)) fail(path, "is a folder, not an OBJ file");
    require_regular_scene_file(path);
    check_vertex_lines(path);
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::vector<uint8_t> bytes;
    const FileRead read = read_regular_file(path, kMaxSceneFileBytes, kMaxSceneFileBytes, bytes);
    if (!read.ok) fail(path, read.why);
    std::istringstream obj(std::string(bytes.begin(), bytes.end()));
    PolicyMaterialReader mtl(path);
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &obj, &mtl, true))
        fail(path, "not a valid OBJ file: " + (err.empty() ? std::string("tinyobjloader could not parse it") : err));
    if (!mtl.refused().empty()) fail(path, mtl.refused());
    Scene scene;
    scene.name = path;
    scene.ambient = vec3(0.15f);
    for (const auto& m : materials) {
        Material mat;
        mat.name = m.name;
        mat.diffuse = vec3(m.diffuse[0], m.diffuse[1], m.diffuse[2]);
        mat.specular = vec3(m.specular[0], m.specular[1], m.specular[2]);
        mat.shininess = std::clamp(float(m.shininess), 1.0f, 10000.0f);
        mat.opacity = float(m.dissolve);
        scene.materials.push_back(mat);
    }
    Material fallback;
    fallback.name = "default";
    set_from_metallic_roughness(fallback, vec3(0.8f), 0.0f, 0.6f);
    scene.materials.push_back(fallback);
    const uint32_t fallback_index = uint32_t(materials.size());

    size_t vertex_count = attrib.vertices.size() / 3;
    size_t normal_count = attrib.normals.size() / 3;
    size_t uv_count = attrib.texcoords.size() / 2;
    for (size_t s = 0; s < shapes.size(); ++s) {
        const tinyobj::mesh_t& mesh = shapes[s].mesh;
        // One Scene mesh per (shape, material) so every triangle keeps its material; OBJ indexes
        // positions, normals and uvs separately, so vertices are expanded per corner.
        std::map<uint32_t, std::vector<size_t>> faces_by_material;
        for (size_t f = 0; f < mesh.material_ids.size(); ++f) {
            int mid = mesh.material_ids[f];
            uint32_t m = (mid >= 0 && size_t(mid) < materials.size()) ? uint32_t(mid) : fallback_index;
            faces_by_material[m].push_back(f);
        }
        for (const auto& [material, faces] : faces_by_material) {
            std::vector<dvec3> pos;
            std::vector<vec3> nrm;
            std::vector<vec2> uv;
            std::vector<uint32_t> idx;
            bool all_normals = true, all_uvs = true;
            for (size_t f : faces) {
                if (mesh.num_face_vertices[f] != 3) continue;
                for (int k = 0; k < 3; ++k) {
                    const tinyobj::index_t& ix = mesh.indices[3 * f + size_t(k)];
                    if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= vertex_count)
                        fail(path, "face " + std::to_string(f) + " of shape '" + shapes[s].name + "' refers to vertex " + std::to_string(ix.vertex_index) + " which does not exist");
                    const float* v = &attrib.vertices[3 * size_t(ix.vertex_index)];
                    pos.emplace_back(v[0], v[1], v[2]);
                    if (ix.normal_index >= 0 && size_t(ix.normal_index) < normal_count) {
                        const float* n = &attrib.normals[3 * size_t(ix.normal_index)];
                        nrm.emplace_back(n[0], n[1], n[2]);
                    } else {
                        all_normals = false;
                    }
                    if (ix.texcoord_index >= 0 && size_t(ix.texcoord_index) < uv_count) {
                        const float* t = &attrib.texcoords[2 * size_t(ix.texcoord_index)];
                        uv.emplace_back(t[0], 1.0f - t[1]);  // OBJ's v points up, textures' rows go down
                    } else {
                        all_uvs = false;
                    }
                    idx.push_back(uint32_t(idx.size()));
                }
            }
            for (const dvec3& p : pos)
                if (!all_finite(p)) fail(path, "a vertex position is not finite");
            if (!all_normals) {
                // Without normals, share positions so generated normals are smooth across faces.
                std::map<std::tuple<double, double, double>, uint32_t> unique;
                std::vector<dvec3> shared;
                for (uint32_t& i : idx) {
                    auto key = std::make_tuple(pos[i].x, pos[i].y, pos[i].z);
                    auto [it, added] = unique.emplace(key, uint32_t(shared.size()));
                    if (added) shared.push_back(pos[i]);
                    i = it->second;
                }
                pos = std::move(shared);
                nrm.clear();
                uv.clear();
            } else {
                std::vector<vec3> fallback_normals = generate_normals(pos, idx);
                for (size_t i = 0; i < nrm.size(); ++i) nrm[i] = safe_normalize(nrm[i], fallback_normals[i]);
            }
            if (!all_uvs) uv.clear();
            if (idx.empty()) continue;
            append_mesh(scene, pos, std::move(nrm), uv, idx, material, uint32_t(s));
        }
    }
    scene.validate();
    return scene;
}
}  // namespace obscura
