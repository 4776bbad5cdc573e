// Procedural scenes, so the demo, the tests and the benchmarks need no files:
//   cornell    the Cornell box (Goral et al. 1984), scaled to a 2 m room
//   spheres    a floor with n x n UV spheres resting on it, `layers` grids one behind the other
//   colonnade  a stoa: steps, two rows of columns, lintels, joists, a roof and many coloured lights
//   plane      one large floor (open sky: ambient occlusion must be zero)
//   wall       a floor meeting a tall wall (AO at distance h from an infinite wall)
//   ceiling    a floor under a parallel ceiling at height h (AO between two planes)
// All in metres, +Y up, world space; every closed part winds counter-clockwise seen from
// outside, every open quad counter-clockwise seen from the side its normal points to.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/random.h"
#include "scene/scene.h"

namespace obscura {
namespace {

// Past this the vertex and index arrays alone pass 2 GB; refuse rather than thrash.
constexpr uint64_t kMaxTriangles = 50'000'000;
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Parameters: "name?k=v&k=v", each k declared with its range, so a typo fails loudly.

struct ParamSpec {
    const char* name;
    double default_value, min_value, max_value;
    bool integer;
    const char* help;
};

class Params {
public:
    double get(const std::string& name) const { return values_.at(name); }
    int get_int(const std::string& name) const { return int(values_.at(name)); }
    void set(const std::string& name, double value) { values_[name] = value; }

private:
    std::map<std::string, double> values_;
};

struct BuiltinSpec {
    const char* name;
    const char* description;
    std::vector<ParamSpec> params;
    uint64_t (*triangle_estimate)(const Params&);
    Scene (*build)(const Params&);
};

std::string format_number(double v) {
    char buffer[32];
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, end);
}

std::string describe_params(const BuiltinSpec& spec) {
    if (spec.params.empty()) return std::string(spec.name) + " takes no parameters";
    std::string s = std::string("valid parameters for ") + spec.name + ": ";
    for (size_t i = 0; i < spec.params.size(); ++i) {
        const ParamSpec& p = spec.params[i];
        if (i) s += ", ";
        s += std::string(p.name) + " (" + (p.integer ? "integer " : "") + format_number(p.min_value) + ".." +
             format_number(p.max_value) + ", default " + format_number(p.default_value) + ": " + p.help + ")";
    }
    return s;
}

Params parse_params(const std::string& full_spec, const BuiltinSpec& spec, const std::string& query) {
    const std::string file = "builtin:" + full_spec;
    Params params;
    for (const ParamSpec& p : spec.params) params.set(p.name, p.default_value);
    std::vector<std::string> seen;
    size_t start = 0;
    while (start <= query.size()) {
        size_t end = std::min(query.find('&', start), query.size());
        std::string item = query.substr(start, end - start);
        start = end + 1;
        if (item.empty()) continue;  // tolerate "a=1&&b=2" and a trailing '&'
        size_t eq = item.find('=');
        if (eq == std::string::npos || eq == 0)
            fail(file, "parameter '" + item + "' is not of the form key=value; " + describe_params(spec));
        std::string key = item.substr(0, eq), text = item.substr(eq + 1);
        auto it = std::find_if(spec.params.begin(), spec.params.end(),
                               [&](const ParamSpec& p) { return key == p.name; });
        if (it == spec.params.end()) fail(file, "unknown parameter '" + key + "'; " + describe_params(spec));
        if (std::find(seen.begin(), seen.end(), key) != seen.end())
            fail(file, "parameter '" + key + "' given twice; " + describe_params(spec));
        seen.push_back(key);
        double value = 0.0;
        auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        bool parsed = ec == std::errc() && ptr == text.data() + text.size() && !text.empty() && std::isfinite(value);
        if (!parsed || (it->integer && value != std::floor(value)) || value < it->min_value || value > it->max_value)
            fail(file, "bad value '" + text + "' for parameter '" + key + "'; " + describe_params(spec));
        params.set(key, value);
    }
    return params;
}

// ---------------------------------------------------------------------------------------------
// Geometry: a mesh under construction, one material and one object id when appended.

struct Mesh {
    std::vector<dvec3> positions;
    std::vector<vec3> normals;
    std::vector<uint32_t> indices;

    uint32_t vertex(dvec3 p, vec3 n) {
        positions.push_back(p);
        normals.push_back(n);
        return uint32_t(positions.size() - 1);
    }
    void triangle(uint32_t a, uint32_t b, uint32_t c) { indices.insert(indices.end(), {a, b, c}); }

    // The parallelogram origin, origin+u, origin+u+v, origin+v, facing cross(u, v): seen from
    // that side its corners run counter-clockwise. Flat shaded, so its own four vertices.
    void add_quad(dvec3 origin, dvec3 u, dvec3 v) {
        vec3 n = safe_normalize(vec3(glm::cross(u, v)), vec3(0, 0, 1));
        uint32_t a = vertex(origin, n), b = vertex(origin + u, n), c = vertex(origin + u + v, n),
                 d = vertex(origin + v, n);
        triangle(a, b, c);
        triangle(a, c, d);
    }
};

struct QuadFrame {
    dvec3 origin, u, v;
};

dvec3 axis_vector(int axis) {
    dvec3 e(0.0);
    e[axis] = 1.0;
    return e;
}

// The rectangle centred at `centre`, perpendicular to `axis`, facing sign * e_axis, with half
// extents `half` along the other two axes (half[axis] is ignored). The tangent pair is chosen so
// that cross(u, v) points along the facing direction: (y,z) for +x, (z,x) for +y, (x,y) for +z,
// swapped for the negative directions.
QuadFrame axis_rect(dvec3 centre, int axis, int sign, dvec3 half) {
    int a = (axis + 1) % 3, b = (axis + 2) % 3;
    if (sign < 0) std::swap(a, b);
    dvec3 ea = axis_vector(a), eb = axis_vector(b);
    return {centre - half[a] * ea - half[b] * eb, 2.0 * half[a] * ea, 2.0 * half[b] * eb};
}

// Rotation about +y by `angle` radians (counter-clockwise seen from above).
dvec3 rotate_y(dvec3 p, double angle) {
    double c = std::cos(angle), s = std::sin(angle);
    return {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
}

// A closed box: centre, half extents, turned by `yaw` about +y. Six flat faces with their own
// vertices (24) so each face keeps its normal; outward facing.
void add_box(Mesh& mesh, dvec3 centre, dvec3 half, double yaw = 0.0) {
    for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) {
            QuadFrame f = axis_rect(double(sign) * half[axis] * axis_vector(axis), axis, sign, half);
            mesh.add_quad(centre + rotate_y(f.origin, yaw), rotate_y(f.u, yaw), rotate_y(f.v, yaw));
        }
}

// A closed box given by its corners (axis-aligned), the usual way to lay out architecture.
void add_box_span(Mesh& mesh, dvec3 lo, dvec3 hi) { add_box(mesh, 0.5 * (lo + hi), 0.5 * (hi - lo)); }

// A closed cylinder along +y standing on `base`: smooth radial side normals, flat caps.
// Around +y the ring runs d(phi) = (cos phi, 0, -sin phi), i.e. counter-clockwise seen from
// above, which makes (bottom_j, bottom_j+1, top_j+1) wind outward. 4 * segments triangles.
void add_cylinder(Mesh& mesh, dvec3 base, double radius, double height, int segments) {
    auto ring = [&](int j) {
        double phi = 2.0 * kPi * double(j % segments) / double(segments);
        return dvec3(std::cos(phi), 0.0, -std::sin(phi));
    };
    const dvec3 up(0, height, 0);
    uint32_t side = uint32_t(mesh.positions.size());
    for (int j = 0; j < segments; ++j) {
        dvec3 d = ring(j);
        mesh.vertex(base + radius * d, vec3(d));
        mesh.vertex(base + radius * d + up, vec3(d));
    }
    for (int j = 0; j < segments; ++j) {
        uint32_t b0 = side + 2 * j, t0 = b0 + 1;
        uint32_t b1 = side + 2 * ((j + 1) % segments), t1 = b1 + 1;
        mesh.triangle(b0, b1, t1);
        mesh.triangle(b0, t1, t0);
    }
    for (int cap = 0; cap < 2; ++cap) {
        const bool top = cap == 1;
        const vec3 n(0, top ? 1 : -1, 0);
        const dvec3 centre = top ? base + up : base;
        uint32_t c = mesh.vertex(centre, n);
        uint32_t first = uint32_t(mesh.positions.size());
        for (int j = 0; j < segments; ++j) mesh.vertex(centre + radius * ring(j), n);
        for (int j = 0; j < segments; ++j) {
            uint32_t p0 = first + j, p1 = first + (j + 1) % segments;
            if (top) mesh.triangle(c, p0, p1);
            else mesh.triangle(c, p1, p0);
        }
    }
}

// A unit UV sphere about the origin: `slices` around +y, `stacks` from the north pole down.
// Vertex (i, j) is at theta = pi i / stacks, phi = 2 pi j / slices; the seam column and the
// poles are duplicated so every vertex has one normal. The pole rows keep one triangle per
// quad (the other is degenerate): 2 * slices * (stacks - 1) triangles, outward facing.
Mesh unit_uv_sphere(int slices, int stacks) {
    Mesh mesh;
    for (int i = 0; i <= stacks; ++i) {
        double theta = kPi * double(i) / double(stacks);
        for (int j = 0; j <= slices; ++j) {
            double phi = 2.0 * kPi * double(j) / double(slices);
            dvec3 p(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
            if (i == 0 || i == stacks) p = dvec3(0.0, i == 0 ? 1.0 : -1.0, 0.0);  // exact poles
            mesh.vertex(p, vec3(p));
        }
    }
    auto at = [&](int i, int j) { return uint32_t(i * (slices + 1) + j); };
    for (int i = 0; i < stacks; ++i)
        for (int j = 0; j < slices; ++j) {
            if (i != 0) mesh.triangle(at(i, j), at(i, j + 1), at(i + 1, j));
            if (i != stacks - 1) mesh.triangle(at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
        }
    return mesh;
}

uint64_t uv_sphere_triangles(int slices, int stacks) { return 2ull * uint64_t(slices) * uint64_t(stacks - 1); }

// ---------------------------------------------------------------------------------------------
// Scene assembly.

class SceneBuilder {
public:
    explicit SceneBuilder(const std::string& name) { scene_.name = name; }

    uint32_t material(const std::string& name, vec3 diffuse, vec3 specular = vec3(0.0f), float shininess = 1.0f) {
        Material m;
        m.name = name;
        m.diffuse = diffuse;
        m.specular = specular;
        m.shininess = shininess;
        scene_.materials.push_back(m);
        return uint32_t(scene_.materials.size() - 1);
    }
    // Each call is one part: its own object id.
    void add(const Mesh& mesh, uint32_t material) {
        append_mesh(scene_, mesh.positions, mesh.normals, {}, mesh.indices, material, next_object_++);
    }
    void reserve(uint64_t vertices, uint64_t triangles) {
        scene_.positions.reserve(vertices);
        scene_.normals.reserve(vertices);
        scene_.indices.reserve(3 * triangles);
        scene_.triangle_material.reserve(triangles);
        scene_.triangle_object.reserve(triangles);
    }
    Scene& scene() { return scene_; }
    // Moves the finished scene out (a copy of a 50M-triangle scene would cost seconds).
    Scene take() { return std::move(scene_); }

private:
    Scene scene_;
    uint32_t next_object_ = 0;
};

// A camera at `eye` looking at `target` with +y as the up hint (the view must not be vertical).
Camera look_at(dvec3 eye, dvec3 target, float yfov_degrees, float znear, float zfar) {
    Camera camera;
    camera.position = eye;
    camera.forward = safe_normalize(vec3(target - eye), vec3(0, 0, -1));
    camera.right = safe_normalize(glm::cross(camera.forward, vec3(0, 1, 0)), vec3(1, 0, 0));
    camera.up = glm::cross(camera.right, camera.forward);
    camera.yfov = glm::radians(yfov_degrees);
    camera.aspect = 0.0f;  // the image's
    camera.znear = znear;
    camera.zfar = zfar;
    return camera;
}

Light point_light(dvec3 position, vec3 color, float intensity, float range = 0.0f) {
    Light l;
    l.type = LightType::Point;
    l.position = position;
    l.color = color;
    l.intensity = intensity;
    l.range = range;
    return l;
}

Light directional_light(vec3 direction, vec3 color, float illuminance) {
    Light l;
    l.type = LightType::Directional;
    l.direction = glm::normalize(direction);
    l.color = color;
    l.intensity = illuminance;
    return l;
}

// A floor rectangle at height y facing +y.
void add_floor(Mesh& mesh, double x0, double x1, double z0, double z1, double y = 0.0) {
    QuadFrame f = axis_rect(dvec3(0.5 * (x0 + x1), y, 0.5 * (z0 + z1)), 1, +1, dvec3(0.5 * (x1 - x0), 0, 0.5 * (z1 - z0)));
    mesh.add_quad(f.origin, f.u, f.v);
}

void add_rect(Mesh& mesh, dvec3 centre, int axis, int sign, dvec3 half) {
    QuadFrame f = axis_rect(centre, axis, sign, half);
    mesh.add_quad(f.origin, f.u, f.v);
}

constexpr vec3 kAmbient{0.25f};

// ---------------------------------------------------------------------------------------------
// cornell: the room spans x in [-1, 1], y in [0, 2], z in [-1, 1], open towards +z. Box sizes,
// positions and turns are the classic measured data (555 units to the room) scaled by 2/555,
// mirrored in x and z because the original camera looks along +z with +x to the left.

uint64_t cornell_triangles(const Params&) { return 5 * 2 + 2 * 12; }

Scene build_cornell(const Params&) {
    SceneBuilder b("builtin:cornell");
    // Diffuse reflectances commonly used for the Cornell box in linear RGB.
    uint32_t white = b.material("white", vec3(0.73f, 0.73f, 0.73f));
    uint32_t red = b.material("red", vec3(0.63f, 0.065f, 0.05f));
    uint32_t green = b.material("green", vec3(0.14f, 0.45f, 0.091f));
    uint32_t box_white = b.material("box", vec3(0.73f), vec3(0.04f), 16.0f);

    auto wall = [&](dvec3 centre, int axis, int sign, dvec3 half, uint32_t material) {
        Mesh m;
        add_rect(m, centre, axis, sign, half);
        b.add(m, material);
    };
    wall({0, 0, 0}, 1, +1, {1, 0, 1}, white);   // floor, facing up
    wall({0, 2, 0}, 1, -1, {1, 0, 1}, white);   // ceiling, facing down
    wall({0, 1, -1}, 2, +1, {1, 1, 0}, white);  // back wall, facing the opening
    wall({-1, 1, 0}, 0, +1, {0, 1, 1}, red);    // left wall, facing +x
    wall({1, 1, 0}, 0, -1, {0, 1, 1}, green);   // right wall, facing -x

    const double s = 2.0 / 555.0;
    Mesh tall, short_box;
    add_box(tall, dvec3(-0.33, 165.0 * s, -0.26), dvec3(82.5 * s, 165.0 * s, 82.5 * s), glm::radians(17.0));
    add_box(short_box, dvec3(0.33, 82.5 * s, 0.39), dvec3(82.5 * s), glm::radians(-17.0));
    b.add(tall, box_white);
    b.add(short_box, box_white);

    Scene& scene = b.scene();
    // Under the ceiling's centre, where the classic area light hangs: ~1.3 lux on the floor below.
    scene.lights.push_back(point_light({0.0, 1.75, 0.0}, vec3(1.0f, 0.9f, 0.75f), 4.0f));
    // The classic camera: 39.3 degrees, eye at half the room's height, 2.86 m in front of the opening.
    scene.cameras.push_back(look_at({0.0, 1.0, 3.86}, {0.0, 1.0, 0.0}, 39.3f, 0.05f, 20.0f));
    scene.ambient = kAmbient;
    return b.take();
}

// ---------------------------------------------------------------------------------------------
// spheres: layer l, row r, column c sits at x = (c - (n-1)/2) p, z = -(l (n+1) + r) p, radius
// 0.5, pitch p = 1.25, resting on the floor y = 0 (touching it at one point: a contact for AO).
// Layers continue behind one another with a one-pitch gap, for depth-complexity studies.

constexpr double kSphereRadius = 0.5, kSpherePitch = 1.25;

uint64_t spheres_triangles(const Params& p) {
    uint64_t n = uint64_t(p.get_int("n")), seg = uint64_t(p.get_int("seg")), layers = uint64_t(p.get_int("layers"));
    return 2 + n * n * layers * uv_sphere_triangles(int(seg), int(seg / 2));
}

Scene build_spheres(const Params& p) {
    const int n = p.get_int("n"), slices = p.get_int("seg"), stacks = slices / 2, layers = p.get_int("layers");
    SceneBuilder b("builtin:spheres");
    const uint64_t spheres = uint64_t(n) * uint64_t(n) * uint64_t(layers);
    b.reserve(4 + spheres * uint64_t(slices + 1) * uint64_t(stacks + 1), spheres_triangles(p));

    uint32_t floor_material = b.material("floor", vec3(0.6f));
    // Half the palette glossy (k_s 0.5, alpha 64), half matte, so specular and its absence sit side by side.
    const vec3 colours[] = {{0.8f, 0.15f, 0.1f}, {0.15f, 0.6f, 0.2f}, {0.15f, 0.3f, 0.8f},
                            {0.85f, 0.7f, 0.15f}, {0.8f, 0.8f, 0.8f}, {0.7f, 0.25f, 0.7f}};
    std::vector<uint32_t> palette;
    for (int i = 0; i < 6; ++i) {
        bool glossy = i % 2 == 0;
        palette.push_back(b.material("sphere" + std::to_string(i), colours[i], vec3(glossy ? 0.5f : 0.0f),
                                     glossy ? 64.0f : 1.0f));
    }

    const double half_width = 0.5 * (n - 1) * kSpherePitch;
    const double z_back = -(double(layers - 1) * (n + 1) + (n - 1)) * kSpherePitch;  // the last row's centre
    const double field_radius = std::sqrt(half_width * half_width + 0.25 * z_back * z_back) + kSphereRadius;
    // Wide enough that the camera below never sees the floor's far edge (its view's top edge
    // dips 7.5 degrees below the horizon: the floor shows to about 8 camera heights).
    const double margin = 40.0 + 30.0 * field_radius;
    Mesh floor;
    add_floor(floor, -half_width - margin, half_width + margin, z_back - margin, margin);
    b.add(floor, floor_material);

    const Mesh unit = unit_uv_sphere(slices, stacks);
    Mesh sphere = unit;
    for (int layer = 0; layer < layers; ++layer)
        for (int row = 0; row < n; ++row)
            for (int col = 0; col < n; ++col) {
                dvec3 centre((col - 0.5 * (n - 1)) * kSpherePitch, kSphereRadius,
                             -(double(layer) * (n + 1) + row) * kSpherePitch);
                for (size_t v = 0; v < unit.positions.size(); ++v)
                    sphere.positions[v] = centre + kSphereRadius * unit.positions[v];
                b.add(sphere, palette[size_t(row * 5 + col + layer) % palette.size()]);
            }

    Scene& scene = b.scene();
    // From the front, 30 degrees up, at the distance where the field's bounding sphere just fits
    // the 45-degree view (the field is flat, so it fits with room to spare).
    const dvec3 target(0.0, kSphereRadius, 0.5 * z_back);
    const double distance = field_radius / std::sin(glm::radians(22.5));
    const double elevation = glm::radians(30.0);
    const dvec3 eye = target + distance * dvec3(0.0, std::sin(elevation), std::cos(elevation));
    scene.cameras.push_back(look_at(eye, target, 45.0f, 0.1f, float(2.0 * (distance + field_radius + margin))));

    // Warm key from the front left, cool rim from behind, a point fill above the field's centre
    // giving about 1 lux on the floor below it.
    scene.lights.push_back(directional_light({0.5f, -1.0f, -0.4f}, vec3(1.0f, 0.95f, 0.85f), 2.5f));
    scene.lights.push_back(directional_light({-0.3f, -0.5f, 0.8f}, vec3(0.6f, 0.7f, 1.0f), 0.8f));
    const double fill_height = 4.0 + 0.5 * field_radius;
    scene.lights.push_back(point_light({0.0, fill_height, 0.5 * z_back}, vec3(1.0f), float(fill_height * fill_height)));
    scene.ambient = kAmbient;
    return b.take();
}

// ---------------------------------------------------------------------------------------------
// colonnade: a stoa. Three steps up to a platform that runs back to a thick wall; on it one or
// two rows of columns (plinth block, cylindrical shaft, capital block); a lintel beam on each
// row, joists between the rows, a roof slab over it all. Every junction is a crease for ambient
// occlusion. Point lights with a finite range hang among the columns in varied colours.

constexpr double kColumnPitch = 2.5, kStepRise = 0.16, kStepTread = 0.35, kPlatformTop = 3 * kStepRise;
constexpr double kPlinthHeight = 0.25, kShaftHeight = 3.0, kCapitalHeight = 0.3, kBeamHeight = 0.6;
constexpr double kFrontRowZ = -0.2, kBackRowZ = -3.2, kWallFront = -5.0, kWallBack = -5.6;

uint64_t colonnade_triangles(const Params& p) {
    uint64_t columns = uint64_t(p.get_int("columns")) * uint64_t(p.get_int("rows"));
    uint64_t per_column = 12 + 4 * uint64_t(p.get_int("seg")) + 12;
    uint64_t joists = p.get_int("rows") == 2 ? uint64_t(p.get_int("columns")) : 0;
    return 2 + 3 * 12 + 12 + columns * per_column + uint64_t(p.get_int("rows")) * 12 + joists * 12 + 12;
}

// A saturated colour from a hue in [0, 1) (HSV with s = 0.65, v = 1).
vec3 hue_colour(float hue) {
    vec3 k = glm::abs(glm::fract(vec3(hue) + vec3(1.0f, 2.0f / 3.0f, 1.0f / 3.0f)) * 6.0f - vec3(3.0f)) - vec3(1.0f);
    vec3 rgb = glm::clamp(k, vec3(0.0f), vec3(1.0f));
    return glm::mix(vec3(1.0f), rgb, 0.65f);
}

Scene build_colonnade(const Params& p) {
    const int columns = p.get_int("columns"), rows = p.get_int("rows"), segments = p.get_int("seg");
    const int light_count = p.get_int("lights");
    SceneBuilder b("builtin:colonnade");
    uint32_t ground = b.material("ground", vec3(0.45f, 0.42f, 0.38f));
    uint32_t stone = b.material("steps", vec3(0.62f, 0.6f, 0.56f), vec3(0.04f), 16.0f);
    uint32_t plaster = b.material("wall", vec3(0.75f, 0.6f, 0.45f));
    uint32_t marble = b.material("marble", vec3(0.85f, 0.83f, 0.78f), vec3(0.3f), 48.0f);
    uint32_t timber = b.material("beams", vec3(0.45f, 0.3f, 0.2f), vec3(0.05f), 8.0f);
    auto part = [&](auto&& make, uint32_t material) {
        Mesh m;
        make(m);
        b.add(m, material);
    };

    const double row_half = 0.5 * (columns - 1) * kColumnPitch, half_length = row_half + 1.5;
    const double front_z = kFrontRowZ + 0.9;  // the top step's front edge
    part([&](Mesh& m) { add_floor(m, -half_length - 15.0, half_length + 15.0, kWallBack, 16.0); }, ground);
    for (int step = 0; step < 3; ++step) {
        double out = (2 - step) * kStepTread;
        part([&](Mesh& m) {
            add_box_span(m, {-half_length - out, step * kStepRise, kWallFront},
                         {half_length + out, (step + 1) * kStepRise, front_z + out});
        }, stone);
    }
    const double top = kPlatformTop + kPlinthHeight + kShaftHeight + kCapitalHeight;  // capitals' top
    part([&](Mesh& m) { add_box_span(m, {-half_length - 2.0, 0.0, kWallBack}, {half_length + 2.0, top + 1.2, kWallFront}); },
         plaster);

    std::vector<double> row_z{kFrontRowZ};
    if (rows == 2) row_z.push_back(kBackRowZ);
    for (double z : row_z)
        for (int c = 0; c < columns; ++c) {
            const double x = (c - 0.5 * (columns - 1)) * kColumnPitch;
            part([&](Mesh& m) { add_box(m, {x, kPlatformTop + 0.5 * kPlinthHeight, z}, {0.45, 0.5 * kPlinthHeight, 0.45}); },
                 marble);
            part([&](Mesh& m) { add_cylinder(m, {x, kPlatformTop + kPlinthHeight, z}, 0.28, kShaftHeight, segments); },
                 marble);
            part([&](Mesh& m) { add_box(m, {x, top - 0.5 * kCapitalHeight, z}, {0.5, 0.5 * kCapitalHeight, 0.5}); },
                 marble);
        }
    for (double z : row_z)  // lintels: the long beams resting on the capitals
        part([&](Mesh& m) { add_box_span(m, {-half_length, top, z - 0.4}, {half_length, top + kBeamHeight, z + 0.4}); },
             timber);
    if (rows == 2)  // joists between the lintels, a little shallower so each joint is a step
        for (int c = 0; c < columns; ++c) {
            const double x = (c - 0.5 * (columns - 1)) * kColumnPitch;
            part([&](Mesh& m) {
                add_box_span(m, {x - 0.2, top + 0.15, kBackRowZ + 0.4}, {x + 0.2, top + kBeamHeight, kFrontRowZ - 0.4});
            }, timber);
        }
    part([&](Mesh& m) {
        add_box_span(m, {-half_length, top + kBeamHeight, kWallFront}, {half_length, top + kBeamHeight + 0.25, kFrontRowZ + 0.6});
    }, plaster);

    Scene& scene = b.scene();
    // Lights: evenly along the stoa with a hashed jitter, in three lanes (in front of the front
    // row, between the rows, along the wall), at varied heights, hues spread by the golden ratio.
    // The range keeps each one local: about 1 lux at 2 m, fading to zero at 5 m.
    const double lanes[] = {kFrontRowZ + 1.4, 0.5 * (kFrontRowZ + kBackRowZ), kWallFront + 0.7};
    for (int k = 0; k < light_count; ++k) {
        float j0 = to_unit_float(hash_combine(uint32_t(k), 1u)), j1 = to_unit_float(hash_combine(uint32_t(k), 2u));
        double x = -half_length + (k + 0.25 + 0.5 * j0) / light_count * 2.0 * half_length;
        double y = kPlatformTop + 0.4 + 2.6 * j1;
        double z = lanes[k % 3];
        vec3 colour = hue_colour(std::fmod(0.618034f * float(k), 1.0f));
        scene.lights.push_back(point_light({x, y, z}, colour, 4.0f, 5.0f));
    }
    // A dim moonlight so nothing outside the lamps' reach is flat ambient only.
    scene.lights.push_back(directional_light({0.3f, -1.0f, -0.6f}, vec3(0.7f, 0.8f, 1.0f), 0.3f));
    // From the front left at eye height, looking into the stoa and a little up, under the beams.
    scene.cameras.push_back(look_at({-0.25 * half_length - 1.0, 1.7, 7.0}, {0.2 * half_length, 2.3, -3.5}, 60.0f,
                                    0.05f, 200.0f));
    scene.ambient = kAmbient;
    return b.take();
}

// ---------------------------------------------------------------------------------------------
// Analytic AO test scenes: planes large enough (+-size) to act infinite around the origin.

uint64_t plane_triangles(const Params&) { return 2; }
uint64_t two_plane_triangles(const Params&) { return 4; }

Scene finish_test_scene(SceneBuilder& b, Camera camera, Light light) {
    Scene& scene = b.scene();
    scene.cameras.push_back(camera);
    scene.lights.push_back(light);
    scene.ambient = kAmbient;
    return b.take();
}

Scene build_plane(const Params& p) {
    const double size = p.get("size");
    SceneBuilder b("builtin:plane");
    uint32_t grey = b.material("floor", vec3(0.8f));
    Mesh floor;
    add_floor(floor, -size, size, -size, size);
    b.add(floor, grey);
    return finish_test_scene(b, look_at({0.0, 2.0, 4.0}, {0.0, 0.0, 0.0}, 45.0f, 0.01f, float(4.0 * size)),
                             directional_light({0.3f, -1.0f, -0.2f}, vec3(1.0f), 2.0f));
}

// The floor is z in [0, size] in front of the wall at z = 0, which faces +z and rises to H:
// a floor point at distance h from the wall sees it fill the half-space beyond z = 0 up to H.
Scene build_wall(const Params& p) {
    const double height = p.get("H"), size = p.get("size");
    SceneBuilder b("builtin:wall");
    uint32_t grey = b.material("grey", vec3(0.8f));
    Mesh floor, wall;
    add_floor(floor, -size, size, 0.0, size);
    add_rect(wall, {0.0, 0.5 * height, 0.0}, 2, +1, {size, 0.5 * height, 0.0});
    b.add(floor, grey);
    b.add(wall, grey);
    return finish_test_scene(b, look_at({0.0, 2.0, 4.0}, {0.0, 0.3, 0.0}, 45.0f, 0.01f, float(4.0 * size + height)),
                             directional_light({0.3f, -1.0f, -0.4f}, vec3(1.0f), 2.0f));
}

// A floor at y = 0 facing up and a ceiling at y = h facing down, both +-size square.
Scene build_ceiling(const Params& p) {
    const double h = p.get("h"), size = p.get("size");
    SceneBuilder b("builtin:ceiling");
    uint32_t grey = b.material("grey", vec3(0.8f));
    Mesh floor, ceiling;
    add_floor(floor, -size, size, -size, size);
    add_rect(ceiling, {0.0, h, 0.0}, 1, -1, {size, 0.0, size});
    b.add(floor, grey);
    b.add(ceiling, grey);
    // Between the plates at half their gap, looking forward and down at the floor.
    return finish_test_scene(b, look_at({0.0, 0.5 * h, 2.0 * h}, {0.0, 0.0, -h}, 60.0f, float(0.01 * h), float(4.0 * size)),
                             point_light({0.0, 0.8 * h, 0.0}, vec3(1.0f), float(h * h)));
}

const std::vector<BuiltinSpec>& registry() {
    static const std::vector<BuiltinSpec> specs = {
        {"cornell", "the Cornell box: a 2 m room, red left wall, green right wall, a tall and a short box", {},
         cornell_triangles, build_cornell},
        {"spheres", "a floor with an n x n grid of UV spheres resting on it, `layers` grids one behind the other",
         {{"n", 10, 1, 1000, true, "spheres per grid side"},
          {"seg", 32, 4, 4096, true, "slices around each sphere; stacks = seg/2"},
          {"layers", 1, 1, 1000, true, "grids one behind the other"}},
         spheres_triangles, build_spheres},
        {"colonnade", "a stoa with steps, columns, beams and many coloured point lights (the demo scene)",
         {{"lights", 32, 0, 4096, true, "point lights"},
          {"columns", 10, 1, 1000, true, "columns per row"},
          {"rows", 2, 1, 2, true, "rows of columns"},
          {"seg", 24, 3, 1024, true, "segments around each column shaft"}},
         colonnade_triangles, build_colonnade},
        {"plane", "a single large floor quad (ambient occlusion: none)",
         {{"size", 1000, 1e-3, 1e6, false, "half extent in metres"}}, plane_triangles, build_plane},
        {"wall", "a floor meeting a tall wall at z = 0 (ambient occlusion near an infinite wall)",
         {{"H", 100, 1e-3, 1e6, false, "wall height in metres"},
          {"size", 1000, 1e-3, 1e6, false, "half extent in metres"}},
         two_plane_triangles, build_wall},
        {"ceiling", "a floor under a parallel ceiling at height h (ambient occlusion between two planes)",
         {{"h", 1, 1e-3, 1e5, false, "ceiling height in metres"},
          {"size", 1000, 1e-3, 1e6, false, "half extent in metres"}},
         two_plane_triangles, build_ceiling},
    };
    return specs;
}

std::string list_names() {
    std::string s;
    for (const BuiltinSpec& spec : registry()) s += (s.empty() ? "" : ", ") + std::string(spec.name);
    return s;
}

// The spec's scene and its parsed parameters (Error on an unknown name or a bad parameter).
std::pair<const BuiltinSpec*, Params> parse_spec(const std::string& spec) {
    const std::string file = "builtin:" + spec;
    const size_t question = spec.find('?');
    const std::string name = spec.substr(0, question);
    const std::string query = question == std::string::npos ? std::string() : spec.substr(question + 1);
    const auto& specs = registry();
    auto it = std::find_if(specs.begin(), specs.end(), [&](const BuiltinSpec& s) { return name == s.name; });
    if (it == specs.end()) fail(file, "unknown builtin scene '" + name + "'; valid names: " + list_names());
    return {&*it, parse_params(spec, *it, query)};
}
}  // namespace

uint64_t builtin_triangle_estimate(const std::string& spec) {
    auto [builtin, params] = parse_spec(spec);
    return builtin->triangle_estimate(params);
}

Scene make_builtin(const std::string& spec) {
    const std::string file = "builtin:" + spec;
    auto [it, params] = parse_spec(spec);
    uint64_t triangles = it->triangle_estimate(params);
    if (triangles > kMaxTriangles)
        fail(file, "would make " + std::to_string(triangles) + " triangles, more than the limit of " +
                       std::to_string(kMaxTriangles) + "; lower the parameters (" + describe_params(*it) + ")");
    Scene scene = it->build(params);
    scene.name = file;  // as the user wrote it, so later errors quote what they typed
    scene.validate();
    return scene;
}

std::vector<std::string> builtin_names() {
    std::vector<std::string> names;
    for (const BuiltinSpec& spec : registry()) names.push_back(spec.name);
    return names;
}

}  // namespace obscura
