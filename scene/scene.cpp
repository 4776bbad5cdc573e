// The Scene helpers every producer of scenes shares: bounds, validation, framing, mesh appending,
// normal generation and the metallic-roughness to Blinn-Phong mapping. Loading lives elsewhere
// (gltf_loader.cpp, obj_loader.cpp, builtin_scenes.cpp).
#include "scene/scene.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <string>

#include "core/error.h"

namespace obscura {

void Scene::bounds(dvec3& lo, dvec3& hi) const {
    if (positions.empty()) {
        lo = hi = dvec3(0.0);
        return;
    }
    lo = hi = positions[0];
    for (const dvec3& p : positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
}

namespace {
std::string scene_label(const Scene& scene) { return scene.name.empty() ? std::string("<unnamed scene>") : scene.name; }
}  // namespace

// Every later stage indexes these arrays without checks, so this is the one place that makes
// sure they agree; a failure names the scene and the first offending element.
void Scene::validate() const {
    const std::string file = scene_label(*this);
    const size_t vertex_count = positions.size();
    if (normals.size() != vertex_count)
        fail(file, std::to_string(normals.size()) + " normals for " + std::to_string(vertex_count) + " positions");
    if (!uvs.empty() && uvs.size() != vertex_count)
        fail(file, std::to_string(uvs.size()) + " uvs for " + std::to_string(vertex_count) + " positions");
    if (indices.size() % 3 != 0)
        fail(file, "index count " + std::to_string(indices.size()) + " is not a multiple of 3");
    const size_t triangles = triangle_count();
    if (triangle_material.size() != triangles)
        fail(file, std::to_string(triangle_material.size()) + " triangle materials for " + std::to_string(triangles) +
                       " triangles");
    // Object ids are labels (a glTF primitive, a builtin part), not indices into an array, so
    // only their count is checked.
    if (triangle_object.size() != triangles)
        fail(file, std::to_string(triangle_object.size()) + " triangle objects for " + std::to_string(triangles) +
                       " triangles");
    for (size_t i = 0; i < indices.size(); ++i)
        if (indices[i] >= vertex_count)
            fail(file, "index " + std::to_string(i) + " is " + std::to_string(indices[i]) + ", but there are only " +
                           std::to_string(vertex_count) + " vertices");
    for (size_t t = 0; t < triangles; ++t)
        if (triangle_material[t] >= materials.size())
            fail(file, "triangle " + std::to_string(t) + " uses material " + std::to_string(triangle_material[t]) +
                           ", but there are only " + std::to_string(materials.size()) + " materials");
    for (size_t m = 0; m < materials.size(); ++m) {
        const Material& mat = materials[m];
        for (const TextureSlot* slot : {&mat.base_color_texture, &mat.metallic_roughness_texture, &mat.normal_texture,
                                        &mat.occlusion_texture, &mat.emissive_texture}) {
            int tex = slot->texture;
            if (tex < -1 || (tex >= 0 && size_t(tex) >= textures.size()))
                fail(file, "material " + std::to_string(m) + " uses texture " + std::to_string(tex) +
                               ", but there are only " + std::to_string(textures.size()) + " textures");
            if (slot->texcoord != 0 && slot->texcoord != 1)
                fail(file, "material " + std::to_string(m) + " reads TEXCOORD_" + std::to_string(slot->texcoord) +
                               " (only TEXCOORD_0 and TEXCOORD_1 are read)");
        }
    }
    auto same_count = [&](size_t n, const char* what) {
        if (n != 0 && n != vertex_count)
            fail(file, std::to_string(n) + " " + what + " for " + std::to_string(vertex_count) + " positions");
    };
    same_count(uvs1.size(), "TEXCOORD_1 uvs");
    same_count(colors.size(), "vertex colours");
    same_count(tangents.size(), "tangents");
    for (size_t i = 0; i < vertex_count; ++i) {
        if (!all_finite(positions[i])) fail(file, "position " + std::to_string(i) + " is not finite");
        if (!all_finite(normals[i])) fail(file, "normal " + std::to_string(i) + " is not finite");
    }
}

// Looks from the front (+z) and a little above (+y) at the bounding sphere, backed off until
// the sphere fits both the vertical and the horizontal field of view, so every vertex is seen.
Camera frame_bounds(const Scene& scene, float aspect) {
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    const dvec3 centre = 0.5 * (lo + hi);
    const double radius = std::max(0.5 * glm::length(hi - lo), 1e-3);

    Camera camera;
    camera.yfov = glm::radians(45.0f);
    camera.aspect = aspect;
    // An unknown aspect (0) frames for a square image; any wider image then sees more, not less.
    const double framing_aspect = aspect > 0.f ? double(aspect) : 1.0;
    const double half_v = 0.5 * double(camera.yfov);
    const double half_h = std::atan(std::tan(half_v) * framing_aspect);
    const double half_min = std::min(half_v, half_h);
    const double distance = 1.1 * radius / std::sin(half_min);  // 10% margin

    const double elevation = glm::radians(20.0);
    const dvec3 to_camera(0.0, std::sin(elevation), std::cos(elevation));
    camera.position = centre + distance * to_camera;
    camera.forward = vec3(-to_camera);
    camera.right = glm::normalize(glm::cross(camera.forward, vec3(0, 1, 0)));
    camera.up = glm::cross(camera.right, camera.forward);
    // The sphere lies within [distance - radius, distance + radius] along forward; distance >
    // 1.1 radius, so the near plane stays in front of the camera with room to spare.
    // Clamped to the largest float, for bounds near float's range (where the conversion would be
    // undefined and give infinite planes).
    const double largest = double(std::numeric_limits<float>::max());
    camera.znear = float(std::min(std::max(0.5 * (distance - radius), 1e-4 * distance), largest));
    camera.zfar = float(std::min(1.5 * (distance + radius), largest));
    return camera;
}

namespace {
// Appends one mesh's attribute to the scene's, all-or-nothing: once any mesh has it, the ones
// before and after it without it are padded with `pad`. Whether the scene has it is decided
// before padding (the padding of the first mesh is empty).
template <class T>
void append_attribute(std::vector<T>& scene_values, const std::vector<T>& values, size_t base, size_t count, T pad) {
    if (scene_values.empty() && values.empty()) return;
    scene_values.resize(base, pad);
    if (values.empty()) scene_values.resize(base + count, pad);
    else scene_values.insert(scene_values.end(), values.begin(), values.end());
}
}  // namespace

void append_mesh(Scene& scene, const std::vector<dvec3>& positions, std::vector<vec3> normals,
                 const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices, uint32_t material,
                 uint32_t object, const ExtraAttributes& extra) {
    const std::string file = scene_label(scene);
    if (indices.size() % 3 != 0)
        fail(file, "append_mesh: index count " + std::to_string(indices.size()) + " is not a multiple of 3");
    for (uint32_t i : indices)
        if (i >= positions.size())
            fail(file, "append_mesh: index " + std::to_string(i) + " out of range for " +
                           std::to_string(positions.size()) + " vertices");
    if (normals.empty()) normals = generate_normals(positions, indices);
    if (normals.size() != positions.size())
        fail(file, "append_mesh: " + std::to_string(normals.size()) + " normals for " +
                       std::to_string(positions.size()) + " positions");
    if (!uvs.empty() && uvs.size() != positions.size())
        fail(file, "append_mesh: " + std::to_string(uvs.size()) + " uvs for " + std::to_string(positions.size()) +
                       " positions");
    auto check_count = [&](size_t n, const char* what) {
        if (n != 0 && n != positions.size())
            fail(file, "append_mesh: " + std::to_string(n) + " " + what + " for " + std::to_string(positions.size()) + " positions");
    };
    check_count(extra.uvs1.size(), "TEXCOORD_1 uvs");
    check_count(extra.colors.size(), "vertex colours");
    check_count(extra.tangents.size(), "tangents");
    const size_t base = scene.positions.size();
    if (base + positions.size() > size_t(UINT32_MAX))
        fail(file, "append_mesh: more than 2^32 - 1 vertices");
    append_attribute(scene.uvs1, extra.uvs1, base, positions.size(), vec2(0.0f));
    append_attribute(scene.colors, extra.colors, base, positions.size(), vec4(1.0f));
    append_attribute(scene.tangents, extra.tangents, base, positions.size(), vec4(0.0f));

    append_attribute(scene.uvs, uvs, base, positions.size(), vec2(0.0f));
    scene.positions.insert(scene.positions.end(), positions.begin(), positions.end());
    scene.normals.insert(scene.normals.end(), normals.begin(), normals.end());
    // No reserve() here: an exact reserve per call would reallocate on every append (quadratic).
    const size_t first_index = scene.indices.size();
    scene.indices.insert(scene.indices.end(), indices.begin(), indices.end());
    for (size_t k = first_index; k < scene.indices.size(); ++k) scene.indices[k] += uint32_t(base);
    const size_t triangles = indices.size() / 3;
    scene.triangle_material.insert(scene.triangle_material.end(), triangles, material);
    scene.triangle_object.insert(scene.triangle_object.end(), triangles, object);
}

// The unnormalised cross product is twice the face area along the face normal, so summing it
// weights each face by its area; a zero-area (or non-finite) face adds nothing.
std::vector<vec3> generate_normals(const std::vector<dvec3>& positions, const std::vector<uint32_t>& indices) {
    std::vector<dvec3> sums(positions.size(), dvec3(0.0));
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        if (a >= positions.size() || b >= positions.size() || c >= positions.size()) continue;
        dvec3 n = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
        if (!all_finite(n) || glm::dot(n, n) == 0.0) continue;
        sums[a] += n;
        sums[b] += n;
        sums[c] += n;
    }
    std::vector<vec3> normals(positions.size());
    for (size_t i = 0; i < sums.size(); ++i) {
        // Normalise in double first: float could overflow or underflow on the raw sum.
        dvec3 s = sums[i];
        double len = glm::length(s);
        normals[i] = (len > 0.0 && std::isfinite(len)) ? safe_normalize(vec3(s / len), vec3(0, 0, 1)) : vec3(0, 0, 1);
    }
    return normals;
}

BlinnPhong blinn_phong_from_metallic_roughness(vec3 base_color, float metallic, float roughness) {
    metallic = std::isfinite(metallic) ? clamp01(metallic) : 0.0f;
    roughness = std::isfinite(roughness) ? std::clamp(roughness, 0.03f, 1.0f) : 1.0f;
    BlinnPhong b;
    b.diffuse = base_color * (1.0f - metallic);
    b.specular = glm::mix(vec3(0.04f), base_color, metallic);
    float r2 = roughness * roughness;
    b.shininess = std::clamp(2.0f / (r2 * r2) - 2.0f, 1.0f, 10000.0f);
    return b;
}

void set_from_metallic_roughness(Material& m, vec3 base_color, float metallic, float roughness) {
    BlinnPhong b = blinn_phong_from_metallic_roughness(base_color, metallic, roughness);
    m.diffuse = b.diffuse;
    m.specular = b.specular;
    m.shininess = b.shininess;
    m.base_color = base_color;
    m.metallic = metallic;
    m.roughness = roughness;
}

}  // namespace obscura
