#pragma once
// A Scene is what every later stage reads: world-space triangles (positions in double, so a
// scene far from the origin keeps its precision until the rasterizer makes it camera-relative),
// Blinn-Phong materials, punctual lights, one camera and the ambient light.
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

namespace obscura {

// A texture as linear RGBA floats with its full mip chain (level 0 first, box-filtered down).
struct Texture {
    struct Level { int width = 0, height = 0; std::vector<vec4> texels; };
    std::vector<Level> levels;
    // Trilinear lookup with repeat wrapping; lod in levels (0 = finest).
    vec4 sample(vec2 uv, float lod) const;
};
Texture make_texture(int width, int height, std::vector<vec4> linear_rgba);

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

// Blinn-Phong parameters. From glTF metallic-roughness (see ARCHITECTURE.md, "Materials"):
// k_d = baseColor (1 - metallic), k_s = mix(0.04, baseColor, metallic),
// alpha = 2 / r^4 - 2 with r the perceptual roughness (Walter et al. 2007, Beckmann-to-Phong).
struct Material {
    std::string name;
    vec3 diffuse{0.8f};        // k_d, linear
    vec3 specular{0.0f};       // k_s, linear; zero means "no specular term"
    float shininess = 1.0f;    // alpha, Blinn-Phong exponent, clamped to [1, 10000]
    float opacity = 1.0f;      // baseColorFactor.a
    int base_color_texture = -1;  // index into Scene::textures, multiplies diffuse (and alpha)
    AlphaMode alpha_mode = AlphaMode::Opaque;
    float alpha_cutoff = 0.5f;
    bool double_sided = false;
};

enum class LightType : uint8_t { Point, Spot, Directional };
struct Light {
    LightType type = LightType::Point;
    vec3 color{1.0f};
    float intensity = 1.0f;   // candela (point, spot) or lux (directional), as KHR_lights_punctual
    dvec3 position{0.0};      // world; unused for directional
    vec3 direction{0, 0, -1}; // world, the direction the light points to (spot, directional)
    float range = 0.0f;       // 0 = infinite; else attenuation reaches exactly 0 at range
    float inner_cone = 0.0f;  // radians (spot)
    float outer_cone = 0.785398163f;
};

struct Camera {
    dvec3 position{0.0};
    // Orthonormal, right-handed basis: the camera looks along `forward`, `up` is +y on screen,
    // `right` = cross(forward, up) is +x on screen.
    vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
    float yfov = 0.785398163f;  // radians
    float aspect = 0.0f;        // width / height; 0 = the image's
    float znear = 0.01f;
    float zfar = 0.0f;          // 0 = infinite projection
};

struct Scene {
    std::string name;  // the file or builtin:NAME it came from
    // Triangles: vertex arrays plus three indices per triangle.
    std::vector<dvec3> positions;  // world space
    std::vector<vec3> normals;     // world space, unit; same count as positions
    std::vector<vec2> uvs;         // empty, or same count as positions
    std::vector<uint32_t> indices;            // 3 per triangle, into the vertex arrays
    std::vector<uint32_t> triangle_material;  // 1 per triangle, into materials
    std::vector<uint32_t> triangle_object;    // 1 per triangle: the mesh primitive / object it came from
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Light> lights;
    std::vector<Camera> cameras;   // the scene's cameras, in file order
    vec3 ambient{0.0f};            // L_a, linear radiance of the ambient term
    std::string extras_json;       // the scene's glTF "extras" as JSON text, "" if none

    size_t triangle_count() const { return indices.size() / 3; }
    // Axis-aligned bounds of all vertices; {0,0} for an empty scene.
    void bounds(dvec3& lo, dvec3& hi) const;
    // Throws Error naming the scene if any array is inconsistent or a position is not finite.
    void validate() const;
};

// A camera that frames the scene's bounds from the front and slightly above (+z, +y).
Camera frame_bounds(const Scene& scene, float aspect);

// Appends a triangle mesh in world space (helper for builtin scenes and loaders): one material,
// one object id; normals may be empty (then generated, area-weighted, from the triangles).
void append_mesh(Scene& scene, const std::vector<dvec3>& positions, std::vector<vec3> normals,
                 const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices, uint32_t material, uint32_t object);

// Computes area-weighted vertex normals for the given triangles (degenerate ones add nothing;
// a vertex with no valid face gets +z).
std::vector<vec3> generate_normals(const std::vector<dvec3>& positions, const std::vector<uint32_t>& indices);

// The metallic-roughness to Blinn-Phong mapping documented above.
void set_from_metallic_roughness(Material& m, vec3 base_color, float metallic, float roughness);

// Loads a scene: "builtin:NAME[?k=v&...]", a .gltf/.glb or an .obj file. Throws Error naming
// the file and the problem on any bad input.
Scene load_scene(const std::string& spec);
Scene load_gltf(const std::string& path);
Scene load_obj(const std::string& path);
Scene make_builtin(const std::string& spec);  // spec without the "builtin:" prefix
// The triangles make_builtin(spec) would build, after the same parsing and errors, without building.
uint64_t builtin_triangle_estimate(const std::string& spec);
std::vector<std::string> builtin_names();     // for --help
}  // namespace obscura
