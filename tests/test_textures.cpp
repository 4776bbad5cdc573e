// Texture sampling, proven on a screen-filling quad the test writes as glTF: an exact 1:1
// texel-to-pixel mapping gives back the sRGB-decoded texels; minification selects the mip level
// the test computes and the box-filtered value; wrap modes, filters, KHR_texture_transform, the
// second uv set, vertex colours and the metallic-roughness texture give what the glTF spec says;
// every minFilter and wrap mode (under NEAREST and LINEAR), the level of detail of an oblique plane
// and a supplied TANGENT with w = -1 follow OpenGL 4.6 section 8.14 and glTF 3.7.2.1.
// Every expected value is computed here (sRGB curve in double, box filters, wrap rules, the
// metallic-roughness mapping written out again), not by the code under test.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/image_io.h"
#include "frame/frame.h"
#include "gbuffer/fragment.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
using obscura::testing::srgb_eotf;

// An 8-bit RGBA image the test generates (a hash of the texel, so neighbours differ).
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
    // Opaque: OpenImageIO's PNG writer takes RGBA as premultiplied and would divide the colour
    // by alpha on the way out.
    static Image noise(int w, int h, uint32_t seed) {
        Image im{w, h, std::vector<uint8_t>(size_t(w) * h * 4)};
        uint32_t s = seed * 2654435761u + 1u;
        for (size_t i = 0; i < im.rgba.size(); ++i) {
            s = s * 1664525u + 1013904223u;
            im.rgba[i] = i % 4 == 3 ? 255 : uint8_t(s >> 24);
        }
        return im;
    }
    uint8_t at(int x, int y, int c) const { return rgba[(size_t(y) * width + x) * 4 + c]; }
    // Texel (x, y) as the glTF spec decodes it: sRGB colour (or linear), linear alpha.
    std::array<double, 4> decoded(int x, int y, bool srgb = true) const {
        std::array<double, 4> v;
        for (int c = 0; c < 4; ++c) {
            double u = at(x, y, c) / 255.0;
            v[size_t(c)] = (srgb && c < 3) ? srgb_eotf(u) : u;
        }
        return v;
    }
};

// A quad in the z = 0 plane, corners (-a, -b) .. (a, b), uv (0, 0) at the top left (glTF's
// image origin), seen by a camera on +z that it exactly fills: pixel (x, y) of a W x H image
// covers uv [x/W, (x+1)/W] x [y/H, (y+1)/H] when the quad's uvs span [0, 1].
struct Quad {
    int width = 64, height = 48;     // the image the quad fills
    std::array<vec2, 4> uv = {vec2(0, 1), vec2(1, 1), vec2(1, 0), vec2(0, 0)};  // corners: bl, br, tr, tl
    std::array<vec2, 4> uv1 = {vec2(1, 1), vec2(0, 1), vec2(0, 0), vec2(1, 0)};  // TEXCOORD_1: mirrored in u
    std::array<vec4, 4> colour = {vec4(1), vec4(1), vec4(1), vec4(1)};
    std::array<vec4, 4> tangent = {vec4(1, 0, 0, 1), vec4(1, 0, 0, 1), vec4(1, 0, 0, 1), vec4(1, 0, 0, 1)};
    bool with_uv1 = false, with_colour = false, with_tangent = false;
    std::array<double, 4> rotation = {0, 0, 0, 1};  // the quad node's quaternion (x, y, z, w)
    std::vector<json> lights;  // KHR_lights_punctual lights, each on its own node
    json material = json::object();
    std::vector<Image> images;
    json samplers = json::array();
    json textures = json::array();
    json extensions_used = json::array();

    // Writes DIR/quad.gltf (+ .bin and PNGs) and loads it, with the camera.
    Scene load(const std::string& dir) const {
        const float b = 1.0f, a = b * float(width) / float(height);
        const float pos[12] = {-a, -b, 0, a, -b, 0, a, b, 0, -a, b, 0};
        const float nrm[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
        const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
        std::string bin;
        auto put = [&](const void* p, size_t n) {
            bin.append(static_cast<const char*>(p), n);
            while (bin.size() % 4) bin.push_back('\0');
        };
        json views = json::array(), accessors = json::array(), attributes;
        auto add = [&](const void* p, size_t n, int component, int count, const char* type, int target) {
            size_t offset = bin.size();
            put(p, n);
            views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", n}, {"target", target}});
            accessors.push_back({{"bufferView", views.size() - 1}, {"componentType", component}, {"count", count}, {"type", type}});
            return int(accessors.size() - 1);
        };
        attributes["POSITION"] = add(pos, sizeof pos, 5126, 4, "VEC3", 34962);
        accessors.back()["min"] = {-a, -b, 0};
        accessors.back()["max"] = {a, b, 0};
        attributes["NORMAL"] = add(nrm, sizeof nrm, 5126, 4, "VEC3", 34962);
        attributes["TEXCOORD_0"] = add(uv.data(), sizeof(vec2) * 4, 5126, 4, "VEC2", 34962);
        if (with_uv1) attributes["TEXCOORD_1"] = add(uv1.data(), sizeof(vec2) * 4, 5126, 4, "VEC2", 34962);
        if (with_colour) attributes["COLOR_0"] = add(colour.data(), sizeof(vec4) * 4, 5126, 4, "VEC4", 34962);
        if (with_tangent) attributes["TANGENT"] = add(tangent.data(), sizeof(vec4) * 4, 5126, 4, "VEC4", 34962);
        int indices = add(idx, sizeof idx, 5123, 6, "SCALAR", 34963);
        std::ofstream(dir + "/quad.bin", std::ios::binary).write(bin.data(), std::streamsize(bin.size()));
        json images_json = json::array();
        for (size_t i = 0; i < images.size(); ++i) {
            std::string name = "image" + std::to_string(i) + ".png";
            write_png(dir + "/" + name, images[i].width, images[i].height, 4, images[i].rgba);
            images_json.push_back({{"uri", name}});
        }
        json j = {
            {"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", json::array({{{"nodes", {0}}}})},
            {"nodes", json::array({{{"mesh", 0}}})},
            {"meshes", json::array({{{"primitives", json::array({{{"attributes", attributes}, {"indices", indices}, {"material", 0}}})}}})},
            {"materials", json::array({material})},
            {"accessors", accessors},
            {"bufferViews", views},
            {"buffers", json::array({{{"uri", "quad.bin"}, {"byteLength", bin.size()}}})},
        };
        if (rotation != std::array<double, 4>{0, 0, 0, 1}) j["nodes"][0]["rotation"] = rotation;
        if (!images_json.empty()) j["images"] = images_json;
        if (!textures.empty()) j["textures"] = textures;
        if (!samplers.empty()) j["samplers"] = samplers;
        json used = extensions_used;
        if (!lights.empty()) {
            used.push_back("KHR_lights_punctual");
            j["extensions"] = {{"KHR_lights_punctual", {{"lights", lights}}}};
            for (size_t l = 0; l < lights.size(); ++l) {
                j["nodes"].push_back({{"translation", {0.3, 0.4, 2.0}}, {"extensions", {{"KHR_lights_punctual", {{"light", l}}}}}});
                j["scenes"][0]["nodes"].push_back(j["nodes"].size() - 1);
            }
        }
        if (!used.empty()) j["extensionsUsed"] = used;
        std::ofstream(dir + "/quad.gltf") << j.dump(1);
        Scene scene = load_scene(dir + "/quad.gltf");
        Camera c;
        const double distance = 4.0;
        c.position = dvec3(0, 0, distance);
        c.yfov = float(2.0 * std::atan(double(b) / distance));
        c.aspect = float(width) / float(height);
        c.znear = 0.1f;
        c.zfar = 100.0f;
        scene.cameras = {c};
        return scene;
    }
};

class Textures : public ::testing::Test {
protected:
    std::string dir;
    void SetUp() override {
        dir = (fs::temp_directory_path() / ("obscura_textures_" + std::to_string(getpid()) + "_" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name())).string();
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    std::unique_ptr<Frame> render(const Scene& scene, const Quad& q, std::vector<std::string> buffers = {"albedo"},
                                  std::function<void(FrameSettings&)> adjust = {}) {
        FrameSettings fs;
        fs.width = q.width;
        fs.height = q.height;
        fs.camera = 0;
        fs.buffers = std::move(buffers);
        fs.check_finite = true;
        if (adjust) adjust(fs);
        auto f = std::make_unique<Frame>(scene, fs);
        f->render();
        return f;
    }
};

// A diffuse material (metallic 0: k_d = base colour) with base-colour texture 0.
json diffuse_textured(json texture_info = {{"index", 0}}) {
    return {{"pbrMetallicRoughness", {{"baseColorTexture", texture_info}, {"metallicFactor", 0.0}}}};
}

vec3 albedo_at(const Frame& f, int x, int y) {
    size_t i = size_t(y) * size_t(f.gb.width) + size_t(x);
    return vec3(f.gb.albedo[0].data[i], f.gb.albedo[1].data[i], f.gb.albedo[2].data[i]);
}
// The largest difference between the albedo at each pixel and the sRGB-decoded texel of the
// same coordinates (the quad maps texel (x, y) to pixel (x, y) at 1:1).
double worst_difference_from_texels(const Frame& f, const Image& image) {
    double worst = 0.0;
    for (int y = 0; y < f.gb.height; ++y)
        for (int x = 0; x < f.gb.width; ++x) {
            auto texel = image.decoded(x, y);
            vec3 a = albedo_at(f, x, y);
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - texel[size_t(c)]));
        }
    return worst;
}
}  // namespace

TEST_F(Textures, OneToOneGivesTheSrgbDecodedTexel) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 1)};
    q.textures = json::array({{{"source", 0}}});
    q.material = diffuse_textured();
    Scene scene = q.load(dir);
    auto f = render(scene, q);
    EXPECT_LE(worst_difference_from_texels(*f, q.images[0]), 1e-6) << "largest difference from the decoded texel";
    // And the level of detail there is 0 (rho = 1 texel per pixel), to float precision.
    const uint32_t t = 0;
    MaterialSample s = sample_material(scene, f->view, t, 1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f);
    EXPECT_NEAR(s.lod, 0.0f, 1e-5f);
}

// The same 1:1 mapping through an orthographic camera (ymag = the quad's half height): a pixel
// step moves the ray instead of turning it, and the level of detail is still 0.
TEST_F(Textures, OneToOneUnderAnOrthographicCamera) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 3)};
    q.textures = json::array({{{"source", 0}}});
    q.material = diffuse_textured();
    Scene scene = q.load(dir);
    Camera& c = scene.cameras[0];
    c.orthographic = true;
    c.ymag = 1.0f;  // the quad's half height (Quad::load: b = 1)
    c.xmag = c.ymag * float(q.width) / float(q.height);
    auto f = render(scene, q);
    EXPECT_LE(worst_difference_from_texels(*f, q.images[0]), 1e-6) << "largest difference from the decoded texel";
    MaterialSample s = sample_material(scene, f->view, 0, 1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f);
    EXPECT_NEAR(s.lod, 0.0f, 1e-5f);
}

TEST_F(Textures, MinificationSelectsTheMipLevelAndItsBoxFilter) {
    for (int ratio : {2, 4}) {
        Quad q;
        q.images = {Image::noise(q.width * ratio, q.height * ratio, 2)};
        q.textures = json::array({{{"source", 0}}});
        q.material = diffuse_textured();
        Scene scene = q.load(dir);
        auto f = render(scene, q);
        // The level the spec selects: lambda = log2(rho), rho = `ratio` texels per pixel.
        const int level = int(std::lround(std::log2(double(ratio))));
        MaterialSample s = sample_material(scene, f->view, 0, 0.25f, 0.25f, 0.5f);
        EXPECT_NEAR(s.lod, float(level), 1e-5f) << ratio;
        double worst = 0.0;
        for (int y = 0; y < q.height; ++y)
            for (int x = 0; x < q.width; ++x) {
                // That level's texel under the pixel: the mean of the ratio x ratio decoded
                // texels of level 0 it box-filters (2x2 per level).
                double expected[3] = {0, 0, 0};
                for (int dy = 0; dy < ratio; ++dy)
                    for (int dx = 0; dx < ratio; ++dx) {
                        auto t = q.images[0].decoded(x * ratio + dx, y * ratio + dy);
                        for (int c = 0; c < 3; ++c) expected[c] += t[size_t(c)] / double(ratio * ratio);
                    }
                vec3 a = albedo_at(*f, x, y);
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - expected[c]));
            }
        EXPECT_LE(worst, 1e-6) << ratio << ":1";
    }
}

namespace {
// OpenGL 4.6 section 8.14.2 (table 8.20), written out for the test: the texel index a wrap
// mode gives integer coordinate i of an n-texel axis.
int gl_wrap(long long i, int n, int mode) {
    if (mode == 33071) return int(std::min<long long>(std::max<long long>(i, 0), n - 1));  // CLAMP_TO_EDGE
    auto mod = [](long long a, long long b) { return ((a % b) + b) % b; };
    if (mode == 33648) {  // MIRRORED_REPEAT: (n - 1) - mirror((i mod 2n) - n), mirror(a) = a >= 0 ? a : -(1 + a)
        long long a = mod(i, 2LL * n) - n;
        return int((n - 1) - (a >= 0 ? a : -(1 + a)));
    }
    return int(mod(i, n));  // REPEAT
}
// How far texel coordinate s is from a texel boundary (NEAREST flips there).
double boundary_distance(double s) { return std::abs(s - std::round(s)); }
json nearest_sampler(int wrap_s = 10497, int wrap_t = 10497) {
    return {{"magFilter", 9728}, {"minFilter", 9728}, {"wrapS", wrap_s}, {"wrapT", wrap_t}};
}
}  // namespace

TEST_F(Textures, WrapModesRepeatClampAndMirror) {
    const int modes[3][2] = {{10497, 33071}, {33071, 33648}, {33648, 10497}};
    for (const auto& m : modes) {
        Quad q;
        q.width = q.height = 96;
        // uv from -1 to 2 across the screen: three periods of a 4x4 texture, 8 pixels per texel.
        q.uv = {vec2(-1, 2), vec2(2, 2), vec2(2, -1), vec2(-1, -1)};
        q.images = {Image::noise(4, 4, 3)};
        q.samplers = json::array({nearest_sampler(m[0], m[1])});
        q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
        q.material = diffuse_textured();
        Scene scene = q.load(dir);
        auto f = render(scene, q);
        double worst = 0.0;
        for (int y = 0; y < q.height; ++y)
            for (int x = 0; x < q.width; ++x) {
                double s = 4.0 * (-1.0 + 3.0 * (x + 0.5) / q.width), t = 4.0 * (-1.0 + 3.0 * (y + 0.5) / q.height);
                auto texel = q.images[0].decoded(gl_wrap((long long)std::floor(s), 4, m[0]), gl_wrap((long long)std::floor(t), 4, m[1]));
                vec3 a = albedo_at(*f, x, y);
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - texel[size_t(c)]));
            }
        EXPECT_LE(worst, 1e-6) << "wrapS " << m[0] << " wrapT " << m[1];
    }
}

TEST_F(Textures, NearestAgainstLinearMagnification) {
    for (bool linear : {false, true}) {
        Quad q;
        q.width = q.height = 64;
        q.images = {Image::noise(4, 4, 4)};
        json sampler = nearest_sampler();
        if (linear) sampler["magFilter"] = 9729;
        q.samplers = json::array({sampler});
        q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
        q.material = diffuse_textured();
        Scene scene = q.load(dir);
        auto f = render(scene, q);
        double worst = 0.0;
        for (int y = 0; y < q.height; ++y)
            for (int x = 0; x < q.width; ++x) {
                const double s = 4.0 * (x + 0.5) / q.width, t = 4.0 * (y + 0.5) / q.height;  // texel coordinates
                double expected[3];
                if (!linear) {
                    auto texel = q.images[0].decoded(int(std::floor(s)), int(std::floor(t)));
                    for (int c = 0; c < 3; ++c) expected[c] = texel[size_t(c)];
                } else {
                    // OpenGL 4.6 equation 8.11: the four texels around (s - 1/2, t - 1/2), REPEAT.
                    const double i0 = std::floor(s - 0.5), j0 = std::floor(t - 0.5), a = s - 0.5 - i0, b = t - 0.5 - j0;
                    for (int c = 0; c < 3; ++c) {
                        auto tex = [&](double i, double j) { return q.images[0].decoded(gl_wrap((long long)i, 4, 10497), gl_wrap((long long)j, 4, 10497))[size_t(c)]; };
                        expected[c] = (1 - a) * (1 - b) * tex(i0, j0) + a * (1 - b) * tex(i0 + 1, j0) + (1 - a) * b * tex(i0, j0 + 1) + a * b * tex(i0 + 1, j0 + 1);
                    }
                }
                vec3 v = albedo_at(*f, x, y);
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(v[c]) - expected[c]));
            }
        // 16 pixels per texel: the weights are multiples of 1/32, exact at 8-bit sub-texel precision.
        EXPECT_LE(worst, 1e-6) << (linear ? "LINEAR" : "NEAREST");
    }
}

TEST_F(Textures, KhrTextureTransform) {
    Quad q;
    q.width = q.height = 64;
    q.images = {Image::noise(4, 4, 5)};
    q.samplers = json::array({nearest_sampler()});
    q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
    const double offset[2] = {0.3, -0.2}, rotation = 0.5, scale[2] = {1.5, 0.75};
    q.material = diffuse_textured({{"index", 0},
                                   {"extensions", {{"KHR_texture_transform", {{"offset", {offset[0], offset[1]}}, {"rotation", rotation}, {"scale", {scale[0], scale[1]}}}}}}});
    q.extensions_used = {"KHR_texture_transform"};
    Scene scene = q.load(dir);
    auto f = render(scene, q);
    double worst = 0.0;
    int tested = 0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            // translation x rotation x scale, the rotation [cos sin; -sin cos] applied to (u, v).
            const double u = (x + 0.5) / q.width, v = (y + 0.5) / q.height;
            const double su = scale[0] * u, sv = scale[1] * v;
            const double tu = offset[0] + std::cos(rotation) * su + std::sin(rotation) * sv;
            const double tv = offset[1] - std::sin(rotation) * su + std::cos(rotation) * sv;
            const double s = 4.0 * tu, t = 4.0 * tv;
            if (boundary_distance(s) < 1e-3 || boundary_distance(t) < 1e-3) continue;  // NEAREST is ambiguous there
            ++tested;
            auto texel = q.images[0].decoded(gl_wrap((long long)std::floor(s), 4, 10497), gl_wrap((long long)std::floor(t), 4, 10497));
            vec3 a = albedo_at(*f, x, y);
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - texel[size_t(c)]));
        }
    EXPECT_GT(tested, 4000);
    EXPECT_LE(worst, 1e-6);
}

TEST_F(Textures, SecondUvSetAndVertexColours) {
    Quad q;
    q.with_uv1 = true;  // TEXCOORD_1 mirrors u
    q.with_colour = true;
    q.colour = {vec4(0.5f, 0.25f, 1.0f, 1.0f), vec4(0.5f, 0.25f, 1.0f, 1.0f), vec4(0.5f, 0.25f, 1.0f, 1.0f), vec4(0.5f, 0.25f, 1.0f, 1.0f)};
    q.images = {Image::noise(q.width, q.height, 6)};
    q.textures = json::array({{{"source", 0}}});
    q.material = diffuse_textured({{"index", 0}, {"texCoord", 1}});
    Scene scene = q.load(dir);
    ASSERT_EQ(scene.uvs1.size(), scene.positions.size());
    auto f = render(scene, q);
    double worst = 0.0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            auto texel = q.images[0].decoded(q.width - 1 - x, y);  // 1:1 through the mirrored set
            vec3 a = albedo_at(*f, x, y);
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - double(q.colour[0][c]) * texel[size_t(c)]));
        }
    EXPECT_LE(worst, 1e-6);
}

TEST_F(Textures, MetallicRoughnessTexturePerPixel) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 7), Image::noise(q.width, q.height, 8)};
    q.textures = json::array({{{"source", 0}}, {{"source", 1}}});
    const double metallic_factor = 0.8, roughness_factor = 0.9;
    const double base_factor[3] = {0.9, 0.7, 0.5};
    q.material = {{"pbrMetallicRoughness",
                   {{"baseColorTexture", {{"index", 0}}},
                    {"baseColorFactor", {base_factor[0], base_factor[1], base_factor[2], 1.0}},
                    {"metallicRoughnessTexture", {{"index", 1}}},
                    {"metallicFactor", metallic_factor},
                    {"roughnessFactor", roughness_factor}}}};
    Scene scene = q.load(dir);
    auto f = render(scene, q, {"albedo", "specular", "shininess"});
    ASSERT_FALSE(f->gb.specular[0].empty());
    double worst_kd = 0.0, worst_ks = 0.0, worst_alpha = 0.0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            auto base = q.images[0].decoded(x, y);
            auto mr = q.images[1].decoded(x, y, false);  // linear
            // glTF 3.9.2: metallic = factor x B, roughness = factor x G; then the mapping of
            // docs/materials.md: k_d = c (1 - m), k_s = 0.04 (1 - m) + c m, alpha = 2 / r^4 - 2
            // with r clamped to [0.03, 1] and alpha to [1, 10000].
            const double m = metallic_factor * mr[2];
            const double r = std::clamp(roughness_factor * mr[1], 0.03, 1.0);
            const double alpha = std::clamp(2.0 / (r * r * r * r) - 2.0, 1.0, 10000.0);
            const size_t i = size_t(y) * size_t(q.width) + size_t(x);
            for (int c = 0; c < 3; ++c) {
                const double colour = base_factor[c] * base[size_t(c)];
                worst_kd = std::max(worst_kd, std::abs(double(f->gb.albedo[c].data[i]) - colour * (1.0 - m)));
                worst_ks = std::max(worst_ks, std::abs(double(f->gb.specular[c].data[i]) - (0.04 * (1.0 - m) + colour * m)));
            }
            worst_alpha = std::max(worst_alpha, std::abs(double(f->gb.shininess.data[i]) - alpha) / alpha);
        }
    EXPECT_LE(worst_kd, 1e-6);
    EXPECT_LE(worst_ks, 1e-6);
    EXPECT_LE(worst_alpha, 1e-5) << "relative (float's 2/r^4 at r = 0.03)";
}

namespace {
// A constant 4x4 image of one RGB texel (opaque).
Image constant_image(uint8_t r, uint8_t g, uint8_t b) {
    Image im{4, 4, std::vector<uint8_t>(64)};
    for (size_t i = 0; i < 16; ++i) {
        im.rgba[4 * i] = r;
        im.rgba[4 * i + 1] = g;
        im.rgba[4 * i + 2] = b;
        im.rgba[4 * i + 3] = 255;
    }
    return im;
}
vec3 plane3(const Plane<float>* p, size_t i) { return vec3(p[0].data[i], p[1].data[i], p[2].data[i]); }
}  // namespace

TEST_F(Textures, ConstantTiltedNormalMapTexelGivesTheTiltedNormal) {
    const uint8_t texel[3] = {200, 90, 230};
    const double scale = 0.7;
    // glTF 3.9.3: n = normalize((2 rgb - 1) (scale, scale, 1)) in the frame (T, B, N).
    double n[3];
    for (int c = 0; c < 3; ++c) n[c] = (2.0 * texel[c] / 255.0 - 1.0) * (c < 2 ? scale : 1.0);
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& c : n) c /= len;
    struct Case { const char* name; bool rotated, tangent; };
    for (Case k : {Case{"uv frame", false, false}, Case{"TANGENT", false, true}, Case{"rotated uvs", true, false},
                   Case{"rotated uvs with TANGENT", true, true}}) {
        Quad q;
        if (k.rotated) q.uv = {vec2(0, 0), vec2(0, 1), vec2(1, 1), vec2(1, 0)};  // u along +y, v along +x
        q.with_tangent = k.tangent;
        if (k.rotated) q.tangent = {vec4(0, 1, 0, 1), vec4(0, 1, 0, 1), vec4(0, 1, 0, 1), vec4(0, 1, 0, 1)};
        q.images = {constant_image(texel[0], texel[1], texel[2])};
        q.textures = json::array({{{"source", 0}}});
        q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}}}, {"normalTexture", {{"index", 0}, {"scale", scale}}}};
        Scene scene = q.load(dir);
        auto f = render(scene, q, {"N", "Ng"});
        // T is the direction u grows in (+x, or +y when rotated), B = N x T (w = 1: v runs down
        // the image, B up it), N = +z.
        const dvec3 T = k.rotated ? dvec3(0, 1, 0) : dvec3(1, 0, 0), N(0, 0, 1), B = glm::cross(N, T);
        const dvec3 expected = T * n[0] + B * n[1] + N * n[2];
        double worst = 0.0, worst_ng = 0.0;
        for (size_t i = 0; i < f->gb.depth.data.size(); ++i) {
            vec3 got = plane3(f->gb.normal, i), ng = plane3(f->gb.geometric_normal, i);
            for (int c = 0; c < 3; ++c) {
                worst = std::max(worst, std::abs(double(got[c]) - expected[c]));
                worst_ng = std::max(worst_ng, std::abs(double(ng[c]) - N[c]));
            }
        }
        EXPECT_LE(worst, 1e-6) << k.name;
        EXPECT_LE(worst_ng, 1e-6) << k.name << ": Ng is the normal before the map";
    }
}

// A supplied TANGENT that is not the uv-derived frame (turned 60 degrees from +x in the quad's
// plane) and has w = -1: the normal follows the supplied frame and its sign, not the uvs.
TEST_F(Textures, SuppliedTangentAndItsSignDecideTheFrame) {
    const uint8_t texel[3] = {220, 60, 200};
    // glTF 3.9.3: n = normalize((2 rgb - 1) (scale, scale, 1)) in the frame (T, B, N).
    double n[3];
    for (int c = 0; c < 3; ++c) n[c] = 2.0 * texel[c] / 255.0 - 1.0;
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& c : n) c /= len;
    const double angle = 60.0 * 3.14159265358979323846 / 180.0;
    const dvec3 N(0, 0, 1), T(std::cos(angle), std::sin(angle), 0);
    auto frame_normal = [&](dvec3 t, double w) {
        const dvec3 b = glm::cross(N, t) * w;  // glTF 3.7.2.1: bitangent = cross(normal, tangent.xyz) * tangent.w
        return t * n[0] + b * n[1] + N * n[2];
    };
    const dvec3 from_uvs = frame_normal(dvec3(1, 0, 0), 1.0);  // T = +x (u grows), B = +y (v runs down)
    for (double w : {-1.0, 1.0}) {
        const dvec3 expected = frame_normal(T, w);
        // The case can only fail where the two frames disagree: far apart here.
        ASSERT_GT(glm::length(expected - from_uvs), 0.5) << w;
        Quad q;
        q.with_tangent = true;
        const vec4 tangent(float(T.x), float(T.y), float(T.z), float(w));
        q.tangent = {tangent, tangent, tangent, tangent};
        q.images = {constant_image(texel[0], texel[1], texel[2])};
        q.textures = json::array({{{"source", 0}}});
        q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}}}, {"normalTexture", {{"index", 0}}}};
        Scene scene = q.load(dir);
        auto f = render(scene, q, {"N"});
        double worst = 0.0;
        for (size_t i = 0; i < f->gb.depth.data.size(); ++i) {
            const vec3 got = plane3(f->gb.normal, i);
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(got[c]) - expected[c]));
        }
        EXPECT_LE(worst, 1e-6) << "w = " << w;
    }
}

TEST_F(Textures, EmissionAddsExactlyToBeauty) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 9)};
    q.textures = json::array({{{"source", 0}}});
    const double factor[3] = {0.5, 0.25, 1.0}, strength = 2.0;
    q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"baseColorFactor", {0.6, 0.5, 0.4, 1.0}}}},
                  {"emissiveFactor", {factor[0], factor[1], factor[2]}},
                  {"emissiveTexture", {{"index", 0}}},
                  {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", strength}}}}}};
    q.extensions_used = {"KHR_materials_emissive_strength"};
    Scene scene = q.load(dir);
    auto lit = render(scene, q, {"emission"});
    ASSERT_TRUE(lit->is_live("emission"));
    // The same scene without emission.
    Quad dark = q;
    dark.material.erase("emissiveFactor");
    dark.material.erase("emissiveTexture");
    dark.material.erase("extensions");
    Scene dark_scene = dark.load(dir);
    auto unlit = render(dark_scene, dark, {});
    EXPECT_FALSE(unlit->is_live("emission")) << "no emissive material: no emission plane";
    double worst = 0.0;
    size_t differ = 0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            const size_t i = size_t(y) * size_t(q.width) + size_t(x);
            auto t = q.images[0].decoded(x, y);
            for (int c = 0; c < 3; ++c) {
                const double e = factor[c] * strength * t[size_t(c)];
                worst = std::max(worst, std::abs(double(lit->gb.emission[c].data[i]) - e));
                // beauty = (ambient + diffuse + specular) + emission, the last addition in float.
                differ += lit->beauty[c].data[i] != unlit->beauty[c].data[i] + lit->gb.emission[c].data[i];
            }
        }
    EXPECT_LE(worst, 1e-6);
    EXPECT_EQ(differ, 0u);
}

TEST_F(Textures, BakedOcclusionScalesTheAmbientTermExactly) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 10)};
    q.textures = json::array({{{"source", 0}}});
    const double base[3] = {0.8, 0.6, 0.4}, strength = 0.75, ambient = 0.5;
    q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"baseColorFactor", {base[0], base[1], base[2], 1.0}}}},
                  {"occlusionTexture", {{"index", 0}, {"strength", strength}}}};
    Scene scene = q.load(dir);
    auto f = render(scene, q, {"occlusion"}, [&](FrameSettings& s) {
        s.default_light = false;  // the ambient term alone
        s.ambient = vec3(float(ambient));
    });
    double worst = 0.0, worst_channel = 0.0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            const size_t i = size_t(y) * size_t(q.width) + size_t(x);
            // glTF 3.9.3: lerp(1, R, strength), R linear.
            const double occ = 1.0 + strength * (q.images[0].at(x, y, 0) / 255.0 - 1.0);
            worst_channel = std::max(worst_channel, std::abs(double(f->gb.occlusion.data[i]) - occ));
            for (int c = 0; c < 3; ++c) {
                const double expected = base[c] * ambient * occ;  // k_a L_a x occlusion x (1 - 0)
                worst = std::max(worst, std::abs(double(f->beauty[c].data[i]) - expected) / expected);
            }
        }
    EXPECT_LE(worst_channel, 1e-6);
    EXPECT_LE(worst, 1e-6) << "relative";
}

TEST_F(Textures, BakedOcclusionLeavesTheAoEstimateAlone) {
    // study scores the AO plane: it must be the estimator's alone, whatever the material bakes.
    Quad q;
    q.images = {Image::noise(q.width, q.height, 11)};
    q.textures = json::array({{{"source", 0}}});
    q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}}}, {"occlusionTexture", {{"index", 0}}}};
    Scene with = q.load(dir);
    Quad plain = q;
    plain.material.erase("occlusionTexture");
    Scene without = plain.load(dir);
    auto ao = [](FrameSettings& s) { s.ao.method = AoMethod::Gtao; };
    auto a = render(with, q, {"AO"}, ao), b = render(without, plain, {"AO"}, ao);
    EXPECT_EQ(a->ao.ao.data, b->ao.ao.data);
    EXPECT_TRUE(a->is_live("occlusion"));
    EXPECT_FALSE(b->is_live("occlusion"));
}

TEST_F(Textures, ForwardEqualsDeferredWithTexturesNormalMapsAndEmission) {
    Quad q;
    q.images = {Image::noise(q.width * 2, q.height * 2, 12), Image::noise(q.width, q.height, 13), Image::noise(16, 16, 14),
                Image::noise(q.width, q.height, 15)};
    q.textures = json::array({{{"source", 0}}, {{"source", 1}}, {{"source", 2}}, {{"source", 3}}});
    q.material = {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 1}}}}},
                  {"normalTexture", {{"index", 2}}},
                  {"emissiveTexture", {{"index", 3}}},
                  {"emissiveFactor", {0.2, 0.1, 0.3}},
                  {"occlusionTexture", {{"index", 1}}}};
    q.lights = {{{"type", "point"}, {"intensity", 20.0}}};
    Scene scene = q.load(dir);
    auto deferred = render(scene, q, {});
    for (Pipeline p : {Pipeline::Forward, Pipeline::ForwardZPrepass}) {
        auto f = render(scene, q, {}, [&](FrameSettings& s) { s.pipeline = p; });
        for (int c = 0; c < 3; ++c) EXPECT_EQ(f->beauty[c].data, deferred->beauty[c].data) << pipeline_name(p) << " channel " << c;
    }
}

TEST_F(Textures, UnlitIsTheBaseColourWithoutLight) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 16)};
    q.textures = json::array({{{"source", 0}}});
    const double factor[3] = {0.9, 0.8, 0.5};
    q.material = {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"baseColorFactor", {factor[0], factor[1], factor[2], 1.0}}}},
                  {"extensions", {{"KHR_materials_unlit", json::object()}}}};
    q.extensions_used = {"KHR_materials_unlit"};
    q.lights = {{{"type", "point"}, {"intensity", 20.0}}};
    Scene scene = q.load(dir);
    auto f = render(scene, q, {}, [](FrameSettings& s) { s.ambient = vec3(0.3f); });
    double worst = 0.0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            auto t = q.images[0].decoded(x, y);
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(double(f->beauty[c].data[size_t(y) * q.width + x]) - factor[c] * t[size_t(c)]));
        }
    EXPECT_LE(worst, 1e-6) << "beauty is the base colour: no ambient, diffuse or specular light";
}

TEST_F(Textures, OtherMaterialExtensionsAreNamedInOneWarningEach) {
    Quad q;
    q.material = {{"pbrMetallicRoughness", {{"metallicFactor", 0.0}}},
                  {"extensions", {{"KHR_materials_clearcoat", {{"clearcoatFactor", 1.0}}}, {"KHR_materials_sheen", json::object()}}}};
    q.extensions_used = {"KHR_materials_clearcoat", "KHR_materials_sheen"};
    ::testing::internal::CaptureStderr();
    Scene scene = q.load(dir);
    const std::string err = ::testing::internal::GetCapturedStderr();
    for (const char* name : {"KHR_materials_clearcoat", "KHR_materials_sheen"}) {
        size_t count = 0;
        for (size_t at = err.find(name); at != std::string::npos; at = err.find(name, at + 1)) ++count;
        EXPECT_EQ(count, 1u) << name << " in:\n" << err;
    }
    EXPECT_NE(err.find("obscura: warning: "), std::string::npos) << err;
}

TEST_F(Textures, MaskReadsTheTextureAlphaAtTheCutOutEdge) {
    // Alpha rises across the image column by column; colour white (OpenImageIO's PNG writer
    // treats RGBA as premultiplied, and white stays white).
    Quad q;
    Image im{q.width, q.height, std::vector<uint8_t>(size_t(q.width) * q.height * 4, 255)};
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) im.rgba[(size_t(y) * q.width + x) * 4 + 3] = uint8_t(x * 255 / (q.width - 1));
    q.images = {im};
    q.samplers = json::array({nearest_sampler()});
    q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
    const double cutoff = 0.37;
    q.material = diffuse_textured({{"index", 0}, {"texCoord", 0}});
    q.material["alphaMode"] = "MASK";
    q.material["alphaCutoff"] = cutoff;
    Scene scene = q.load(dir);
    auto f = render(scene, q, {"albedo"});
    size_t wrong = 0, covered = 0;
    for (int y = 0; y < q.height; ++y)
        for (int x = 0; x < q.width; ++x) {
            // glTF 3.9.4: rendered where alpha >= alphaCutoff; NEAREST at 1:1 reads texel (x, y).
            const bool expected = im.at(x, y, 3) / 255.0 >= cutoff;
            const bool got = f->gb.covered(size_t(y) * q.width + x);
            wrong += expected != got;
            covered += got;
        }
    EXPECT_EQ(wrong, 0u);
    EXPECT_GT(covered, 0u);
    EXPECT_LT(covered, size_t(q.width * q.height));
}

TEST_F(Textures, PixelInspectionPrintsTheMaterialInputs) {
    Quad q;
    q.images = {Image::noise(q.width, q.height, 17), Image::noise(q.width, q.height, 18), constant_image(200, 90, 230)};
    q.textures = json::array({{{"source", 0}}, {{"source", 1}}, {{"source", 2}}});
    q.material = {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 1}}}}},
                  {"normalTexture", {{"index", 2}}}};
    Scene scene = q.load(dir);
    auto f = render(scene, q, {"uv"});
    const int x = 10, y = 20;
    const std::string text = f->inspect_pixel(x, y);
    // The pixel's uv is the texel centre (x + 0.5) / W, (y + 0.5) / H at 1:1.
    char uv[64];
    std::snprintf(uv, sizeof uv, "uv (%.7g, %.7g)", (x + 0.5) / q.width, (y + 0.5) / q.height);
    EXPECT_NE(text.find(uv), std::string::npos) << text;
    for (const char* want : {"baseColorTexture: texture 0 (64x48", "level of detail", "metallicRoughnessTexture", "metallic ",
                             "roughness ", "normalTexture: tangent-space normal", "frame from the uv derivatives"})
        EXPECT_NE(text.find(want), std::string::npos) << want << " in:\n" << text;
    // The metallic it prints is factor (1) x the texel's blue, decoded as linear.
    char metallic[64];
    std::snprintf(metallic, sizeof metallic, "metallic %.7g", q.images[1].at(x, y, 2) / 255.0);
    EXPECT_NE(text.find(metallic), std::string::npos) << metallic << " in:\n" << text;
}

namespace {
constexpr int kNearest = 9728, kLinear = 9729, kNearestMipmapNearest = 9984, kLinearMipmapNearest = 9985,
              kNearestMipmapLinear = 9986, kLinearMipmapLinear = 9987;
constexpr int kRepeat = 10497, kClampToEdge = 33071, kMirroredRepeat = 33648;
using Rgb = std::array<double, 3>;

// The test's own mip chain of an image: level 0 its sRGB-decoded texels, each further level the
// 2x2 box filter of the one above, for as long as both sizes halve exactly.
struct MipLevel {
    int width = 0, height = 0;
    std::vector<Rgb> texels;
    const Rgb& at(long long x, long long y, int wrap_s, int wrap_t) const {
        return texels[size_t(gl_wrap(y, height, wrap_t)) * size_t(width) + size_t(gl_wrap(x, width, wrap_s))];
    }
};
std::vector<MipLevel> mip_chain(const Image& im) {
    std::vector<MipLevel> chain(1);
    chain[0] = {im.width, im.height, {}};
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
            auto t = im.decoded(x, y);
            chain[0].texels.push_back({t[0], t[1], t[2]});
        }
    while (chain.back().width % 2 == 0 && chain.back().height % 2 == 0) {
        const MipLevel& src = chain.back();
        MipLevel dst{src.width / 2, src.height / 2, {}};
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x) {
                Rgb sum{0, 0, 0};
                for (int k = 0; k < 4; ++k)
                    for (int c = 0; c < 3; ++c) sum[size_t(c)] += 0.25 * src.at(2 * x + k % 2, 2 * y + k / 2, kRepeat, kRepeat)[size_t(c)];
                dst.texels.push_back(sum);
            }
        chain.push_back(std::move(dst));
    }
    return chain;
}
// OpenGL 4.6 section 8.14.2: NEAREST takes texel (floor(u w), floor(v h)); LINEAR (equation
// 8.11) the four around (u w - 1/2, v h - 1/2), weighted by the fractions.
Rgb filter_texels(const MipLevel& l, double u, double v, bool linear, int wrap_s = kRepeat, int wrap_t = kRepeat) {
    const double s = u * l.width, t = v * l.height;
    if (!linear) return l.at((long long)std::floor(s), (long long)std::floor(t), wrap_s, wrap_t);
    const double i0 = std::floor(s - 0.5), j0 = std::floor(t - 0.5), a = s - 0.5 - i0, b = t - 0.5 - j0;
    auto tex = [&](double i, double j) { return l.at((long long)i, (long long)j, wrap_s, wrap_t); };
    Rgb out;
    for (size_t c = 0; c < 3; ++c)
        out[c] = (1 - a) * (1 - b) * tex(i0, j0)[c] + a * (1 - b) * tex(i0 + 1, j0)[c] + (1 - a) * b * tex(i0, j0 + 1)[c] +
                 a * b * tex(i0 + 1, j0 + 1)[c];
    return out;
}
// A minifying sample as OpenGL 4.6 section 8.14.3 defines each minFilter at level of detail
// lambda > 0: NEAREST and LINEAR read level 0; *_MIPMAP_NEAREST the nearest level
// d = ceil(lambda + 1/2) - 1 (equation 8.10); *_MIPMAP_LINEAR levels floor(lambda) and
// floor(lambda) + 1, blended by frac(lambda).
Rgb minify(const std::vector<MipLevel>& chain, int min_filter, double lambda, double u, double v) {
    const bool linear = min_filter == kLinear || min_filter == kLinearMipmapNearest || min_filter == kLinearMipmapLinear;
    if (min_filter == kNearest || min_filter == kLinear) return filter_texels(chain[0], u, v, linear);
    if (min_filter == kNearestMipmapNearest || min_filter == kLinearMipmapNearest)
        return filter_texels(chain.at(size_t(std::ceil(lambda + 0.5) - 1)), u, v, linear);
    const size_t d = size_t(std::floor(lambda));
    const double f = lambda - std::floor(lambda);
    const Rgb a = filter_texels(chain.at(d), u, v, linear), b = filter_texels(chain.at(d + 1), u, v, linear);
    return {(1 - f) * a[0] + f * b[0], (1 - f) * a[1] + f * b[1], (1 - f) * a[2] + f * b[2]};
}
double worst_difference(const Frame& f, int x, int y, const Rgb& expected) {
    const vec3 a = albedo_at(f, x, y);
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[c]) - expected[size_t(c)]));
    return worst;
}
}  // namespace

// Every minFilter on the screen-filling quad at rho = 2.5 and 3 texels a pixel (lambda = 1.32 and
// 1.58): the nearest-level rule takes level 1 for the first and 2 for the second (a floor would
// take 1 for both), the trilinear blend weighs levels 1 and 2 by 0.32 and 0.58. Every texel
// coordinate is at least 1/16 texel from a NEAREST boundary and every LINEAR weight a multiple of
// 1/16, so the renderer's 8-bit sub-texel weights are exact; the bound is the float level of
// detail (within 1e-5 of log2 rho, as the 1:1 tests show) times the blend.
TEST_F(Textures, EveryMinFilterMinifiesAsOpenGlDefines) {
    for (double ratio : {2.5, 3.0}) {
        Quad q;
        q.images = {Image::noise(int(q.width * ratio), int(q.height * ratio), 19)};
        const std::vector<MipLevel> chain = mip_chain(q.images[0]);
        ASSERT_GE(chain.size(), 3u);
        const double lambda = std::log2(ratio);
        for (int min_filter : {kNearest, kLinear, kNearestMipmapNearest, kLinearMipmapNearest, kNearestMipmapLinear, kLinearMipmapLinear}) {
            q.samplers = json::array({{{"magFilter", kLinear}, {"minFilter", min_filter}}});
            q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
            q.material = diffuse_textured();
            Scene scene = q.load(dir);
            auto f = render(scene, q);
            double worst = 0.0;
            for (int y = 0; y < q.height; ++y)
                for (int x = 0; x < q.width; ++x)
                    worst = std::max(worst, worst_difference(*f, x, y, minify(chain, min_filter, lambda, (x + 0.5) / q.width, (y + 0.5) / q.height)));
            EXPECT_LE(worst, 1e-5) << "minFilter " << min_filter << " at " << ratio << " texels a pixel";
        }
    }
}

// Each wrap mode on each axis under LINEAR (magnified 8 pixels a texel, uv from -1 to 2): the four
// texels of equation 8.11 wrapped by table 8.20, every weight a multiple of 1/16.
TEST_F(Textures, WrapModesUnderLinearFiltering) {
    for (int wrap_s : {kRepeat, kClampToEdge, kMirroredRepeat})
        for (int wrap_t : {kRepeat, kClampToEdge, kMirroredRepeat}) {
            Quad q;
            q.width = q.height = 96;
            q.uv = {vec2(-1, 2), vec2(2, 2), vec2(2, -1), vec2(-1, -1)};
            q.images = {Image::noise(4, 4, 20)};
            q.samplers = json::array({{{"magFilter", kLinear}, {"minFilter", kLinear}, {"wrapS", wrap_s}, {"wrapT", wrap_t}}});
            q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
            q.material = diffuse_textured();
            Scene scene = q.load(dir);
            auto f = render(scene, q);
            const MipLevel level0 = mip_chain(q.images[0])[0];
            double worst = 0.0;
            for (int y = 0; y < q.height; ++y)
                for (int x = 0; x < q.width; ++x) {
                    const double u = -1.0 + 3.0 * (x + 0.5) / q.width, v = -1.0 + 3.0 * (y + 0.5) / q.height;
                    worst = std::max(worst, worst_difference(*f, x, y, filter_texels(level0, u, v, true, wrap_s, wrap_t)));
                }
            EXPECT_LE(worst, 1e-6) << "wrapS " << wrap_s << " wrapT " << wrap_t;
        }
}

namespace {
// The screen point (px, py) of the Quad's camera (on +z at distance 4, tan(yfov / 2) = 1/4) on the
// quad turned by `tilt` radians about x: its uv, in double from the ray and the plane.
glm::dvec2 oblique_uv(double px, double py, const Quad& q, double tilt) {
    const double b = 1.0, a = b * q.width / q.height, tan_y = 0.25, tan_x = tan_y * q.width / q.height;
    const dvec3 eye(0, 0, 4), d(tan_x * (2.0 * px / q.width - 1.0), tan_y * (1.0 - 2.0 * py / q.height), -1.0);
    const dvec3 axis_y(0, std::cos(tilt), std::sin(tilt)), normal(0, -std::sin(tilt), std::cos(tilt));
    const dvec3 p = eye + d * (-glm::dot(normal, eye) / glm::dot(normal, d));
    return {(p.x + a) / (2 * a), (b - glm::dot(p, axis_y)) / (2 * b)};
}
}  // namespace

// The level of detail on a plane turned 70 degrees away: the footprint is stretched along v, and
// OpenGL 4.6 section 8.14.1 takes rho = the larger of its two axes (lambda = log2 rho), not the
// area's side sqrt|det J| (which picks another level at most pixels here). Rho is computed by the
// test from the ray-plane intersection (central differences of uv over a pixel step);
// LINEAR_MIPMAP_NEAREST then reads the bilinear texel of level round(lambda), and
// LINEAR_MIPMAP_LINEAR blends levels floor(lambda) and floor(lambda) + 1 by frac(lambda). The
// bound: the renderer's 8-bit sub-texel weights are each off by at most 1/512 of a texel
// difference (< 1), and its uv by a few thousandths of a pixel (checked).
TEST_F(Textures, ObliquePlaneTakesTheLevelOfTheLongerFootprintAxis) {
    const double tilt = 70.0 * 3.14159265358979323846 / 180.0;
    Quad q;
    q.images = {Image::noise(q.width * 4, q.height * 4, 21)};
    const std::vector<MipLevel> chain = mip_chain(q.images[0]);
    q.textures = json::array({{{"source", 0}, {"sampler", 0}}});
    q.material = diffuse_textured();
    q.rotation = {std::sin(tilt / 2), 0.0, 0.0, std::cos(tilt / 2)};
    for (int min_filter : {kLinearMipmapNearest, kLinearMipmapLinear}) {
        const bool nearest_level = min_filter == kLinearMipmapNearest;
        q.samplers = json::array({{{"magFilter", kLinear}, {"minFilter", min_filter}}});
        Scene scene = q.load(dir);
        auto f = render(scene, q, {"albedo", "uv"});
        const double texels_x = q.images[0].width, texels_y = q.images[0].height, h = 1e-3;
        int tested = 0, area_rule_differs = 0;
        double worst = 0.0, worst_uv = 0.0;
        for (int y = 0; y < q.height; ++y)
            for (int x = 0; x < q.width; ++x) {
                if (!f->gb.covered(size_t(y) * q.width + x)) continue;
                const double px = x + 0.5, py = y + 0.5;
                const glm::dvec2 uv = oblique_uv(px, py, q, tilt);
                const glm::dvec2 ddx = (oblique_uv(px + h, py, q, tilt) - oblique_uv(px - h, py, q, tilt)) / (2 * h);
                const glm::dvec2 ddy = (oblique_uv(px, py + h, q, tilt) - oblique_uv(px, py - h, q, tilt)) / (2 * h);
                const glm::dvec2 tx = ddx * glm::dvec2(texels_x, texels_y), ty = ddy * glm::dvec2(texels_x, texels_y);
                const double lambda = std::log2(std::max(glm::length(tx), glm::length(ty)));
                const double lambda_area = 0.5 * std::log2(std::abs(tx.x * ty.y - tx.y * ty.x));
                const size_t i = size_t(y) * q.width + x;
                // The renderer's uv against the test's, in pixels along each axis (u moves along x, v along y).
                worst_uv = std::max({worst_uv, std::abs(double(f->gb.uv[0].data[i]) - uv.x) / std::abs(ddx.x),
                                     std::abs(double(f->gb.uv[1].data[i]) - uv.y) / std::abs(ddy.y)});
                // Skip past the chain, and (nearest level) where lambda is within float rounding of a
                // level boundary.
                if (lambda + 1.0 >= double(chain.size()) || (nearest_level && std::abs(lambda - std::floor(lambda) - 0.5) < 0.02)) continue;
                ++tested;
                area_rule_differs += nearest_level ? std::lround(lambda) != std::lround(lambda_area) : std::abs(lambda - lambda_area) > 0.25;
                worst = std::max(worst, worst_difference(*f, x, y, minify(chain, min_filter, lambda, uv.x, uv.y)));
            }
        EXPECT_GT(tested, 200) << min_filter;
        EXPECT_GT(area_rule_differs, tested / 2) << min_filter << ": the scene must tell the two rules apart";
        EXPECT_LE(worst_uv, 0.01) << "pixels: the test's ray-plane geometry is the renderer's";
        EXPECT_LE(worst, 1.0 / 256.0 + 1e-4) << "minFilter " << min_filter;
        std::printf("minFilter %d: %d pixels tested (the area rule differs at %d), uv within %.2g px, worst %.2g\n", min_filter,
                    tested, area_rule_differs, worst_uv, worst);
    }
}
