// The Khronos glTF test models (../shared/scenes/khronos-tests): each is built to show one feature
// right or wrong, and its README says what right looks like. Each test renders its model through a
// Frame and checks a plane that lighting does not blur (albedo, N, emission, Z, coverage) against
// what the file itself defines. The expectations are computed here from the file: the glTF JSON,
// its buffers and its PNGs are read again by this test (node transforms composed per glTF 2.0
// section 3.5.3, accessors as the spec lays them out, the sRGB curve of IEC 61966-2-1), the
// triangles traced by a small orthographic ray caster (the millimetre sphere grid: ray-sphere depths
// through a perspective view), never taken from the renderer's output.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "core/image_io.h"
#include "frame/ao_warnings.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;
namespace fs = std::filesystem;
using nlohmann::json;
using glm::dmat3;
using glm::dvec2;

namespace {
fs::path model_file(const std::string& name) {
    return fs::path(obscura::testing::shared_dir()) / "scenes/khronos-tests" / name / "glTF" / (name + ".gltf");
}

double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double srgb_encode(double c) {
    c = std::clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}
double luminance(dvec3 c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// ---- The file, read again: JSON, buffers, accessors, node transforms ----
struct Vertex {
    dvec3 p{0.0}, n{0.0, 0.0, 1.0};
    dvec2 uv{0.0}, uv1{0.0};
    dvec4 color{1.0};
    dvec4 tangent{0.0};
};
struct Tri {
    Vertex v[3];
    int material = -1;  // glTF material index, -1: none
    bool double_sided = false;
    int node = -1;
    int component = -1;  // connected piece of its mesh (welded positions), see components()
};

struct Gltf {
    fs::path dir;
    json j;
    std::vector<std::string> buffers;
    std::vector<dmat4> world;      // per node; only nodes of the default scene are set
    std::vector<bool> in_scene;

    explicit Gltf(const fs::path& file) : dir(file.parent_path()) {
        std::ifstream(file) >> j;
        for (const auto& b : j["buffers"]) {
            std::ifstream in(dir / b["uri"].get<std::string>(), std::ios::binary);
            buffers.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        }
        world.assign(j["nodes"].size(), dmat4(1.0));
        in_scene.assign(j["nodes"].size(), false);
        for (const auto& root : j["scenes"][j.value("scene", 0)]["nodes"]) walk(root.get<int>(), dmat4(1.0));
    }
    // glTF 2.0 section 3.5.3: a node's matrix, or T * R * S; the world matrix is parent * local.
    dmat4 local(const json& node) const {
        if (node.contains("matrix")) {
            dmat4 m;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) m[c][r] = node["matrix"][size_t(4 * c + r)].get<double>();  // column-major
            return m;
        }
        dvec3 t(0.0), s(1.0);
        dvec4 q(0, 0, 0, 1);
        for (int k = 0; k < 3 && node.contains("translation"); ++k) t[k] = node["translation"][size_t(k)].get<double>();
        for (int k = 0; k < 3 && node.contains("scale"); ++k) s[k] = node["scale"][size_t(k)].get<double>();
        for (int k = 0; k < 4 && node.contains("rotation"); ++k) q[k] = node["rotation"][size_t(k)].get<double>();
        // The unit quaternion (x, y, z, w) as a rotation matrix, written out (not glm's cast).
        const double x = q.x, y = q.y, z = q.z, w = q.w;
        dmat3 r;
        r[0] = dvec3(1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w));
        r[1] = dvec3(2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w));
        r[2] = dvec3(2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y));
        dmat4 m(1.0);
        for (int c = 0; c < 3; ++c) m[c] = dvec4(r[c] * s[c], 0.0);
        m[3] = dvec4(t, 1.0);
        return m;
    }
    void walk(int node, const dmat4& parent) {
        world[size_t(node)] = parent * local(j["nodes"][size_t(node)]);
        in_scene[size_t(node)] = true;
        for (const auto& c : j["nodes"][size_t(node)].value("children", json::array())) walk(c.get<int>(), world[size_t(node)]);
    }
    int node(const std::string& name) const {
        for (size_t i = 0; i < j["nodes"].size(); ++i)
            if (j["nodes"][i].value("name", "") == name) return int(i);
        ADD_FAILURE() << "no node named " << name;
        return 0;
    }
    // An accessor's elements as doubles, normalized unsigned integers mapped to [0, 1] (c / (2^n - 1)).
    std::vector<double> read(int accessor, int& components) const {
        const json& a = j["accessors"][size_t(accessor)];
        static const std::map<std::string, int> kComponents = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
        components = kComponents.at(a["type"].get<std::string>());
        const int type = a["componentType"].get<int>();
        const int size = type == 5126 || type == 5125 ? 4 : type == 5123 || type == 5122 ? 2 : 1;
        const json& view = j["bufferViews"][a["bufferView"].get<size_t>()];
        const size_t stride = view.value("byteStride", size_t(components * size));
        const size_t offset = view.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
        const std::string& buf = buffers[view["buffer"].get<size_t>()];
        const bool normalized = a.value("normalized", false);
        std::vector<double> out;
        for (size_t e = 0; e < a["count"].get<size_t>(); ++e)
            for (int c = 0; c < components; ++c) {
                const char* p = buf.data() + offset + e * stride + size_t(c * size);
                double v = 0.0;
                if (type == 5126) { float f; std::memcpy(&f, p, 4); v = f; }
                else if (type == 5125) { uint32_t u; std::memcpy(&u, p, 4); v = u; }
                else if (type == 5123) { uint16_t u; std::memcpy(&u, p, 2); v = normalized ? u / 65535.0 : u; }
                else if (type == 5121) { v = normalized ? uint8_t(*p) / 255.0 : uint8_t(*p); }
                else ADD_FAILURE() << "component type " << type << " not read by this test";
                out.push_back(v);
            }
        return out;
    }
    // Every triangle of the node's mesh, in world space (normals by the inverse transpose).
    std::vector<Tri> triangles(int node) const {
        std::vector<Tri> tris;
        const json& n = j["nodes"][size_t(node)];
        if (!n.contains("mesh") || !in_scene[size_t(node)]) return tris;
        const dmat4& m = world[size_t(node)];
        const dmat3 normal_matrix = glm::transpose(glm::inverse(dmat3(m)));
        // A negative determinant reverses the winding (glTF 2.0, meshes): the vertices are swapped so that
        // counter-clockwise is the front face in world space.
        const bool mirrored = glm::determinant(dmat3(m)) < 0.0;
        for (const auto& prim : j["meshes"][n["mesh"].get<size_t>()]["primitives"]) {
            const json& at = prim["attributes"];
            int k = 0;
            auto attr = [&](const char* name) { return at.contains(name) ? read(at[name].get<int>(), k) : std::vector<double>{}; };
            const std::vector<double> pos = attr("POSITION"), nor = attr("NORMAL"), uv = attr("TEXCOORD_0"), uv1 = attr("TEXCOORD_1"),
                                      tan = attr("TANGENT");
            std::vector<double> col = attr("COLOR_0");
            const int col_k = k;
            std::vector<uint32_t> idx;
            if (prim.contains("indices")) {
                for (double v : read(prim["indices"].get<int>(), k)) idx.push_back(uint32_t(v));
            } else {
                idx.resize(pos.size() / 3);
                std::iota(idx.begin(), idx.end(), 0u);
            }
            for (size_t t = 0; t + 2 < idx.size(); t += 3) {
                Tri tri;
                tri.material = prim.value("material", -1);
                tri.double_sided = material(tri.material).value("doubleSided", false);
                tri.node = node;
                for (int c = 0; c < 3; ++c) {
                    const size_t i = idx[t + size_t(mirrored && c > 0 ? 3 - c : c)];
                    Vertex& v = tri.v[c];
                    v.p = dvec3(m * dvec4(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0));
                    if (!nor.empty()) v.n = glm::normalize(normal_matrix * dvec3(nor[3 * i], nor[3 * i + 1], nor[3 * i + 2]));
                    if (!uv.empty()) v.uv = dvec2(uv[2 * i], uv[2 * i + 1]);
                    if (!uv1.empty()) v.uv1 = dvec2(uv1[2 * i], uv1[2 * i + 1]);
                    if (!tan.empty()) v.tangent = dvec4(tan[4 * i], tan[4 * i + 1], tan[4 * i + 2], tan[4 * i + 3]);
                    if (!col.empty())
                        for (int q = 0; q < col_k; ++q) v.color[q] = col[size_t(col_k) * i + size_t(q)];
                }
                tris.push_back(tri);
            }
        }
        return tris;
    }
    std::vector<Tri> all_triangles() const {
        std::vector<Tri> all;
        for (size_t n = 0; n < j["nodes"].size(); ++n) {
            std::vector<Tri> t = triangles(int(n));
            all.insert(all.end(), t.begin(), t.end());
        }
        return all;
    }
    json material(int m) const { return m < 0 ? json::object() : j["materials"][size_t(m)]; }
};

// Connected pieces of a triangle list (triangles sharing a welded position), numbered into
// Tri::component; returns the count.
int components(std::vector<Tri>& tris) {
    std::map<std::array<long long, 3>, int> vertex_of;
    std::vector<int> parent;
    auto find = [&](int x) { while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])]; return x; };
    std::vector<std::array<int, 3>> ids(tris.size());
    for (size_t t = 0; t < tris.size(); ++t)
        for (int c = 0; c < 3; ++c) {
            const dvec3 p = tris[t].v[c].p;
            std::array<long long, 3> key{std::llround(p.x * 1e4), std::llround(p.y * 1e4), std::llround(p.z * 1e4)};
            auto [it, fresh] = vertex_of.emplace(key, int(parent.size()));
            if (fresh) parent.push_back(int(parent.size()));
            ids[t][size_t(c)] = it->second;
        }
    for (const auto& id : ids) {
        parent[size_t(find(id[1]))] = find(id[0]);
        parent[size_t(find(id[2]))] = find(id[0]);
    }
    std::map<int, int> number;
    for (size_t t = 0; t < tris.size(); ++t) tris[t].component = number.emplace(find(ids[t][0]), int(number.size())).first->second;
    return int(number.size());
}

std::vector<Tri> pieces(std::vector<Tri> tris) {
    components(tris);
    return tris;
}

// ---- Textures as the file has them ----
struct Image {
    int width = 0, height = 0;
    std::vector<dvec4> texels;  // as stored: 8-bit values / 255, not decoded
    dvec4 at(long long x, long long y) const {
        x = std::clamp(x, 0ll, (long long)width - 1);
        y = std::clamp(y, 0ll, (long long)height - 1);
        return texels[size_t(y) * size_t(width) + size_t(x)];
    }
};
Image read_image(const fs::path& file) {
    ExrImage e = read_exr(file.string());
    Image img;
    img.width = e.width;
    img.height = e.height;
    const bool grey = !e.channels.count("G");
    const std::vector<float>& r = grey ? e.channels.begin()->second : e.channels.at("R");
    const std::vector<float>& g = grey ? r : e.channels.at("G");
    const std::vector<float>& b = grey ? r : e.channels.at("B");
    const std::vector<float>* a = e.channels.count("A") ? &e.channels.at("A") : nullptr;
    for (size_t i = 0; i < r.size(); ++i) img.texels.emplace_back(r[i], g[i], b[i], a ? (*a)[i] : 1.0);
    return img;
}
Image texture_image(const Gltf& g, int texture) {
    const int source = g.j["textures"][size_t(texture)]["source"].get<int>();
    return read_image(g.dir / g.j["images"][size_t(source)]["uri"].get<std::string>());
}
// A texel index under a glTF wrap mode (OpenGL 4.6 section 8.14.2): REPEAT 10497, CLAMP_TO_EDGE
// 33071, MIRRORED_REPEAT 33648.
long long wrap(long long i, long long size, int mode) {
    if (mode == 33071) return std::clamp(i, 0ll, size - 1);
    if (mode == 33648) {
        const long long m = ((i % (2 * size)) + 2 * size) % (2 * size);
        return m < size ? m : 2 * size - 1 - m;
    }
    return ((i % size) + size) % size;
}
// Bilinear at level 0, each texel decoded first when sRGB (filtering happens on linear values,
// as TextureLinearInterpolationTest's README says).
dvec4 bilinear(const Image& img, dvec2 uv, bool srgb, int wrap_s = 33071, int wrap_t = 33071) {
    const double s = uv.x * img.width - 0.5, t = uv.y * img.height - 0.5;
    const double x0 = std::floor(s), y0 = std::floor(t), a = s - x0, b = t - y0;
    auto texel = [&](double x, double y) {
        dvec4 c = img.at(wrap((long long)x, img.width, wrap_s), wrap((long long)y, img.height, wrap_t));
        if (srgb) c = dvec4(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z), c.w);
        return c;
    };
    return (1 - a) * (1 - b) * texel(x0, y0) + a * (1 - b) * texel(x0 + 1, y0) + (1 - a) * b * texel(x0, y0 + 1) + a * b * texel(x0 + 1, y0 + 1);
}

// ---- An orthographic shot of the model, and the same view traced here ----
// The camera looks along `forward` at the rectangle lo..hi of the (right, up) plane through
// `centre`; pixels are square, so the image height follows from the width.
struct Shot {
    Scene scene;
    std::unique_ptr<Frame> frame;
    dvec3 centre{0.0}, right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
    double pixel = 0.0;        // world units per pixel
    double distance = 100.0;   // from the camera to the centre's plane
    int width = 0, height = 0;
    double half_x = 0.0, half_y = 0.0;
    // The camera-plane coordinates (along right, up) of pixel (x, y)'s centre, and back.
    dvec2 plane_point(double px, double py) const { return {(px / width * 2 - 1) * half_x, (1 - py / height * 2) * half_y}; }
    dvec2 pixel_of(dvec3 world) const {
        const dvec3 d = world - centre;
        return {(glm::dot(d, right) / half_x + 1) * 0.5 * width, (1 - glm::dot(d, up) / half_y) * 0.5 * height};
    }
    size_t at(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
    const GBuffer& gb() const { return frame->gb; }
    dvec3 albedo(size_t i) const { return {gb().albedo[0].data[i], gb().albedo[1].data[i], gb().albedo[2].data[i]}; }
    dvec3 normal(size_t i) const { return {gb().normal[0].data[i], gb().normal[1].data[i], gb().normal[2].data[i]}; }
    dvec3 emission(size_t i) const { return {gb().emission[0].data[i], gb().emission[1].data[i], gb().emission[2].data[i]}; }
    dvec3 beauty(size_t i) const { return {frame->beauty[0].data[i], frame->beauty[1].data[i], frame->beauty[2].data[i]}; }
};

std::unique_ptr<Shot> shoot(const fs::path& file, dvec2 lo, dvec2 hi, int width, std::vector<std::string> buffers,
                            dvec3 forward = {0, 0, -1}, dvec3 up = {0, 1, 0}, double plane_offset = 0.0,
                            const std::function<void(Scene&)>& edit = {}) {
    auto s = std::make_unique<Shot>();
    s->scene = load_scene(file.string());
    if (edit) edit(s->scene);
    s->forward = glm::normalize(forward);
    s->up = glm::normalize(up - glm::dot(up, s->forward) * s->forward);
    s->right = glm::cross(s->forward, s->up);
    s->width = width;
    s->pixel = (hi.x - lo.x) / width;
    s->height = int(std::ceil((hi.y - lo.y) / s->pixel));
    s->half_x = 0.5 * width * s->pixel;
    s->half_y = 0.5 * s->height * s->pixel;
    const dvec2 mid = 0.5 * (lo + hi);
    s->centre = s->right * mid.x + s->up * mid.y + s->forward * plane_offset;
    Camera cam;
    cam.orthographic = true;
    cam.position = s->centre - s->forward * s->distance;
    cam.forward = vec3(s->forward);
    cam.up = vec3(s->up);
    cam.right = vec3(s->right);
    cam.xmag = float(s->half_x);
    cam.ymag = float(s->half_y);
    cam.znear = 0.01f;
    cam.zfar = float(4 * s->distance);
    s->scene.cameras = {cam};
    FrameSettings fs;
    fs.width = s->width;
    fs.height = s->height;
    fs.camera = 0;
    fs.buffers = std::move(buffers);
    fs.check_finite = true;
    s->frame = std::make_unique<Frame>(s->scene, fs);
    s->frame->render();
    return s;
}

// What the ray through a pixel centre meets first among `tris`, with its barycentrics.
struct Hit {
    const Tri* tri = nullptr;
    double b[3] = {0, 0, 0};
    double depth = 0.0;  // along forward from the camera plane
    explicit operator bool() const { return tri != nullptr; }
    template <class F> auto lerp(F field) const { return b[0] * field(tri->v[0]) + b[1] * field(tri->v[1]) + b[2] * field(tri->v[2]); }
};
struct Tracer {
    struct Projected { const Tri* tri; dvec2 q[3]; double z[3]; dvec2 lo, hi; };
    std::vector<Projected> tris;
    Tracer(const Shot& s, const std::vector<Tri>& all) {
        for (const Tri& t : all) {
            Projected p{&t, {}, {}, dvec2(1e300), dvec2(-1e300)};
            for (int c = 0; c < 3; ++c) {
                const dvec3 d = t.v[c].p - s.centre;
                p.q[c] = {glm::dot(d, s.right), glm::dot(d, s.up)};
                p.z[c] = glm::dot(d, s.forward) + s.distance;
                p.lo = glm::min(p.lo, p.q[c]);
                p.hi = glm::max(p.hi, p.q[c]);
            }
            tris.push_back(p);
        }
    }
    Hit trace(dvec2 q) const {
        Hit h;
        for (const Projected& p : tris) {
            if (q.x < p.lo.x || q.y < p.lo.y || q.x > p.hi.x || q.y > p.hi.y) continue;
            auto edge = [&](int a, int b) { return (p.q[b].x - p.q[a].x) * (q.y - p.q[a].y) - (p.q[b].y - p.q[a].y) * (q.x - p.q[a].x); };
            const double e0 = edge(1, 2), e1 = edge(2, 0), e2 = edge(0, 1), area = e0 + e1 + e2;
            // Counter-clockwise on the (right, up) plane faces the camera; a single-sided triangle is culled otherwise.
            if (area == 0.0 || (area < 0.0 && !p.tri->double_sided)) continue;
            const double b0 = e0 / area, b1 = e1 / area, b2 = e2 / area;
            if (b0 < 0 || b1 < 0 || b2 < 0) continue;
            const double z = b0 * p.z[0] + b1 * p.z[1] + b2 * p.z[2];
            if (h && z >= h.depth) continue;
            h.tri = p.tri;
            h.b[0] = b0, h.b[1] = b1, h.b[2] = b2;
            h.depth = z;
        }
        return h;
    }
    // The hit at pixel (x, y), and whether the same triangle's piece covers the pixel's whole
    // footprint (its corners hit the same node and component): pixels on an edge are left out.
    Hit interior(const Shot& s, int x, int y) const {
        Hit h = trace(s.plane_point(x + 0.5, y + 0.5));
        if (!h) return h;
        for (double dx : {0.0, 1.0})
            for (double dy : {0.0, 1.0}) {
                Hit c = trace(s.plane_point(x + dx, y + dy));
                if (!c || c.tri->node != h.tri->node || c.tri->component != h.tri->component) return Hit{};
            }
        return h;
    }
};

bool is_red(dvec3 c) { return c.x > 0.1 && c.y < 0.3 * c.x && c.z < 0.3 * c.x; }

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
    const double n = double(a.size());
    const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n, mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / std::sqrt(saa * sbb);
}
double angle_degrees(dvec3 a, dvec3 b) { return glm::degrees(std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0))); }

// The base colour a material gives at a hit: factor x decoded texture x COLOR_0 (glTF 2.0, 3.9.2),
// the texture box-filtered over the pixel's footprint by 4x4 bilinear samples of its uvs.
dvec3 expected_base_color(const Gltf& g, const Tracer& tracer, const Shot& s, int x, int y, std::map<int, Image>& images) {
    dvec3 sum(0.0);
    int n = 0;
    for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
            Hit h = tracer.trace(s.plane_point(x + (sx + 0.5) / 4, y + (sy + 0.5) / 4));
            if (!h) continue;
            const json m = g.material(h.tri->material);
            const json pbr = m.value("pbrMetallicRoughness", json::object());
            dvec3 c(1.0);
            if (pbr.contains("baseColorFactor"))
                for (int k = 0; k < 3; ++k) c[k] = pbr["baseColorFactor"][size_t(k)].get<double>();
            if (pbr.contains("baseColorTexture")) {
                const int tex = pbr["baseColorTexture"]["index"].get<int>();
                if (!images.count(tex)) images[tex] = texture_image(g, tex);
                const json& texture = g.j["textures"][size_t(tex)];
                const json sampler = texture.contains("sampler") ? g.j["samplers"][texture["sampler"].get<size_t>()] : json::object();
                c *= dvec3(bilinear(images[tex], h.lerp([](const Vertex& v) { return v.uv; }), true, sampler.value("wrapS", 10497),
                                    sampler.value("wrapT", 10497)));
            }
            c *= dvec3(h.lerp([](const Vertex& v) { return v.color; }));
            sum += c;
            ++n;
        }
    return n ? sum / double(n) : dvec3(0.0);
}

struct Box { dvec2 lo{1e300}, hi{-1e300}; };
Box plane_box(const Shot& s, const std::vector<Tri>& tris) {
    Box b;
    for (const Tri& t : tris)
        for (const Vertex& v : t.v) {
            const dvec3 d = v.p - s.centre;
            const dvec2 q(glm::dot(d, s.right), glm::dot(d, s.up));
            b.lo = glm::min(b.lo, q);
            b.hi = glm::max(b.hi, q);
        }
    return b;
}
bool inside(const Shot& s, const Box& b, int x, int y, double margin_pixels = 0.0) {
    const dvec2 q = s.plane_point(x + 0.5, y + 0.5);
    const double m = margin_pixels * s.pixel;
    return q.x > b.lo.x + m && q.x < b.hi.x - m && q.y > b.lo.y + m && q.y < b.hi.y - m;
}

#define KHRONOS_MODEL(name)                       \
    OBSCURA_REQUIRE_SHARED();                     \
    const fs::path file = model_file(name);       \
    OBSCURA_REQUIRE_SHARED_PATH(file);            \
    const Gltf gltf(file)
}  // namespace

// Four quads, each coloured by its baseColorFactor times the template texture; V runs down the
// image (glTF 2.0, mesh attributes: TEXCOORD), so each quad shows its own corner of the texture: its label reads normally
// and the checker "L" sits in the quad's outer corner.
TEST(KhronosModels, TextureCoordinateTestQuadsShowTheirCornerOfTheTexture) {
    KHRONOS_MODEL("TextureCoordinateTest");
    auto s = shoot(file, {-1.25, -1.25}, {1.25, 1.25}, 250, {"albedo"});
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    const Tracer tracer(*s, all);
    std::map<int, Image> images;
    for (const char* name : {"TopLeftObj", "TopRightObj", "BottomLeftObj", "BottomRightObj"}) {
        const int node = gltf.node(name);
        const std::vector<Tri> quad = gltf.triangles(node);
        const Box box = plane_box(*s, quad);
        dvec3 factor(0.0);
        for (int k = 0; k < 3; ++k) factor[k] = gltf.material(quad[0].material)["pbrMetallicRoughness"]["baseColorFactor"][size_t(k)].get<double>();
        std::vector<double> want, got;
        double error = 0.0;
        // The quad's outer corner is the one away from the centre; its two neighbours along the
        // outer edges are plain colour.
        const dvec2 mid = 0.5 * (box.lo + box.hi);
        const dvec2 outer(mid.x < 0 ? box.lo.x : box.hi.x, mid.y < 0 ? box.lo.y : box.hi.y);
        const dvec2 side_a(mid.x < 0 ? box.hi.x : box.lo.x, outer.y), side_b(outer.x, mid.y < 0 ? box.hi.y : box.lo.y);
        double corner[3] = {0, 0, 0};
        int corner_n[3] = {0, 0, 0};
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                Hit h = tracer.interior(*s, x, y);
                if (!h || h.tri->node != node) continue;
                const dvec3 e = expected_base_color(gltf, tracer, *s, x, y, images), a = s->albedo(s->at(x, y));
                want.push_back(luminance(e));
                got.push_back(luminance(a));
                error += glm::length(e - a);
                const dvec2 q = s->plane_point(x + 0.5, y + 0.5);
                const dvec2 corners[3] = {outer, side_a, side_b};
                for (int c = 0; c < 3; ++c)
                    if (glm::length(q - corners[c]) < 0.15) corner[c] += luminance(a) < 0.25 * luminance(factor), ++corner_n[c];
            }
        ASSERT_GT(want.size(), 5000u) << name;
        EXPECT_LT(error / double(want.size()), 0.015) << name << ": mean |albedo - factor x texture(uv)|";
        EXPECT_GT(correlation(want, got), 0.97) << name << ": the texture's pattern (labels, L marks)";
        for (int c = 0; c < 3; ++c) ASSERT_GT(corner_n[c], 20) << name;
        EXPECT_GT(corner[0], 0.1 * corner_n[0]) << name << ": dark pixels of the checker L in the outer corner";
        EXPECT_EQ(corner[1] + corner[2], 0.0) << name << ": dark pixels in the corners beside it";
    }
}

// Rows of tiles for sidedness and wrap modes: the "Test" column must look like the "Sample pass"
// column beside it; the texture's red crosses show only where a sampler or culling is wrong.
TEST(KhronosModels, TextureSettingsTestColumnsMatchAndShowNoRed) {
    KHRONOS_MODEL("TextureSettingsTest");
    auto s = shoot(file, {-5.2, -5.7}, {5.2, 4.5}, 416, {"albedo"});
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    const Tracer tracer(*s, all);
    std::map<int, Image> images;
    int rows = 0;
    for (size_t n = 0; n < gltf.j["nodes"].size(); ++n) {
        std::vector<Tri> tris = gltf.triangles(int(n));
        if (tris.empty()) continue;
        const std::string mat = gltf.material(tris[0].material).value("name", "");
        if (mat == "LabelMaterial" || mat == "BackgroundMaterial") continue;
        ++rows;
        // The row's two tiles: left of the row's middle is Test, right is Sample pass.
        const Box row = plane_box(*s, tris);
        const double split = 0.5 * (row.lo.x + row.hi.x);
        std::vector<Tri> test_tris, sample_tris;
        for (const Tri& t : tris) ((t.v[0].p.x + t.v[1].p.x + t.v[2].p.x) / 3 < split ? test_tris : sample_tris).push_back(t);
        const Box test = plane_box(*s, test_tris), sample = plane_box(*s, sample_tris);
        const int shift = int(std::lround((sample.lo.x - test.lo.x) / s->pixel));
        double error[2] = {0, 0};
        std::vector<double> test_green, sample_green;
        size_t compared = 0, red = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                if (!inside(*s, row, x, y)) continue;
                red += is_red(s->albedo(s->at(x, y)));
                if (!inside(*s, test, x, y, 1.5) || x + shift >= s->width) continue;
                for (int k = 0; k < 2; ++k) {
                    const int px = x + k * shift;
                    error[k] += glm::length(s->albedo(s->at(px, y)) - expected_base_color(gltf, tracer, *s, px, y, images));
                }
                test_green.push_back(s->albedo(s->at(x, y)).y);
                sample_green.push_back(s->albedo(s->at(x + shift, y)).y);
                ++compared;
            }
        ASSERT_GT(compared, 600u) << mat;
        EXPECT_EQ(red, 0u) << mat << ": red pixels in the row";
        EXPECT_LT(error[0] / double(compared), 0.05) << mat << ": Test tile, mean |albedo - texture(uv) under its sampler|";
        EXPECT_LT(error[1] / double(compared), 0.05) << mat << ": Sample pass tile, mean |albedo - texture(uv) under its sampler|";
        // The two tiles' uv windows differ by a few percent in size (0.25 against 0.26 for the S
        // rows), so their checks do not overlap exactly: measured 0.82 to 0.98; a wrong wrap mode
        // gives 0.29.
        const bool solid = mat.find("Clamp") != std::string::npos;  // both tiles one green
        if (!solid) {
            EXPECT_GT(correlation(test_green, sample_green), 0.7) << mat << ": the Test tile's check against the Sample pass tile's";
        }
    }
    EXPECT_EQ(rows, 8);
}

// MASK with alphaCutoff 0.25, 0.5 (default) and 0.75 over a texture whose alpha ramps from 0 to 1
// down the panel: a texel is kept when alpha >= cutoff (glTF 2.0, alpha coverage); OPAQUE ignores alpha; the
// labels' red crosses show only if OPAQUE uses alpha or BLEND does not blend.
TEST(KhronosModels, AlphaBlendModeTestMaskCutsAtTheCutoffAndNoRedCross) {
    KHRONOS_MODEL("AlphaBlendModeTest");
    auto s = shoot(file, {-4.4, -0.2}, {4.4, 2.4}, 352, {"Z", "albedo"});
    const Image labels = texture_image(gltf, 3);
    std::vector<double> kept_fraction;
    for (const char* name : {"TestOpaque", "TestCutoff25", "TestCutoffDefault", "TestCutoff75"}) {
        const int node = gltf.node(name);
        const std::vector<Tri> panel = pieces(gltf.triangles(node));
        const Tracer panel_tracer(*s, panel);
        const json m = gltf.material(panel[0].material);
        const bool mask = m.value("alphaMode", "OPAQUE") == "MASK";
        const double cutoff = m.value("alphaCutoff", 0.5);
        size_t pixels = 0, wrong = 0, kept = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                Hit h = panel_tracer.interior(*s, x, y);
                if (!h) continue;
                const double alpha = bilinear(labels, h.lerp([](const Vertex& v) { return v.uv; }), false).w;
                if (mask && std::abs(alpha - cutoff) < 0.03) continue;  // the cut line itself
                const bool want = !mask || alpha >= cutoff;
                // Where the panel is drawn, Z is its depth along the view axis.
                const bool drawn = std::abs(s->gb().depth.data[s->at(x, y)] - h.depth) < 1e-3;
                ++pixels;
                wrong += want != drawn;
                kept += drawn;
            }
        ASSERT_GT(pixels, 3000u) << name;
        EXPECT_LT(double(wrong), 0.002 * double(pixels)) << name << ": pixels kept or cut against alpha >= " << cutoff;
        kept_fraction.push_back(double(kept) / double(pixels));
    }
    EXPECT_EQ(kept_fraction[0], 1.0) << "OPAQUE ignores alpha";
    EXPECT_GT(kept_fraction[1], kept_fraction[2] + 0.1);
    EXPECT_GT(kept_fraction[2], kept_fraction[3] + 0.1);
    // No red cross by OPAQUE (opaque labels in the albedo) or BLEND (blended over it, in beauty).
    for (const char* name : {"DecalOpaque", "DecalBlend"}) {
        const Box box = plane_box(*s, gltf.triangles(gltf.node(name)));
        size_t red = 0, seen = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                if (!inside(*s, box, x, y)) continue;
                ++seen;
                red += is_red(std::string(name) == "DecalOpaque" ? s->albedo(s->at(x, y)) : s->beauty(s->at(x, y)));
            }
        ASSERT_GT(seen, 30u) << name;
        EXPECT_EQ(red, 0u) << name << ": red cross pixels";
    }
}

// COLOR_0 multiplies the base colour (glTF 2.0, 3.9.2): the Test row's white checks become pure red,
// green and blue; ignored colours show a cyan, magenta or yellow cross.
TEST(KhronosModels, VertexColorTestChecksArePureRedGreenBlue) {
    KHRONOS_MODEL("VertexColorTest");
    auto s = shoot(file, {-1.05, -1.05}, {1.05, 1.05}, 210, {"albedo"});
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    const Tracer tracer(*s, all);
    std::map<int, Image> images;
    const int node = gltf.node("VertexColorTest");
    size_t pixels = 0, secondary = 0, primary[3] = {0, 0, 0};
    double error = 0.0;
    for (int y = 0; y < s->height; ++y)
        for (int x = 0; x < s->width; ++x) {
            Hit h = tracer.interior(*s, x, y);
            if (!h || h.tri->node != node) continue;
            const dvec3 a = s->albedo(s->at(x, y));
            error += glm::length(a - expected_base_color(gltf, tracer, *s, x, y, images));
            ++pixels;
            if (s->plane_point(x + 0.5, y + 0.5).y < 0.0) continue;  // the Sample pass row
            double c[3] = {a.x, a.y, a.z};
            std::sort(c, c + 3);
            secondary += c[1] > 0.1;
            for (int k = 0; k < 3; ++k) primary[k] += a[k] > 0.3 && a[(k + 1) % 3] < 0.02 && a[(k + 2) % 3] < 0.02;
        }
    ASSERT_GT(pixels, 10000u);
    EXPECT_LT(error / double(pixels), 0.01) << "mean |albedo - texture x COLOR_0|";
    EXPECT_EQ(secondary, 0u) << "cyan, magenta or yellow pixels in the Test row";
    for (int k = 0; k < 3; ++k) EXPECT_GT(primary[k], 200u) << "pure " << "RGB"[k] << " check pixels";
}

// No material, so the default; COLOR_0 equals the position on the unit cube. Obscura's default
// material has k_d 0.8 (docs/materials.md), so albedo = 0.8 COLOR_0 = 0.8 position.
TEST(KhronosModels, BoxVertexColorsColourEqualsPosition) {
    KHRONOS_MODEL("BoxVertexColors");
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    size_t pure[4] = {0, 0, 0, 0};  // black, red, green, blue corners
    for (double side : {1.0, -1.0}) {  // the z = 1 face from the front, the z = 0 face from behind
        // Plane coordinates are (right, up) components: from behind, right is -x.
        const dvec2 lo = side > 0 ? dvec2(-0.1, -0.1) : dvec2(-1.1, -0.1);
        auto s = shoot(file, lo, lo + dvec2(1.2), 120, {"albedo"}, {0, 0, -side});
        const Tracer tracer(*s, all);
        size_t pixels = 0;
        double error = 0.0, position_error = 0.0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                Hit h = tracer.interior(*s, x, y);
                if (!h) continue;
                const dvec3 a = s->albedo(s->at(x, y));
                const dvec3 colour(h.lerp([](const Vertex& v) { return v.color; }));
                const dvec3 position = h.lerp([](const Vertex& v) { return v.p; });
                error += glm::length(a - 0.8 * colour);
                position_error += glm::length(a / 0.8 - position);
                ++pixels;
                const dvec3 c = a / 0.8;
                pure[0] += glm::length(c) < 0.05;
                for (int k = 0; k < 3; ++k) pure[k + 1] += c[k] > 0.95 && c[(k + 1) % 3] < 0.05 && c[(k + 2) % 3] < 0.05;
            }
        ASSERT_GT(pixels, 8000u);
        EXPECT_LT(error / double(pixels), 1e-4) << "mean |albedo - 0.8 COLOR_0|, side " << side;
        EXPECT_LT(position_error / double(pixels), 1e-4) << "mean |albedo / 0.8 - position|, side " << side;
    }
    for (int k = 0; k < 4; ++k) EXPECT_GT(pure[k], 3u) << "pixels of the pure corner colour " << k << " (black, red, green, blue)";
}

namespace {
// The cells of the normal-tangent models: 0.3 x 0.3 squares, "Geometry" cells modelled (many
// triangles), the others flat quads with a normal map; each mapped cell is compared with the
// nearest Geometry cell to its left in its row.
void check_normal_mapped_cells_match_geometry(const fs::path& file, const Gltf& gltf, size_t expected_mapped) {
    auto s = shoot(file, {-1.45, -1.25}, {1.45, 1.1}, 290, {"N"});
    std::vector<Tri> all = gltf.all_triangles();
    const int count = components(all);
    struct Cell { Box box; size_t triangles = 0; };
    std::vector<Cell> cells(static_cast<size_t>(count), Cell{});
    for (const Tri& t : all) {
        Cell& c = cells[size_t(t.component)];
        ++c.triangles;
        const Box b = plane_box(*s, {t});
        c.box.lo = glm::min(c.box.lo, b.lo);
        c.box.hi = glm::max(c.box.hi, b.hi);
    }
    std::vector<Cell> geometry, mapped;
    for (const Cell& c : cells) {
        const dvec2 size = c.box.hi - c.box.lo;
        if (std::abs(size.x - 0.3) > 0.01 || std::abs(size.y - 0.3) > 0.01) continue;  // labels
        (c.triangles > 2 ? geometry : mapped).push_back(c);
    }
    ASSERT_EQ(mapped.size(), expected_mapped);
    const Tracer tracer(*s, all);
    for (const Cell& m : mapped) {
        const Cell* g = nullptr;
        for (const Cell& c : geometry)
            if (std::abs(c.box.lo.y - m.box.lo.y) < 0.01 && c.box.lo.x < m.box.lo.x && (!g || c.box.lo.x > g->box.lo.x)) g = &c;
        ASSERT_NE(g, nullptr);
        const int shift = int(std::lround((m.box.lo.x - g->box.lo.x) / s->pixel));
        double angle = 0.0, geometry_angle = 0.0;
        size_t n = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                if (!inside(*s, g->box, x, y, 1.5) || x + shift >= s->width) continue;
                const Hit h = tracer.trace(s->plane_point(x + 0.5, y + 0.5));
                if (!h) continue;
                const dvec3 want = s->normal(s->at(x, y));
                geometry_angle += angle_degrees(want, h.lerp([](const Vertex& v) { return v.n; }));
                angle += angle_degrees(s->normal(s->at(x + shift, y)), want);
                ++n;
            }
        ASSERT_GT(n, 500u);
        const dvec2 at = 0.5 * (m.box.lo + m.box.hi);
        EXPECT_LT(geometry_angle / double(n), 1.0) << "Geometry cell left of (" << at.x << ", " << at.y << "): N against the file's NORMAL";
        EXPECT_LT(angle / double(n), 4.5) << "cell at (" << at.x << ", " << at.y << "): mean angle between its N and the Geometry cell's";
    }
}
}  // namespace

// No TANGENT attribute: the renderer derives the frame from the uvs; each normal-mapped cell must
// turn N as the modelled bump beside it does.
TEST(KhronosModels, NormalTangentTestMappedCellsMatchGeometry) {
    KHRONOS_MODEL("NormalTangentTest");
    check_normal_mapped_cells_match_geometry(file, gltf, 15);
}

// Supplied TANGENTs with w = +1 ("Normal") and w = -1 (the U- and V-mirrored cells).
TEST(KhronosModels, NormalTangentMirrorTestMappedCellsMatchGeometry) {
    KHRONOS_MODEL("NormalTangentMirrorTest");
    check_normal_mapped_cells_match_geometry(file, gltf, 30);
}

// Rotations as quaternions and as matrices: each arrow points at the target of its colour, whose
// position is baked into its vertices. Checked on the loaded world-space triangles (each arrow's
// axis, from its vertices, against the direction to its target) and on the file's own transforms.
TEST(KhronosModels, OrientationTestArrowsPointAtTheirTargets) {
    KHRONOS_MODEL("OrientationTest");
    const Scene scene = load_scene(file.string());
    for (const char* axis : {"X1", "X2", "Y1", "Y2", "Z1", "Z2"}) {
        const int arrow_node = gltf.node(std::string("Arrow") + axis), target_node = gltf.node(std::string("Target") + axis);
        const std::vector<Tri> arrow = gltf.triangles(arrow_node), target = gltf.triangles(target_node);
        // The loaded scene's triangles of this material, split by object into arrow and target:
        // the one whose vertices match the file's target is the target.
        const std::string material = gltf.material(arrow[0].material).value("name", "");
        std::map<uint32_t, std::vector<dvec3>> objects;
        for (size_t t = 0; t < scene.triangle_count(); ++t)
            if (scene.materials[scene.triangle_material[t]].name == material)
                for (int c = 0; c < 3; ++c) objects[scene.triangle_object[t]].push_back(scene.positions[scene.indices[3 * t + size_t(c)]]);
        ASSERT_EQ(objects.size(), 2u) << axis;
        dvec3 target_centre(0.0);
        for (const Tri& t : target) target_centre += (t.v[0].p + t.v[1].p + t.v[2].p) / (3.0 * double(target.size()));
        auto centre_of = [](const std::vector<dvec3>& v) { dvec3 c(0.0); for (const dvec3& p : v) c += p / double(v.size()); return c; };
        const std::vector<dvec3>* loaded_arrow = nullptr;
        for (const auto& [id, v] : objects)
            if (glm::length(centre_of(v) - target_centre) > 1e-4) loaded_arrow = &v;
        ASSERT_NE(loaded_arrow, nullptr) << axis;
        // The arrow's world vertices against the file's: node transforms as glTF defines them.
        std::vector<dvec3> file_arrow;
        for (const Tri& t : arrow)
            for (const Vertex& v : t.v) file_arrow.push_back(v.p);
        ASSERT_EQ(file_arrow.size(), loaded_arrow->size()) << axis;
        double worst = 0.0;
        for (size_t i = 0; i < file_arrow.size(); ++i) worst = std::max(worst, glm::length(file_arrow[i] - (*loaded_arrow)[i]));
        EXPECT_LT(worst, 1e-5) << axis << ": loaded arrow vertices against the file's transform";
        // The arrow's axis: the direction of largest extent of its vertices (power iteration on
        // their covariance), against the line from the arrow's centre to the target's.
        const dvec3 c = centre_of(*loaded_arrow);
        dmat3 cov(0.0);
        for (const dvec3& p : *loaded_arrow) cov += glm::outerProduct(p - c, p - c);
        dvec3 dir(1.0, 0.7, 0.3);
        for (int it = 0; it < 200; ++it) dir = glm::normalize(cov * dir);
        const double angle = angle_degrees(dir, target_centre - c);
        EXPECT_LT(std::min(angle, 180.0 - angle), 2.0) << axis << ": arrow axis against the direction to its target";
    }
}

// The render check of the same: seen from behind the arrow along the line to its target, an arrow
// that points at the target covers only a disk of its own cross-section around the target's
// image (its radius: the file's vertices' largest distance from that line); one turned away
// shows its length.
TEST(KhronosModels, OrientationTestArrowsSeenEndOnCoverOnlyTheirCrossSection) {
    KHRONOS_MODEL("OrientationTest");
    for (const char* axis : {"X1", "X2", "Y1", "Y2", "Z1", "Z2"}) {
        const std::vector<Tri> arrow = gltf.triangles(gltf.node(std::string("Arrow") + axis));
        const std::vector<Tri> target = gltf.triangles(gltf.node(std::string("Target") + axis));
        dvec3 c(0.0), t(0.0);
        for (const Tri& tri : arrow) c += (tri.v[0].p + tri.v[1].p + tri.v[2].p) / (3.0 * double(arrow.size()));
        for (const Tri& tri : target) t += (tri.v[0].p + tri.v[1].p + tri.v[2].p) / (3.0 * double(target.size()));
        const dvec3 forward = glm::normalize(t - c);
        const dvec3 up = std::abs(forward.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
        double radius = 0.0, near = 1e300, far = -1e300;
        for (const Tri& tri : arrow)
            for (const Vertex& v : tri.v) {
                const double along = glm::dot(v.p - c, forward);
                radius = std::max(radius, glm::length(v.p - c - along * forward));
                near = std::min(near, along);
                far = std::max(far, along);
            }
        const dvec3 right = glm::cross(forward, glm::normalize(up - glm::dot(up, forward) * forward));
        const dvec2 mid(glm::dot(c, right), glm::dot(c, glm::normalize(up - glm::dot(up, forward) * forward)));
        auto s = shoot(file, mid - dvec2(1.5), mid + dvec2(1.5), 150, {"Z"}, forward, up, glm::dot(c, forward));
        const dvec2 aim = s->pixel_of(t);
        size_t arrow_pixels = 0, outside = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                // The arrow's own depth range along the view (the camera sits `distance` behind c).
                const double z = s->gb().depth.data[s->at(x, y)] - s->distance;
                if (z < near - 1e-3 || z > far + 1e-3) continue;
                ++arrow_pixels;
                outside += glm::length(dvec2(x + 0.5, y + 0.5) - aim) > radius / s->pixel + 1.5;
            }
        EXPECT_GT(arrow_pixels, 20u) << axis;
        EXPECT_EQ(outside, 0u) << axis << ": arrow pixels farther from the target's image than its cross-section (" << radius << ")";
    }
}

// Negative node scales flip the winding (glTF 2.0, meshes: a negative determinant of the global
// transform reverses front faces): the -1.0 row must look like the 1.0 row, without red crosses, and the mirrored spheres'
// normals must point out of them like the unmirrored ones.
TEST(KhronosModels, NegativeScaleTestRowsMatchAndSpheresFaceOut) {
    KHRONOS_MODEL("NegativeScaleTest");
    auto s = shoot(file, {-5.2, -4.5}, {5.2, 4.5}, 520, {"albedo", "N"});
    ASSERT_NEAR(s->pixel, 0.02, 1e-12);
    const Box positive = plane_box(*s, gltf.triangles(gltf.node("PositiveScaleTest")));
    Box negative = plane_box(*s, gltf.triangles(gltf.node("NegativeScaleBack")));
    const int shift = int(std::lround((positive.lo.y - negative.lo.y) / s->pixel));  // rows: 1.16 apart
    size_t red = 0, compared = 0;
    double diff = 0.0;
    for (int y = 0; y < s->height; ++y)
        for (int x = 0; x < s->width; ++x) {
            if (inside(*s, positive, x, y) || inside(*s, negative, x, y)) red += is_red(s->albedo(s->at(x, y)));
            if (!inside(*s, negative, x, y, 1.5) || y < shift) continue;
            diff += glm::length(s->albedo(s->at(x, y)) - s->albedo(s->at(x, y - shift)));
            ++compared;
        }
    ASSERT_GT(compared, 5000u);
    EXPECT_EQ(red, 0u) << "red pixels in the scale 1.0 and -1.0 rows";
    EXPECT_LT(diff / double(compared), 0.01) << "mean |albedo(-1.0 row) - albedo(1.0 row)|";
    // Spheres: N against the outward normal of a unit-diameter sphere about the node's centre.
    for (const char* name : {"NotShiny1", "NotShinyMinus1", "Shiny1", "ShinyMinus1", "Dark1", "DarkMinus1"}) {
        const Box box = plane_box(*s, gltf.triangles(gltf.node(name)));
        const dvec2 centre = 0.5 * (box.lo + box.hi);
        const double radius = 0.5 * (box.hi.x - box.lo.x);
        double angle = 0.0;
        size_t n = 0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                const dvec2 q = (s->plane_point(x + 0.5, y + 0.5) - centre) / radius;
                if (glm::length(q) > 0.9) continue;
                angle += angle_degrees(s->normal(s->at(x, y)), dvec3(q, std::sqrt(1 - glm::dot(q, q))));
                ++n;
            }
        ASSERT_GT(n, 1000u) << name;
        EXPECT_LT(angle / double(n), 1.0) << name << ": mean angle of N from the sphere's outward normal";
    }
}

// Left sphere: emissiveFactor (0, 0.5, 0). Right: a 2x1 sRGB texture black-green filtered
// LINEAR at its middle: filtering after the sRGB decode gives 0.5 too (0.21 before it).
TEST(KhronosModels, TextureLinearInterpolationTestSpheresGlowTheSameGreen) {
    KHRONOS_MODEL("TextureLinearInterpolationTest");
    auto s = shoot(file, {-2.6, -2.1}, {2.6, 0.1}, 260, {"emission"});
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    const Tracer tracer(*s, all);
    const Image texture = texture_image(gltf, 0);
    double mean[2] = {0, 0};
    size_t n[2] = {0, 0};
    int worst_levels = 0;
    for (int y = 0; y < s->height; ++y)
        for (int x = 0; x < s->width; ++x) {
            Hit h = tracer.interior(*s, x, y);
            if (!h || h.tri->material > 1) continue;
            const int m = h.tri->material;
            const double want = m == 0 ? gltf.material(0)["emissiveFactor"][1].get<double>()
                                       : bilinear(texture, h.lerp([](const Vertex& v) { return v.uv; }), true).y;
            const double got = s->emission(s->at(x, y)).y;
            worst_levels = std::max(worst_levels, int(std::abs(std::lround(255 * srgb_encode(got)) - std::lround(255 * srgb_encode(want)))));
            mean[m] += got;
            ++n[size_t(m)];
        }
    ASSERT_GT(n[0], 3000u);
    ASSERT_GT(n[1], 3000u);
    EXPECT_LE(worst_levels, 3) << "8-bit sRGB levels between the emission and the file's";
    const long long left = std::lround(255 * srgb_encode(mean[0] / n[0])), right = std::lround(255 * srgb_encode(mean[1] / n[1]));
    EXPECT_LE(std::abs(left - right), 3) << "the spheres' mean green, in 8-bit sRGB levels: " << left << " and " << right;
}

// KHR_materials_emissive_strength multiplies emissiveFactor: five cubes of (0.1, 0.5, 0.9) times
// 1, 2, 4, 8 and 16.
TEST(KhronosModels, EmissiveStrengthTestCubesStepByTwo) {
    KHRONOS_MODEL("EmissiveStrengthTest");
    auto s = shoot(file, {-7, -1}, {7, 1}, 280, {"emission"});
    for (const char* name : {"Cube1", "Cube2", "Cube4", "Cube8", "Cube16"}) {
        const std::vector<Tri> cube = gltf.triangles(gltf.node(name));
        const json m = gltf.material(cube[0].material);
        const double strength = m.value("extensions", json::object()).value("KHR_materials_emissive_strength", json::object()).value("emissiveStrength", 1.0);
        EXPECT_EQ(strength, double(std::stoi(std::string(name).substr(4)))) << name << ": the file's strength";
        const Box box = plane_box(*s, cube);
        size_t n = 0;
        double worst = 0.0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                if (!inside(*s, box, x, y, 1.5)) continue;
                ++n;
                for (int k = 0; k < 3; ++k)
                    worst = std::max(worst, std::abs(s->emission(s->at(x, y))[k] - strength * m["emissiveFactor"][size_t(k)].get<double>()));
            }
        ASSERT_GT(n, 200u) << name;
        EXPECT_LT(worst, 1e-5 * strength) << name << ": emission against emissiveFactor x emissiveStrength";
    }
}

// The emissive texture reads TEXCOORD_1 (texCoord 1); the base colour TEXCOORD_0. Seen along the
// cube's diagonal, three faces show uv1.png at TEXCOORD_1; swapping the two sets changes that.
TEST(KhronosModels, MultiUVTestEmissionFollowsTexcoord1) {
    KHRONOS_MODEL("MultiUVTest");
    const std::vector<Tri> all = pieces(gltf.all_triangles());
    const Image uv1 = texture_image(gltf, gltf.j["materials"][0]["emissiveTexture"]["index"].get<int>());
    ASSERT_EQ(gltf.j["materials"][0]["emissiveTexture"].value("texCoord", 0), 1);
    // The file's camera hangs under a parent node with a correction rotation: the loaded camera
    // sits at the composed world transform, looking along its -Z with +Y up (glTF 2.0, cameras).
    {
        const Scene scene = load_scene(file.string());
        ASSERT_EQ(scene.cameras.size(), 1u);
        const dmat4& w = gltf.world[size_t(gltf.node("Correction_Camera"))];
        const Camera& cam = scene.cameras[0];
        EXPECT_LT(glm::length(cam.position - dvec3(w[3])), 1e-5);
        EXPECT_LT(angle_degrees(dvec3(cam.forward), -dvec3(w[2])), 0.01);
        EXPECT_LT(angle_degrees(dvec3(cam.up), dvec3(w[1])), 0.01);
        EXPECT_FLOAT_EQ(cam.yfov, gltf.j["cameras"][0]["perspective"]["yfov"].get<float>());
    }
    auto check = [&](bool swap, double& error, double& corr) {
        auto s = shoot(file, {-1.8, -1.8}, {1.8, 1.8}, 180, {"emission"}, {-1, -1, -1}, {0, 1, 0}, 0.0,
                       [&](Scene& scene) { if (swap) std::swap(scene.uvs, scene.uvs1); });
        const Tracer tracer(*s, all);
        std::vector<double> want, got;
        error = 0.0;
        for (int y = 0; y < s->height; ++y)
            for (int x = 0; x < s->width; ++x) {
                Hit h = tracer.interior(*s, x, y);
                if (!h) continue;
                dvec3 e(0.0);
                for (int sy = 0; sy < 4; ++sy)
                    for (int sx = 0; sx < 4; ++sx) {
                        Hit hs = tracer.trace(s->plane_point(x + (sx + 0.5) / 4, y + (sy + 0.5) / 4));
                        if (hs) e += dvec3(bilinear(uv1, hs.lerp([](const Vertex& v) { return v.uv1; }), true)) / 16.0;
                    }
                const dvec3 a = s->emission(s->at(x, y));
                error += glm::length(a - e);
                want.push_back(luminance(e));
                got.push_back(luminance(a));
            }
        ASSERT_GT(want.size(), 5000u);
        error /= double(want.size());
        corr = correlation(want, got);
    };
    double error = 0, corr = 0, swapped_error = 0, swapped_corr = 0;
    check(false, error, corr);
    check(true, swapped_error, swapped_corr);
    EXPECT_LT(error, 0.03) << "mean |emission - uv1.png(TEXCOORD_1)|";
    EXPECT_GT(corr, 0.95);
    EXPECT_GT(swapped_error, 3 * error) << "with the uv sets swapped the emission must differ";
}

// About 7 mm wide, 98 spheres of 0.7 mm, a million triangles: the frame is finite, its depth
// matches the spheres' at the scale, and the fitted AO radius is neither under a pixel nor zero.
TEST(KhronosModels, MetalRoughSpheresNoTexturesRendersAtMillimetreScale) {
    KHRONOS_MODEL("MetalRoughSpheresNoTextures");
    const Scene scene = load_scene(file.string());
    ASSERT_GT(scene.triangle_count(), 1000000u);
    FrameSettings fs;
    fs.width = 128;
    fs.height = 96;
    fs.check_finite = true;
    fs.buffers = {"Z", "AO"};
    EffectOverrides overrides;
    overrides.ao = AoMethod::Gtao;
    overrides.ambient = vec3(0.3f);
    resolve_scene_effects(scene, overrides).apply_to(fs);
    Frame f(scene, fs);
    f.render();
    // The depth at each sphere centre's pixel: the nearest point of the sphere along that pixel's ray.
    const dvec3 base_lo(gltf.j["accessors"][0]["min"][0].get<double>(), gltf.j["accessors"][0]["min"][1].get<double>(), gltf.j["accessors"][0]["min"][2].get<double>());
    const dvec3 base_hi(gltf.j["accessors"][0]["max"][0].get<double>(), gltf.j["accessors"][0]["max"][1].get<double>(), gltf.j["accessors"][0]["max"][2].get<double>());
    const double radius = 0.5 * (base_hi.x - base_lo.x);
    std::vector<dvec3> centres;  // view space
    for (size_t n = 0; n < gltf.j["nodes"].size(); ++n)
        if (gltf.j["nodes"][n].contains("mesh") && gltf.in_scene[n] &&
            gltf.j["meshes"][gltf.j["nodes"][n]["mesh"].get<size_t>()]["primitives"][0]["attributes"]["POSITION"] == 0)
            centres.push_back(dvec3(f.view.to_view(f.view.relative(dvec3(gltf.world[n] * dvec4(0.5 * (base_lo + base_hi), 1.0))))));
    ASSERT_EQ(centres.size(), 98u);
    size_t checked = 0;
    double worst = 0.0;
    for (const dvec3& centre : centres) {
        const vec2 p = f.view.project(vec3(centre));
        const int x = int(p.x), y = int(p.y);
        if (x < 0 || y < 0 || x >= fs.width || y >= fs.height) continue;
        // The ray through the pixel centre, in view space with z = 1, against every sphere: the
        // nearest intersection's t is the view depth there.
        const dvec3 d(f.view.tan_half_x * ((x + 0.5) / fs.width * 2 - 1), f.view.tan_half_y * (1 - (y + 0.5) / fs.height * 2), 1.0);
        double nearest = 1e300;
        for (const dvec3& c : centres) {
            const double b = glm::dot(d, c), a = glm::dot(d, d), disc = b * b - a * (glm::dot(c, c) - radius * radius);
            if (disc > 0) nearest = std::min(nearest, (b - std::sqrt(disc)) / a);
        }
        // Within 10% of the radius of a silhouette the tessellation moves the surface more than
        // the depth precision asked for: those pixels are left out.
        const dvec3 q = d * glm::dot(d, centre) / glm::dot(d, d);
        if (glm::length(q - centre) > 0.8 * radius) continue;
        worst = std::max(worst, std::abs(double(f.gb.depth.data[size_t(y) * size_t(fs.width) + size_t(x)]) - nearest));
        ++checked;
    }
    EXPECT_GT(checked, 40u);
    EXPECT_LT(worst, 0.02 * radius) << "depth at sphere centres against the ray-sphere intersection (radius " << radius << " m)";
    // The fitted radius (5% of the bounding sphere's) is under the 0.3 mm gap between spheres
    // (1 mm apart, 0.7 mm wide, the golden grid 3 mm behind): no occluder lies within it, so
    // gtao's O is exactly 0; a radius of 1.5 mm reaches the neighbours and must find occlusion.
    double lo_x = 1e300, hi_x = -1e300;
    for (const dvec3& p : scene.positions) lo_x = std::min(lo_x, p.x), hi_x = std::max(hi_x, p.x);
    EXPECT_LT(f.settings.ao.radius, 0.3e-3) << "the fitted AO radius, for a scene " << (hi_x - lo_x) * 1e3 << " mm wide";
    EXPECT_GT(f.settings.ao.radius, 0.1e-3);
    EXPECT_FALSE(ao_radius_coverage(f.gb, f.view, f.settings.ao.radius).mostly_under_one_pixel()) << "AO radius " << f.settings.ao.radius;
    EXPECT_TRUE(ao_is_zero_where_covered(f.ao.ao, f.gb)) << "AO radius " << f.settings.ao.radius;
    overrides.ao_radius = 1.5e-3f;
    FrameSettings wide = fs;
    resolve_scene_effects(scene, overrides).apply_to(wide);
    Frame g(scene, wide);
    g.render();
    size_t occluded = 0;
    for (size_t i = 0; i < g.ao.ao.data.size(); ++i) occluded += g.gb.covered(i) && g.ao.ao.data[i] > 0.05f;
    EXPECT_GT(occluded, 100u) << "pixels with O > 0.05 at a 1.5 mm radius";
}
