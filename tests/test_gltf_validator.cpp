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
#include "scene/gltf_validator.h"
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
