#pragma once
// A Scene is what every later stage reads: world-space triangles (positions in double, so a
// scene far from the origin keeps its precision until the rasterizer makes it camera-relative),
// Blinn-Phong materials, punctual lights, one camera and the ambient light.
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

namespace obscura {

// How a texture is read (a glTF sampler): wrap mode per axis, magnification and minification
// filters (glTF 2.0 section 3.8.4, OpenGL 4.6 section 8.14). glTF leaves an absent filter to the
// implementation: Obscura then filters trilinearly (LINEAR, LINEAR_MIPMAP_LINEAR).
enum class Wrap : uint8_t { Repeat, ClampToEdge, MirroredRepeat };
enum class MinFilter : uint8_t { Nearest, Linear, NearestMipmapNearest, LinearMipmapNearest, NearestMipmapLinear, LinearMipmapLinear };
struct Sampler {
    Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
    bool mag_linear = true;  // false: NEAREST
    MinFilter min = MinFilter::LinearMipmapLinear;
};

// A texture as linear RGBA floats with its full mip chain (level 0 first, box-filtered down).
struct Texture {
    struct Level { int width = 0, height = 0; std::vector<vec4> texels; };
    std::vector<Level> levels;
    // The lookup the sampler asks for at level of detail `lod` (log2 of texels per pixel, 0 =
    // finest): lod <= 0 magnifies (mag filter on level 0), above 0 minifies (min filter, its mip
    // mode choosing one level or blending two). Default: trilinear, repeat.
    vec4 sample(vec2 uv, float lod, const Sampler& sampler = {}) const;
    // Texel (x, y) of `level` after the sampler's wrap modes (for the pixel inspector and tests).
    vec4 texel(int level, long long x, long long y, const Sampler& sampler = {}) const;
};
Texture make_texture(int width, int height, std::vector<vec4> linear_rgba);

// KHR_texture_transform: uv' = offset + R(rotation) (scale * uv), with R = [cos sin; -sin cos]
// as the extension's matrices (translation x rotation x scale) write it.
struct UvTransform {
    vec2 offset{0.0f}, scale{1.0f};
    float rotation = 0.0f;  // radians, counter-clockwise in uv space
    bool identity() const { return offset == vec2(0.0f) && scale == vec2(1.0f) && rotation == 0.0f; }
    vec2 apply(vec2 uv) const;         // the full affine map
    vec2 apply_linear(vec2 d) const;   // its linear part (for uv derivatives)
};

// One texture input of a material (a glTF textureInfo): which texture, which uv set, how sampled.
struct TextureSlot {
    int texture = -1;   // index into Scene::textures; -1 = none
    int texcoord = 0;   // 0: TEXCOORD_0, 1: TEXCOORD_1
    Sampler sampler;
    UvTransform transform;
    bool present() const { return texture >= 0; }
};

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

// Blinn-Phong parameters. From glTF metallic-roughness (see ARCHITECTURE.md, "Materials"):
// k_d = baseColor (1 - metallic), k_s = mix(0.04, baseColor, metallic),
// alpha = 2 / r^4 - 2 with r the perceptual roughness (Walter et al. 2007, Beckmann-to-Phong).
// diffuse/specular/shininess are the mapping of the constant factors; where a texture varies an
// input per pixel, the G-buffer applies the same mapping to the per-pixel values (gbuffer/fragment.h).
struct Material {
    std::string name;
    vec3 diffuse{0.8f};        // k_d, linear
    vec3 specular{0.0f};       // k_s, linear; zero means "no specular term"
    float shininess = 1.0f;    // alpha, Blinn-Phong exponent, clamped to [1, 10000]
    float opacity = 1.0f;      // baseColorFactor.a
    // The glTF inputs the per-pixel mapping starts from (metallic_roughness: the material came
    // from glTF pbrMetallicRoughness; OBJ materials keep Kd, Ks, Ns and only multiply k_d).
    bool metallic_roughness = false;
    vec3 base_color{0.8f};     // baseColorFactor.rgb
    float metallic = 0.0f, roughness = 1.0f;  // metallicFactor, roughnessFactor
    TextureSlot base_color_texture;          // sRGB; rgb multiplies base colour (k_d for OBJ), a the opacity
    TextureSlot metallic_roughness_texture;  // linear; B multiplies metallic, G roughness
    TextureSlot normal_texture;              // linear tangent-space normal map
    float normal_scale = 1.0f;
    TextureSlot occlusion_texture;           // linear; R is the baked ambient occlusion
    float occlusion_strength = 1.0f;
    TextureSlot emissive_texture;            // sRGB
    vec3 emissive{0.0f};                     // emissiveFactor x KHR_materials_emissive_strength
    bool unlit = false;                      // KHR_materials_unlit: base colour only
    AlphaMode alpha_mode = AlphaMode::Opaque;
    float alpha_cutoff = 0.5f;
    bool double_sided = false;
    // Whether k_d, k_s or alpha vary per pixel (a base-colour or metallic-roughness texture).
    bool textured() const { return base_color_texture.present() || metallic_roughness_texture.present(); }
    bool emits() const { return emissive.x > 0.0f || emissive.y > 0.0f || emissive.z > 0.0f; }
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
    std::string name;  // glTF camera name ("" if none), for messages
    dvec3 position{0.0};
    // Orthonormal, right-handed basis: the camera looks along `forward`, `up` is +y on screen,
    // `right` = cross(forward, up) is +x on screen.
    vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
    float yfov = 0.785398163f;  // radians (perspective)
    float aspect = 0.0f;        // width / height; 0 = the image's
    float znear = 0.01f;
    float zfar = 0.0f;          // 0 = infinite projection
    // glTF's orthographic camera: a parallel projection of the box |x| <= xmag, |y| <= ymag
    // (half the width and height of the view, world units) beyond znear.
    bool orthographic = false;
    float xmag = 1.0f, ymag = 1.0f;
};

struct Scene {
    std::string name;  // the file or builtin:NAME it came from
    // Triangles: vertex arrays plus three indices per triangle.
    std::vector<dvec3> positions;  // world space
    std::vector<vec3> normals;     // world space, unit; same count as positions
    std::vector<vec2> uvs;         // TEXCOORD_0: empty, or same count as positions
    std::vector<vec2> uvs1;        // TEXCOORD_1: empty, or same count as positions
    std::vector<vec4> colors;      // COLOR_0 (linear RGBA, multiplies the base colour): empty, or same count
    std::vector<vec4> tangents;    // TANGENT (world xyz, w = bitangent sign): empty, or same count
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

// Per-vertex attributes beyond position, normal and TEXCOORD_0 (each empty or one per vertex).
struct ExtraAttributes {
    std::vector<vec2> uvs1;
    std::vector<vec4> colors;
    std::vector<vec4> tangents;
};
// Appends a triangle mesh in world space (helper for builtin scenes and loaders): one material,
// one object id; normals may be empty (then generated, area-weighted, from the triangles).
// Attributes are all-or-nothing across the scene: a mesh without one is padded (uvs with 0,
// colours with 1, tangents with 0 = "none: derive the frame from the uvs").
void append_mesh(Scene& scene, const std::vector<dvec3>& positions, std::vector<vec3> normals,
                 const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices, uint32_t material, uint32_t object,
                 const ExtraAttributes& extra = {});

// Computes area-weighted vertex normals for the given triangles (degenerate ones add nothing;
// a vertex with no valid face gets +z).
std::vector<vec3> generate_normals(const std::vector<dvec3>& positions, const std::vector<uint32_t>& indices);

// The metallic-roughness to Blinn-Phong mapping documented above, for the constant factors
// (also records them in m.base_color, m.metallic, m.roughness) ...
void set_from_metallic_roughness(Material& m, vec3 base_color, float metallic, float roughness);
// ... and for any values: what the G-buffer applies per pixel.
struct BlinnPhong { vec3 diffuse, specular; float shininess; };
BlinnPhong blinn_phong_from_metallic_roughness(vec3 base_color, float metallic, float roughness);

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
