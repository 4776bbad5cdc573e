// Hostile input, as a user would hand it to `obscura render`: each is refused with exit 2 and an
// error naming the file and the problem, quickly and in little memory (the child's peak RSS from
// wait4). Images that declare more texels than Obscura will keep (scene/texture_limits.h): the
// size is read from the header before any pixel is decoded, so a small PNG declaring 16000x16000
// texels is refused at once, naming the image and the limit, instead of decoding gigabytes. The
// PNGs are written here with zlib (1-bit grey, every row zero: valid images that deflate to almost
// nothing).
#include <gtest/gtest.h>
#include <zlib.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "scene/scene.h"
#include "scene/texture_limits.h"

// GCC says so with __SANITIZE_ADDRESS__, clang with __has_feature.
#if defined(__SANITIZE_ADDRESS__)
#define OBSCURA_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OBSCURA_UNDER_ASAN 1
#endif
#endif
#ifndef OBSCURA_UNDER_ASAN
#define OBSCURA_UNDER_ASAN 0
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

void put_u32be(std::string& out, uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(char((v >> shift) & 0xFF));
}
// One PNG chunk (ISO/IEC 15948 section 5.3): length, type, data, CRC-32 of type and data.
void put_chunk(std::string& out, const char* type, const std::string& data) {
    put_u32be(out, uint32_t(data.size()));
    std::string body = std::string(type, 4) + data;
    out += body;
    put_u32be(out, uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

// A width x height 1-bit greyscale PNG of zeros: each row is a filter byte and ceil(width / 8)
// bytes, deflated a row at a time so that even 16000 x 16000 needs only one row in memory.
std::string zero_png(uint32_t width, uint32_t height) {
    std::string ihdr;
    put_u32be(ihdr, width);
    put_u32be(ihdr, height);
    ihdr += std::string("\x01\x00\x00\x00\x00", 5);  // bit depth 1, greyscale, deflate, no filter, no interlace
    z_stream z{};
    EXPECT_EQ(deflateInit(&z, Z_BEST_COMPRESSION), Z_OK);
    std::vector<unsigned char> row(1 + (width + 7) / 8, 0), out(1 << 16);
    std::string idat;
    for (uint32_t y = 0; y <= height; ++y) {
        const bool last = y == height;
        z.next_in = row.data();
        z.avail_in = last ? 0 : uInt(row.size());
        do {
            z.next_out = out.data();
            z.avail_out = uInt(out.size());
            deflate(&z, last ? Z_FINISH : Z_NO_FLUSH);
            idat.append(reinterpret_cast<const char*>(out.data()), out.size() - z.avail_out);
        } while (z.avail_out == 0);
    }
    deflateEnd(&z);
    std::string png = "\x89PNG\r\n\x1a\n";
    put_chunk(png, "IHDR", ihdr);
    put_chunk(png, "IDAT", idat);
    put_chunk(png, "IEND", "");
    return png;
}

// One triangle with uvs whose first material reads `images` through the slots named in `slots`
// (baseColorTexture, emissiveTexture, occlusionTexture, metallicRoughnessTexture), slot k from
// texture k, texture k from image `sources[k]`.
json textured_triangle(const std::vector<std::string>& images, const std::vector<std::string>& slots, const std::vector<int>& sources) {
    json j = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", json::array({{{"nodes", {0}}}})},
        {"nodes", json::array({{{"mesh", 0}}})},
        {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}}, {"material", 0}}})}}})},
        {"accessors", json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                                   {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}}})},
        {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}}, {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 24}}})},
        {"buffers", json::array({{{"uri", "tri.bin"}, {"byteLength", 60}}})},
    };
    json material = {{"emissiveFactor", {1, 1, 1}}, {"pbrMetallicRoughness", json::object()}};
    for (size_t k = 0; k < slots.size(); ++k) {
        if (slots[k] == "baseColorTexture" || slots[k] == "metallicRoughnessTexture") material["pbrMetallicRoughness"][slots[k]] = {{"index", k}};
        else material[slots[k]] = {{"index", k}};
        j["textures"].push_back({{"source", sources[k]}});
    }
    for (const std::string& uri : images) j["images"].push_back({{"uri", uri}});
    j["materials"] = json::array({material});
    return j;
}

class TextureLimits : public ::testing::Test {
protected:
    fs::path dir;
    void SetUp() override {
        dir = fs::temp_directory_path() / ("obscura_test_hostile_input_" + std::to_string(getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
        const float triangle[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1};
        write(path("tri.bin"), std::string(reinterpret_cast<const char*>(triangle), sizeof triangle));
    }
    void TearDown() override {
        unsetenv("OBSCURA_TEXTURE_LIMIT");
        fs::remove_all(dir);
    }
    std::string path(const std::string& name) const { return (dir / name).string(); }
    static void write(const std::string& file, const std::string& bytes) {
        std::ofstream f(file, std::ios::binary | std::ios::trunc);
        f.write(bytes.data(), std::streamsize(bytes.size()));
        ASSERT_TRUE(f.good()) << file;
    }
    std::string scene(const std::vector<std::string>& images, const std::vector<std::string>& slots, const std::vector<int>& sources) {
        write(path("scene.gltf"), textured_triangle(images, slots, sources).dump());
        return path("scene.gltf");
    }
    // The message of the Error load_scene throws for `file` ("" and a test failure if it loads).
    static std::string refusal(const std::string& file) {
        try {
            obscura::Scene s = obscura::load_scene(file);
            ADD_FAILURE() << file << " loaded with " << s.textures.size() << " textures but should have been refused";
        } catch (const obscura::Error& e) {
            return e.what();
        }
        return "";
    }
};

// make_texture's mip chain of a 2^n x 2^n image, by its closed form: sum over k of 4^k texels
// = (4^(n+1) - 1) / 3, 16 bytes (a vec4) each.
uint64_t square_chain_bytes(int n) { return ((uint64_t(1) << (2 * (n + 1))) - 1) / 3 * 16; }

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// One `obscura ARGS` run: exit status, stdout and stderr, wall time and peak RSS.
struct CliRun {
    int status = -1;  // exit status, or 128 + signal
    std::string output;
    double peak_mib = 0.0;
};
CliRun run_obscura(const std::vector<std::string>& args, const std::string& log) {
    CliRun r;
    const pid_t pid = fork();
    if (pid < 0) {
        ADD_FAILURE() << "fork: " << std::strerror(errno);
        return r;
    }
    if (pid == 0) {
#if !OBSCURA_UNDER_ASAN
        // A refusal that regressed into a decode or an allocation of gigabytes becomes a failed
        // allocation under 1 GiB of address space, not a machine out of memory (ASan reserves
        // terabytes of address space, so not there).
        const rlimit space{rlim_t(1) << 30, rlim_t(1) << 30};
        setrlimit(RLIMIT_AS, &space);
#endif
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 1);
        dup2(fd, 2);
        std::vector<std::string> all = {kObscura};
        all.insert(all.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& a : all) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv(kObscura.c_str(), argv.data());
        _exit(127);
    }
    int status = 0;
    rusage usage{};
    while (wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {}
    r.peak_mib = double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
    std::ifstream f(log);
    std::stringstream output;
    output << f.rdbuf();
    r.output = output.str();
    return r;
}

// Far more than a refusal needs (the 100,000-node chain's 2.3 MB of JSON peaks at 214 MiB, held
// as the validator's, the normaliser's and tinygltf's documents; ASan's shadow memory and redzones
// take it to 530), far less than what the inputs ask for (the bomb's decode: over 6 GB).
// No bound on time: a wall-clock limit fails on a loaded machine or under the sanitizers (the
// 100,000-node chain took 13 s under ASan at a load of 30) and proves nothing the peak does not;
// a hang is ctest's TIMEOUT.
constexpr double kRefusalMib = OBSCURA_UNDER_ASAN ? 1024.0 : 400.0;
}  // namespace

TEST_F(TextureLimits, AnImageFromTheSameWriterLoadsAtItsSize) {
    // The writer's PNGs are real images: a small one decodes to the size it declares.
    write(path("small.png"), zero_png(64, 40));
    const obscura::Scene s = obscura::load_scene(scene({"small.png"}, {"baseColorTexture"}, {0}));
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].levels[0].width, 64);
    EXPECT_EQ(s.textures[0].levels[0].height, 40);
    EXPECT_EQ(s.textures[0].levels[0].texels[0], obscura::vec4(0, 0, 0, 1));
    EXPECT_EQ(obscura::texture_bytes(64, 64), square_chain_bytes(6));
}

// A 16000 x 16000 PNG a few tens of kilobytes long, through the command line as a user runs it:
// exit 2 with the image and the limit named, in far less time and memory than its decode (the
// decoded image alone is 1 GB of RGBA8, its float mip chain 5.5 GB).
TEST_F(TextureLimits, AnImageBombIsRefusedBeforeItIsDecoded) {
    ASSERT_TRUE(fs::exists(kObscura)) << kObscura << " is not built";
    const std::string bomb = zero_png(16000, 16000);
    ASSERT_LT(bomb.size(), size_t(1) << 20) << "the bomb should be small on disk";
    write(path("bomb.png"), bomb);
    const std::string file = scene({"bomb.png"}, {"baseColorTexture"}, {0});
    const CliRun r = run_obscura({"render", file, "--size", "64x48", "--quiet", "--out", path("out")}, path("log.txt"));
    EXPECT_EQ(r.status, 2) << r.output;
    for (const std::string& part : {file, std::string("/images/0 ('bomb.png')"), std::string("16000x16000"),
                                    std::to_string(obscura::kMaxSceneTextureBytes >> 20) + " MiB"})
        EXPECT_TRUE(contains(r.output, part)) << "no '" << part << "' in: " << r.output;
    EXPECT_LT(r.peak_mib, kRefusalMib) << "the refusal should not decode the image";
    EXPECT_FALSE(fs::exists(path("out") + "/beauty.png"));
}

TEST_F(TextureLimits, EachSideHasItsLimit) {
    const uint32_t side = obscura::kMaxTextureSide;
    write(path("wide.png"), zero_png(side + 1, 1));
    write(path("tall.png"), zero_png(1, side + 1));
    write(path("edge.png"), zero_png(side, 1));
    for (const char* name : {"wide.png", "tall.png"}) {
        const std::string message = refusal(scene({name}, {"baseColorTexture"}, {0}));
        EXPECT_TRUE(contains(message, path("scene.gltf"))) << message;
        EXPECT_TRUE(contains(message, std::string("('") + name + "')")) << message;
        EXPECT_TRUE(contains(message, "more than the " + std::to_string(side) + " per side")) << message;
    }
    const obscura::Scene s = obscura::load_scene(scene({"edge.png"}, {"baseColorTexture"}, {0}));
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].levels[0].width, int(side));
}

// The scene's total: three 64x64 images under a limit of exactly two of their mip chains load
// two and refuse the third, naming it; a limit of exactly three loads all three.
TEST_F(TextureLimits, TheScenesTexturesTogetherHaveALimit) {
    for (const char* name : {"a.png", "b.png", "c.png"}) write(path(name), zero_png(64, 64));
    const std::vector<std::string> slots = {"baseColorTexture", "emissiveTexture", "occlusionTexture"};
    const std::string file = scene({"a.png", "b.png", "c.png"}, slots, {0, 1, 2});
    setenv("OBSCURA_TEXTURE_LIMIT", std::to_string(2 * square_chain_bytes(6)).c_str(), 1);
    const std::string message = refusal(file);
    EXPECT_TRUE(contains(message, file)) << message;
    EXPECT_TRUE(contains(message, "/images/2 ('c.png')")) << message;
    EXPECT_TRUE(contains(message, "with the scene's other textures " + std::to_string((3 * square_chain_bytes(6) + (1 << 20) - 1) >> 20) + " MiB")) << message;
    setenv("OBSCURA_TEXTURE_LIMIT", std::to_string(3 * square_chain_bytes(6)).c_str(), 1);
    EXPECT_EQ(obscura::load_scene(file).textures.size(), 3u);
}

// An image read both as colour (sRGB-decoded) and as data is two textures: the total counts both.
TEST_F(TextureLimits, AnImageReadAsColourAndAsDataCountsTwice) {
    write(path("a.png"), zero_png(64, 64));
    const std::string file = scene({"a.png"}, {"baseColorTexture", "occlusionTexture"}, {0, 0});
    setenv("OBSCURA_TEXTURE_LIMIT", std::to_string(2 * square_chain_bytes(6) - 1).c_str(), 1);
    const std::string message = refusal(file);
    EXPECT_TRUE(contains(message, "/images/0 ('a.png')")) << message;
    setenv("OBSCURA_TEXTURE_LIMIT", std::to_string(2 * square_chain_bytes(6)).c_str(), 1);
    EXPECT_EQ(obscura::load_scene(file).textures.size(), 2u);
}

TEST_F(TextureLimits, ALimitThatIsNotANumberIsAnError) {
    write(path("a.png"), zero_png(4, 4));
    const std::string file = scene({"a.png"}, {"baseColorTexture"}, {0});
    for (const char* bad : {"lots", "-5", "0", "12x"}) {
        setenv("OBSCURA_TEXTURE_LIMIT", bad, 1);
        EXPECT_TRUE(contains(refusal(file), "OBSCURA_TEXTURE_LIMIT")) << bad;
    }
}

// The header reader against the fields it reads: PNG's IHDR and a JPEG's first frame header,
// after other segments and fill bytes; anything else has no declared size.
TEST(DeclaredImageSize, ReadsPngAndJpegHeaders) {
    const std::string png = zero_png(300, 7);
    const auto p = obscura::declared_image_size(reinterpret_cast<const uint8_t*>(png.data()), png.size());
    ASSERT_TRUE(p);
    EXPECT_EQ(p->width, 300u);
    EXPECT_EQ(p->height, 7u);
    // SOI, an APP0 segment of 16 bytes, a fill byte, then SOF2 (progressive): length 11,
    // precision 8, height 0x1234, width 0x0567, one component.
    const std::vector<uint8_t> jpeg = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 'J', 'F', 'I', 'F', 0, 1, 1, 0, 0, 1, 0, 1, 0, 0,
                                       0xFF, 0xFF, 0xC2, 0x00, 0x0B, 0x08, 0x12, 0x34, 0x05, 0x67, 0x01, 0x01, 0x11, 0x00};
    const auto j = obscura::declared_image_size(jpeg.data(), jpeg.size());
    ASSERT_TRUE(j);
    EXPECT_EQ(j->width, 0x0567u);
    EXPECT_EQ(j->height, 0x1234u);
    EXPECT_FALSE(obscura::declared_image_size(jpeg.data(), 26));  // ends inside the frame header
    const std::string gif = "GIF89a\x10\x00\x10\x00";
    EXPECT_FALSE(obscura::declared_image_size(reinterpret_cast<const uint8_t*>(gif.data()), gif.size()));
}

// ---------------------------------------------------------------------------------------------
// The other hostile inputs, each a change of one thing in a triangle that renders.

namespace {
class HostileInput : public TextureLimits {
protected:
    json triangle() const { return textured_triangle({}, {}, {}); }
    // `obscura render FILE` must exit `status` quickly and in little memory, saying each of `parts`.
    void expect_refused(const std::vector<std::string>& args, int status, const std::vector<std::string>& parts) {
        std::vector<std::string> all = {"render"};
        all.insert(all.end(), args.begin(), args.end());
        for (const char* a : {"--quiet", "--out"}) all.push_back(a);
        all.push_back(path("out"));
        const CliRun r = run_obscura(all, path("log.txt"));
        EXPECT_EQ(r.status, status) << r.output;
        for (const std::string& part : parts) EXPECT_TRUE(contains(r.output, part)) << "no '" << part << "' in: " << r.output;
        EXPECT_LT(r.peak_mib, kRefusalMib) << r.output;
        EXPECT_FALSE(fs::exists(path("out") + "/beauty.png"));
    }
    // A GLB of the triangle with its buffer in the BIN chunk, whose header says `bin_length` bytes
    // and the container `total` bytes (0: the true total).
    std::string glb(uint32_t bin_length, uint32_t total) const {
        json j = triangle();
        j["buffers"][0].erase("uri");
        std::string js = j.dump();
        while (js.size() % 4) js += ' ';
        std::ifstream f(path("tri.bin"), std::ios::binary);
        std::string bin((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
        const uint32_t true_total = uint32_t(12 + 8 + js.size() + 8 + bin.size());
        return "glTF" + u32(2) + u32(total ? total : true_total) + u32(uint32_t(js.size())) + "JSON" + js + u32(bin_length) +
               std::string("BIN\0", 4) + bin;
    }
};
}  // namespace

TEST_F(HostileInput, TheTriangleTheyChangeRenders) {
    write(path("ok.gltf"), triangle().dump());
    const CliRun r = run_obscura({"render", path("ok.gltf"), "--size", "32x24", "--quiet", "--out", path("out")}, path("log.txt"));
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(path("out") + "/beauty.png"));
    write(path("ok.glb"), glb(60, 0));
    EXPECT_EQ(run_obscura({"render", path("ok.glb"), "--size", "32x24", "--quiet", "--out", path("out2")}, path("log.txt")).status, 0);
}

TEST_F(HostileInput, JsonNested200000Deep) {
    write(path("deep.gltf"), std::string(200000, '['));
    expect_refused({path("deep.gltf")}, 2, {path("deep.gltf"), "nesting deeper than"});
}

TEST_F(HostileInput, AnAccessorOf2To31Elements) {
    json j = triangle();
    j["accessors"][0]["count"] = uint64_t(1) << 31;
    write(path("count.gltf"), j.dump());
    expect_refused({path("count.gltf")}, 2, {path("count.gltf"), "/accessors/0", "does not fit"});
}

TEST_F(HostileInput, AGlbChunkLongerThanTheFile) {
    // Past the container's declared length, and (the container declaring as much) past the file.
    write(path("chunk.glb"), glb(1 << 20, 0));
    expect_refused({path("chunk.glb")}, 2, {path("chunk.glb"), "does not fit total GLB length"});
    const std::string whole = glb(1 << 20, 0);
    write(path("file.glb"), glb(1 << 20, uint32_t(whole.size() - 60 + (1 << 20))));
    expect_refused({path("file.glb")}, 2, {path("file.glb"), "Unexpected end of chunk data"});
}

TEST_F(HostileInput, ANodeChain100000Deep) {
    json j = triangle();
    const int depth = 100000;
    j["nodes"] = json::array();
    for (int i = 0; i + 1 < depth; ++i) j["nodes"].push_back({{"children", {i + 1}}});
    j["nodes"].push_back({{"mesh", 0}});
    write(path("chain.gltf"), j.dump());
    expect_refused({path("chain.gltf")}, 2, {path("chain.gltf"), "hierarchy is deeper than"});
}

TEST_F(HostileInput, AZeroYfov) {
    json j = triangle();
    j["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0}, {"znear", 0.1}}}}});
    j["nodes"][0]["camera"] = 0;
    write(path("yfov.gltf"), j.dump());
    expect_refused({path("yfov.gltf")}, 2, {path("yfov.gltf"), "/cameras/0/perspective/yfov"});
}

TEST_F(HostileInput, ASpotLightWithItsConesInverted) {
    json j = triangle();
    j["extensionsUsed"] = {"KHR_lights_punctual"};
    j["extensions"]["KHR_lights_punctual"]["lights"] =
        json::array({{{"type", "spot"}, {"spot", {{"innerConeAngle", 0.6}, {"outerConeAngle", 0.3}}}}});
    j["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["scenes"][0]["nodes"].push_back(1);
    write(path("cones.gltf"), j.dump());
    expect_refused({path("cones.gltf")}, 2, {path("cones.gltf"), "outerConeAngle is less than or equal to innerConeAngle"});
}

TEST_F(HostileInput, AHundredMillionLights) {
    write(path("ok.gltf"), triangle().dump());
    expect_refused({path("ok.gltf"), "--lights", "100000000"}, 1, {"--lights", "100000000"});
}

TEST_F(HostileInput, A16384SquareImageAtSsaa4) {
    write(path("ok.gltf"), triangle().dump());
    expect_refused({path("ok.gltf"), "--size", "16384x16384", "--ssaa", "4"}, 2, {"--ssaa 4", "65536x65536", "16384 pixels per side"});
}
