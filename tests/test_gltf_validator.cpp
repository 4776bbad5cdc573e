// The glTF validator against the Khronos glTF-Validator's own regression cases (every case with
// errors must be refused, every case without must be accepted), the real shared scenes (all must
// validate clean), and a few malformed files written on the fly.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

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

// Every case the Khronos validator reports without errors must load and render; every case with
// errors must stay refused. The counts come from INDEX.md; the corpus has 99 and 164.
TEST(GltfLoader, EveryValidCaseRendersAndEveryInvalidCaseIsRefused) {
    OBSCURA_REQUIRE_SHARED();
    const fs::path root = fs::path(obscura::testing::shared_dir()) / "scenes" / "invalid" / "validator";
    OBSCURA_REQUIRE_SHARED_PATH(root / "INDEX.md");
    const std::vector<ValidatorCase> cases = obscura::testing::read_validator_index(root / "INDEX.md");
    int valid = 0, invalid = 0, rendered = 0, refused = 0;
    for (const ValidatorCase& c : cases) {
        const std::string file = (root / c.file).string();
        (c.errors == 0 ? valid : invalid)++;
        try {
            const obscura::Scene scene = obscura::load_scene(file);
            obscura::FrameSettings settings;
            settings.width = 32;
            settings.height = 24;
            obscura::Frame frame(scene, settings);
            frame.render();
            EXPECT_EQ(c.errors, 0) << file << " has " << c.errors << " error(s) (" << c.codes << ") but rendered";
            if (c.errors == 0) ++rendered;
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
    std::printf("validator cases: %d of %d valid rendered, %d of %d invalid refused\n", rendered, valid, refused, invalid);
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

std::string base64(const std::string& in) {
    static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < in.size(); i += 3) {
        uint32_t v = uint32_t(uint8_t(in[i])) << 16;
        if (i + 1 < in.size()) v |= uint32_t(uint8_t(in[i + 1])) << 8;
        if (i + 2 < in.size()) v |= uint8_t(in[i + 2]);
        out += a[(v >> 18) & 63];
        out += a[(v >> 12) & 63];
        out += i + 1 < in.size() ? a[(v >> 6) & 63] : '=';
        out += i + 2 < in.size() ? a[v & 63] : '=';
    }
    return out;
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
    const std::string uri = "data:application/octet-stream;base64," + base64(triangle_bytes());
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
