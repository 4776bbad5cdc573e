// Golden hashes: every frame of tests/golden/golden_frames.cpp is rendered and the XXH3-64 hash
// of each live plane's raw bytes compared with the value committed in tests/golden/frames.txt.
// The build is x86-64-v3 with explicit contraction and no fast-math, so the same source must give
// the same bits on every machine of that baseline and at every thread count: a mismatch names the
// frame and every plane that moved. When a change is meant to move bits, `make golden` rewrites
// the file and the commit says why. (docs/conventions.md, "Golden hashes", lists the CPUs the values held on.)
#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "gbuffer/compact.h"
#include "golden/golden_frames.h"
#include "test_support.h"

using namespace obscura;
using namespace obscura::golden;

namespace {
const std::vector<GoldenRecord>& committed() {
    static const std::vector<GoldenRecord> records = read_golden(OBSCURA_GOLDEN_FILE);
    return records;
}
const GoldenRecord* committed_record(const std::string& name) {
    for (const GoldenRecord& r : committed())
        if (r.name == name) return &r;
    return nullptr;
}

class Golden : public ::testing::TestWithParam<size_t> {};
}  // namespace

// A frame on a SIMD path this CPU lacks is a skip that names what is missing (the one kind of skip
// .ci/run allows, counted by name: OBSCURA_SKIP_FOR_LACK_OF).
#define SKIP_WHERE_UNAVAILABLE(frame)                                                               \
    do {                                                                                           \
        if (const std::string why = golden_unavailable_reason(frame); !why.empty())                \
            OBSCURA_SKIP_FOR_LACK_OF("AVX-512", "frame " << (frame).name << ": " << why);          \
    } while (0)

TEST_P(Golden, EveryPlaneHasItsCommittedHash) {
    const GoldenFrame& f = golden_frames()[GetParam()];
    if (f.shared()) OBSCURA_REQUIRE_SHARED();
    SKIP_WHERE_UNAVAILABLE(f);
    const GoldenRecord* expected = committed_record(f.name);
    ASSERT_NE(expected, nullptr) << "frame " << f.name << " has no hashes in " OBSCURA_GOLDEN_FILE << " (run `make golden`)";
    const Scene scene = load_golden_scene(f, obscura::testing::shared_dir());
    Frame frame(scene, golden_settings(f, scene));
    render_golden(f, frame);
    const GoldenRecord actual = hash_frame(f, frame);
    ASSERT_GE(actual.planes.size(), 2u) << f.name;
    for (const std::string& problem : compare_records(*expected, actual)) ADD_FAILURE() << problem;
}

INSTANTIATE_TEST_SUITE_P(Frames, Golden, ::testing::Range(size_t(0), golden_frames().size()),
                         [](const ::testing::TestParamInfo<size_t>& info) {
                             std::string name = golden_frames()[info.param].name;
                             for (char& c : name)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return name;
                         });

// The table covers what the golden file promises to pin, and the file matches the table.
TEST(GoldenFile, HoldsExactlyTheFramesOfTheTable) {
    ASSERT_GE(golden_frames().size(), 20u);
    for (const GoldenFrame& f : golden_frames()) EXPECT_NE(committed_record(f.name), nullptr) << f.name << " (run `make golden`)";
    for (const GoldenRecord& r : committed()) {
        bool defined = false;
        for (const GoldenFrame& f : golden_frames()) defined = defined || f.name == r.name;
        EXPECT_TRUE(defined) << "frames.txt holds " << r.name << ", which golden_frames() no longer defines";
    }
    bool pipelines[3] = {}, methods[int(AoMethod::Hybrid) + 1] = {}, tiled = false, clustered = false, ssaa = false, blend = false, far = false,
         shared = false;
    for (const GoldenFrame& f : golden_frames()) {
        pipelines[int(f.settings.pipeline)] = true;
        methods[int(f.settings.ao.method)] = true;
        tiled |= f.settings.light_culling == LightCulling::Tiled;
        clustered |= f.settings.light_culling == LightCulling::Clustered;
        ssaa |= f.settings.ssaa > 1;
        blend |= !f.blend.empty();
        far |= f.offset != dvec3(0.0);
        shared |= f.shared();
        EXPECT_FALSE(f.settings.width % 64 == 0 && f.settings.height % 64 == 0) << f.name << ": whole tiles only";
    }
    for (bool p : pipelines) EXPECT_TRUE(p);
    for (AoMethod m : {AoMethod::None, AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao,
                       AoMethod::Ssdo, AoMethod::Raytraced, AoMethod::Hybrid})
        EXPECT_TRUE(methods[int(m)]) << ao_method_name(m);
    EXPECT_TRUE(tiled && clustered && ssaa && blend && far && shared);
}

// Every option that changes bits has a frame, and so do both SIMD paths and the command line's
// default path (a frame that sets nothing but a size, on a built-in scene and a shared one).
TEST(GoldenFile, CoversEveryOptionAndTheDefaultPath) {
    using S = FrameSettings;
    auto any = [](auto&& has) {
        for (const GoldenFrame& f : golden_frames())
            if (has(f, f.settings)) return true;
        return false;
    };
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.gbuffer_format == GBufferFormat::Compact; })) << "compact";
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.ao.guard_band != 0; })) << "guard band";
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.ao.layers == 2 && s.ao.thickness == 0; })) << "layers 2";
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.ao.layers == 2 && s.ao.thickness > 0; })) << "thickness";
    for (int k : {2, 4}) EXPECT_TRUE(any([k](const GoldenFrame&, const S& s) { return s.ao.resolution == k; })) << k;
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.ao.method == AoMethod::Hybrid; })) << "hybrid";
    EXPECT_TRUE(any([](const GoldenFrame&, const S& s) { return s.ao.method == AoMethod::Raytraced && s.ao.target_error > 0; }))
        << "adaptive ray-traced AO";
    for (AoMethod m : {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo, AoMethod::Raytraced})
        EXPECT_TRUE(any([m](const GoldenFrame&, const S& s) { return s.pipeline == Pipeline::ForwardZPrepass && s.ao.method == m; }))
            << ao_method_name(m) << " in forward-zprepass";
    EXPECT_TRUE(any([](const GoldenFrame& f, const S& s) { return s.ssaa == 2 && !f.blend.empty(); })) << "ssaa 2 with BLEND";
    for (SimdPath p : {SimdPath::Avx2, SimdPath::Avx512})
        EXPECT_TRUE(any([p](const GoldenFrame& f, const S&) { return f.simd == p; })) << simd_path_name(p);
    for (bool in_shared : {false, true})
        EXPECT_TRUE(any([in_shared](const GoldenFrame& f, const S& s) {
            const std::vector<std::string> size_only{"--size", std::to_string(s.width) + "x" + std::to_string(s.height)};
            return f.shared() == in_shared && f.command == size_only;
        })) << "the default path, " << (in_shared ? "a shared scene" : "a built-in scene");
    for (const GoldenFrame& f : golden_frames())
        EXPECT_TRUE(f.settings.width <= 160 && f.settings.height <= 120) << f.name << " is larger than 160x120";
}

// Every model folder of ../shared/scenes (and of its khronos-tests/) has a frame: the folders are
// read from disk, so a scene added there without a frame fails here.
TEST(GoldenFile, CoversEverySharedScene) {
    OBSCURA_REQUIRE_SHARED();
    namespace fs = std::filesystem;
    const fs::path scenes = fs::path(obscura::testing::shared_dir()) / "scenes";
    std::vector<std::string> folders;
    for (const fs::directory_entry& e : fs::directory_iterator(scenes)) {
        const std::string name = e.path().filename().string();
        if (!e.is_directory() || name == "invalid") continue;  // the validator's corpus is not a scene
        if (name != "khronos-tests") folders.push_back("scenes/" + name + "/");
        else
            for (const fs::directory_entry& k : fs::directory_iterator(e.path()))
                if (k.is_directory()) folders.push_back("scenes/khronos-tests/" + k.path().filename().string() + "/");
    }
    EXPECT_GE(folders.size(), 13u + 14u);
    for (const std::string& folder : folders) {
        int frames = 0;
        for (const GoldenFrame& f : golden_frames()) frames += f.scene.rfind(folder, 0) == 0;
        EXPECT_GE(frames, 1) << folder << " has no golden frame";
    }
}

// A frame over another changes one setting of it. That setting must move some plane both frames
// have (a plane only one of them has proves nothing: it has no counterpart), else the frame pins
// nothing the other does not; except where it is another route to the same frame (a SIMD path,
// forward-zprepass against deferred), which must move none.
TEST(GoldenFile, OptionFramesDifferFromTheirBaseWhereTheyShould) {
    int variants = 0;
    for (const GoldenFrame& f : golden_frames()) {
        if (f.over.empty()) continue;
        const GoldenRecord* mine = committed_record(f.name);
        const GoldenRecord* base = committed_record(f.over);
        ASSERT_TRUE(mine && base) << f.name << " over " << f.over;
        std::map<std::string, uint64_t> base_hashes;
        for (const PlaneHash& p : base->planes) base_hashes[p.plane] = p.hash;
        int moved = 0;
        for (const PlaneHash& p : mine->planes) {
            auto it = base_hashes.find(p.plane);
            moved += it != base_hashes.end() && it->second != p.hash;
        }
        if (f.same_bits) {
            EXPECT_EQ(moved, 0) << f.name << " moved " << moved << " planes of " << f.over << ", which it must equal";
            EXPECT_EQ(mine->planes.size(), base->planes.size()) << f.name;
        } else {
            EXPECT_GT(moved, 0) << f.name << " has the hashes of " << f.over << ": its setting changes nothing";
        }
        ++variants;
    }
    EXPECT_GE(variants, 15);
}

// XXH3-64 is the upstream algorithm (a plane hash means the same on every machine and in every
// xxHash build): inputs of 1 to 3 bytes computed from the specification (xxHash's
// doc/xxhash_spec.md, "XXH3 ... len 1-3": the bytes and length combined into 32 bits, xored with
// the first two 32-bit words of the default secret, then the XXH64 avalanche), and the empty
// input's published value (xxhsum's sanity vectors, seed 0).
namespace {
uint64_t xxh64_avalanche(uint64_t h) {
    h ^= h >> 33;
    h *= 0xC2B2AE3D27D4EB4Full;
    h ^= h >> 29;
    h *= 0x165667B19E3779F9ull;
    h ^= h >> 32;
    return h;
}
uint64_t xxh3_1to3_from_spec(const uint8_t* in, size_t len) {
    const uint32_t c1 = in[0], c2 = in[len >> 1], c3 = in[len - 1];
    const uint32_t combined = (c1 << 16) | (c2 << 24) | c3 | (uint32_t(len) << 8);
    const uint64_t bitflip = uint64_t(0x396cfeb8u ^ 0xbe4ba423u);  // secret bytes b8 fe 6c 39 | 23 a4 4b be, little-endian
    return xxh64_avalanche(uint64_t(combined) ^ bitflip);
}
}  // namespace

TEST(GoldenFile, Xxh3MatchesItsSpecification) {
    EXPECT_EQ(xxh3_64("", 0), 0x2D06800538D394C2ull);
    const uint8_t bytes[3] = {0x00, 0x61, 0xff};
    for (size_t len = 1; len <= 3; ++len) EXPECT_EQ(xxh3_64(bytes, len), xxh3_1to3_from_spec(bytes, len)) << len << " bytes";
}

// A plane whose bytes change is named, with the frame; so are a plane that appears, one that
// goes away and a changed definition.
TEST(GoldenFile, ComparisonNamesTheFrameAndThePlaneThatMoved) {
    const GoldenFrame& f = golden_frames().front();
    const Scene scene = load_golden_scene(f, "");
    Frame frame(scene, golden_settings(f, scene));
    render_golden(f, frame);
    const GoldenRecord clean = hash_frame(f, frame);
    EXPECT_TRUE(compare_records(clean, clean).empty());
    // One bit of one beauty pixel.
    uint32_t bits;
    std::memcpy(&bits, &frame.beauty[1].data[7], 4);
    bits ^= 1u;
    std::memcpy(&frame.beauty[1].data[7], &bits, 4);
    const GoldenRecord moved = hash_frame(f, frame);
    const std::vector<std::string> problems = compare_records(clean, moved);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("frame " + f.name), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("plane beauty.G moved"), std::string::npos) << problems[0];

    GoldenRecord fewer = clean, renamed = clean;
    fewer.planes.pop_back();
    renamed.description += " changed";
    EXPECT_NE(compare_records(fewer, clean).at(0).find("is live now and has no committed hash"), std::string::npos);
    EXPECT_NE(compare_records(clean, fewer).at(0).find("is no longer live"), std::string::npos);
    EXPECT_NE(compare_records(renamed, clean).at(0).find("definition changed"), std::string::npos);
}

// The file format round-trips, and a malformed line is refused naming the file and the line.
TEST(GoldenFile, ReadsWhatItWritesAndRefusesMalformedLines) {
    const std::string dir = ::testing::TempDir();
    GoldenRecord r{"a-frame", "scene=builtin:plane size=3x2", {{"Z", "3x2", 0x0123456789abcdefull}, {"beauty.R", "3x2", 42}}};
    {
        std::ofstream out(dir + "/golden_ok.txt");
        write_golden(out, {r}, "header\nsecond line");
    }
    const std::vector<GoldenRecord> back = read_golden(dir + "/golden_ok.txt");
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].name, r.name);
    EXPECT_EQ(back[0].description, r.description);
    ASSERT_EQ(back[0].planes.size(), 2u);
    EXPECT_EQ(back[0].planes[0].hash, 0x0123456789abcdefull);
    EXPECT_EQ(back[0].planes[1].hash, 42u);
    EXPECT_TRUE(compare_records(r, back[0]).empty());
    {
        std::ofstream out(dir + "/golden_bad.txt");
        out << "frame x\n  Z 3x2 12345\n";
    }
    try {
        read_golden(dir + "/golden_bad.txt");
        ADD_FAILURE() << "a short hash was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("golden_bad.txt: line 2"), std::string::npos) << e.what();
    }
}
