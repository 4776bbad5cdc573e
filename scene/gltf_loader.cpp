// glTF 2.0 (.gltf and .glb) through tinygltf, flattened into world-space triangles.
// The structural validator (gltf_validator.h) runs first, so by the time tinygltf parses the
// file the references and ranges are known good; every read below still checks its bounds,
// because the loader must not crash on anything the validator lets through.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "scene/glb.h"
#include "scene/gltf_materials.h"
#include "scene/gltf_normalise.h"
#include "scene/gltf_validator.h"
#include "scene/scene.h"
#include "scene/texture_limits.h"
#include "scene/uri_policy.h"

namespace obscura {
namespace {

constexpr uint32_t kUnused = 0xffffffffu;

struct Loader {
    const std::string& path;
    const tinygltf::Model& model;
    Scene& scene;
    std::vector<uint32_t> material_base;  // glTF material index -> Scene::materials index
    bool warned_skipped_mode = false;
    uint32_t next_object = 0;
    std::vector<int> camera_source;  // per Scene::cameras entry: its index in the glTF cameras array

    [[noreturn]] void error(const std::string& what) const { fail(path, what); }

    // Reads accessor `index` as `components` floats per element (normalized integers mapped to
    // [0,1] or [-1,1] as glTF specifies), applying sparse substitution. Bounds-checked.
    std::vector<float> read_floats(int index, int components, const std::string& where) const {
        if (index < 0 || size_t(index) >= model.accessors.size()) error(where + ": accessor " + std::to_string(index) + " does not exist");
        const tinygltf::Accessor& a = model.accessors[size_t(index)];
        int n = tinygltf::GetNumComponentsInType(uint32_t(a.type));
        if (n != components) error(where + ": accessor " + std::to_string(index) + " has " + std::to_string(n) + " components, expected " + std::to_string(components));
        std::vector<float> out(a.count * size_t(components), 0.0f);
        if (a.bufferView >= 0) read_view(a.bufferView, a.byteOffset, a.componentType, a.normalized, components, a.count, out.data(), where);
        if (a.sparse.isSparse) {
            size_t count = size_t(std::max(a.sparse.count, 0));
            std::vector<uint32_t> idx = read_index_view(a.sparse.indices.bufferView, size_t(std::max(a.sparse.indices.byteOffset, 0)),
                                                        a.sparse.indices.componentType, count, where + " (sparse indices)");
            std::vector<float> values(count * size_t(components));
            read_view(a.sparse.values.bufferView, size_t(std::max(a.sparse.values.byteOffset, 0)), a.componentType, a.normalized,
                      components, count, values.data(), where + " (sparse values)");
            for (size_t k = 0; k < count; ++k) {
                if (idx[k] >= a.count) error(where + ": sparse index " + std::to_string(idx[k]) + " is past the accessor's count " + std::to_string(a.count));
                std::memcpy(&out[size_t(idx[k]) * components], &values[k * components], sizeof(float) * size_t(components));
            }
        }
        return out;
    }

    const unsigned char* view_bytes(int view, size_t offset, size_t stride, size_t element_bytes, size_t count,
                                    const std::string& where) const {
        if (view < 0 || size_t(view) >= model.bufferViews.size()) error(where + ": bufferView " + std::to_string(view) + " does not exist");
        const tinygltf::BufferView& bv = model.bufferViews[size_t(view)];
        if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size()) error(where + ": buffer " + std::to_string(bv.buffer) + " does not exist");
        const std::vector<unsigned char>& data = model.buffers[size_t(bv.buffer)].data;
        // The last element ends at offset + (count-1)*stride + element_bytes, inside the view and the buffer.
        if (count == 0) return nullptr;
        size_t need = offset + (count - 1) * stride + element_bytes;
        if (need > bv.byteLength || bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
            error(where + ": accessor data runs past the end of bufferView " + std::to_string(view) + " or its buffer");
        return data.data() + bv.byteOffset + offset;
    }

    void read_view(int view, size_t offset, int component_type, bool normalized, int components, size_t count, float* out,
                   const std::string& where) const {
        int csize = tinygltf::GetComponentSizeInBytes(uint32_t(component_type));
        if (csize <= 0) error(where + ": unknown componentType " + std::to_string(component_type));
        size_t element = size_t(csize) * size_t(components);
        size_t stride = element;
        if (view >= 0 && size_t(view) < model.bufferViews.size() && model.bufferViews[size_t(view)].byteStride)
            stride = model.bufferViews[size_t(view)].byteStride;
        if (stride < element) error(where + ": byteStride is smaller than an element");
        const unsigned char* base = view_bytes(view, offset, stride, element, count, where);
        for (size_t i = 0; i < count; ++i) {
            const unsigned char* e = base + i * stride;
            for (int c = 0; c < components; ++c) out[i * components + c] = component(e + size_t(c) * csize, component_type, normalized);
        }
    }

    static float component(const unsigned char* p, int type, bool normalized) {
        switch (type) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p, 4); return v; }
            case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(float(v) / 127.0f, -1.0f) : float(v); }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { uint8_t v = *p; return normalized ? float(v) / 255.0f : float(v); }
            case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(float(v) / 32767.0f, -1.0f) : float(v); }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? float(v) / 65535.0f : float(v); }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return float(v); }
            default: return 0.0f;
        }
    }

    std::vector<uint32_t> read_index_view(int view, size_t offset, int type, size_t count, const std::string& where) const {
        int csize = tinygltf::GetComponentSizeInBytes(uint32_t(type));
        if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            error(where + ": indices must be unsigned byte, short or int");
        size_t stride = size_t(csize);
        if (view >= 0 && size_t(view) < model.bufferViews.size() && model.bufferViews[size_t(view)].byteStride)
            stride = model.bufferViews[size_t(view)].byteStride;
        const unsigned char* base = view_bytes(view, offset, stride, size_t(csize), count, where);
        std::vector<uint32_t> out(count);
        for (size_t i = 0; i < count; ++i) {
            const unsigned char* e = base + i * stride;
            if (csize == 1) out[i] = *e;
            else if (csize == 2) { uint16_t v; std::memcpy(&v, e, 2); out[i] = v; }
            else { uint32_t v; std::memcpy(&v, e, 4); out[i] = v; }
        }
        return out;
    }

    std::vector<uint32_t> read_indices(int index, const std::string& where) const {
        if (index < 0 || size_t(index) >= model.accessors.size()) error(where + ": accessor " + std::to_string(index) + " does not exist");
        const tinygltf::Accessor& a = model.accessors[size_t(index)];
        if (a.type != TINYGLTF_TYPE_SCALAR) error(where + ": index accessor must be SCALAR");
        if (a.sparse.isSparse) {  // rare: read through the float path, exact for indices below 2^24
            std::vector<float> f = read_floats(index, 1, where);
            std::vector<uint32_t> out(f.size());
            for (size_t i = 0; i < f.size(); ++i) out[i] = uint32_t(f[i]);
            return out;
        }
        if (a.bufferView < 0) return std::vector<uint32_t>(a.count, 0u);
        return read_index_view(a.bufferView, a.byteOffset, a.componentType, a.count, where);
    }

    uint32_t material_index(int gltf_material) const {
        if (gltf_material < 0 || size_t(gltf_material) >= model.materials.size()) return uint32_t(model.materials.size());
        return uint32_t(gltf_material);
    }

    static dmat4 local_transform(const tinygltf::Node& n) {
        if (n.matrix.size() == 16) {
            dmat4 m;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[size_t(c * 4 + r)];
            return m;
        }
        dmat4 t(1.0), r(1.0), s(1.0);
        if (n.translation.size() == 3) t = glm::translate(dmat4(1.0), dvec3(n.translation[0], n.translation[1], n.translation[2]));
        if (n.rotation.size() == 4) r = glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
        if (n.scale.size() == 3) s = glm::scale(dmat4(1.0), dvec3(n.scale[0], n.scale[1], n.scale[2]));
        return t * r * s;
    }

    void visit(int node_index, const dmat4& parent, std::vector<uint8_t>& on_path, int depth) {
        if (node_index < 0 || size_t(node_index) >= model.nodes.size()) error("node " + std::to_string(node_index) + " does not exist");
        if (on_path[size_t(node_index)]) error("/nodes/" + std::to_string(node_index) + ": the node hierarchy has a cycle");
        if (depth > 1024) error("/nodes/" + std::to_string(node_index) + ": the node hierarchy is deeper than 1024");
        on_path[size_t(node_index)] = 1;
        const tinygltf::Node& n = model.nodes[size_t(node_index)];
        dmat4 world = parent * local_transform(n);
        for (int k = 0; k < 16; ++k)
            if (!std::isfinite(world[k / 4][k % 4])) error("/nodes/" + std::to_string(node_index) + ": transform is not finite");
        if (n.mesh >= 0) add_mesh(n.mesh, world, node_index);
        if (n.camera >= 0) add_camera(n.camera, world);
        auto light = n.extensions.find("KHR_lights_punctual");
        if (light != n.extensions.end() && light->second.Has("light")) add_light(light->second.Get("light").GetNumberAsInt(), world);
        for (int child : n.children) visit(child, world, on_path, depth + 1);
        on_path[size_t(node_index)] = 0;
    }

    void add_camera(int index, const dmat4& world) {
        if (index < 0 || size_t(index) >= model.cameras.size()) error("camera " + std::to_string(index) + " does not exist");
        const tinygltf::Camera& gc = model.cameras[size_t(index)];
        const std::string where = "/cameras/" + std::to_string(index);
        Camera c;
        c.name = gc.name;
        // glTF 2.0 section 3.10: the camera looks along its node's local -Z with +Y up. Only the
        // rotation counts (a scaled node must not scale the view): the axes are normalised.
        c.position = dvec3(world[3]);
        c.forward = safe_normalize(vec3(-dvec3(world[2])), vec3(0, 0, -1));
        c.up = safe_normalize(vec3(dvec3(world[1])), vec3(0, 1, 0));
        c.right = glm::cross(c.forward, c.up);
        if (gc.type == "orthographic") {
            c.orthographic = true;
            c.xmag = float(gc.orthographic.xmag);
            c.ymag = float(gc.orthographic.ymag);
            c.znear = float(gc.orthographic.znear);
            c.zfar = float(gc.orthographic.zfar);
            if (!std::isfinite(c.xmag) || !std::isfinite(c.ymag) || c.xmag == 0.0f || c.ymag == 0.0f)
                error(where + ": orthographic xmag and ymag must be finite and non-zero");
            if (!(c.znear >= 0.0f) || !(c.zfar > c.znear)) error(where + ": orthographic znear must be >= 0 and zfar greater");
        } else if (gc.type == "perspective") {
            c.yfov = float(gc.perspective.yfov);
            c.aspect = float(gc.perspective.aspectRatio);
            c.znear = float(gc.perspective.znear);
            c.zfar = float(gc.perspective.zfar);
            if (!(c.yfov > 0.0f) || !(c.znear > 0.0f)) error(where + ": yfov and znear must be positive");
        } else {
            error(where + ": unknown camera type '" + gc.type + "'");
        }
        scene.cameras.push_back(c);
        camera_source.push_back(index);
    }

    // --camera N counts cameras in glTF order: by their index in the cameras array (a camera on
    // several nodes once per node, in node order). A camera no node uses has no place and is absent.
    void order_cameras() {
        std::vector<size_t> order(scene.cameras.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return camera_source[a] < camera_source[b]; });
        std::vector<Camera> sorted;
        for (size_t i : order) sorted.push_back(scene.cameras[i]);
        scene.cameras = std::move(sorted);
    }

    void add_light(int index, const dmat4& world) {
        if (index < 0 || size_t(index) >= model.lights.size()) error("KHR_lights_punctual light " + std::to_string(index) + " does not exist");
        const tinygltf::Light& gl = model.lights[size_t(index)];
        Light l;
        l.type = gl.type == "spot" ? LightType::Spot : gl.type == "directional" ? LightType::Directional : LightType::Point;
        if (gl.color.size() == 3) l.color = vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
        l.intensity = float(gl.intensity);
        l.range = float(std::max(gl.range, 0.0));
        l.position = dvec3(world[3]);
        l.direction = safe_normalize(vec3(-dvec3(world[2])), vec3(0, 0, -1));
        l.inner_cone = float(gl.spot.innerConeAngle);
        l.outer_cone = float(gl.spot.outerConeAngle);
        if (!all_finite(l.color) || !std::isfinite(l.intensity) || l.intensity < 0.0f) error("KHR_lights_punctual light " + std::to_string(index) + ": colour or intensity is not finite and non-negative");
        scene.lights.push_back(l);
    }

    void add_mesh(int mesh_index, const dmat4& world, int node_index) {
        if (mesh_index < 0 || size_t(mesh_index) >= model.meshes.size()) error("mesh " + std::to_string(mesh_index) + " does not exist");
        const tinygltf::Mesh& mesh = model.meshes[size_t(mesh_index)];
        glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(world)));
        bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& prim = mesh.primitives[p];
            std::string where = "/meshes/" + std::to_string(mesh_index) + "/primitives/" + std::to_string(p);
            int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                if (!warned_skipped_mode) std::cerr << "obscura: warning: " << path << ": skipping point and line primitives (" << where << ")\n";
                warned_skipped_mode = true;
                continue;
            }
            auto pos_it = prim.attributes.find("POSITION");
            if (pos_it == prim.attributes.end()) continue;  // nothing to draw
            std::vector<float> pos = read_floats(pos_it->second, 3, where + "/attributes/POSITION");
            size_t vcount = pos.size() / 3;
            std::vector<float> nrm, uv, uv1, colour, tangent;
            if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) nrm = read_floats(it->second, 3, where + "/attributes/NORMAL");
            if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) uv = read_floats(it->second, 2, where + "/attributes/TEXCOORD_0");
            if (auto it = prim.attributes.find("TEXCOORD_1"); it != prim.attributes.end()) uv1 = read_floats(it->second, 2, where + "/attributes/TEXCOORD_1");
            if (auto it = prim.attributes.find("TANGENT"); it != prim.attributes.end()) tangent = read_floats(it->second, 4, where + "/attributes/TANGENT");
            int colour_components = 4;
            if (auto it = prim.attributes.find("COLOR_0"); it != prim.attributes.end()) {
                // VEC3 or VEC4 (glTF 3.7.2.1); RGB colours get alpha 1.
                if (it->second >= 0 && size_t(it->second) < model.accessors.size() && model.accessors[size_t(it->second)].type == TINYGLTF_TYPE_VEC3)
                    colour_components = 3;
                colour = read_floats(it->second, colour_components, where + "/attributes/COLOR_0");
            }
            if (nrm.size() != pos.size()) nrm.clear();
            if (uv.size() / 2 != vcount) uv.clear();
            if (uv1.size() / 2 != vcount) uv1.clear();
            if (tangent.size() / 4 != vcount) tangent.clear();
            if (colour.size() / size_t(colour_components) != vcount) colour.clear();
            std::vector<uint32_t> order;
            if (prim.indices >= 0) {
                order = read_indices(prim.indices, where + "/indices");
            } else {
                order.resize(vcount);
                for (size_t i = 0; i < vcount; ++i) order[i] = uint32_t(i);
            }
            for (uint32_t i : order)
                if (i >= vcount) error(where + "/indices: index " + std::to_string(i) + " is past the vertex count " + std::to_string(vcount));
            std::vector<uint32_t> tris = assemble_triangles(order, mode);
            if (mirrored)
                for (size_t t = 0; t < tris.size(); t += 3) std::swap(tris[t + 1], tris[t + 2]);
            // Primitives may share one large vertex accessor and each draw only a range of it:
            // keep just the vertices this primitive's triangles use (in first-use order), so a
            // shared accessor is not copied, transformed and rasterized once per primitive.
            std::vector<uint32_t> remap(vcount, kUnused), used;
            for (uint32_t& i : tris) {
                if (remap[i] == kUnused) {
                    remap[i] = uint32_t(used.size());
                    used.push_back(i);
                }
                i = remap[i];
            }
            std::vector<dvec3> wpos(used.size());
            for (size_t k = 0; k < used.size(); ++k) {
                size_t i = used[k];
                dvec3 local(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
                if (!all_finite(local)) error(where + "/attributes/POSITION: vertex " + std::to_string(i) + " is not finite");
                wpos[k] = dvec3(world * dvec4(local, 1.0));
            }
            std::vector<vec3> wnrm;
            if (!nrm.empty()) {
                wnrm.resize(used.size());
                std::vector<vec3> fallback = generate_normals(wpos, tris);
                for (size_t k = 0; k < used.size(); ++k) {
                    size_t i = used[k];
                    vec3 n(normal_matrix * glm::dvec3(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]));
                    wnrm[k] = safe_normalize(n, fallback[k]);
                }
            }
            std::vector<vec2> wuv;
            if (!uv.empty()) {
                wuv.resize(used.size());
                for (size_t k = 0; k < used.size(); ++k) wuv[k] = vec2(uv[2 * used[k]], uv[2 * used[k] + 1]);
            }
            ExtraAttributes extra;
            if (!uv1.empty()) {
                extra.uvs1.resize(used.size());
                for (size_t k = 0; k < used.size(); ++k) extra.uvs1[k] = vec2(uv1[2 * used[k]], uv1[2 * used[k] + 1]);
            }
            if (!colour.empty()) {
                extra.colors.resize(used.size());
                for (size_t k = 0; k < used.size(); ++k) {
                    const float* c = &colour[size_t(colour_components) * used[k]];
                    vec4 v(c[0], c[1], c[2], colour_components == 4 ? c[3] : 1.0f);
                    extra.colors[k] = all_finite(vec3(v)) && std::isfinite(v.w) ? v : vec4(1.0f);
                }
            }
            if (!tangent.empty()) {
                // Tangents are directions on the surface: they transform with the model matrix
                // (not its inverse transpose); a mirroring transform flips the bitangent's sign.
                extra.tangents.resize(used.size());
                const glm::dmat3 model_matrix(world);
                for (size_t k = 0; k < used.size(); ++k) {
                    const float* t = &tangent[4 * used[k]];
                    vec3 xyz = safe_normalize(vec3(model_matrix * glm::dvec3(t[0], t[1], t[2])), vec3(0.0f));
                    float w = (t[3] < 0.0f ? -1.0f : 1.0f) * (mirrored ? -1.0f : 1.0f);
                    extra.tangents[k] = vec4(xyz, w);
                }
            }
            (void)node_index;
            append_mesh(scene, wpos, std::move(wnrm), wuv, tris, material_index(prim.material), next_object++, extra);
        }
    }

    // TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN into a list, keeping each triangle's winding as
    // the glTF spec defines it (strips alternate the order of the first two vertices).
    static std::vector<uint32_t> assemble_triangles(const std::vector<uint32_t>& v, int mode) {
        std::vector<uint32_t> t;
        if (mode == TINYGLTF_MODE_TRIANGLES) {
            t.assign(v.begin(), v.begin() + (v.size() / 3) * 3);
        } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            for (size_t i = 2; i < v.size(); ++i) {
                if (i % 2 == 0) t.insert(t.end(), {v[i - 2], v[i - 1], v[i]});
                else t.insert(t.end(), {v[i - 1], v[i - 2], v[i]});
            }
        } else {
            for (size_t i = 2; i < v.size(); ++i) t.insert(t.end(), {v[0], v[i - 1], v[i]});
        }
        return t;
    }
};

// What glTF can define that a still frame of Obscura does not draw: animations, skins and morph
// targets. The scene is drawn at rest (node transforms, base mesh), and the user is told so.
void warn_unsupported_motion(const std::string& path, const tinygltf::Model& model) {
    size_t morphed = 0;
    for (const tinygltf::Mesh& mesh : model.meshes)
        for (const tinygltf::Primitive& p : mesh.primitives) morphed += p.targets.empty() ? 0 : 1;
    auto count = [](size_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); };
    std::string skipped;
    if (!model.animations.empty()) skipped += count(model.animations.size(), "animation");
    if (!model.skins.empty()) skipped += (skipped.empty() ? "" : ", ") + count(model.skins.size(), "skin");
    if (morphed) skipped += (skipped.empty() ? "" : ", ") + count(morphed, "primitive") + " with morph targets";
    if (!skipped.empty())
        std::cerr << "obscura: warning: " << path << ": " << skipped
                  << " ignored; the scene is drawn at rest (node transforms as written, base meshes)\n";
}

bool is_png_or_jpeg(const unsigned char* bytes, int size) {
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    if (size >= 8 && std::memcmp(bytes, png, 8) == 0) return true;
    return size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
}

// The texture bytes the images decoded so far will take (one mip chain each), and why the first
// image that did not fit was refused.
struct ImageBudget {
    uint64_t limit = 0;  // scene_texture_limit()
    uint64_t texture_bytes = 0;
    std::string refused;
};

// tinygltf's own image decoder, for PNG and JPEG, the formats of glTF 2.0 (section 3.8.2); any
// other (WebP, KTX2, or one only stb knows) is left without pixels, and the material loader
// (gltf_materials.cpp) warns, naming it, and renders without that texture. Before decoding, the
// size the header declares must fit texture_limits.h's limits; an image that does not, or a PNG
// or JPEG that does not decode, is an error naming the image's file (tinygltf's message gives
// only the image's index).
bool load_image_naming_file(tinygltf::Image* image, const int index, std::string* err, std::string* warn, int req_width,
                            int req_height, const unsigned char* bytes, int size, void* user) {
    const std::string name = "/images/" + std::to_string(index) + (image->uri.empty() ? std::string() : " ('" + image->uri + "')");
    if (!is_png_or_jpeg(bytes, size)) {
        image->width = image->height = 0;
        image->image.clear();
        return true;
    }
    const std::optional<ImageSize> declared = declared_image_size(bytes, size_t(size));
    if (!declared) {  // stb_image would find no size either
        if (err) *err += name + " cannot be decoded: no PNG IHDR or JPEG frame header gives its size";
        return false;
    }
    ImageBudget& budget = *static_cast<ImageBudget*>(user);
    budget.refused = reserve_texture_bytes(name, declared->width, declared->height, budget.limit, budget.texture_bytes);
    if (!budget.refused.empty()) {
        if (err) *err += budget.refused;
        return false;
    }
    std::string decode_error;
    if (tinygltf::LoadImageData(image, index, &decode_error, warn, req_width, req_height, bytes, size, nullptr)) return true;
    if (err) *err += decode_error + name + " cannot be decoded";
    return false;
}

bool has_glb_magic(const std::string& path) {
    std::vector<uint8_t> head;
    const FileRead read = read_regular_file(path, 4, kMaxSceneFileBytes, head);
    return read.ok && head.size() == 4 && std::memcmp(head.data(), "glTF", 4) == 0;
}

// What tinygltf may read besides the scene file: every external file goes through read_scene_resource
// (scene/uri_policy.h), a buffer no further than its declared byteLength (tinygltf then requires
// exactly that many bytes), anything else (an image) up to kMaxImageFileBytes.
struct ResourceReads {
    std::string scene_file;
    std::map<std::string, uint64_t> buffer_bytes;  // tinygltf-decoded buffer URI -> byteLength
};

// tinygltf's decoding of a URI before it asks for the file (dlib's urldecode: '+' is a space).
std::string tinygltf_decoded(const std::string& uri) {
    std::string out;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '+') out += ' ';
        else if (uri[i] == '%' && uri.size() > i + 2) {
            auto hex = [](char c) { return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : 0; };
            out += char((hex(uri[i + 1]) << 4) | hex(uri[i + 2]));
            i += 2;
        } else out += uri[i];
    }
    return out;
}

// The buffers' URIs and byteLengths, from the JSON (of a .gltf, or a .glb's JSON chunk) the
// validator has already accepted.
std::map<std::string, uint64_t> declared_buffer_bytes(const std::vector<uint8_t>& file, bool glb) {
    std::map<std::string, uint64_t> out;
    const uint8_t* begin = file.data();
    const uint8_t* end = file.data() + file.size();
    if (glb) {
        const GlbChunks chunks = glb_chunks(file.data(), file.size());
        if (!chunks.json) return out;
        begin = file.data() + chunks.json->offset;
        end = begin + chunks.json->length;
    }
    const nlohmann::json doc = nlohmann::json::parse(begin, end, nullptr, false);
    if (!doc.is_object() || !doc.contains("buffers") || !doc["buffers"].is_array()) return out;
    for (const auto& b : doc["buffers"]) {
        if (!b.is_object() || !b.contains("uri") || !b["uri"].is_string()) continue;
        if (!b.contains("byteLength") || !b["byteLength"].is_number_unsigned()) continue;
        uint64_t& limit = out[tinygltf_decoded(b["uri"].get<std::string>())];
        limit = std::max(limit, b["byteLength"].get<uint64_t>());
    }
    return out;
}

bool resource_exists(const std::string&, void*) { return true; }  // read_resource decides
std::string resource_path_unchanged(const std::string& path, void*) { return path; }
bool read_resource(std::vector<unsigned char>* out, std::string* err, const std::string& uri, void* user) {
    const auto& reads = *static_cast<const ResourceReads*>(user);
    const auto buffer = reads.buffer_bytes.find(uri);
    const uint64_t limit = buffer != reads.buffer_bytes.end() ? buffer->second : kMaxImageFileBytes;
    std::vector<uint8_t> bytes;
    const FileRead read = read_scene_resource(reads.scene_file, uri, limit, std::max(limit, kMaxImageFileBytes), bytes);
    if (!read.ok) {
        if (err) *err += "'" + uri + "' " + read.why;
        return false;
    }
    out->assign(bytes.begin(), bytes.end());
    return true;
}
bool refuse_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not supported";
    return false;
}
}  // namespace

Scene load_gltf(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) fail(path, "no such file");
    if (std::filesystem::is_directory(path, ec)) fail(path, "is a folder, not a glTF file");
    require_regular_scene_file(path);
    require_valid_gltf(path);

    // The file is read here and tinygltf parses it from memory with an empty base folder, so every
    // external file it wants arrives at read_resource as the decoded URI itself, to be resolved
    // against this file's folder by the URI policy (tinygltf would otherwise also try the working
    // directory, and read any file whole).
    std::vector<uint8_t> bytes;
    const FileRead read = read_regular_file(path, kMaxSceneFileBytes, kMaxSceneFileBytes, bytes);
    if (!read.ok) fail(path, read.why);
    // Valid glTF that tinygltf 2.7 refuses is rewritten first (gltf_normalise.h); a file that
    // needs no rewrite is handed over as it is.
    const NormalisedGltf normalised = normalise_gltf(path, bytes);
    for (const std::string& w : normalised.warnings) std::cerr << "obscura: warning: " << path << ": " << w << "\n";
    if (normalised.changed) {
        if (normalised.binary) bytes = make_glb(normalised.json, normalised.bin);
        else bytes.assign(normalised.json.begin(), normalised.json.end());
    }
    const bool glb = normalised.binary;
    ResourceReads reads{path, declared_buffer_bytes(bytes, glb)};

    tinygltf::TinyGLTF reader;
    reader.SetStoreOriginalJSONForExtrasAndExtensions(true);
    ImageBudget images{scene_texture_limit(), 0, {}};
    reader.SetImageLoader(load_image_naming_file, &images);
    reader.SetFsCallbacks({resource_exists, resource_path_unchanged, read_resource, refuse_write, &reads});
    tinygltf::Model model;
    std::string err, warn;
    bool ok = glb ? reader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), "")
                  : reader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                               unsigned(bytes.size()), "");
    if (!images.refused.empty()) fail(path, images.refused);
    if (!ok) fail(path, "not a valid glTF file: " + (err.empty() ? std::string("tinygltf could not parse it") : err));

    Scene scene;
    scene.name = path;
    scene.ambient = vec3(0.15f);
    Loader loader{path, model, scene, {}, false, 0, {}};
    load_gltf_materials(path, model, scene);
    warn_unsupported_motion(path, model);
    int scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
    std::vector<uint8_t> on_path(model.nodes.size(), 0);
    if (!model.scenes.empty()) {
        if (size_t(scene_index) >= model.scenes.size()) fail(path, "default scene " + std::to_string(scene_index) + " does not exist");
        const tinygltf::Scene& s = model.scenes[size_t(scene_index)];
        scene.extras_json = s.extras_json_string;
        for (int root : s.nodes) loader.visit(root, dmat4(1.0), on_path, 0);
    } else {
        // No scenes: draw every node that is nobody's child.
        std::vector<uint8_t> is_child(model.nodes.size(), 0);
        for (const auto& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = 1;
        for (size_t i = 0; i < model.nodes.size(); ++i)
            if (!is_child[i]) loader.visit(int(i), dmat4(1.0), on_path, 0);
    }
    loader.order_cameras();
    scene.validate();
    return scene;
}

Scene load_scene(const std::string& spec) {
    if (spec.rfind("builtin:", 0) == 0) return make_builtin(spec.substr(8));
    std::string ext = std::filesystem::path(spec).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".obj") return load_obj(spec);
    if (ext == ".gltf" || ext == ".glb") return load_gltf(spec);
    std::error_code ec;
    if (!std::filesystem::exists(spec, ec)) fail(spec, "no such file (scenes are .gltf, .glb, .obj or builtin:NAME)");
    if (std::filesystem::is_directory(spec, ec)) fail(spec, "is a folder, not a scene file (scenes are .gltf, .glb, .obj or builtin:NAME)");
    require_regular_scene_file(spec);  // before any open that could wait on a FIFO
    if (has_glb_magic(spec)) return load_gltf(spec);
    std::ifstream f(spec, std::ios::binary);
    char first = 0;
    while (f.get(first) && std::isspace(static_cast<unsigned char>(first))) {}
    if (first == '{') return load_gltf(spec);
    fail(spec, "not a glTF, GLB or OBJ file (unknown extension '" + ext + "' and no glTF content)");
}
}  // namespace obscura
