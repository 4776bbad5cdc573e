// The glTF validator against the Khronos glTF-Validator's own regression cases (every case with
// errors must be refused, every case without must be accepted), the real shared scenes (all must
// validate clean), and a few malformed files written on the fly.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/encoding.h"
#include "core/error.h"
#include "frame/frame.h"
#include "scene/gltf_validator.h"
#include "scene/scene.h"
#include "test_support.h"

namespace fs = std::filesystem;
using obscura::GltfIssue;
using obscura::validate_gltf_file;

namespace {

using obscura::testing::ValidatorCase;

std::string describe(const std::vector<GltfIssue>& issues) {
    std::string s;
    for (size_t i = 0; i < issues.size() && i < 5; ++i) s += "\n    " + issues[i].code + " " + issues[i].pointer + ": " + issues[i].message;
    return s;
}

fs::path temp_dir() {
    fs::path dir = fs::temp_directory_path() / ("obscura_validator_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                                "_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir);
    return dir;
}

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& bytes) {
    const fs::path path = dir / name;
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return path;
}

std::string u32(uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[size_t(i)] = char((v >> (8 * i)) & 0xFF);
    return s;
}

// A well-formed GLB around the given JSON (padded with spaces) and optional BIN chunk.
std::string make_glb(std::string json_text, std::string bin = {}) {
    while (json_text.size() % 4) json_text += ' ';
    while (bin.size() % 4) bin += '\0';
    std::string body = u32(uint32_t(json_text.size())) + "JSON" + json_text;
    if (!bin.empty()) body += u32(uint32_t(bin.size())) + std::string("BIN\0", 4) + bin;
    return "glTF" + u32(2) + u32(uint32_t(12 + body.size())) + body;
}

bool has_code(const std::vector<GltfIssue>& issues, const std::string& code) {
    for (const GltfIssue& i : issues)
        if (i.code == code) return true;
    return false;
}

}  // namespace

TEST(GltfValidator, KhronosValidatorCases) {
    OBSCURA_REQUIRE_SHARED();
    const fs::path root = fs::path(obscura::testing::shared_dir()) / "scenes" / "invalid" / "validator";
    OBSCURA_REQUIRE_SHARED_PATH(root / "INDEX.md");
    const std::vector<ValidatorCase> cases = obscura::testing::read_validator_index(root / "INDEX.md");
    ASSERT_GT(cases.size(), 0u);
    int refused = 0, accepted = 0, wrong = 0, expected_code_hit = 0;
    for (const ValidatorCase& c : cases) {
        const std::vector<GltfIssue> issues = validate_gltf_file((root / c.file).string());
        if (c.errors > 0) {
            EXPECT_FALSE(issues.empty()) << c.file << " has " << c.errors << " error(s) (" << c.codes << ") but was accepted";
            if (issues.empty()) { ++wrong; continue; }
            ++refused;
            for (const GltfIssue& i : issues)
                if ((" " + c.codes + " ").find(" " + i.code + " ") != std::string::npos) { ++expected_code_hit; break; }
        } else {
            EXPECT_TRUE(issues.empty()) << c.file << " is valid but was refused:" << describe(issues);
            if (!issues.empty()) { ++wrong; continue; }
            ++accepted;
        }
    }
    std::printf("validator cases: %d refused as expected, %d accepted as expected\n", refused, accepted);
    std::printf("validator cases: %d wrong; %d of %d refused cases report one of the Khronos error codes\n", wrong, expected_code_hit, refused);
}

TEST(GltfValidator, RealScenesValidateClean) {
    OBSCURA_REQUIRE_SHARED();
    const fs::path scenes = fs::path(obscura::testing::shared_dir()) / "scenes";
    int checked = 0;
    for (auto it = fs::recursive_directory_iterator(scenes); it != fs::recursive_directory_iterator(); ++it) {
        if (it->is_directory() && it->path().filename() == "invalid") {
            it.disable_recursion_pending();
            continue;
        }
        const std::string ext = it->path().extension().string();
        if (!it->is_regular_file() || (ext != ".gltf" && ext != ".glb")) continue;
        const auto start = std::chrono::steady_clock::now();
        const std::vector<GltfIssue> issues = validate_gltf_file(it->path().string());
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        EXPECT_TRUE(issues.empty()) << it->path() << " should be valid:" << describe(issues);
        std::printf("  %-70s %7.2f ms\n", fs::relative(it->path(), scenes).string().c_str(), ms);
        ++checked;
    }
    EXPECT_GT(checked, 0);
}

TEST(GltfValidator, MalformedFilesInMemory) {
    const fs::path dir = temp_dir();
    const std::string valid_json = R"({"asset":{"version":"2.0"}})";

    EXPECT_TRUE(validate_gltf_file(write_file(dir, "ok.gltf", valid_json).string()).empty());
    EXPECT_TRUE(validate_gltf_file(write_file(dir, "ok.glb", make_glb(valid_json)).string()).empty());

    EXPECT_TRUE(has_code(validate_gltf_file(write_file(dir, "empty.gltf", "").string()), "INVALID_JSON"));
    EXPECT_TRUE(has_code(validate_gltf_file(write_file(dir, "empty.glb", "").string()), "GLB_UNEXPECTED_END_OF_HEADER"));
    EXPECT_FALSE(validate_gltf_file(write_file(dir, "garbage.gltf", std::string("\x01\xff\x7f garbage \0 bytes", 18)).string()).empty());
    EXPECT_FALSE(validate_gltf_file(write_file(dir, "garbage.glb", std::string(64, '\xAB')).string()).empty());
    EXPECT_TRUE(has_code(validate_gltf_file((dir / "missing.gltf").string()), "IO_ERROR"));

    // Every truncation of a valid GLB (with a BIN chunk) must be refused, never crash.
    const std::string glb = make_glb(R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":8}]})", std::string(8, '\x11'));
    EXPECT_TRUE(validate_gltf_file(write_file(dir, "full.glb", glb).string()).empty());
    for (size_t n = 0; n < glb.size(); ++n)
        EXPECT_FALSE(validate_gltf_file(write_file(dir, "cut.glb", glb.substr(0, n)).string()).empty()) << "truncated to " << n;

    // Every truncation of a JSON file is refused too (an object needs its closing brace).
    for (size_t n = 0; n < valid_json.size(); ++n)
        EXPECT_FALSE(validate_gltf_file(write_file(dir, "cut.gltf", valid_json.substr(0, n)).string()).empty()) << "truncated to " << n;

    // Deep nesting is refused without recursion.
    EXPECT_TRUE(has_code(validate_gltf_file(write_file(dir, "deep.gltf", std::string(100000, '[')).string()), "INVALID_JSON"));

    // Huge declared sizes do not allocate or loop: accessor far larger than its (absent) data.
    const std::string huge = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":9007199254740991}],
        "bufferViews":[{"buffer":0,"byteLength":9007199254740991}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":9007199254740991,"type":"MAT4"},
                     {"componentType":5126,"count":9007199254740991,"type":"VEC3",
                      "sparse":{"count":1,"indices":{"bufferView":0,"componentType":5125},"values":{"bufferView":0}}}]})";
    EXPECT_FALSE(validate_gltf_file(write_file(dir, "huge.gltf", huge).string()).empty());

    // A reference out of range names the offending pointer.
    const auto issues = validate_gltf_file(write_file(dir, "ref.gltf", R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[3]}]})").string());
    ASSERT_EQ(issues.size(), 1u);
    EXPECT_EQ(issues[0].code, "UNRESOLVED_REFERENCE");
    EXPECT_EQ(issues[0].pointer, "/scenes/0/nodes/0");

    std::error_code ec;
    fs::remove_all(dir, ec);
}

TEST(GltfValidator, RequireValidNamesFileAndCode) {
    const fs::path dir = temp_dir();
    const fs::path bad = write_file(dir, "bad.gltf", R"({"asset":{"version":"2.0"},"nodes":[{"mesh":0}]})");
    try {
        obscura::require_valid_gltf(bad.string());
        FAIL() << "expected obscura::Error";
    } catch (const obscura::Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(bad.string() + ": "), std::string::npos) << what;
        EXPECT_NE(what.find("at /nodes/0/mesh [UNRESOLVED_REFERENCE]"), std::string::npos) << what;
    }
    EXPECT_NO_THROW(obscura::require_valid_gltf(write_file(dir, "good.gltf", R"({"asset":{"version":"2.0"}})").string()));
    std::error_code ec;
    fs::remove_all(dir, ec);
}

// Triangles of the scene with a non-zero area (in double). A zero-area triangle covers no pixel
// (it has no interior, and the rasterizer's top-left rule gives no pixel to an edge alone).
size_t triangles_with_area(const obscura::Scene& scene) {
    size_t n = 0;
    for (size_t t = 0; t + 2 < scene.indices.size(); t += 3) {
        const obscura::dvec3 a = scene.positions[scene.indices[t]], b = scene.positions[scene.indices[t + 1]],
                             c = scene.positions[scene.indices[t + 2]];
        n += glm::length(glm::cross(b - a, c - a)) > 0.0;
    }
    return n;
}

// The glTF JSON of a .gltf or .glb file (a GLB's first chunk), or null when it cannot be read.
nlohmann::json gltf_json(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.rfind("glTF", 0) == 0) {
        if (bytes.size() < 20) return nullptr;
        uint32_t length = 0;
        for (int i = 0; i < 4; ++i) length |= uint32_t(uint8_t(bytes[size_t(12 + i)])) << (8 * i);
        bytes = bytes.substr(20, length);
    }
    return nlohmann::json::parse(bytes, nullptr, false);
}
// True when, by the file's own JSON, every POSITION a mesh primitive names is an accessor without
// a bufferView or sparse values: glTF 3.6.2.3 fills it with zeros, so no triangle has an area.
bool positions_all_zero_in_file(const std::string& file) {
    const nlohmann::json j = gltf_json(file);
    if (!j.is_object()) return false;
    for (const auto& mesh : j.value("meshes", nlohmann::json::array()))
        for (const auto& primitive : mesh.value("primitives", nlohmann::json::array())) {
            const auto& attributes = primitive.value("attributes", nlohmann::json::object());
            if (!attributes.contains("POSITION")) continue;
            const auto& accessor = j["accessors"][attributes["POSITION"].get<size_t>()];
            if (accessor.contains("bufferView") || accessor.contains("sparse")) return false;
        }
    return true;
}

// Renders the scene with check_finite (an Error naming the pass at any NaN or Inf) and checks the
// beauty is finite and the coverage is what the geometry gives; returns the covered pixels.
size_t render_and_check(const std::string& file, const obscura::Scene& scene, obscura::FrameSettings settings) {
    settings.check_finite = true;
    obscura::Frame frame(scene, settings);
    frame.render();
    size_t covered = 0, not_finite = 0;
    for (size_t i = 0; i < frame.gb.depth.data.size(); ++i) {
        covered += frame.gb.covered(i);
        for (int k = 0; k < 3; ++k) not_finite += !std::isfinite(frame.beauty[k].data[i]);
    }
    EXPECT_EQ(frame.gb.depth.data.size(), size_t(settings.width) * size_t(settings.height)) << file;
    EXPECT_EQ(not_finite, 0u) << file << ": beauty";
    const size_t area = triangles_with_area(scene);
    if (positions_all_zero_in_file(file)) {
        EXPECT_EQ(area, 0u) << file << ": its positions are all zero, yet a triangle has an area";
    }
    if (area == 0) {
        EXPECT_EQ(covered, 0u) << file << ": no triangle has an area, yet pixels are covered";
    } else if (scene.cameras.empty()) {
        EXPECT_GT(covered, 0u) << file << ": " << area << " triangle(s) with an area, framed, yet nothing covered";
    }
    return covered;
}

// Every case the Khronos validator reports without errors must load and render, with finite
// planes (check_finite after every pass, and the beauty checked here) and the coverage its
// geometry gives: none where every triangle has zero area (the corpus's accessors mostly have no
// bufferView, which glTF 3.6.2.3 fills with zeros), some where one has an area and the frame is
// framed on it (no camera). Every case with errors must stay refused. The counts come from
// INDEX.md; the corpus has 99 and 164.
TEST(GltfLoader, EveryValidCaseRendersAndEveryInvalidCaseIsRefused) {
    OBSCURA_REQUIRE_SHARED();
    const fs::path root = fs::path(obscura::testing::shared_dir()) / "scenes" / "invalid" / "validator";
    OBSCURA_REQUIRE_SHARED_PATH(root / "INDEX.md");
    const std::vector<ValidatorCase> cases = obscura::testing::read_validator_index(root / "INDEX.md");
    int valid = 0, invalid = 0, rendered = 0, refused = 0, with_triangles = 0, zero_positions = 0;
    for (const ValidatorCase& c : cases) {
        const std::string file = (root / c.file).string();
        (c.errors == 0 ? valid : invalid)++;
        try {
            const obscura::Scene scene = obscura::load_scene(file);
            obscura::FrameSettings settings;
            settings.width = 32;
            settings.height = 24;
            render_and_check(file, scene, settings);
            EXPECT_EQ(c.errors, 0) << file << " has " << c.errors << " error(s) (" << c.codes << ") but rendered";
            if (c.errors == 0) ++rendered;
            with_triangles += scene.indices.empty() ? 0 : 1;
            zero_positions += positions_all_zero_in_file(file) ? 1 : 0;
        } catch (const obscura::Error& e) {
            EXPECT_GT(c.errors, 0) << file << " is valid but was refused: " << e.what();
            if (c.errors > 0) ++refused;
            // A refusal names the file.
            EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
        }
    }
    EXPECT_EQ(rendered, valid);
    EXPECT_EQ(refused, invalid);
    EXPECT_EQ(valid, 99) << "the shared corpus changed";
    EXPECT_EQ(invalid, 164) << "the shared corpus changed";
    std::printf("validator cases: %d of %d valid rendered (%d with triangles, %d whose positions are all zero), %d of %d invalid refused\n",
                rendered, valid, with_triangles, zero_positions, refused, invalid);
}

// The coverage check above sees only zero-area triangles in the corpus; here one of its valid cases
// (a skinned mesh without a skin, positions without a bufferView) gets a buffer holding a real,
// double-sided triangle: framed on it, the frame covers pixels, and its planes stay finite.
TEST(GltfLoader, ACorpusCaseGivenARealTriangleIsCovered) {
    OBSCURA_REQUIRE_SHARED();
    const fs::path source = fs::path(obscura::testing::shared_dir()) / "scenes" / "invalid" / "validator" / "base" / "data" / "node" /
                            "node_skinned_mesh_without_skin.gltf";
    OBSCURA_REQUIRE_SHARED_PATH(source);
    nlohmann::json j;
    std::ifstream(source) >> j;
    // Three float3 positions (0,0,0), (1,0,0), (0,1,0) as a base64 data URI (36 bytes).
    const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::string bytes(reinterpret_cast<const char*>(positions), sizeof positions);
    static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (size_t i = 0; i < bytes.size(); i += 3) {  // 36 bytes: whole 3-byte groups, no padding
        const uint32_t v = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8 | uint32_t(uint8_t(bytes[i + 2]));
        for (int k = 3; k >= 0; --k) b64 += digits[(v >> (6 * k)) & 63];
    }
    ASSERT_EQ(j["meshes"][0]["primitives"][0]["attributes"]["POSITION"], 0);
    j["accessors"][0]["bufferView"] = 0;
    j["accessors"][0]["min"] = {0, 0, 0};
    j["accessors"][0]["max"] = {1, 1, 0};
    j["buffers"] = {{{"byteLength", 36}, {"uri", "data:application/octet-stream;base64," + b64}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteLength", 36}}};
    j["materials"] = {{{"doubleSided", true}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    const std::string json = j.dump();
    const fs::path dir = temp_dir();
    const fs::path file = write_file(dir, "realised.gltf", json);
    EXPECT_TRUE(validate_gltf_file(file.string()).empty()) << json << describe(validate_gltf_file(file.string()));
    const obscura::Scene scene = obscura::load_scene(file.string());
    ASSERT_EQ(triangles_with_area(scene), 1u) << json;
    obscura::FrameSettings settings;
    settings.width = 32;
    settings.height = 24;
    EXPECT_GT(render_and_check(file.string(), scene, settings), 0u);
    std::error_code ec;
    fs::remove_all(dir, ec);
}

namespace {
// One triangle (positions 0,0,0 / 1,0,0 / 0,1,0) in a buffer given as a data URI, with indices.
std::string triangle_gltf(const std::string& numbers_style, const std::string& buffer_uri) {
    // numbers_style "1.0" writes every integer as a float.
    const bool f = numbers_style == "1.0";
    auto n = [&](int v) { return f ? std::to_string(v) + ".0" : std::to_string(v); };
    return R"({"asset":{"version":"2.0"},"scene":)" + n(0) + R"(,"scenes":[{"nodes":[)" + n(0) + R"(]}],"nodes":[{"mesh":)" + n(0) +
           R"(}],"meshes":[{"primitives":[{"attributes":{"POSITION":)" + n(0) + R"(},"indices":)" + n(1) + R"(,"mode":)" + n(4) +
           R"(}]}],"accessors":[{"bufferView":)" + n(0) + R"(,"componentType":)" + n(5126) + R"(,"count":)" + n(3) +
           R"(,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},{"bufferView":)" + n(1) + R"(,"componentType":)" + n(5123) + R"(,"count":)" + n(3) +
           R"(,"type":"SCALAR"}],"bufferViews":[{"buffer":)" + n(0) + R"(,"byteLength":)" + n(36) + R"(},{"buffer":)" + n(0) +
           R"(,"byteOffset":)" + n(36) + R"(,"byteLength":)" + n(6) + R"(}],"buffers":[{"byteLength":)" + n(42) + R"(,"uri":")" + buffer_uri + R"("}]})";
}

std::string triangle_bytes() {
    std::string b;
    const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    b.append(reinterpret_cast<const char*>(p), sizeof p);
    const uint16_t idx[3] = {0, 1, 2};
    b.append(reinterpret_cast<const char*>(idx), sizeof idx);
    return b;
}

void expect_the_triangle(const obscura::Scene& s, const std::string& what) {
    ASSERT_EQ(s.triangle_count(), 1u) << what;
    ASSERT_EQ(s.positions.size(), 3u) << what;
    const double expected[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    for (uint32_t k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(s.positions[s.indices[k]][c], expected[k][c]) << what << " vertex " << k;
}
}  // namespace

// JSON has one number type: 1.0 is the integer 1 wherever glTF expects an integer.
TEST(GltfLoader, IntegersWrittenWithZeroFractionLoad) {
    const fs::path dir = temp_dir();
    const std::string bytes = triangle_bytes();
    const std::string uri = "data:application/octet-stream;base64," + obscura::base64_encode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    const fs::path ints = write_file(dir, "ints.gltf", triangle_gltf("1", uri));
    const fs::path floats = write_file(dir, "floats.gltf", triangle_gltf("1.0", uri));
    EXPECT_TRUE(validate_gltf_file(floats.string()).empty()) << describe(validate_gltf_file(floats.string()));
    expect_the_triangle(obscura::load_scene(ints.string()), "integers");
    expect_the_triangle(obscura::load_scene(floats.string()), "1.0 for integers");
    // A fractional index stays an error.
    std::string half = triangle_gltf("1", uri);
    half.replace(half.find(R"("mesh":0)"), 8, R"("mesh":0.5)");
    EXPECT_FALSE(validate_gltf_file(write_file(dir, "half.gltf", half).string()).empty());
    std::error_code ec;
    fs::remove_all(dir, ec);
}

// A data: URI that is not base64 (RFC 2397: percent-encoded) carries the same bytes.
TEST(GltfLoader, PercentEncodedDataUriLoads) {
    const fs::path dir = temp_dir();
    std::string encoded;
    for (unsigned char c : triangle_bytes()) {
        char hex[4];
        std::snprintf(hex, sizeof hex, "%%%02X", c);
        encoded += hex;
    }
    const fs::path file = write_file(dir, "percent.gltf", triangle_gltf("1", "data:application/octet-stream," + encoded));
    ASSERT_TRUE(validate_gltf_file(file.string()).empty()) << describe(validate_gltf_file(file.string()));
    expect_the_triangle(obscura::load_scene(file.string()), "percent-encoded data URI");
    std::error_code ec;
    fs::remove_all(dir, ec);
}

// Bytes after a GLB's declared length are not part of it; an unused buffer without a uri is no
// reason to refuse a file either.
TEST(GltfLoader, GlbTrailingBytesAndUnusedBufferWithoutUri) {
    const fs::path dir = temp_dir();
    std::string json_text = triangle_gltf("1", "X");
    json_text.replace(json_text.find(R"(,"uri":"X")"), 10, "");  // buffer 0 is the BIN chunk
    json_text.replace(json_text.rfind("]}"), 2, R"(,{"byteLength":64}]})");  // buffer 1: no uri, unused
    const std::string glb = make_glb(json_text, triangle_bytes());
    const fs::path exact = write_file(dir, "exact.glb", glb);
    const fs::path trailing = write_file(dir, "trailing.glb", glb + std::string(12, '\x7f'));
    EXPECT_TRUE(validate_gltf_file(exact.string()).empty()) << describe(validate_gltf_file(exact.string()));
    EXPECT_TRUE(validate_gltf_file(trailing.string()).empty()) << describe(validate_gltf_file(trailing.string()));
    expect_the_triangle(obscura::load_scene(exact.string()), "GLB with an unused buffer without uri");
    expect_the_triangle(obscura::load_scene(trailing.string()), "GLB with trailing bytes");
    // A GLB shorter than it declares stays refused.
    EXPECT_FALSE(validate_gltf_file(write_file(dir, "short.glb", glb.substr(0, glb.size() - 4)).string()).empty());
    std::error_code ec;
    fs::remove_all(dir, ec);
}
