// Which files a scene can make Obscura read (scene/uri_policy.h): URIs resolve inside the scene
// file's folder; ".." and absolute paths that leave it are refused unless --allow-external-uris;
// only regular files are read (a FIFO, /dev/zero or a folder is a clear error naming the scene and
// the URI, and nothing waits on a FIFO); no read goes past a buffer's byteLength or the image cap.
//
// A FIFO without a writer blocks a plain open() forever, so every load that touches one runs under
// a watchdog: if it has not returned after a while, the test fails and opens the FIFO's write end
// itself, which ends the blocked read and lets the test finish.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "scene/gltf_validator.h"
#include "scene/scene.h"
#include "scene/uri_policy.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

// One triangle's positions (3 x vec3 float) as a little-endian buffer: 36 bytes.
std::string triangle_bytes() {
    const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    return std::string(reinterpret_cast<const char*>(p), sizeof p);
}

// A glTF with one triangle whose buffer is `buffer_uri` (byteLength 36) and, if image_uri is not
// empty, a textured material whose image is image_uri.
std::string triangle_gltf(const std::string& buffer_uri, const std::string& image_uri = "") {
    std::string material, materials;
    if (!image_uri.empty()) {
        material = R"(, "material": 0)";
        materials = R"(, "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
            "textures": [{"source": 0}], "images": [{"uri": ")" + image_uri + R"("}])";
    }
    return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0})" + material + R"(}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"uri": ")" + buffer_uri + R"(", "byteLength": 36}])" + materials + "}";
}

void write_file(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

class UriSafety : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() /
                ("obscura_uri_test_" + std::to_string(getpid()) + "_" +
                 std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
        scene_dir_ = root_ / "scene";
        fs::create_directories(scene_dir_);
        obscura::set_allow_external_uris(false);
    }
    void TearDown() override {
        obscura::set_allow_external_uris(false);
        std::error_code ec;
        fs::remove_all(root_, ec);
    }
    std::string scene(const std::string& name, const std::string& text) {
        const fs::path p = scene_dir_ / name;
        write_file(p, text);
        return p.string();
    }
    std::string make_fifo(const fs::path& p) {
        if (::mkfifo(p.c_str(), 0600) != 0) ADD_FAILURE() << "mkfifo " << p << " failed";
        fifos_.push_back(p.string());
        return p.string();
    }

    // Runs load_scene(path) under the watchdog; returns the error message ("" if it loaded).
    std::string load_error(const std::string& path) {
        auto result = std::async(std::launch::async, [path]() -> std::string {
            try {
                obscura::Scene s = obscura::load_scene(path);
                return s.triangle_count() == 1 ? std::string() : "loaded " + std::to_string(s.triangle_count()) + " triangles";
            } catch (const obscura::Error& e) {
                return std::string("error: ") + e.what();
            }
        });
        if (result.wait_for(std::chrono::seconds(20)) == std::future_status::timeout) {
            ADD_FAILURE() << path << ": the load did not return (it is waiting on a FIFO?)";
            for (const std::string& f : fifos_) {  // unblock it: a writer that closes at once gives EOF
                int fd = ::open(f.c_str(), O_WRONLY | O_NONBLOCK);
                if (fd >= 0) ::close(fd);
            }
        }
        return result.get();
    }
    // Expects load_scene(path) to fail naming the scene file and containing every word in `words`.
    void expect_refused(const std::string& path, const std::vector<std::string>& words) {
        const std::string message = load_error(path);
        ASSERT_FALSE(message.empty()) << path << " loaded but should have been refused";
        EXPECT_NE(message.find("error: " + path), std::string::npos) << "does not name the scene file: " << message;
        for (const std::string& w : words) EXPECT_NE(message.find(w), std::string::npos) << "no '" << w << "' in: " << message;
    }
    void expect_loads(const std::string& path) { EXPECT_EQ(load_error(path), "") << path; }

    fs::path root_, scene_dir_;
    std::vector<std::string> fifos_;
};

TEST_F(UriSafety, AnInsideBufferLoadsAndSubfoldersWithDotDotThatStayInsideToo) {
    fs::create_directories(scene_dir_ / "data");
    write_file(scene_dir_ / "data" / "tri.bin", triangle_bytes());
    expect_loads(scene("plain.gltf", triangle_gltf("data/tri.bin")));
    expect_loads(scene("roundabout.gltf", triangle_gltf("data/../data/tri.bin")));
    expect_loads(scene("encoded.gltf", triangle_gltf("data%2Ftri.bin")));
}

TEST_F(UriSafety, ABufferFifoIsRefusedWithoutWaiting) {
    make_fifo(scene_dir_ / "fifo.bin");
    const std::string path = scene("fifo.gltf", triangle_gltf("fifo.bin"));
    expect_refused(path, {"fifo.bin", "FIFO", "not a regular file"});
    const auto issues = obscura::validate_gltf_file(path);
    ASSERT_FALSE(issues.empty());
    EXPECT_EQ(issues[0].code, "IO_ERROR");
    EXPECT_EQ(issues[0].pointer, "/buffers/0/uri");
}

TEST_F(UriSafety, AnImageFifoIsRefusedWithoutWaiting) {
    write_file(scene_dir_ / "tri.bin", triangle_bytes());
    make_fifo(scene_dir_ / "texture.png");
    expect_refused(scene("fifo_image.gltf", triangle_gltf("tri.bin", "texture.png")), {"texture.png", "FIFO"});
}

TEST_F(UriSafety, TheSceneFileItselfMayNotBeAFifo) {
    for (const char* name : {"fifo.gltf", "fifo.glb", "fifo.obj", "fifo"})
        expect_refused(make_fifo(scene_dir_ / name), {"FIFO", "not a regular file"});
}

TEST_F(UriSafety, DevZeroIsRefusedAsOutsideAndWithTheFlagAsADevice) {
    const std::string path = scene("zero.gltf", triangle_gltf("/dev/zero"));
    expect_refused(path, {"/dev/zero", "outside the scene's folder", "--allow-external-uris"});
    obscura::set_allow_external_uris(true);
    expect_refused(path, {"/dev/zero", "character device", "not a regular file"});
}

TEST_F(UriSafety, ASymlinkInsideTheFolderIsJudgedByWhatItNames) {
    fs::create_symlink("/dev/zero", scene_dir_ / "zero.bin");
    const std::string path = scene("link.gltf", triangle_gltf("zero.bin"));
    expect_refused(path, {"zero.bin", "outside the scene's folder"});
    obscura::set_allow_external_uris(true);
    expect_refused(path, {"zero.bin", "character device"});
}

TEST_F(UriSafety, ASymlinkToAFileOutsideIsRefusedNamingTheUri) {
    write_file(root_ / "outside.bin", triangle_bytes());
    fs::create_symlink(root_ / "outside.bin", scene_dir_ / "data.bin");
    const std::string path = scene("link_out.gltf", triangle_gltf("data.bin"));
    expect_refused(path, {"data.bin", "outside the scene's folder"});
    obscura::set_allow_external_uris(true);
    expect_loads(path);
}

// The link the scene names points inside when its path is checked and is swapped to a file outside
// just before the open (the hook runs at that moment): only a check of the opened descriptor, not
// of the path, sees where the read would go.
fs::path g_swap_link, g_swap_target;
void swap_link_before_open(const std::string& path) {
    if (fs::path(path).filename() != g_swap_link.filename()) return;
    std::error_code ec;
    fs::remove(g_swap_link, ec);
    fs::create_symlink(g_swap_target, g_swap_link, ec);
}

TEST_F(UriSafety, ALinkSwappedBetweenTheCheckAndTheOpenIsRefused) {
    write_file(scene_dir_ / "inside.bin", triangle_bytes());
    write_file(root_ / "outside.bin", triangle_bytes());
    g_swap_link = scene_dir_ / "data.bin";
    g_swap_target = root_ / "outside.bin";
    const std::string path = scene("swap.gltf", triangle_gltf("data.bin"));
    fs::create_symlink(scene_dir_ / "inside.bin", g_swap_link);
    expect_loads(path);  // without the swap, the link inside is read
    obscura::set_before_scene_resource_open(swap_link_before_open);
    expect_refused(path, {"data.bin", "outside the scene's folder", "outside.bin"});
    // One read on its own: the path checked is inside, the file opened is not, and nothing of it is read.
    fs::remove(g_swap_link);
    fs::create_symlink(scene_dir_ / "inside.bin", g_swap_link);
    std::vector<uint8_t> bytes;
    const obscura::FileRead r = obscura::read_scene_resource(path, "data.bin", 1024, 1024, bytes);
    obscura::set_before_scene_resource_open(nullptr);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(bytes.empty()) << bytes.size() << " bytes of the file outside were read";
    EXPECT_NE(r.why.find("outside the scene's folder"), std::string::npos) << r.why;
}

TEST_F(UriSafety, AFolderIsRefused) {
    fs::create_directories(scene_dir_ / "data.bin");
    expect_refused(scene("folder.gltf", triangle_gltf("data.bin")), {"data.bin", "folder", "not a regular file"});
}

TEST_F(UriSafety, DotDotOutOfTheFolderIsRefusedUnlessAllowed) {
    write_file(root_ / "outside.bin", triangle_bytes());
    const std::string path = scene("dotdot.gltf", triangle_gltf("../outside.bin"));
    expect_refused(path, {"../outside.bin", "outside the scene's folder"});
    obscura::set_allow_external_uris(true);
    expect_loads(path);
}

TEST_F(UriSafety, AnAbsolutePathOutsideIsRefusedUnlessAllowedAndOneInsideIsRead) {
    write_file(root_ / "outside.bin", triangle_bytes());
    const std::string outside = (root_ / "outside.bin").string();
    const std::string path = scene("absolute.gltf", triangle_gltf(outside));
    expect_refused(path, {outside, "absolute path outside the scene's folder"});
    write_file(scene_dir_ / "inside.bin", triangle_bytes());
    expect_loads(scene("absolute_inside.gltf", triangle_gltf((scene_dir_ / "inside.bin").string())));
    obscura::set_allow_external_uris(true);
    expect_loads(path);
}

TEST_F(UriSafety, AnImageOutsideIsRefused) {
    write_file(scene_dir_ / "tri.bin", triangle_bytes());
    write_file(root_ / "outside.png", std::string("\x89PNG\r\n\x1a\n", 8));
    expect_refused(scene("image_outside.gltf", triangle_gltf("tri.bin", "../outside.png")), {"../outside.png", "outside"});
}

TEST_F(UriSafety, AnObjMtllibIsReadUnderTheSamePolicy) {
    const std::string obj = "mtllib ../outside.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    write_file(root_ / "outside.mtl", "newmtl red\nKd 1 0 0\n");
    const std::string path = scene("outside.obj", obj);
    expect_refused(path, {"../outside.mtl", "outside the scene's folder"});
    obscura::set_allow_external_uris(true);
    expect_loads(path);
    EXPECT_EQ(obscura::load_scene(path).materials.at(0).diffuse, obscura::vec3(1, 0, 0));
    obscura::set_allow_external_uris(false);
    make_fifo(scene_dir_ / "fifo.mtl");
    expect_refused(scene("fifo.obj", "mtllib fifo.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), {"fifo.mtl", "FIFO"});
}

TEST_F(UriSafety, ABufferFileIsReadOnlyToItsByteLengthAndMayNotBeShorter) {
    // Longer than byteLength: the bytes past it are never read, and the scene loads (tinygltf on
    // its own requires the file to be exactly byteLength long).
    write_file(scene_dir_ / "long.bin", triangle_bytes() + std::string(1000, '\x7f'));
    expect_loads(scene("long.gltf", triangle_gltf("long.bin")));
    write_file(scene_dir_ / "short.bin", triangle_bytes().substr(0, 24));
    expect_refused(scene("short.gltf", triangle_gltf("short.bin")), {"24", "less than the declared buffer byteLength 36"});
}

TEST_F(UriSafety, ReadRegularFileStopsAtItsLimitAndRefusesAboveItsCap) {
    const fs::path file = scene_dir_ / "bytes.bin";
    write_file(file, std::string(1000, 'x'));
    std::vector<uint8_t> out;
    obscura::FileRead r = obscura::read_regular_file(file.string(), 36, 1000, out);
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(out.size(), 36u);
    EXPECT_EQ(r.file_size, 1000u);
    r = obscura::read_regular_file(file.string(), 5000, 999, out);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(out.empty());
    EXPECT_NE(r.why.find("1000 bytes"), std::string::npos) << r.why;
    r = obscura::read_regular_file("/dev/zero", 16, 16, out);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(out.empty());
}

TEST_F(UriSafety, AnImageAboveTheImageCapIsRefusedWithoutReadingIt) {
    write_file(scene_dir_ / "tri.bin", triangle_bytes());
    const fs::path png = scene_dir_ / "huge.png";
    write_file(png, std::string("\x89PNG\r\n\x1a\n", 8));
    fs::resize_file(png, obscura::kMaxImageFileBytes + 1);  // sparse: costs no disk
    expect_refused(scene("huge_image.gltf", triangle_gltf("tri.bin", "huge.png")), {"huge.png", "256 MiB"});
}

// The command line: every command takes --allow-external-uris (render and plan parse it like their
// other flags; it is taken out before profile and study parse theirs).
int run_obscura(const std::string& args, std::string& err) {
    const std::string err_file = (fs::temp_directory_path() / ("obscura_uri_cli_" + std::to_string(getpid()) + ".err")).string();
    const int rc = std::system((kObscura + " " + args + " >/dev/null 2>" + err_file).c_str());
    std::ifstream in(err_file);
    err.assign(std::istreambuf_iterator<char>(in), {});
    std::remove(err_file.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST_F(UriSafety, TheCommandLineFlagAllowsExternalUris) {
    write_file(root_ / "outside.bin", triangle_bytes());
    const std::string path = scene("dotdot.gltf", triangle_gltf("../outside.bin"));
    std::string err;
    EXPECT_EQ(run_obscura("plan " + path, err), 2);
    EXPECT_NE(err.find("outside the scene's folder"), std::string::npos) << err;
    EXPECT_EQ(run_obscura("plan " + path + " --allow-external-uris", err), 0) << err;
    EXPECT_EQ(run_obscura("--allow-external-uris render " + path + " --size 8x8 --quiet --out " + (root_ / "out").string(), err), 0) << err;
    EXPECT_TRUE(fs::exists(root_ / "out" / "beauty.png"));
    // profile and study, at the smallest settings they take.
    const std::string profile = "profile " + path + " --size 8x8 --lights 1 --runs 1 --quiet --out " + (root_ / "p").string();
    EXPECT_EQ(run_obscura(profile, err), 2);
    EXPECT_NE(err.find("outside the scene's folder"), std::string::npos) << err;
    EXPECT_EQ(run_obscura(profile + " --allow-external-uris", err), 0) << err;
    const std::string study = "study " + path + " --size 8x8 --methods crytek --samples 4 --reference-samples 16 --runs 1 --quiet --out " +
                              (root_ / "s").string();
    EXPECT_EQ(run_obscura(study, err), 2);
    EXPECT_NE(err.find("outside the scene's folder"), std::string::npos) << err;
    EXPECT_EQ(run_obscura(study + " --allow-external-uris", err), 0) << err;
}
}  // namespace
